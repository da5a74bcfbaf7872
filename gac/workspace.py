"""The Workspace: seeding, construction, the train/eval loop, checkpoint and resume.

Each environment family (tabular MDPs, Keane-Wolpin, DeepMind Control) has one Workspace subclass;
the env config names it in `workspace:` so adding a family never edits this file. Only this module,
its subclasses and `gac.cli` know Hydra/OmegaConf; algorithms take plain typed arguments.
"""

from __future__ import annotations

import random
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any

import numpy as np
import torch
from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf

from gac.checkpoint import LATEST
from gac.logging import MetricsLogger


class NotAvailableError(RuntimeError):
    """A command asked for something this environment family does not provide (yet)."""


def seed_everything(seed: int) -> np.random.Generator:
    """Seed Python, NumPy and torch once from the config; returns the run's NumPy generator."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    return np.random.default_rng(seed)


class Workspace(ABC):
    """One run: owns the run directory, the logger and the checkpoints.

    Subclasses build their environment and algorithm from `cfg` in `__init__` and implement
    `train`; `evaluate`, `make_demonstrations` and `transfer` are optional capabilities.
    """

    def __init__(self, cfg: DictConfig, run_dir: str | Path) -> None:
        self.cfg = cfg
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.checkpoint_dir = self.run_dir / "checkpoints"
        self.rng = seed_everything(int(cfg.seed))
        self.device = torch.device(cfg.get("device", "cpu"))
        if cfg.get("num_threads"):  # small networks on a shared CPU lose much to oversubscription
            torch.set_num_threads(int(cfg.num_threads))

    @property
    def latest_checkpoint(self) -> Path:
        return self.checkpoint_dir / LATEST

    def make_logger(self) -> MetricsLogger:
        """The run's metrics logger, as configured by the `logger` group."""
        log_cfg = self.cfg.logger
        wandb_kwargs = None
        if log_cfg.get("wandb", False):
            wandb_kwargs = {
                "project": log_cfg.get("project", "gac"),
                "mode": log_cfg.get("mode", "offline"),
                "name": self.run_dir.name,
                "config": OmegaConf.to_container(self.cfg, resolve=True),
            }
        return MetricsLogger(
            self.run_dir,
            use_wandb=bool(log_cfg.get("wandb", False)),
            wandb_kwargs=wandb_kwargs,
            console=bool(log_cfg.get("console", False)),
        )

    @abstractmethod
    def train(self) -> dict[str, Any]:
        """Run the configured job; returns the final metrics (also written to metrics.json)."""

    def evaluate(self, num_episodes: int) -> dict[str, Any]:
        """Evaluate the run's learned policy; families without one raise `NotAvailableError`."""
        raise NotAvailableError(
            f"gac-evaluate is not available for env family {self.cfg.env.family!r} yet"
        )

    def make_demonstrations(self, num_episodes: int, path: Path) -> Path:
        """Roll the run's policy out into a demonstrations file."""
        raise NotAvailableError(
            f"gac-demos is not available for env family {self.cfg.env.family!r} yet"
        )

    def transfer(self, target_env: DictConfig, num_steps: int) -> dict[str, Any]:
        """Re-optimise the run's learned reward in another environment."""
        raise NotAvailableError(
            f"gac-transfer is not available for env family {self.cfg.env.family!r} yet"
        )


def make_workspace(cfg: DictConfig, run_dir: str | Path) -> Workspace:
    """Build the Workspace named by `cfg.env.workspace` (a dotted class path)."""
    target = cfg.env.get("workspace")
    if not target:
        raise ValueError(f"env config {cfg.env.get('name')!r} does not name a `workspace:` class")
    cls = get_class(target)
    if not issubclass(cls, Workspace):
        raise TypeError(f"{target} is not a gac.workspace.Workspace")
    return cls(cfg, run_dir)
