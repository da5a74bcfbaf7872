"""Shared helpers: compose the real Hydra configs (conf/) the way `gac-train` does."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig

import gac  # noqa: F401  (registers the config resolvers, as gac-train does)

REPO = Path(__file__).resolve().parent.parent
CONF_DIR = str(REPO / "conf")
BIN = REPO / ".venv" / "bin"


def compose_train(overrides: list[str]) -> DictConfig:
    """The `gac-train` config for `overrides`, without the hydra section."""
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose(config_name="train", overrides=overrides)


@pytest.fixture
def console_script():
    """Path of an installed console script (gac-train, ...), from the venv running the tests."""

    def path(name: str) -> str:
        import sys

        candidate = Path(sys.executable).parent / name
        return str(candidate if candidate.exists() else BIN / name)

    return path


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Tests run tiny networks: one intra-op thread is fastest and does not oversubscribe a
    shared 2-core machine (with the default count and a loaded CPU some ran 20x slower)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(autouse=True)
def _quiet_wandb(monkeypatch):
    monkeypatch.setenv("WANDB_MODE", os.environ.get("WANDB_MODE", "offline"))
