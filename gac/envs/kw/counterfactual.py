"""Counterfactual policies under subsidies (Figure 1): first-order score prediction vs re-solve.

A subsidy of S dollars moves theta along one coordinate, theta' = theta + (S / 1000) e_j:
- `tuition`: college-tuition subsidy, added to `nonpec_school.hs_graduate` (the tuition term of
  every school year at schooling >= 12);
- `military`: military-participation incentive, added to `nonpec_military.not_any_exp_military`.
The prediction is Eq. 9 per period, log pi'_k ~ log pi_k + s_k . (theta' - theta), with the score
along e_j from one scalar Q-gradient recursion; the predicted log-policy is renormalised over the
admissible actions (a softmax of Eq. 9's right-hand side). The truth re-solves the model at theta'.
Outcomes from the exact forward occupancy: share of each action by age, mean years of schooling
at the end of the horizon, mean years of military service, high-school and college shares.

Run: `gac-counterfactual [env.horizon=..] [theta=<run dir>|true]` (its entry point is in gac.commands.cli).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from tqdm import tqdm

from gac.envs.kw.occupancy import state_occupancy
from gac.envs.kw.params import ACTIONS, MILITARY, SCHOOL, param_index
from gac.envs.kw.simulate import action_shares, initial_distribution
from gac.envs.kw.solve import KWModel, Solution, directional_scores, solve
from gac.envs.kw.states import E_MIL, SCHOOLING
from gac.run.run_dir import COUNTERFACTUAL_FILE

SCENARIOS = {
    "tuition": "nonpec_school.hs_graduate",
    "military": "nonpec_military.not_any_exp_military",
}


class Outcomes(NamedTuple):
    """Behaviour implied by a policy: shares (T, A) by period; mean years of schooling (final),
    military years, high-school (>= 12) and college (>= 16) shares at the end."""

    shares: np.ndarray
    schooling: float
    military: float
    hs_share: float
    college_share: float


def scenario_direction(model: KWModel, scenario: str) -> np.ndarray:
    """Unit direction e_j (63,) of a subsidy scenario (per thousand dollars)."""
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; options: {', '.join(SCENARIOS)}")
    direction = np.zeros(model.num_params)
    direction[param_index(model.params.names, SCENARIOS[scenario])] = 1.0
    return direction


def first_order_log_policy(
    solution: Solution, scores: list[np.ndarray], step: float, admissible: list[np.ndarray]
) -> list[np.ndarray]:
    """Eq. 9: log pi_k + step * s_k . e_j, renormalised over admissible actions; list over k."""
    out = []
    for lp, sc, adm in zip(solution.log_policy, scores, admissible, strict=True):
        z = np.where(adm[None], lp.astype(np.float64) + step * sc, -np.inf)
        z -= z.max(axis=-1, keepdims=True)
        out.append(z - np.log(np.exp(z).sum(axis=-1, keepdims=True)))
    return out


def outcomes(model: KWModel, log_policy: list[np.ndarray], initial: np.ndarray) -> Outcomes:
    """Exact expected behaviour of a policy from the initial distribution."""
    occ = state_occupancy(model, log_policy, initial)
    shares = action_shares(log_policy, occ)
    last = model.space.periods[-1].states
    sa = np.einsum("ts,tsa->sa", occ[-1], np.exp(log_policy[-1].astype(np.float64)))
    school_end = last[:, SCHOOLING][:, None] + (np.arange(len(ACTIONS)) == SCHOOL)[None]
    mil_end = last[:, E_MIL][:, None] + (np.arange(len(ACTIONS)) == MILITARY)[None]
    return Outcomes(
        shares=shares,
        schooling=float((sa * school_end).sum()),
        military=float((sa * mil_end).sum()),
        hs_share=float((sa * (school_end >= 12)).sum()),
        college_share=float((sa * (school_end >= 16)).sum()),
    )


def compare(
    model: KWModel,
    theta: np.ndarray,
    scenario: str,
    amounts: list[float],
    theta_true: np.ndarray | None = None,
    on_solve: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Baseline, first-order prediction and exact re-solve for each subsidy in `amounts` (dollars).

    The prediction starts from `theta` (true or estimated); the re-solve uses `theta_true`
    (default: `theta`), so with an estimate the errors include the estimation error.
    Returns a JSON-ready dict: per amount the predicted and re-solved outcomes and their errors
    (max absolute share error over ages and actions; schooling / military year errors).
    `on_solve` is called after each model solve (`solves_per_scenario` of them), for progress.
    """
    solved = on_solve or (lambda: None)
    truth = theta if theta_true is None else np.asarray(theta_true)
    base = solve(model, theta)
    solved()
    init = initial_distribution(model)
    direction = scenario_direction(model, scenario)
    scores = directional_scores(model, theta, direction, base)
    admissible = [p.admissible for p in model.space.periods]
    none = outcomes(model, base.log_policy, init)
    none_true = none
    if theta_true is not None:
        none_true = outcomes(model, solve(model, truth).log_policy, init)
        solved()
    rows = []
    for amount in amounts:
        step = float(amount) / 1000.0
        pred = outcomes(model, first_order_log_policy(base, scores, step, admissible), init)
        true = outcomes(model, solve(model, truth + step * direction).log_policy, init)
        solved()
        rows.append(
            {
                "amount": float(amount),
                "predicted": _plain(pred),
                "resolved": _plain(true),
                "share_max_abs_error": float(np.abs(pred.shares - true.shares).max()),
                "schooling_error": pred.schooling - true.schooling,
                "military_error": pred.military - true.military,
                "predicted_change_schooling": pred.schooling - none.schooling,
                "resolved_change_schooling": true.schooling - none_true.schooling,
                "predicted_change_military": pred.military - none.military,
                "resolved_change_military": true.military - none_true.military,
            }
        )
    return {
        "scenario": scenario,
        "parameter": SCENARIOS[scenario],
        "baseline": _plain(none),
        "subsidies": rows,
    }


