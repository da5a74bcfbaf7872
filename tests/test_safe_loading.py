"""Loading a checkpoint, a reward file or a demonstrations file never runs code from it: crafted
payloads of every file kind are refused before anything in them is built (issue 29, item 2)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import torch

from gac.algos.encoded_reward import EncodedReward
from gac.algos.reward_file import REWARD_FORMAT, load_reward_file, save_reward_file
from gac.data.demos import DemonstrationsError, load_demonstrations
from gac.errors import UserError
from gac.run.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from gac.score.networks import RewardMLP

SHIPPED = sorted((Path(__file__).resolve().parent.parent / "gac" / "experts").glob("*/*.pt"))


class _Payload:
    """Unpickling this runs `touch <marker>` (what a crafted file would do)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _crafted(path: Path, marker: Path, **extra) -> Path:
    torch.save({"step": 3, "payload": _Payload(marker), **extra}, path)
    return path


def test_a_checkpoint_with_a_payload_is_refused_without_running_it(tmp_path) -> None:
    marker = tmp_path / "ran"
    path = _crafted(tmp_path / "latest.pt", marker)
    with pytest.raises(CheckpointError, match="system.*could run code"):
        load_checkpoint(path)
    assert not marker.exists()


def test_a_reward_file_naming_any_class_is_refused(tmp_path) -> None:
    marker = tmp_path / "ran"
    path = _crafted(tmp_path / "reward.pt", marker, format=REWARD_FORMAT)
    with pytest.raises(UserError, match="could run code"):
        load_reward_file(path)
    assert not marker.exists()
    # a plain file whose "class" is an importable callable (the subprocess.Popen)
    state = {
        "format": REWARD_FORMAT,
        "class": "subprocess.Popen",
        "kwargs": {"args": ["touch", str(marker)]},
        "state_dict": {},
    }
    save_checkpoint(tmp_path / "popen.pt", state)
    with pytest.raises(UserError, match="names the reward 'subprocess.Popen'; the kinds are"):
        load_reward_file(tmp_path / "popen.pt")
    assert not marker.exists()


def test_a_demonstrations_file_with_a_payload_is_refused(tmp_path) -> None:
    marker = tmp_path / "ran"
    with pytest.raises(DemonstrationsError):
        load_demonstrations(_crafted(tmp_path / "demos.pt", marker))
    assert not marker.exists()


def test_numeric_numpy_state_loads_and_object_arrays_are_refused(tmp_path) -> None:
    rng = np.random.default_rng(0)
    state = {
        "theta": np.arange(3.0),
        "empty": np.zeros((0, 2), dtype=np.float32),
        "counts": np.arange(4, dtype=np.uint32),
        "flag": np.bool_(True),
        "scalar": np.float64(2.5),
        "rng": rng.bit_generator.state,
        "env_random": np.random.RandomState(1).get_state(),
        "gen": torch.Generator().manual_seed(3).get_state(),
    }
    save_checkpoint(tmp_path / "ok.pt", state)
    loaded = load_checkpoint(tmp_path / "ok.pt")
    np.testing.assert_array_equal(loaded["theta"], state["theta"])
    assert loaded["counts"].dtype == np.uint32 and loaded["scalar"] == 2.5
    assert loaded["rng"] == state["rng"] and loaded["empty"].shape == (0, 2)
    torch.save({"x": np.array([None, 1], dtype=object)}, tmp_path / "obj.pt")
    with pytest.raises(CheckpointError, match="could run code"):
        load_checkpoint(tmp_path / "obj.pt")


def test_a_non_finite_learned_state_is_refused(tmp_path) -> None:
    save_checkpoint(tmp_path / "nan.pt", {"agent": {"w": torch.tensor([1.0, float("nan")])}})
    with pytest.raises(CheckpointError, match=r"agent.w = nan \(not finite\)"):
        load_checkpoint(tmp_path / "nan.pt")


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_the_shipped_experts_load(path) -> None:
    state = load_checkpoint(path)
    assert state["format"]


def _reward_state(net: torch.nn.Module, **fields) -> dict:
    weights = {k: v.detach().clone() for k, v in net.state_dict().items()}
    return {"format": REWARD_FORMAT, "state_dict": weights, **fields}


