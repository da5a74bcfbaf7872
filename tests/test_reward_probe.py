"""The learned-reward probe (gac.commands.reward_probe) on a smoke GAC run of the mock task."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gac.commands.reward_probe import (
    average_ranks,
    discounted_weight_by_true_band,
    learned_by_true_band,
    learned_reward,
    main,
    probe,
    replay_transitions,
    summary,
)
from gac.errors import UserError
from gac.run.checkpoint import load_checkpoint
from gac.workspace import make_workspace
from tests.conftest import compose_train
from tests.workspaces.imitation_demos import save_reach_demonstrations


@pytest.fixture(scope="module")
def gac_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("probe")
    demos = save_reach_demonstrations(root / "demos.pt", 2)
    overrides = ["env=mock_reach", "experiment=smoke", "num_steps=300", "progress=false"]
    overrides += ["algo=gac", f"demos={demos}", "num_demos=1", "rl.reward_snapshot_every_steps=150"]
    run = root / "gac"
    make_workspace(compose_train(overrides), run).train()
    return run


def test_the_probe_reports_each_behaviour_and_the_runs_replay(gac_run, tmp_path) -> None:
    doc = probe(gac_run, [gac_run], num_steps=50, last=120)
    assert doc["source_algo"] == "gac" and doc["env"] == "mock_reach"
    keys = set(doc["results"])
    assert {"demonstrations", "random policy (mock_reach)", "zero policy (mock_reach)"} <= keys
    weights = doc["results"]["demonstrations"]["eq7_weight_by_true"]
    assert sum(b["weight"] for b in weights) == pytest.approx(1.0)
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
    assert (out["learned"], out["true"], out["num_steps"]) == (1.0, 1.5, 4)
    assert np.isnan(out["corr"]) and np.isnan(out["spearman"])
    assert summary(np.arange(4.0), 2 * np.arange(4.0))["corr"] == pytest.approx(1.0)


def test_spearman_is_the_correlation_of_ranks_with_ties_averaged() -> None:
    np.testing.assert_array_equal(average_ranks(np.array([3.0, 1.0, 3.0, 2.0])), [2.5, 0, 2.5, 1])
    # a monotone but nonlinear reward ranks like the true one: Spearman 1, Pearson below it
    true = np.linspace(0.0, 1.0, 50)
    out = summary(np.exp(8 * true), true)
    assert out["spearman"] == pytest.approx(1.0) and out["corr"] < 0.9
    assert summary(-true, true)["spearman"] == pytest.approx(-1.0)


def test_learned_reward_by_band_of_the_true_one() -> None:
    true = np.array([0.0, 0.05, 0.2, 0.95, 1.0])
    learned = np.array([1.0, 3.0, 5.0, 7.0, 9.0])
    bands = learned_by_true_band(learned, true, bands=(0.0, 0.1, 0.5, 0.9, 1.0))
    assert [b["true"] for b in bands] == [[0.0, 0.1], [0.1, 0.5], [0.5, 0.9], [0.9, 1.0]]
    assert [b["learned"] for b in bands] == [2.0, 5.0, None, 8.0]  # the last band is closed
    assert [b["num_steps"] for b in bands] == [2, 1, 0, 2]


def test_eq7_weight_by_band_is_gamma_to_the_t_from_each_episode_start() -> None:
    # two episodes of 3 steps: a low-reward first step then high; gamma 0.5 weighs 1, 0.5, 0.25
    true = np.array([0.0, 1.0, 1.0, 0.2, 0.95, 1.0])
    bands = discounted_weight_by_true_band(true, np.array([3, 3]), 0.5, bands=(0.0, 0.5, 1.0))
    assert [b["true"] for b in bands] == [[0.0, 0.5], [0.5, 1.0]]
    assert [b["weight"] for b in bands] == pytest.approx([2 / 3.5, 1.5 / 3.5])
    flat = discounted_weight_by_true_band(true, np.array([6]), 1.0, bands=(0.0, 0.5, 1.0))
    assert [b["weight"] for b in flat] == pytest.approx([2 / 6, 4 / 6])  # gamma 1: step counts
    with pytest.raises(ValueError, match="episode lengths sum to 5, but there are 6 steps"):
        discounted_weight_by_true_band(true, np.array([2, 3]), 0.5)


def test_a_snapshot_on_whole_replays_and_their_pool(gac_run, tmp_path) -> None:
    from gac.algos.transfer import load_source_reward
    from gac.run.run_dir import reward_snapshot_path

    doc = probe(gac_run, [gac_run, gac_run], num_steps=20, last=0, reward="150")
    assert doc["reward_file"] == str(reward_snapshot_path(gac_run, 150).resolve())
    obs, action, true = replay_transitions(gac_run, 0)  # the whole buffer
    state = load_checkpoint(gac_run / "checkpoints" / "final.pt")["replay"]
    assert obs.shape[0] == int(state["size"])
    net = load_source_reward(gac_run, obs.shape[1], action.shape[1], doc["reward_file"])
    entry = doc["results"][f"replay of {gac_run}"]
    assert entry["learned"] == pytest.approx(float(learned_reward(net, obs, action).mean()))
    pooled = doc["results"]["pooled replays"]
    assert pooled["num_steps"] == 2 * entry["num_steps"]
    assert pooled["learned"] == pytest.approx(entry["learned"])
    no_rollouts = probe(gac_run, [gac_run], num_steps=0, last=0, reward="150")
    assert set(no_rollouts["results"]) == {"demonstrations", f"replay of {gac_run}"}
    with pytest.raises(UserError, match="rollout length must be >= 0"):
        probe(gac_run, [], num_steps=-1)
    with pytest.raises(UserError, match="saved no reward at step 7"):
        probe(gac_run, [], num_steps=5, reward="7")
    out = tmp_path / "p.json"
    main(["--source", str(gac_run), "--reward", "150", "300", "--out", str(out),
          "--rollout-steps", "5"])  # fmt: skip
    files = [e["reward_file"] for e in json.loads(out.read_text())]
    assert [Path(f).name for f in files] == ["reward_150.pt", "reward_300.pt"]
