"""A run directory, once for every family: the names of its files, the checkpoint a finished
or stopped run is read from, and its resolved config.

    <run dir>/
      config.yaml          the resolved config (Workspace.prepare; every reader goes through
                           `read_run_config`)
      .hydra/              Hydra's record: config.yaml (unresolved), overrides.yaml, hydra.yaml
      .lock                held while a process runs it (gac.run.run_lock)
      environment.json     the software of each start (gac.run.provenance)
      metrics.jsonl        one record per log call; metrics.csv at close (gac.run.logging)
      metrics.json         the final metrics and the run's status
      checkpoints/         latest.pt (overwritten, resumed from) and final.pt (at the end)
      reward.pt            a DMC imitation run's learned reward (for gac-transfer)
      rewards/reward_<step>.pt   its reward along the run (rl.reward_snapshot_every_steps;
                           gac-transfer reward=<step>)
      reward.npz           a tabular run's estimated reward weights
      theta.json           a Keane-Wolpin or tabular run's estimate (gac.estimation.inference)
      demos.npz            a Keane-Wolpin run's demonstrations
      source.json          what a transfer or DIRECT run was built from
      evaluation.json      gac-evaluate's result
      demos.pt, demos_pixels.pt   gac-demos' default outputs
      wandb/               wandb's own folder, when the logger enables it

These names are read back by later commands (resume, gac-evaluate, gac-transfer, gac-report,
`python -m gac.commands.reward_probe`), so runs written earlier stay readable only while they stay.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from omegaconf import DictConfig, OmegaConf

from gac.errors import UserError

RESOLVED_CONFIG = "config.yaml"
HYDRA_DIR = ".hydra"
HYDRA_CONFIG, HYDRA_OVERRIDES, HYDRA_SETTINGS = "config.yaml", "overrides.yaml", "hydra.yaml"
LOCK_FILE = ".lock"
ENVIRONMENT_FILE = "environment.json"
METRICS_JSONL = "metrics.jsonl"
METRICS_CSV = "metrics.csv"
METRICS_FINAL = "metrics.json"
CHECKPOINT_DIR = "checkpoints"
LATEST = "latest.pt"
FINAL = "final.pt"
REWARD_FILE = "reward.pt"
REWARD_SNAPSHOT_DIR = "rewards"
REWARD_ARRAYS = "reward.npz"
THETA_FILE = "theta.json"  # a run's estimate by name beside the truth, with its standard errors
KW_DEMOS_FILE = "demos.npz"
SOURCE_FILE = "source.json"  # in a transfer or DIRECT run: describe_source of its source
EVALUATION_FILE = "evaluation.json"
STATE_DEMOS_FILE, PIXEL_DEMOS_FILE = "demos.pt", "demos_pixels.pt"
WANDB_DIR = "wandb"
# gac-counterfactual's output directory: its resolved config.yaml and this
COUNTERFACTUAL_FILE = "counterfactual.json"


def checkpoint_dir(run_dir: str | Path) -> Path:
    """`<run dir>/checkpoints`."""
    return Path(run_dir) / CHECKPOINT_DIR


def checkpoint_path(run_dir: str | Path) -> Path | None:
    """The checkpoint a run is read from after training: `final.pt`, else `latest.pt` (a run
    stopped early); None when it has neither."""
    for name in (FINAL, LATEST):
        path = checkpoint_dir(run_dir) / name
        if path.is_file():
            return path
    return None


def reward_snapshot_path(run_dir: str | Path, step: int) -> Path:
    """`<run dir>/rewards/reward_<step>.pt`: the learned reward as it was at env step `step`."""
    return Path(run_dir) / REWARD_SNAPSHOT_DIR / f"reward_{int(step)}.pt"


def reward_snapshot_steps(run_dir: str | Path) -> list[int]:
    """The env steps at which a run saved its reward (`reward_snapshot_path`), ascending."""
    steps = []
    for path in (Path(run_dir) / REWARD_SNAPSHOT_DIR).glob("reward_*.pt"):
        suffix = path.stem.removeprefix("reward_")
        if suffix.isdigit():
            steps.append(int(suffix))
    return sorted(steps)


def read_run_config(run_dir: str | Path, role: str = "") -> DictConfig:
    """A run directory's resolved `config.yaml`; a UserError naming the directory (after
    `role`, e.g. "transfer source") when it is absent, not YAML or not a mapping."""
    run_dir = Path(run_dir)
    name = f"{role} {run_dir}" if role else str(run_dir)
    path = run_dir / RESOLVED_CONFIG
    if not path.is_file():
        raise UserError(f"{name} is not a gac run directory (no {RESOLVED_CONFIG})")
    try:
        cfg = OmegaConf.load(path)
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise UserError(f"{path} is not readable YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(cfg, DictConfig):
        raise UserError(f"{path} does not hold a config mapping")
    return cfg


def run_config_dict(run_dir: str | Path, role: str = "") -> dict[str, Any]:
    """`read_run_config` as plain containers (for code that takes no OmegaConf: algorithms)."""
    return OmegaConf.to_container(read_run_config(run_dir, role), resolve=True)
