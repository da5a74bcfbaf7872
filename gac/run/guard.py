"""The divergence guard: one check of metrics and of checkpoint state for every family.

`check_metrics` runs on every record the Workspace logs, `check_state` on every state it is about
to checkpoint; both raise `DivergenceError` naming the step and the first non-finite quantity,
so a run stops before it writes NaN parameters over its last good checkpoint.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np
import torch

from gac.errors import DivergenceError

# Checkpoint entries that hold data or bookkeeping rather than learned state (the replay is
# environment data, RNG states are integers, the config is text): not scanned.
UNSCANNED = frozenset({"replay", "rng", "env_random", "config", "last_eval"})


def _non_finite(value: Any) -> Any | None:
    """The offending value if `value` is a non-finite float / array / tensor, else None."""
    if isinstance(value, torch.Tensor):
        if value.is_floating_point() or value.is_complex():
            if not bool(torch.isfinite(value).all()):
                return "nan" if bool(torch.isnan(value).any()) else "inf"
        return None
    if isinstance(value, np.ndarray):
        if np.issubdtype(value.dtype, np.inexact) and not np.isfinite(value).all():
            return "nan" if np.isnan(value).any() else "inf"
        return None
    if isinstance(value, float | np.floating) and not math.isfinite(float(value)):
        return float(value)
    return None


def _leaves(tree: Any, prefix: str) -> Iterator[tuple[str, Any]]:
    if isinstance(tree, Mapping):
        for key, value in tree.items():
            if prefix == "" and key in UNSCANNED:
                continue
            yield from _leaves(value, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(tree, list | tuple):
        for i, value in enumerate(tree):
            yield from _leaves(value, f"{prefix}[{i}]")
    else:
        yield prefix, tree


def first_non_finite(tree: Any) -> tuple[str, Any] | None:
    """(path, value) of the first non-finite float in a nested dict/list of numbers, arrays and
    tensors (top-level `UNSCANNED` keys skipped), or None."""
    for path, leaf in _leaves(tree, ""):
        bad = _non_finite(leaf)
        if bad is not None:
            return path, bad
    return None


def check_metrics(metrics: Mapping[str, Any], step: int) -> None:
    """Raise DivergenceError if a logged metric is NaN or infinite."""
    found = first_non_finite(dict(metrics))
    if found is not None:
        raise DivergenceError(step, *found)


def check_state(state: Mapping[str, Any], step: int) -> None:
    """Raise DivergenceError if the state about to be checkpointed holds a non-finite value."""
    found = first_non_finite(state)
    if found is not None:
        raise DivergenceError(step, f"checkpoint state {found[0]}", found[1])
