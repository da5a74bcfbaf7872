"""Atomic checkpoints: dicts of state_dicts plus counters plus the resolved config.

Writes go to a temporary file in the same directory and are renamed over the target, so a
killed run never leaves a half-written `latest.pt`.

Loading never runs code from the file: `load_checkpoint` reads with `torch.load(...,
weights_only=True)`, which builds only tensors and plain containers (dict, list, tuple, str,
numbers, None), plus `NUMPY_GLOBALS`: numpy's array and scalar reconstructors and its numeric
dtypes (run states hold numpy arrays and RNG states; object arrays, whose items could be any
class, are refused). A file that names any other class or function is refused before anything
in it is built, and one whose learned state holds a NaN or infinity is refused too.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy._core import multiarray as _np_multiarray

from gac.errors import UserError
from gac.run.guard import first_non_finite


class CheckpointError(UserError):
    """A checkpoint file is missing, corrupt, unsafe or of the wrong kind."""


# What a checkpoint may hold besides tensors and plain containers: numpy arrays and scalars of
# numeric dtypes, under numpy 2's module names and numpy 1's (`numpy.core`), as the files of
# earlier runs name them. Nothing here calls code a file chooses.
_NUMERIC_DTYPES = [type(np.dtype(code)) for code in "?bhilqBHILQefdgFDG"]
NUMPY_GLOBALS: list[Any] = [
    bytes,  # an empty array's data pickles as `bytes()` (protocol 2)
    np.ndarray,
    np.dtype,
    *_NUMERIC_DTYPES,
    _np_multiarray._reconstruct,
    _np_multiarray.scalar,
    (_np_multiarray._reconstruct, "numpy.core.multiarray._reconstruct"),
    (_np_multiarray.scalar, "numpy.core.multiarray.scalar"),
]


def _file_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


_FILE_MODE = _file_mode()


def atomic_write(path: str | Path, write) -> None:
    """Call `write(f)` on a binary temporary file beside `path`, then rename it over `path`:
    the file is replaced whole or not at all (a failed write leaves no temporary behind)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, _FILE_MODE)  # mkstemp's 0600 -> what open() would give (0644 at umask 022)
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


def tensors_digest(tensors: dict[str, torch.Tensor]) -> str:
    """A sha256 hex digest of named tensors (names, dtypes, shapes and values): equal for equal
    networks whatever file or write produced them."""
    digest = hashlib.sha256()
    for name in sorted(tensors):
        tensor = tensors[name].detach().cpu().contiguous()
        digest.update(f"{name}:{tensor.dtype}:{tuple(tensor.shape)};".encode())
        digest.update(tensor.numpy().tobytes() if tensor.numel() else b"")
    return digest.hexdigest()


def save_checkpoint(path: str | Path, state: dict[str, Any]) -> None:
    """Save `state` (state_dicts, counters, RNG states, config) to `path` atomically."""
    atomic_write(path, lambda f: torch.save(state, f))


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    """Load a checkpoint written by `save_checkpoint` without running code from it (see the
    module doc); raises `CheckpointError` naming the file when it is missing, corrupt, names a
    class outside tensors / plain containers / `NUMPY_GLOBALS`, or holds a non-finite value
    in its learned state."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint not found: {path}")
    try:
        with torch.serialization.safe_globals(NUMPY_GLOBALS):
            state = torch.load(path, map_location=map_location, weights_only=True)
    except pickle.UnpicklingError as exc:
        if "weights only load failed" in str(exc).lower() or "unsupported" in str(exc).lower():
            found = _unsafe_globals(path)
            raise CheckpointError(
                f"{path} is refused: it holds {found or 'objects'} beyond tensors, plain "
                "containers and numeric numpy arrays, and loading it could run code"
            ) from None
        raise CheckpointError(f"checkpoint {path} is corrupt or unreadable: {exc}") from exc
    except Exception as exc:  # torch raises several types for truncated/corrupt files
        raise CheckpointError(f"checkpoint {path} is corrupt or unreadable: {exc}") from exc
    if not isinstance(state, dict):
        raise CheckpointError(
            f"checkpoint {path} does not hold a dict (got {type(state).__name__})"
        )
    found = first_non_finite(state)  # learned state only: data and RNG states are skipped
    if found is not None:
        raise CheckpointError(f"{path} is refused: {found[0]} = {found[1]} (not finite)")
    return state


def _unsafe_globals(path: Path) -> str:
    """The classes / functions a refused file names (for the message), or ''."""
    try:
        names = torch.serialization.get_unsafe_globals_in_checkpoint(path)
    except Exception:  # noqa: BLE001 (only decorates a message; the file is refused anyway)
        return ""
    allowed = {
        f"{g.__module__}.{g.__qualname__}" for g in NUMPY_GLOBALS if not isinstance(g, tuple)
    }
    names = [n for n in names if n not in allowed and not n.startswith("numpy.core.")]
    return ", ".join(names[:4])
