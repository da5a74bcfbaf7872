"""Counterfactuals: Eq. 9 is exact to first order, and its error shrinks with the subsidy."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gac.envs.kw.counterfactual import (
    compare,
    first_order_log_policy,
    scenario_direction,
    solves_per_scenario,
)
from gac.envs.kw.solve import directional_scores, make_model, solve


@pytest.fixture(scope="module")
def model8():
    return make_model(horizon=8)


@pytest.mark.parametrize("scenario", ["tuition", "military"])
def test_prediction_error_shrinks_with_the_subsidy(model8, scenario):
    res = compare(model8, model8.params.theta, scenario, [250, 1000, 4000, 16000])
    errors = [r["share_max_abs_error"] for r in res["subsidies"]]
    assert all(a < b for a, b in zip(errors, errors[1:], strict=False))
    assert errors[0] < 1e-3
    # first order: quartering the subsidy cuts the error by ~16 (>= 8 stated) at small sizes
    assert errors[1] / errors[0] > 8.0


def test_first_order_policy_matches_finite_difference(model8):
    theta = model8.params.theta
    base = solve(model8, theta)
    direction = scenario_direction(model8, "military")
    scores = directional_scores(model8, theta, direction, base)
    eps = 1e-5
    moved = solve(model8, theta + eps * direction)
    adm = [p.admissible for p in model8.space.periods]
    pred = first_order_log_policy(base, scores, eps, adm)
    for k in range(8):
        ok = np.broadcast_to(adm[k][None], pred[k].shape)
        np.testing.assert_allclose(pred[k][ok], moved.log_policy[k][ok], atol=1e-9)
    with pytest.raises(ValueError, match="unknown scenario"):
        scenario_direction(model8, "housing")


def test_progress_counts_every_solve(model8):
    calls = []
    theta = model8.params.theta
    compare(
        model8, theta, "tuition", [1000, 2000], theta_true=theta, on_solve=lambda: calls.append(1)
    )
    assert len(calls) == solves_per_scenario(2, separate_truth=True) == 4


def test_counterfactual_command_writes_json_and_plots(tmp_path, command):
    out = tmp_path / "cf"
    proc = command(
        "gac-counterfactual",
        ["env.horizon=5", "sweep=[1000]", "progress=true", f"hydra.run.dir={out}"],
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((out / "counterfactual.json").read_text())
    assert {d["scenario"] for d in doc["results"]} == {"tuition", "military"}
    assert doc["protocol"]["env"]["horizon"] == 5 and "sweep=[1000]" in doc["protocol"]["command"]
    assert (out / "figure1.png").stat().st_size > 0 and (out / "breakdown.png").is_file()
    assert "counterfactual solves: 100%" in proc.stderr  # 2 scenarios x (1 + 1 + 3 sizes)
    bad = command(
        "gac-counterfactual",
        ["env.horizon=5", f"theta={tmp_path}", f"hydra.run.dir={tmp_path / 'bad'}"],
    )
    assert bad.returncode == 2 and "error: theta=" in bad.stderr and "Traceback" not in bad.stderr
