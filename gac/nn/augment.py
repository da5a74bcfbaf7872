"""Random-shift image augmentation (DrQ, Kostrikov et al., 2021; DrQ-v2, Yarats et al., 2022).

Each image of a batch is padded by `pad` pixels on every side (replicating its border) and
cropped back to its size at an offset drawn uniformly from {0, ..., 2 pad}^2: a shift by up to
`pad` pixels in each direction. Integer shifts, as DrQ-v2's bilinear form reduces to on its
pixel-aligned grid. Used on pixel observations for SAC's critic and actor updates and for the
learned rewards' (discriminators', r_theta's, g_psi's) inputs.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor


def random_shift(
    images: Tensor,
    pad: int,
    generator: torch.Generator | None = None,
    offsets: Tensor | None = None,
) -> Tensor:
    """Shift each image of `images [B, C, H, W]` by up to `pad` pixels; same shape and dtype.

    `offsets [B, 2]` (row, column crop offsets in [0, 2 pad]) fixes the shifts (tests);
    by default they are drawn with `generator`. `pad=0` returns `images` unchanged.
    """
    if images.dim() != 4:
        raise ValueError(f"random_shift expects [B, C, H, W] images; got {tuple(images.shape)}")
    if pad < 0:
        raise ValueError(f"pad must be >= 0; got {pad}")
    if pad == 0:
        return images
    n, _, h, w = images.shape
    if offsets is None:
        offsets = torch.randint(0, 2 * pad + 1, (n, 2), generator=generator, device=images.device)
    offsets = offsets.to(images.device)
    padded = F.pad(images.float(), (pad, pad, pad, pad), mode="replicate").to(images.dtype)
    rows = (offsets[:, :1] + torch.arange(h, device=images.device))[:, :, None]  # [B, H, 1]
    cols = (offsets[:, 1:] + torch.arange(w, device=images.device))[:, None, :]  # [B, 1, W]
    batch = torch.arange(n, device=images.device)[:, None, None]
    return padded.permute(0, 2, 3, 1)[batch, rows, cols].permute(0, 3, 1, 2).contiguous()