def _plain(o: Outcomes) -> dict[str, Any]:
    return {
        "shares": {a: o.shares[:, i].tolist() for i, a in enumerate(ACTIONS)},
        "schooling": o.schooling,
        "military": o.military,
        "hs_share": o.hs_share,
        "college_share": o.college_share,
    }


def plot_figure1(results: list[dict[str, Any]], amounts: list[float], path: Path) -> Path:
    """Figure 1: share of the scenario's action by age, no subsidy vs re-solved vs predicted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        len(results), len(amounts), figsize=(4 * len(amounts), 3.2 * len(results)), squeeze=False
    )
    for i, res in enumerate(results):
        action = "school" if res["scenario"] == "tuition" else "military"
        base = np.array(res["baseline"]["shares"][action])
        ages = 16 + np.arange(len(base))
        for j, amount in enumerate(amounts):
            row = next(r for r in res["subsidies"] if r["amount"] == amount)
            ax = axes[i, j]
            ax.plot(ages, base, "k-", label="no sub")
            ax.plot(ages, row["resolved"]["shares"][action], "b-", label="true sub")
            ax.plot(ages, row["predicted"]["shares"][action], "r--", label="pred sub")
            ax.set_title(f"{res['scenario']} {amount:.0f}: share {action}")
            ax.set_xlabel("age")
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_breakdown(results: list[dict[str, Any]], path: Path) -> Path:
    """Error of the first-order prediction against the subsidy size (log-log)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    for res in results:
        amounts = [r["amount"] for r in res["subsidies"]]
        ax.loglog(
            amounts,
            [r["share_max_abs_error"] for r in res["subsidies"]],
            "o-",
            label=f"{res['scenario']}: max share error",
        )
    ax.set_xlabel("subsidy ($ per year)")
    ax.set_ylabel("first-order error")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def solves_per_scenario(num_amounts: int, separate_truth: bool) -> int:
    """Model solves `compare` makes: the baseline, the truth's baseline when it differs, and one
    re-solve per amount."""
    return 1 + int(separate_truth) + num_amounts


def run(
    model: KWModel,
    theta: np.ndarray,
    scenarios: list[str],
    amounts: list[float],
    sweep: list[float],
    out_dir: Path,
    theta_true: np.ndarray | None = None,
    protocol: dict[str, Any] | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Compare the scenarios at `amounts` and over `sweep`; write counterfactual.json
    (`{"protocol": ..., "results": [per scenario]}`) and PNGs. `progress`: a tqdm bar of solves."""
    out_dir.mkdir(parents=True, exist_ok=True)
    sizes = sorted(set(float(a) for a in list(amounts) + list(sweep)))
    total = len(scenarios) * solves_per_scenario(len(sizes), theta_true is not None)
    with tqdm(total=total, desc="counterfactual solves", disable=not progress) as bar:
        results = [
            compare(model, theta, s, sizes, theta_true, on_solve=lambda: bar.update(1))
            for s in scenarios
        ]
    from gac.run.checkpoint import atomic_write_text

    doc = {"protocol": protocol or {}, "results": results}
    atomic_write_text(out_dir / COUNTERFACTUAL_FILE, json.dumps(doc, indent=1) + "\n")
    plot_figure1(results, [float(a) for a in amounts], out_dir / "figure1.png")
    plot_breakdown(results, out_dir / "breakdown.png")
    return {"results": results, "out_dir": str(out_dir)}
