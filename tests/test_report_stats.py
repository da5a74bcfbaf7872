"""The rliable-style estimators of gac.report.stats and their use in gac-report."""

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf
from scipy.stats import trim_mean

import gac.report.runs
from gac.report import write_report
from gac.report.plots import mean_ci_over_covering_runs
from gac.report.stats import (
    iqm,
    mann_whitney_fraction,
    mean_ci,
    normalize,
    performance_profile,
    pooled,
    probability_of_improvement,
    run_score_distribution,
    stratified_bootstrap_ci,
)
from tests.conftest import make_run


def pooled_mean(scores) -> float:
    return float(np.mean(pooled(scores)))


# --- IQM ---------------------------------------------------------------------------------------


def test_iqm_by_hand() -> None:
    # sorted: 1 2 | 3 4 5 7 | 10 100 -> int(8 / 4) = 2 cut from each end
    assert iqm([10, 1, 100, 3, 2, 4, 7, 5]) == pytest.approx((3 + 4 + 5 + 7) / 4)
    # 10 values: int(2.5) = 2 cut from each end, 6 kept
    assert iqm(np.arange(10.0)) == pytest.approx(np.mean(np.arange(2.0, 8.0)))
    assert iqm([3.0]) == 3.0 and iqm([1.0, 5.0, 9.0]) == 5.0  # n < 4: nothing cut
    with pytest.raises(ValueError):
        iqm([])


def test_iqm_matches_scipy_trim_mean_pooled_over_runs_and_tasks() -> None:
    rng = np.random.default_rng(1)
    for n in range(1, 40):
        x = rng.standard_normal(n) ** 3
        assert iqm(x) == pytest.approx(trim_mean(x, 0.25))
    matrix = rng.exponential(size=(7, 5))  # (runs, tasks): pooled, as rliable's aggregate
    assert iqm(matrix) == pytest.approx(trim_mean(matrix, 0.25, axis=None))
    tasks = {"a": matrix[:, 0], "b": matrix[:3, 1]}
    assert iqm(tasks) == pytest.approx(trim_mean(np.r_[matrix[:, 0], matrix[:3, 1]], 0.25))


def test_normalize_maps_the_references_to_zero_and_one() -> None:
    assert normalize([0.0, 50.0, 100.0, 150.0], 0.0, 100.0).tolist() == [0.0, 0.5, 1.0, 1.5]
    assert normalize([10.0], 10.0, 20.0).tolist() == [0.0]
    with pytest.raises(ValueError):
        normalize([1.0], 5.0, 5.0)


# --- stratified bootstrap ---------------------------------------------------------------------


def test_bootstrap_ci_contains_the_estimate_and_is_deterministic_given_the_seed() -> None:
    rng = np.random.default_rng(2)
    scores = {"a": rng.normal(size=10), "b": rng.normal(5, 2, size=7)}
    ci = stratified_bootstrap_ci(scores, iqm, reps=500, seed=3)
    assert ci.estimate == pytest.approx(iqm(scores))
    assert ci.lo <= ci.estimate <= ci.hi and ci.lo < ci.hi
    assert stratified_bootstrap_ci(scores, iqm, reps=500, seed=3) == ci
    assert stratified_bootstrap_ci(scores, iqm, reps=500, seed=4) != ci
    one_task = stratified_bootstrap_ci(scores["a"], iqm, reps=500)  # an array is one task
    assert one_task.lo <= iqm(scores["a"]) <= one_task.hi


def test_bootstrap_ci_narrows_with_more_runs() -> None:
    rng = np.random.default_rng(5)
    widths = []
    for n in (5, 20, 80, 320):
        ci = stratified_bootstrap_ci({"t": rng.normal(size=n)}, iqm, reps=500)
        widths.append(ci.hi - ci.lo)
    assert widths == sorted(widths, reverse=True)
    assert widths[-1] < widths[0] / 4


