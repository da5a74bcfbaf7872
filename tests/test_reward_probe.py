"""The learned-reward probe (gac.reward_probe) on a smoke GAC run of the mock task."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gac.checkpoint import load_checkpoint
from gac.reward_probe import learned_reward, main, probe, replay_transitions, summary
from gac.workspace import make_workspace
from tests.conftest import compose_train
from tests.workspaces.imitation_demos import save_reach_demonstrations


@pytest.fixture(scope="module")
def gac_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("probe")
    demos = save_reach_demonstrations(root / "demos.pt", 2)
    overrides = ["env=mock_reach", "experiment=smoke", "num_steps=300", "progress=false"]
    overrides += ["algo=gac", f"demos={demos}", "num_demos=1"]
    run = root / "gac"
    make_workspace(compose_train(overrides), run).train()
    return run


def test_the_probe_reports_each_behaviour_and_the_runs_replay(gac_run, tmp_path) -> None:
    doc = probe(gac_run, [gac_run], num_steps=50, last=120)
    assert doc["source_algo"] == "gac" and doc["env"] == "mock_reach"
    keys = set(doc["results"])
    assert {"demonstrations", "random policy (mock_reach)", "zero policy (mock_reach)"} <= keys
    replay = doc["results"][f"replay of {gac_run}"]
    assert replay["num_steps"] == 120
    # the replay entry is the reward net on the buffer's last 120 transitions
    obs, action, true = replay_transitions(gac_run, 120)
    state = load_checkpoint(gac_run / "checkpoints" / "final.pt")["replay"]
    np.testing.assert_array_equal(obs[-1], np.asarray(state["obs"])[int(state["next"]) - 1])
    assert replay["true"] == pytest.approx(float(np.mean(true)))
    np.testing.assert_allclose(replay["obs_mean"], obs.mean(axis=0), atol=1e-4)
    from gac.algos.transfer import load_source_reward

    net = load_source_reward(gac_run, obs.shape[1], action.shape[1])
    assert replay["learned"] == pytest.approx(float(learned_reward(net, obs, action).mean()))
    main(["--source", str(gac_run), "--out", str(tmp_path / "p.json"), "--rollout-steps", "20"])
    assert json.loads((tmp_path / "p.json").read_text())[0]["source"] == str(gac_run)


def test_summary_of_constant_values_has_no_correlation() -> None:
    out = summary(np.ones(4), np.arange(4.0))
    assert out == {"learned": 1.0, "true": 1.5, "corr": out["corr"], "num_steps": 4}
    assert np.isnan(out["corr"])
    assert summary(np.arange(4.0), 2 * np.arange(4.0))["corr"] == pytest.approx(1.0)
