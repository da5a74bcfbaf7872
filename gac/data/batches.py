"""Typed batches of transitions (NamedTuples of tensors, one shape comment per field)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch


class TransitionBatch(NamedTuple):
    """B transitions (x, a, r, x', a'). `obs_shape` is `(D,)` from states, `(C, H, W)` from pixels.

    `discount` is the environment's continuation flag, *not* yet multiplied by gamma: 1 for an
    ordinary step and for a time-limit end (bootstrap through it), 0 only at a true terminal.
    `next_action` is the action actually taken at `next_obs` (demonstrations carry it, for
    SARSA-style targets such as the expert's Q-gradient); replay batches leave it `None`.
    """

    obs: torch.Tensor  # [B, *obs_shape] float32 (uint8 pixels are cast, not rescaled)
    action: torch.Tensor  # [B, A] float32 in [-1, 1]
    reward: torch.Tensor  # [B, 1] float32, the environment's reward
    next_obs: torch.Tensor  # [B, *obs_shape] float32
    discount: torch.Tensor  # [B, 1] float32 in {0, 1} (continuation; multiply by gamma)
    next_action: torch.Tensor | None = None  # [B, A] float32, or None


def _to_device(array: np.ndarray, device: torch.device) -> torch.Tensor:
    """A host array on `device`; to CUDA through pinned memory, asynchronously, in its own
    dtype (uint8 pixels cross the bus at a quarter of float32's bytes)."""
    if device.type != "cuda":
        return torch.as_tensor(array, device=device)
    host = torch.from_numpy(np.ascontiguousarray(array)).pin_memory()
    return host.to(device, non_blocking=True)


def to_batch(arrays: dict[str, np.ndarray], device: torch.device | str = "cpu") -> TransitionBatch:
    """Turn numpy arrays keyed by `TransitionBatch` field names into a batch on `device`.

    `reward` and `discount` may be `[B]` or `[B, 1]`; they come out `[B, 1]`.
    """
    fields = {}
    for name in TransitionBatch._fields:
        value = arrays.get(name)
        if value is None:
            if name != "next_action":
                raise ValueError(f"batch is missing field {name!r}")
            fields[name] = None
            continue
        tensor = _to_device(np.asarray(value), torch.device(device)).float()
        if name in ("reward", "discount") and tensor.dim() == 1:
            tensor = tensor.unsqueeze(-1)
        fields[name] = tensor
    return TransitionBatch(**fields)


def first_rows(batch: TransitionBatch, num: int) -> TransitionBatch:
    """The first `num` transitions of `batch` (all of them when it holds fewer)."""
    return TransitionBatch(*(None if x is None else x[:num] for x in batch))


def concat_batches(a: TransitionBatch, b: TransitionBatch) -> TransitionBatch:
    """Rows of `a` then `b` (fields present in both; next_action only if both carry it)."""
    return TransitionBatch(
        *(None if x is None or y is None else torch.cat([x, y]) for x, y in zip(a, b, strict=True))
    )