def test_bootstrap_resamples_runs_within_each_task() -> None:
    """Tasks all 0 and all 1 with 4 runs each: every stratified resample pools four of each."""
    ci = stratified_bootstrap_ci({"zeros": [0.0] * 4, "ones": [1.0] * 4}, pooled_mean, reps=200)
    assert (ci.estimate, ci.lo, ci.hi) == (0.5, 0.5, 0.5)
    constant = stratified_bootstrap_ci([2.0], iqm, reps=50)  # one run: no spread
    assert (constant.lo, constant.hi) == (2.0, 2.0)
    with pytest.raises(ValueError):
        stratified_bootstrap_ci({"a": [1.0], "b": []}, iqm)


def test_bootstrap_ci_has_roughly_nominal_coverage_on_normal_samples() -> None:
    rng = np.random.default_rng(6)
    sims, covered = 200, 0
    for sim in range(sims):
        ci = stratified_bootstrap_ci(rng.normal(size=25), pooled_mean, reps=400, seed=sim)
        covered += ci.lo <= 0.0 <= ci.hi
    assert 0.87 <= covered / sims <= 0.99  # nominal 0.95; percentile intervals run a bit short


def test_mean_ci_is_a_bootstrap_interval_of_the_mean() -> None:
    x = np.random.default_rng(7).normal(size=30)
    ci = mean_ci(x, reps=1000, seed=0)
    assert ci.estimate == pytest.approx(x.mean()) and ci.lo < ci.estimate < ci.hi
    half = ci.hi - ci.estimate
    assert 0.5 * 1.96 * x.std() / np.sqrt(30) < half < 1.5 * 1.96 * x.std() / np.sqrt(30)


# --- performance profiles and probability of improvement ---------------------------------------


def test_performance_profile_counts_pooled_runs_above_tau() -> None:
    scores = {"a": [0.1, 0.5, 0.9], "b": [0.5, 1.2]}
    taus = [0.0, 0.5, 1.0, 2.0]
    # runs > tau among the 5 pooled: 5, 2 (0.9, 1.2), 1 (1.2), 0
    assert run_score_distribution(scores, taus).tolist() == [1.0, 0.4, 0.2, 0.0]
    profile = performance_profile(scores, taus, reps=300)
    assert profile.fraction.tolist() == [1.0, 0.4, 0.2, 0.0]
    assert np.all(profile.lo <= profile.fraction) and np.all(profile.fraction <= profile.hi)


def test_performance_profile_is_non_increasing_in_tau() -> None:
    rng = np.random.default_rng(8)
    scores = {t: rng.gamma(2.0, size=6) for t in "abc"}
    taus = np.linspace(-1, 8, 50)
    profile = performance_profile(scores, taus, reps=300)
    for curve in (profile.fraction, profile.lo, profile.hi):
        assert np.all(np.diff(curve) <= 0)
    assert profile.fraction[0] == 1.0 and profile.fraction[-1] == 0.0


def brute_force_improvement(x: dict, y: dict) -> float:
    per_task = []
    for task in x:
        pairs = list(itertools.product(x[task], y[task]))
        wins = sum(1.0 if a > b else 0.5 if a == b else 0.0 for a, b in pairs)
        per_task.append(wins / len(pairs))
    return float(np.mean(per_task))


def test_probability_of_improvement_on_dominated_dominating_and_identical_samples() -> None:
    high, low = {"a": [5.0, 6.0, 7.0], "b": [3.0, 4.0]}, {"a": [1.0, 2.0], "b": [0.0, 1.0, 2.0]}
    assert probability_of_improvement(high, low, reps=100) == (1.0, 1.0, 1.0)
    assert probability_of_improvement(low, high, reps=100) == (0.0, 0.0, 0.0)
    same = probability_of_improvement(high, high, reps=100)
    assert same.estimate == 0.5 and 0.0 <= same.lo <= 0.5 <= same.hi <= 1.0
    assert mann_whitney_fraction([1.0, 1.0], [1.0]) == 0.5  # ties count one half
    with pytest.raises(ValueError):
        probability_of_improvement(high, {"a": [1.0]})


