"""What software a run was trained with: `environment.json` in its run directory.

Two runs of one config on one seed give the same metrics only with the same builds of the
libraries under them (a MuJoCo or torch release changes the floating-point path, and with it
every later step of an RL run). So each time a run starts or resumes, the Workspace appends an
entry to `environment.json`: `{"starts": [{"step", "time", "python", "platform", "cpu",
"packages": {name: version or null}, "gac_commit", "gac_dirty"}]}` (`cpu`: `cpu_info()`, the
model and the instruction sets a speed choice depends on) (`step`: 0 for a fresh start, else the
checkpoint's step; the git fields null outside a git checkout). A run resumed under other
versions shows it there; gac-report does not read it.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from gac.run.checkpoint import atomic_write_json, read_json_object
from gac.run.run_dir import ENVIRONMENT_FILE

# The distributions whose builds decide a run's numbers.
PACKAGES = ("gac", "torch", "numpy", "mujoco", "dm-control", "hydra-core", "omegaconf")


def package_versions(names: tuple[str, ...] = PACKAGES) -> dict[str, str | None]:
    """`{distribution: installed version}`, None for one that is not installed."""
    versions: dict[str, str | None] = {}
    for name in names:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


# CPU flags that decide which kernels (and which precision) are fast here
CPU_FLAGS = ("avx2", "fma", "avx512f", "avx512_bf16", "amx_bf16", "amx_tile", "avx512_vnni")


def cpu_info() -> dict[str, Any]:
    """`{"model", "cores", "flags": [the CPU_FLAGS it has], "torch_capability", "native_bf16"}`
    (model and flags from /proc/cpuinfo on Linux, else the platform's processor and null)."""
    import torch

    model, flags = None, None
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        text = ""
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "model name" and model is None:
            model = value.strip()
        if key.strip() == "flags" and flags is None:
            have = set(value.split())
            flags = [f for f in CPU_FLAGS if f in have]
    return {
        "model": model or platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "flags": flags,
        "torch_capability": torch.backends.cpu.get_cpu_capability(),
        "native_bf16": bool(torch.ops.mkldnn._is_mkldnn_bf16_supported()),
    }


def _git(repo: Path, *args: str) -> str:
    out = subprocess.run(
        ["git", *args], cwd=repo, capture_output=True, text=True, check=True, timeout=10
    )
    return out.stdout.strip()


def git_state(repo: Path) -> tuple[str | None, bool | None]:
    """(HEAD commit, whether tracked files differ from it) when `repo` is the top of a git
    checkout, else (None, None) (also without git, or for a package installed elsewhere)."""
    try:
        if Path(_git(repo, "rev-parse", "--show-toplevel")).resolve() != repo.resolve():
            return None, None
        commit = _git(repo, "rev-parse", "HEAD")
        dirty = bool(_git(repo, "status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return None, None
    return commit, dirty


def environment_entry(step: int) -> dict[str, Any]:
    """One `starts` entry: the step the run (re)starts at and the software it runs on."""
    commit, dirty = git_state(Path(__file__).resolve().parents[2])  # the checkout holding gac/
    return {
        "step": int(step),
        "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "cpu": cpu_info(),
        "packages": package_versions(),
        "gac_commit": commit,
        "gac_dirty": dirty,
    }


def record_start(run_dir: Path, step: int) -> None:
    """Append this start's entry to `<run_dir>/environment.json` (atomically; an unreadable
    earlier file is replaced by this one entry rather than stopping the run)."""
    path = Path(run_dir) / ENVIRONMENT_FILE
    starts = (read_json_object(path) or {}).get("starts")
    starts = list(starts) if isinstance(starts, list) else []
    starts.append(environment_entry(step))
    atomic_write_json(path, {"starts": starts})