def test_reward_files_round_trip_by_kind_and_old_files_by_class_path(tmp_path) -> None:
    kwargs = {"obs_dim": 3, "action_dim": 2, "hidden_dim": 8, "hidden_depth": 1, "sigmoid": True}
    net = RewardMLP(**kwargs)
    loaded = load_reward_file(save_reward_file(tmp_path / "new.pt", net, kwargs))
    assert load_checkpoint(tmp_path / "new.pt")["kind"] == "reward_mlp"
    obs, action = torch.randn(4, 3), torch.randn(4, 2)
    torch.testing.assert_close(loaded(obs, action), net(obs, action))
    old = _reward_state(net, kwargs=kwargs, **{"class": "gac.score.networks.RewardMLP"})
    save_checkpoint(tmp_path / "old.pt", old)
    torch.testing.assert_close(load_reward_file(tmp_path / "old.pt")(obs, action), net(obs, action))
    pixels = {"obs_shape": [3, 16, 16], "reward": {"obs_dim": 50, "action_dim": 2}}
    encoded = EncodedReward(**pixels)
    assert isinstance(
        load_reward_file(save_reward_file(tmp_path / "px.pt", encoded, pixels)), EncodedReward
    )


@pytest.mark.parametrize(
    "change, message",
    [
        ({"kwargs": {"obs_dim": 3, "action_dim": 2, "args": ["ls"]}}, "unknown \\['args'\\]"),
        ({"kwargs": {"obs_dim": -3, "action_dim": 2}}, "kwargs.obs_dim must be an integer >= 1"),
        ({"kwargs": {"obs_dim": 3.5, "action_dim": 2}}, "kwargs.obs_dim must be an integer"),
        ({"kwargs": {"obs_dim": 4, "action_dim": 2}}, "net.0.weight has shape \\(8, 5\\)"),
        ({"kind": "gac.score.networks.RewardMLP"}, "the kinds are reward_mlp, encoded_reward"),
        ({"format": "something"}, "not a gac learned-reward file"),
    ],
)
def test_a_reward_file_that_does_not_fit_is_one_user_error(tmp_path, change, message) -> None:
    kwargs = {"obs_dim": 3, "action_dim": 2, "hidden_dim": 8}
    state = {**_reward_state(RewardMLP(**kwargs), kind="reward_mlp", kwargs=kwargs), **change}
    save_checkpoint(tmp_path / "reward.pt", state)
    with pytest.raises(UserError, match=message):
        load_reward_file(tmp_path / "reward.pt")


def test_a_reward_file_with_a_nan_weight_is_a_user_error_not_divergence(tmp_path) -> None:
    kwargs = {"obs_dim": 3, "action_dim": 2, "hidden_dim": 8}
    state = _reward_state(RewardMLP(**kwargs), kind="reward_mlp", kwargs=kwargs)
    state["state_dict"]["net.0.weight"][0, 0] = float("nan")
    save_checkpoint(tmp_path / "reward.pt", state)
    with pytest.raises(UserError, match="state_dict.net.0.weight = nan"):
        load_reward_file(tmp_path / "reward.pt")


@pytest.mark.parametrize(
    "key, value",
    [
        ("env.workspace", "this.s"),
        ("algo.dmc._target_", "os.system"),
        ("env.problem._target_", "os.getcwd"),
    ],
)
def test_a_copied_run_naming_a_class_outside_gac_is_refused_and_imports_nothing(
    tmp_path, monkeypatch, capsys, key, value
) -> None:
    """gac-evaluate on a run whose config.yaml was edited to name another package's class: one
    `error:` line (exit 2) naming the key, and the module is never imported (issue 41, item 5)."""
    import sys

    from omegaconf import OmegaConf

    import gac.commands.cli
    from gac.workspace import make_workspace
    from tests.conftest import compose_train

    run = tmp_path / "run"
    make_workspace(compose_train(["num_steps=5", "progress=false"]), run).train()
    cfg = OmegaConf.load(run / "config.yaml")
    OmegaConf.update(cfg, key, value, force_add=True)
    OmegaConf.save(cfg, run / "config.yaml")
    monkeypatch.delitem(sys.modules, "this", raising=False)
    monkeypatch.setattr(sys, "argv", ["gac-evaluate", f"run={run}"])
    with pytest.raises(SystemExit) as exit_info:
        gac.commands.cli.evaluate()
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error:")]
    assert exit_info.value.code == 2 and len(lines) == 1, lines
    assert f"{key}={value}" in lines[0] and "outside gac" in lines[0]
    assert "this" not in sys.modules