def test_probability_of_improvement_equals_a_pairwise_count() -> None:
    rng = np.random.default_rng(9)
    x = {"a": rng.integers(0, 5, 7).astype(float), "b": rng.normal(size=4)}  # with ties
    y = {"b": rng.normal(size=6), "a": rng.integers(0, 5, 3).astype(float)}
    result = probability_of_improvement(x, y, reps=500, seed=1)
    assert result.estimate == pytest.approx(brute_force_improvement(x, y))
    assert 0.0 <= result.lo <= result.estimate <= result.hi <= 1.0
    assert probability_of_improvement(x, y, reps=500, seed=1) == result


# --- the report -------------------------------------------------------------------------------

EXPERT = {"cheetah_run": 400.0, "walker_walk": 800.0}
ALGOS = {"gac": "gac (learned)", "bc": "bc"}


def imitation_run(sweep: Path, env: str, algo: str, seed: int, final: dict | None) -> Path:
    """A fake DMC imitation run (with a demos file: the report adds the expert column)."""
    run = sweep / f"{env}_{algo}_{seed}"
    run.mkdir(parents=True)
    cfg = {
        "env": {"name": env, "family": "dmc"},
        "algo": {"name": algo},
        "seed": seed,
        "demos": f"/demos/{env}.pt",
        "num_demos": 10,
    }
    if algo == "gac":
        cfg["score"] = {"name": "learned"}
    OmegaConf.save(cfg, run / "config.yaml")
    if final is not None:
        (run / "metrics.json").write_text(json.dumps(final))
    reward = (final or {}).get("eval/episode_reward") or 1.0
    records = [{"step": s, "eval/episode_reward": reward * s / 3} for s in (1, 2, 3)]
    (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return run


@pytest.fixture
def imitation_sweep(tmp_path, monkeypatch) -> Path:
    """2 envs x 2 algos x 5 seeds, gac ahead of bc, plus a diverged and an incomplete gac run."""
    monkeypatch.setattr(
        gac.report.runs, "demonstration_returns", lambda cfg: [EXPERT[cfg.env.name]]
    )
    sweep = tmp_path / "sweep"
    rng = np.random.default_rng(0)
    for env, expert in EXPERT.items():
        for algo, level in (("gac", 0.9), ("bc", 0.6)):
            for seed in range(5):
                value = float(expert * (level + 0.1 * rng.standard_normal()))
                final = {"status": "finished", "eval/episode_reward": value}
                imitation_run(sweep, env, algo, seed, final)
    diverged = {"status": "diverged", "diverged_step": 2, "diverged_quantity": "train/loss"}
    imitation_run(sweep, "walker_walk", "gac", 5, diverged)
    imitation_run(sweep, "walker_walk", "gac", 6, None)
    return sweep


def test_the_report_json_has_iqm_aggregate_and_improvement(imitation_sweep) -> None:
    write_report(imitation_sweep)
    doc = json.loads((imitation_sweep / "report.json").read_text())
    assert doc["expert"] == EXPERT
    assert set(doc["iqm"]) == set(EXPERT)
    for env in EXPERT:
        assert set(doc["iqm"][env]) == set(ALGOS.values())
        for algo, values in doc["results"][env].items():
            entry = doc["iqm"][env][algo]
            assert entry["n"] == len(values) == 5  # the diverged and incomplete runs: not in n
            assert entry["iqm"] == pytest.approx(iqm(values))
            ci = stratified_bootstrap_ci({env: values}, iqm)
            assert entry["ci"] == [ci.lo, ci.hi]
            assert entry["ci"][0] <= entry["iqm"] <= entry["ci"][1]
    assert doc["runs"]["walker_walk"]["gac (learned)"] == {
        "finished": 5, "diverged": 1, "incomplete": 1, "missing_metric": 0
    }  # fmt: skip

    aggregate = doc["aggregate"]
    assert aggregate["envs"] == sorted(EXPERT) and aggregate["not_normalized"] == []
    for algo in ALGOS.values():
        normalized = {e: aggregate["normalized"][e][algo] for e in EXPERT}
        for env, values in normalized.items():
            expected = np.array(doc["results"][env][algo]) / EXPERT[env]
            assert values == pytest.approx(expected)
        entry = aggregate["iqm"][algo]
        assert entry["n"] == 10 and entry["envs"] == sorted(EXPERT)
        assert entry["iqm"] == pytest.approx(iqm(normalized))
        assert entry["ci"][0] <= entry["iqm"] <= entry["ci"][1]
        profile = aggregate["profiles"]["algos"][algo]
        taus = aggregate["profiles"]["taus"]
        assert profile["fraction"] == pytest.approx(run_score_distribution(normalized, taus))
        assert np.all(np.diff(profile["fraction"]) <= 0)

    improvement = doc["probability_of_improvement"]
    assert set(improvement) == {"gac (learned)"} and set(improvement["gac (learned)"]) == {"bc"}
    entry = improvement["gac (learned)"]["bc"]
    x = {e: doc["results"][e]["gac (learned)"] for e in EXPERT}
    y = {e: doc["results"][e]["bc"] for e in EXPERT}
    assert entry["probability"] == pytest.approx(brute_force_improvement(x, y))
    for env in EXPERT:
        expected = brute_force_improvement({env: x[env]}, {env: y[env]})
        assert entry["per_env"][env] == pytest.approx(expected)
    assert entry["envs"] == sorted(EXPERT)
    assert 0.0 <= entry["ci"][0] <= entry["probability"] <= entry["ci"][1] <= 1.0
    assert entry["probability"] > 0.8  # gac's returns are well above bc's
    assert (imitation_sweep / "profiles.png").exists()


def test_the_report_markdown_has_the_iqm_and_improvement_tables(imitation_sweep) -> None:
    report = write_report(imitation_sweep).read_text()
    assert "| IQM [95% CI] | bc | gac (learned) |" in report
    assert "| all envs (score / expert) | " in report and "(n=10; 2 envs)" in report
    assert "(n=5; 1 diverged, 1 incomplete) |" in report  # in the IQM table too
    assert "| X | Y | P(X > Y) [95% CI] | envs |" in report
    assert "| gac (learned) | bc | " in report
    assert "![profiles](profiles.png)" in report
    assert "stratified bootstrap" in report
    doc = (imitation_sweep / "report.json").read_text()
    write_report(imitation_sweep)
    assert (imitation_sweep / "report.json").read_text() == doc  # deterministic


def test_without_an_expert_there_is_no_aggregate_and_lower_mse_is_better(tmp_path) -> None:
    sweep = tmp_path / "sweep"
    for seed in range(3):
        make_run(sweep, f"m{seed}", {"eval/reward_mse": 1.0 + seed}, seed=seed)
        make_run(sweep, f"g{seed}", {"eval/reward_mse": 0.1 * seed}, algo="gac", seed=seed)
    report = write_report(sweep).read_text()
    assert "No expert returns" in report and "no aggregate across envs" in report
    assert "all envs" not in report and not (sweep / "profiles.png").exists()
    assert "lower eval/reward_mse is better" in report
    doc = json.loads((sweep / "report.json").read_text())
    assert "aggregate" not in doc
    assert doc["iqm"]["gridworld"]["maxent"]["iqm"] == pytest.approx(2.0)
    entry = doc["probability_of_improvement"]["gac"]["maxent"]
    assert (entry["probability"], entry["ci"]) == (1.0, [1.0, 1.0])  # every gac MSE is lower


def test_curve_bands_are_bootstrap_intervals_of_the_mean() -> None:
    runs = [
        (np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 3.0])),
        (np.array([1.0, 2.0]), np.array([3.0, 6.0])),
    ]
    grid, mean, lo, hi = mean_ci_over_covering_runs(runs)
    assert grid.tolist() == [1.0, 2.0, 3.0] and mean.tolist() == [2.0, 4.0, 3.0]
    assert lo[:2].tolist() == [1.0, 2.0] and hi[:2].tolist() == [3.0, 6.0]  # two runs: min/max
    assert lo[2] == hi[2] == 3.0  # one run reached step 3: no band
