"""Which precision g_psi's matmuls run in: float32, bfloat16, or `auto` (the faster, measured).

bfloat16 under autocast is several times cheaper on CPUs with native bf16 (AVX512-BF16, AMX)
and on GPUs, and a trap elsewhere: on an AVX2-only CPU one Eq. 4 step on walker took 758 ms in
bf16 against 20 ms in float32 (bf16 is emulated there). So:

- `auto` times one forward and backward pass of the Q-gradient network's output layer at the
  run's own sizes in both precisions, once per process and size, and takes bf16 only where it
  measures faster by `MARGIN`; it never picks a precision that measures slower;
- asking for `bfloat16` on a CPU without native bf16 is kept (it is what was asked) with a
  warning naming the measured cost.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

import torch

from gac.errors import SettingError, warn

PRECISIONS = ("float32", "bfloat16", "auto")
MARGIN = 0.9  # bf16 must take at most this fraction of float32's time to be chosen
_CHOICES: dict[tuple[str, int, int, int], tuple[str, float, float]] = {}


@contextlib.contextmanager
def matmul_precision(device: torch.device, precision: str) -> Iterator[None]:
    """Run the network passes inside in `precision`: "float32" as they are, "bfloat16" under
    torch.autocast (bf16 matmuls with float32 accumulation and float32 master weights)."""
    if precision == "float32":
        yield
        return
    with torch.autocast(device_type=device.type, dtype=torch.bfloat16):
        yield


def native_bf16(device: torch.device) -> bool:
    """Whether `device` computes bf16 natively (a CUDA GPU, or a CPU whose oneDNN has bf16
    kernels: AVX512-BF16 or AMX)."""
    if device.type == "cuda":
        return True
    if device.type != "cpu":
        return False
    return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())


def time_output_layer(
    device: torch.device, precision: str, rows: int, hidden: int, outputs: int, repeats: int = 3
) -> float:
    """Best-of-`repeats` seconds of one forward + backward pass of a `hidden -> outputs` linear
    layer on `rows` inputs in `precision` (after one untimed pass)."""
    layer = torch.nn.Linear(hidden, outputs, device=device)
    x = torch.randn(rows, hidden, device=device)
    best = float("inf")
    for i in range(repeats + 1):
        start = time.perf_counter()
        with matmul_precision(device, precision):
            out = layer(x)
        out.float().square().mean().backward()
        if device.type == "cuda":
            torch.cuda.synchronize(device)
        if i:
            best = min(best, time.perf_counter() - start)
    return best


def resolve_precision(
    requested: str, device: torch.device, rows: int, hidden: int, outputs: int
) -> str:
    """The precision a ScoreLearner runs in: `requested`, or for `auto` the faster measured one
    (cached per process and size; see the module doc). Warns when bf16 is asked for on a CPU
    without native bf16."""
    if requested not in PRECISIONS:
        raise SettingError(f"precision must be one of {PRECISIONS}; got {requested!r}")
    if requested == "bfloat16" and device.type == "cpu" and not native_bf16(device):
        warn(
            "score.precision=bfloat16 on a CPU without native bf16 (no AVX512-BF16 or AMX): "
            "its matmuls are emulated and can be many times slower than float32; "
            "score.precision=auto picks the faster"
        )
    if requested != "auto":
        return requested
    key = (device.type, rows, hidden, outputs)
    if key not in _CHOICES:
        fp32 = time_output_layer(device, "float32", rows, hidden, outputs)
        bf16 = time_output_layer(device, "bfloat16", rows, hidden, outputs)
        _CHOICES[key] = ("bfloat16" if bf16 <= MARGIN * fp32 else "float32", fp32, bf16)
    return _CHOICES[key][0]


def measured_choices() -> dict[str, dict[str, float | str]]:
    """What `auto` measured in this process: `{"<device> rows x hidden -> outputs": {"chosen",
    "float32_ms", "bfloat16_ms"}}` (for a run's record)."""
    return {
        f"{d} {r}x{h}->{o}": {"chosen": c, "float32_ms": 1e3 * f, "bfloat16_ms": 1e3 * b}
        for (d, r, h, o), (c, f, b) in _CHOICES.items()
    }
