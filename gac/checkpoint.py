"""Atomic checkpoints: dicts of state_dicts plus counters plus the resolved config.

Writes go to a temporary file in the same directory and are renamed over the target, so a
killed run never leaves a half-written `latest.pt`.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import torch

LATEST = "latest.pt"
FINAL = "final.pt"


class CheckpointError(RuntimeError):
    """A checkpoint file is missing, corrupt or of the wrong kind."""


def atomic_write(path: str | Path, write) -> None:
    """Call `write(f)` on a binary temporary file beside `path`, then rename it over `path`:
    the file is replaced whole or not at all (a failed write leaves no temporary behind)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write `text` to `path` atomically (temporary file + rename)."""
    atomic_write(path, lambda f: f.write(text.encode("utf-8")))


def strict_json(value: Any) -> Any:
    """`value` with every NaN or infinite float replaced by None, so that `json.dumps` writes
    standard JSON (null) that any parser (jq, R, JavaScript) reads."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    return value


def atomic_write_json(path: str | Path, value: Any, indent: int = 1) -> None:
    """Write `value` as standard JSON (non-finite numbers as null) to `path` atomically."""
    text = json.dumps(strict_json(value), indent=indent, allow_nan=False) + "\n"
    atomic_write_text(path, text)


def read_json_object(path: str | Path) -> dict[str, Any] | None:
    """The JSON object in `path`, or None when the file is absent, unreadable or not an object
    (a summary file of a run that is still being written, or of another kind)."""
    try:
        value = json.loads(Path(path).read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError, UnicodeDecodeError):
        return None
    return value if isinstance(value, dict) else None


def save_checkpoint(path: str | Path, state: dict[str, Any]) -> None:
    """Save `state` (state_dicts, counters, RNG states, config) to `path` atomically."""
    atomic_write(path, lambda f: torch.save(state, f))


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    """Load a checkpoint written by `save_checkpoint`; raises `CheckpointError` naming the file."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint not found: {path}")
    try:
        state = torch.load(path, map_location=map_location, weights_only=False)
    except Exception as exc:  # torch raises several types for truncated/corrupt files
        raise CheckpointError(f"checkpoint {path} is corrupt or unreadable: {exc}") from exc
    if not isinstance(state, dict):
        raise CheckpointError(
            f"checkpoint {path} does not hold a dict (got {type(state).__name__})"
        )
    return state
