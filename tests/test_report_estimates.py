"""gac.report.estimates: standard errors checked against the truth and the seeds in a report."""

import json
import math

import numpy as np
import pytest
from omegaconf import OmegaConf

from gac.report import write_report
from gac.report.estimates import (
    Estimate,
    coverage,
    estimates_markdown,
    median_abs_z,
    std_err_over_spread,
)
from tests.conftest import REPO

NAMES = [f"p{i}" for i in range(200)]


def _estimate(theta_hat, truth, se) -> Estimate:
    return Estimate("run", NAMES[: len(truth)], np.asarray(theta_hat, float),
                    np.asarray(truth, float), np.asarray(se, float), None, {})  # fmt: skip


def test_coverage_counts_intervals_that_hold_the_truth_and_skips_frozen_parameters() -> None:
    truth = np.zeros(4)
    theta_hat = np.array([0.5, 3.0, -1.9, 7.0])
    se = np.array([1.0, 1.0, 1.0, np.nan])  # the last is frozen: no interval
    assert coverage(theta_hat, truth, se) == pytest.approx(2 / 3)
    assert coverage(theta_hat, truth, np.full(4, np.nan)) is None
    assert median_abs_z(_estimate(theta_hat, truth, se)) == pytest.approx(1.9)


def test_calibrated_standard_errors_give_95_percent_coverage_and_a_ratio_near_one() -> None:
    """Estimates drawn as truth + se * N(0, 1): the checks read what the simulation put in."""
    rng = np.random.default_rng(0)
    truth = rng.normal(size=200)
    se = rng.uniform(0.1, 2.0, size=200)
    runs = [_estimate(truth + se * rng.normal(size=200), truth, se) for _ in range(40)]
    assert np.mean([coverage(e.theta_hat, truth, se) for e in runs]) == pytest.approx(
        0.95, abs=0.01
    )
    assert np.median([median_abs_z(e) for e in runs]) == pytest.approx(0.674, abs=0.03)
    assert std_err_over_spread(runs) == pytest.approx(1.0, abs=0.05)
    too_small = [_estimate(e.theta_hat, truth, se / 4) for e in runs]
    assert std_err_over_spread(too_small) == pytest.approx(0.25, abs=0.02)
    assert std_err_over_spread(runs[:1]) is None  # no spread from one run


def _kw_run(path, seed: int, theta_json: dict | None, mse: float) -> None:
    path.mkdir(parents=True)
    cfg = {"env": {"name": "kw_edu", "family": "kw"}, "algo": {"name": "mle"}, "seed": seed}
    OmegaConf.save(cfg, path / "config.yaml")
    (path / "metrics.json").write_text(json.dumps({"status": "finished", "eval/reward_mse": mse}))
    (path / "metrics.jsonl").write_text(json.dumps({"step": 1, "eval/reward_mse": mse}) + "\n")
    if theta_json is not None:
        (path / "theta.json").write_text(json.dumps(theta_json))


def test_report_writes_the_estimates_section_from_theta_json(tmp_path) -> None:
    names = ["a", "b", "c"]
    truth = [1.0, -1.0, 0.0]
    contrast = {"a_minus_b": {"weights": {"a": 1.0, "b": -1.0}, "value": 2.5,
                              "std_err_sandwich": 0.2, "std_err_bhhh": 0.25}}  # fmt: skip
    sweep = tmp_path / "sweep"
    for seed, hat in enumerate(([1.1, -1.0, 0.05], [0.9, -0.8, 3.0])):
        record = {"names": names, "theta_hat": hat, "theta_true": truth,
                  "std_err_sandwich": [0.1, 0.2, None], "std_err_bhhh": [0.1, 0.1, None],
                  "contrasts": contrast}  # fmt: skip
        _kw_run(sweep / f"seed{seed}", seed, record, 0.1 * (seed + 1))
    _kw_run(sweep / "seed2", 2, {"names": names, "theta_hat": truth, "std_errors":
                                 "not computed: l2 > 0"}, 0.3)  # fmt: skip
    _kw_run(sweep / "seed3", 3, None, 0.4)  # no theta.json: not in the section

    text = write_report(sweep).read_text()
    cell = json.loads((sweep / "report.json").read_text())["estimates"]["kw_edu"]["mle"]
    assert cell["runs"] == ["seed0", "seed1"]
    assert cell["not_computed"] == [{"run": "seed2", "reason": "not computed: l2 > 0"}]
    # seed0: |0.1| <= 1.96 * 0.1 and 0 <= 1.96 * 0.2; seed1: 0.1 <= 0.196, 0.2 <= 0.392 (c frozen)
    assert cell["coverage_sandwich"] == [1.0, 1.0]
    assert cell["coverage_bhhh"] == [1.0, 0.5]  # seed1's b: 0.2 > 1.96 * 0.1
    assert cell["median_abs_z"] == pytest.approx([0.5, 1.0])
    # mean se / std over seeds: a: 0.1 / 0.1414, b: 0.2 / 0.1414; median of the two
    assert cell["std_err_over_spread"] == pytest.approx(np.median([0.1, 0.2]) / math.sqrt(0.02))
    c = cell["contrasts"]["a_minus_b"]
    assert c["truth"] == 2.0 and c["value"] == [2.5, 2.5]
    assert c["covered_sandwich"] == [False, False]  # 0.5 > 1.96 * 0.2
    assert (
        "| kw_edu | mle | 2 | 1.000 (1.00-1.00) | 0.750 (0.50-1.00) | 0.750 (0.50-1.00) |" in text
    )
    assert "| kw_edu | mle | a_minus_b | 2 | 2.5 ± 0.2, 2.5 ± 0.2 | 0 / 2 |" in text


def test_runs_without_standard_errors_leave_the_report_without_the_section(tmp_path) -> None:
    _kw_run(tmp_path / "sweep" / "seed0", 0, None, 0.1)
    assert "Standard errors" not in write_report(tmp_path / "sweep").read_text()
    assert "estimates" not in json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert estimates_markdown({}) == ""


def test_a_trained_tabular_run_reports_its_contrast_against_the_truth(tmp_path, cli):
    """The gridworld default's theta.json (sandwich errors, one contrast) read by the report."""
    run = tmp_path / "sweep" / "run"
    out = cli("gac-train", ["experiment=smoke", f"hydra.run.dir={run}"], cwd=REPO)
    assert out.returncode == 0, out.stderr
    write_report(tmp_path / "sweep")
    cell = json.loads((tmp_path / "sweep" / "report.json").read_text())["estimates"]
    cell = cell["gridworld"]["gac (exact)"]
    theta = json.loads((run / "theta.json").read_text())
    assert cell["runs"] == ["run"] and 0.0 <= cell["coverage_sandwich"][0] <= 1.0
    contrast = cell["contrasts"]["color_1_minus_color_2"]
    assert contrast["truth"] == pytest.approx(0.5)  # theta* = (0, -0.5, -1, 2)
    assert contrast["value"] == [theta["contrasts"]["color_1_minus_color_2"]["value"]]
