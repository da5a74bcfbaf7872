"""The re-optimisation diagnostics of issue 39 (algo=transfer): a positive affine rescale of the
frozen reward (at a fixed SAC temperature, so that the rescale is not undone by the temperature's
own tuning), an ensemble (mean or min) of several frozen rewards, and a replay that starts with
the source's demonstrations; each checked against the reward by hand, and labelled in the
report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from gac.algos.reward_file import load_reward_file
from gac.algos.reward_transforms import AffineReward, RewardEnsemble
from gac.algos.transfer import source_config, source_sac_config
from gac.errors import UserError
from gac.workspace import make_workspace
from tests.conftest import compose_train
from tests.workspaces.imitation_demos import save_reach_demonstrations

BASE = ["env=mock_reach", "experiment=smoke", "num_steps=200", "progress=false"]


@pytest.fixture(scope="module")
def sources(tmp_path_factory) -> dict[str, Path]:
    """Two finished GAC smoke runs (seeds 0 and 1) on mock_reach and their demonstrations."""
    root = tmp_path_factory.mktemp("sources")
    demos = save_reach_demonstrations(root / "demos.pt", 2)
    runs = {}
    for seed in (0, 1):
        run = root / f"gac{seed}"
        cfg = compose_train([*BASE, "algo=gac", f"demos={demos}", "num_demos=1", f"seed={seed}"])
        make_workspace(cfg, run).train()
        runs[f"gac{seed}"] = run
    return runs


def _transfer(sources, *extra: str, run: Path):
    cfg = compose_train([*BASE, "algo=transfer", f"algo.source={sources['gac0']}", *extra])
    return make_workspace(cfg, run)


def _probe(dim: int = 2, n: int = 64) -> tuple[torch.Tensor, torch.Tensor]:
    gen = torch.Generator().manual_seed(0)
    return torch.randn(n, dim, generator=gen), torch.rand(n, 1, generator=gen) * 2 - 1


def test_the_rescaled_reward_is_scale_r_plus_shift(tmp_path, sources) -> None:
    ws = _transfer(sources, "algo.dmc.reward_scale=10", "algo.dmc.reward_shift=-2", run=tmp_path)
    raw = load_reward_file(sources["gac0"] / "reward.pt")
    obs, act = _probe()
    torch.testing.assert_close(ws.agent.reward_net(obs, act), 10 * raw(obs, act) - 2)
    torch.testing.assert_close(
        ws.agent.policy_reward(obs, act, obs).squeeze(-1), 10 * raw(obs, act) - 2
    )
    with pytest.raises(UserError, match="reward_scale must be > 0"):
        AffineReward(raw, scale=-1.0)


def test_a_fixed_temperature_stays_at_the_sources_temperature(tmp_path, sources) -> None:
    ws = _transfer(sources, "rl.learn_temperature=false", "algo.dmc.reward_scale=10", run=tmp_path)
    source_temperature = source_sac_config(source_config(sources["gac0"]))["init_temperature"]
    assert ws.agent.sac.learn_temperature is False
    ws.train()
    assert float(ws.agent.sac.alpha) == pytest.approx(source_temperature, rel=1e-6)
    logged = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    alphas = {row["train/alpha"] for row in logged if "train/alpha" in row}
    assert alphas and all(a == pytest.approx(source_temperature, rel=1e-6) for a in alphas)


@pytest.mark.parametrize("combine", ["mean", "min"])
def test_the_ensemble_is_the_mean_or_min_of_its_rewards(tmp_path, sources, combine) -> None:
    other = sources["gac1"] / "reward.pt"
    ws = _transfer(
        sources,
        f"algo.dmc.reward_ensemble=[{other}]",
        f"algo.dmc.reward_ensemble_combine={combine}",
        run=tmp_path,
    )
    first, second = (load_reward_file(s / "reward.pt") for s in sources.values())
    obs, act = _probe()
    both = torch.stack([first(obs, act), second(obs, act)])
    expected = both.mean(0) if combine == "mean" else both.min(0).values
    torch.testing.assert_close(ws.agent.reward_net(obs, act), expected)
    assert not torch.equal(first(obs, act), second(obs, act))  # two different rewards
    final = ws.train()  # trains, checkpoints and reports like any transfer
    assert np.isfinite(final["eval/episode_reward"])
    with pytest.raises(UserError, match="at least 2"):
        RewardEnsemble([first])
    with pytest.raises(UserError, match="combine must be one of"):
        RewardEnsemble([first, second], "max")


def test_demonstrations_in_the_replay_are_its_first_rows(tmp_path, sources) -> None:
    ws = _transfer(sources, "algo.dmc.demos_in_replay=true", "num_steps=60", run=tmp_path)
    demos = ws.agent.source_demos
    ws.train()
    rows = ws.replay.state_dict()
    n = demos.num_transitions
    np.testing.assert_array_equal(rows["obs"][:n], demos.obs.numpy())
    np.testing.assert_array_equal(rows["action"][:n], demos.action.numpy())
    assert len(ws.replay) == n + 60


def test_the_report_names_each_diagnostic(tmp_path, sources) -> None:
    from gac.report import write_report

    other = sources["gac1"] / "reward.pt"
    variants = {
        "scaled": ["algo.dmc.reward_scale=10"],
        "ensemble": [f"algo.dmc.reward_ensemble=[{other}]", "algo.dmc.reward_ensemble_combine=min"],
        "demos": ["algo.dmc.demos_in_replay=true"],
        "fixed": ["rl.learn_temperature=false", "algo.dmc.reward_scale=10"],
    }
    for name, extra in variants.items():
        _transfer(sources, *extra, "num_steps=50", run=tmp_path / "sweep" / name).train()
    write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    labels = set(doc["results"]["mock_reach"])
    assert {"gac reward (x 10 + 0)", "gac reward (min of 2 rewards)"} <= labels, labels
    assert "gac reward (demos in replay)" in labels, labels
    assert "gac reward (x 10 + 0, temperature fixed)" in labels, labels


def test_a_reward_from_outside_the_source_is_labelled_external(tmp_path, sources) -> None:
    """A reference reward (another run's, or a released one) re-optimised with a source run's
    settings: source.json says external_reward with no return, the report's column says so."""
    from gac.report import write_report

    other = sources["gac1"] / "reward.pt"
    run = tmp_path / "sweep" / "external"
    _transfer(sources, f"algo.reward_file={other}", "num_steps=50", run=run).train()
    described = json.loads((run / "source.json").read_text())
    assert described["external_reward"] is True and described["return"] is None
    assert described["algo"] is None and described["variant"] == ""
    write_report(tmp_path / "sweep")
    labels = set(
        json.loads((tmp_path / "sweep" / "report.json").read_text())["results"]["mock_reach"]
    )
    assert labels == {"external reward (reward reward.pt)"}, labels


def test_a_released_set_of_external_rewards_pools_in_one_column(tmp_path, sources) -> None:
    """External rewards named `<set>_<i>.pt` (one file each of a released set, as the authors'
    walker_walk_0..2) are one column, `reward <set>_*.pt`, as a learned reward's source seeds
    are one column; a lone file keeps its name."""
    import shutil

    from gac.report import write_report
    from gac.report.runs import reward_set_name

    assert reward_set_name("authors_walker_walk_0.pt") == "authors_walker_walk_*.pt"
    assert reward_set_name("reward.pt") == "reward.pt" and reward_set_name("run_2") == "run_2"
    for i in (0, 1):
        released = tmp_path / "released" / f"set_{i}.pt"
        released.parent.mkdir(exist_ok=True)
        shutil.copy(sources[f"gac{i}"] / "reward.pt", released)
        run = tmp_path / "sweep" / f"set_{i}"
        _transfer(sources, f"algo.reward_file={released}", "num_steps=50", run=run).train()
    write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert set(doc["results"]["mock_reach"]) == {"external reward (reward set_*.pt)"}
    assert len(doc["results"]["mock_reach"]["external reward (reward set_*.pt)"]) == 2


def test_the_report_grids_each_reward_by_re_optimisation_seed(tmp_path, sources) -> None:
    """`reward_quality_by_seed`: a row per re-optimised reward (its source run's name, or an
    external file's), a value per re-optimisation seed, the row's mean; the same numbers as
    each run's final return."""
    from gac.report import write_report

    runs = {
        "own_s0": ["seed=0"],
        "own_s1": ["seed=1"],
        "ext_s1": ["seed=1", f"algo.reward_file={sources['gac1'] / 'reward.pt'}"],
    }
    for name, extra in runs.items():
        _transfer(sources, *extra, "num_steps=50", run=tmp_path / "sweep" / name).train()
    out = write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    final = {
        name: json.loads((tmp_path / "sweep" / name / "metrics.json").read_text())[
            "eval/episode_reward"
        ]
        for name in runs
    }
    rows = {(r["column"], r["reward"]): r for r in doc["reward_quality_by_seed"]["mock_reach"]}
    assert set(rows) == {
        ("gac reward", "gac0"),
        ("external reward (reward reward.pt)", "reward.pt"),
    }, rows
    own = rows[("gac reward", "gac0")]
    assert own["values"] == {"0": [final["own_s0"]], "1": [final["own_s1"]]}
    assert own["mean"] == pytest.approx((final["own_s0"] + final["own_s1"]) / 2)
    assert rows[("external reward (reward reward.pt)", "reward.pt")]["values"] == {
        "1": [final["ext_s1"]]
    }
    text = out.read_text()
    assert "Reward quality by re-optimisation seed (mock_reach" in text
    assert "| column | reward | seed 0 | seed 1 | mean |" in text


def _source_with_snapshots(sources, tmp_path: Path) -> Path:
    """gac0's run copied, with two reward snapshots: gac0's reward at 100 and gac1's at 200."""
    import shutil

    run = tmp_path / "source"
    shutil.copytree(sources["gac0"], run)
    (run / "rewards").mkdir(exist_ok=True)
    shutil.copy(sources["gac0"] / "reward.pt", run / "rewards" / "reward_100.pt")
    shutil.copy(sources["gac1"] / "reward.pt", run / "rewards" / "reward_200.pt")
    return run


def test_reward_snapshots_mean_is_the_mean_of_every_snapshot(tmp_path, sources) -> None:
    """reward_snapshots=mean: SAC on the mean of the source's rewards/reward_<step>.pt (the
    time-average of the game's rewards), labelled in the report; refused without snapshots or
    beside an explicit reward file or ensemble."""
    from gac.report import write_report

    source = _source_with_snapshots(sources, tmp_path)
    cfg = compose_train(
        [*BASE, "algo=transfer", f"algo.source={source}", "algo.dmc.reward_snapshots=mean"]
    )
    ws = make_workspace(cfg, tmp_path / "sweep" / "mean")
    first, second = (load_reward_file(s / "reward.pt") for s in sources.values())
    obs, act = _probe()
    expected = (first(obs, act) + second(obs, act)) / 2
    torch.testing.assert_close(ws.agent.reward_net(obs, act), expected)
    ws.cfg.num_steps = 50
    ws.train()
    write_report(tmp_path / "sweep")
    labels = set(
        json.loads((tmp_path / "sweep" / "report.json").read_text())["results"]["mock_reach"]
    )
    assert labels == {"gac reward (mean of 2 rewards)"}, labels
    # the explicit ensemble of the same rewards (the final reward.pt is gac0's, as reward_100)
    explicit = f"algo.dmc.reward_ensemble=[{source / 'rewards' / 'reward_200.pt'}]"
    cfg = compose_train([*BASE, "algo=transfer", f"algo.source={source}", explicit])
    ws = make_workspace(cfg, tmp_path / "sweep" / "explicit")
    torch.testing.assert_close(ws.agent.reward_net(obs, act), expected)
    ws.cfg.num_steps = 50
    ws.train()
    write_report(tmp_path / "sweep")
    results = json.loads((tmp_path / "sweep" / "report.json").read_text())["results"]
    assert len(results["mock_reach"]["gac reward (mean of 2 rewards)"]) == 2  # one column
    with pytest.raises(UserError, match="saved no rewards/reward_<step>.pt"):
        _transfer(sources, "algo.dmc.reward_snapshots=mean", run=tmp_path / "none")
    with pytest.raises(UserError, match="not combined with reward_file or reward_ensemble"):
        make_workspace(
            compose_train([*BASE, "algo=transfer", f"algo.source={source}",
                           "algo.dmc.reward_snapshots=mean",
                           f"algo.dmc.reward_ensemble=[{source / 'reward.pt'}]"]),
            tmp_path / "both",
        )  # fmt: skip
    with pytest.raises(UserError, match="reward_snapshots must be one of final, mean"):
        _transfer(sources, "algo.dmc.reward_snapshots=last", run=tmp_path / "bad")


def test_reward_snapshots_running_mean_follows_the_sources_clock(tmp_path, sources) -> None:
    """reward_snapshots=running_mean: at step t SAC's critic sees the mean of the snapshots
    saved by step t (the first alone before its step), the whole mean after the last; the
    clock survives a checkpoint, the count is logged and the report labels the column."""
    from gac.algos.reward_transforms import RunningMeanReward
    from gac.report import write_report

    source = _source_with_snapshots(sources, tmp_path)  # gac0's reward at 100, gac1's at 200
    cfg = compose_train(
        [*BASE, "algo=transfer", f"algo.source={source}", "algo.dmc.reward_snapshots=running_mean"]
    )
    ws = make_workspace(cfg, tmp_path / "sweep" / "running")
    first, second = (load_reward_file(s / "reward.pt") for s in sources.values())
    obs, act = _probe()
    agent = ws.agent
    for step, expected in (
        (0, first(obs, act)),
        (150, first(obs, act)),
        (200, (first(obs, act) + second(obs, act)) / 2),
        (10_000, (first(obs, act) + second(obs, act)) / 2),
    ):
        agent.reward_clock.set_step(step)
        torch.testing.assert_close(agent.reward_net(obs, act), expected)
        torch.testing.assert_close(
            agent.policy_reward(obs, act, obs).squeeze(-1), expected
        )  # what SAC's critic target reads
    agent.reward_clock.set_step(150)
    restored = make_workspace(cfg, tmp_path / "restored").agent
    restored.load_state_dict(agent.state_dict())
    assert int(restored.reward_clock.active) == 1
    ws.cfg.num_steps = 250
    ws.train()
    records = [
        json.loads(line)
        for line in (tmp_path / "sweep" / "running" / "metrics.jsonl").read_text().splitlines()
    ]
    averaged = [r["train/reward_snapshots_averaged"] for r in records if
                "train/reward_snapshots_averaged" in r]  # fmt: skip
    assert averaged and averaged[-1] == 2.0, averaged
    write_report(tmp_path / "sweep")
    labels = set(
        json.loads((tmp_path / "sweep" / "report.json").read_text())["results"]["mock_reach"]
    )
    assert labels == {"gac reward (running mean of 2 rewards)"}, labels
    with pytest.raises(UserError, match="steps must increase"):
        RunningMeanReward([first, second], [200, 100])
