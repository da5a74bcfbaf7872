"""Estimators from config: each algo's `kw:` section names its builder in `_target_`.

A builder is `(problem, settings, context) -> Estimator`: `settings` is the algo's `kw:`
section as a plain dict, `context` what the run supplies (the score group, the estimator's RNG,
seed, device). An `Estimator` yields `(step, theta, metrics, adam_state)` from `iterate`,
carries the state a checkpoint needs (`state_dict` / `load_state_dict`) and scores any theta by
its own fit criterion (`evaluate`, beside the run's evaluations: at the truth it says whether an
estimate that misses the truth fits better than the truth, or the optimizer stopped short), so
the KW Workspace needs no if/elif on the algorithm's name: adding an estimator is a builder and a
config.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any, NamedTuple

import numpy as np

from gac.algos.kw.estimators import (
    AdamState,
    GCLObjective,
    KWProblem,
    Objective,
    StatefulObjective,
    ascend,
    gac_exact_objective,
    mle_objective,
)
from gac.errors import SettingError

Item = tuple[int, np.ndarray, dict[str, float], AdamState | None]


class EstimatorContext(NamedTuple):
    """What a run hands every builder."""

    rng: np.random.Generator  # the estimator's own stream (GCL samples, learned rollouts, MSM)
    score: Mapping[str, Any]  # the `score` config group
    seed: int
    device: str


class GradientEstimator:
    """An `Objective` ascended by `ascend` (Adam or L-BFGS over scaled coordinates)."""

    def __init__(self, problem: KWProblem, objective: Objective, settings: Mapping[str, Any]):
        self.problem, self.objective = problem, objective
        self.lr = float(settings.get("lr", 0.0))
        self.optimizer = str(settings.get("optimizer", "adam"))
        self.l2 = float(settings.get("l2", 0.0))

    @property
    def uses_adam(self) -> bool:
        """Adam resumes exactly; L-BFGS restarts from theta with the steps left."""
        return self.optimizer == "adam"

    def iterate(
        self, num_steps: int, theta_start: np.ndarray | None, adam: AdamState | None
    ) -> Iterator[Item]:
        p = self.problem
        yield from ascend(
            self.objective, p.theta_init, p.scale, num_steps, self.lr, self.optimizer, self.l2,
            theta_start, adam,
        )  # fmt: skip

    def evaluate(self, theta: np.ndarray) -> dict[str, float]:
        """Nothing: the run's evaluations hold the demonstrations' likelihood already."""
        return {}

    def state_dict(self) -> dict[str, Any] | None:
        """The objective's state (GCL, learned GAC), None for the exact objectives."""
        stateful = isinstance(self.objective, StatefulObjective)
        return self.objective.state_dict() if stateful else None

    def load_state_dict(self, state: dict[str, Any] | None) -> None:
        if state is not None and isinstance(self.objective, StatefulObjective):
            self.objective.load_state_dict(state)


def _require_adam(settings: Mapping[str, Any], who: str) -> None:
    """Stochastic gradients (sampled, or from networks still learning) break L-BFGS's line
    search and curvature pairs: refuse it with the reason."""
    optimizer = str(settings.get("optimizer", "adam"))
    if optimizer != "adam":
        raise SettingError(
            f"{who} needs algo.kw.optimizer=adam (got {optimizer!r}): its gradient is a "
            "stochastic estimate, which L-BFGS cannot use"
        )


def gac(
    problem: KWProblem, settings: Mapping[str, Any], context: EstimatorContext
) -> GradientEstimator:
    """GAC: Theorem 2's exact gradient (score=exact; `form` occupancy | q_gradient) or Eq. 7
    with learned Q-gradients (score=learned_kw, `settings["learned"]`)."""
    score = str(context.score.get("name"))
    if score == "exact":
        objective = gac_exact_objective(problem, form=str(settings.get("form", "occupancy")))
    elif score == "learned":
        _require_adam(settings, "gac with score=learned_kw")
        objective = learned_objective(problem, settings.get("learned") or {}, context)
    else:
        raise SettingError(f"unknown score {score!r} for kw (exact | learned)")
    return GradientEstimator(problem, objective, settings)


def learned_objective(problem: KWProblem, learned: Mapping[str, Any], context: EstimatorContext):
    """Eq. 7 with Q-gradients learned by Eq. 4: networks from the score group (on kw
    `score=learned_kw`), the schedule from `algo.kw.learned`."""
    from gac.algos.kw.learned import LearnedGACObjective

    s = context.score
    score_kwargs = {
        "hidden_dim": int(s["hidden_dim"]),
        "hidden_depth": int(s["hidden_depth"]),
        "lr_q_gradient": float(s["lr_q_gradient"]),
        "alpha_g": float(s["alpha_g"]),
        "num_indicators": int(s.get("num_indicators", 0)),
        "precision": str(s.get("precision", "float32")),
        "device": context.device,
    }
    return LearnedGACObjective(
        problem,
        context.rng,
        score_kwargs,
        num_score_steps=int(learned.get("num_score_steps", 60)),
        batch_size=int(s["batch_size"]),
        num_rollouts=int(learned.get("num_rollouts", 1000)),
        resample_every=int(learned.get("resample_every", 1)),
        warmup_steps=int(learned.get("warmup_steps", 0)),
        seed=context.seed,
        compare_exact=bool(learned.get("compare_exact", False)),
        use_target=bool(learned.get("use_target", False)),
    )


def mle(
    problem: KWProblem, settings: Mapping[str, Any], context: EstimatorContext
) -> GradientEstimator:
    """Exact maximum likelihood (the oracle)."""
    objective = mle_objective(problem, form=str(settings.get("form", "occupancy")))
    return GradientEstimator(problem, objective, settings)


def gcl(
    problem: KWProblem, settings: Mapping[str, Any], context: EstimatorContext
) -> GradientEstimator:
    """GCL: importance-weighted Monte Carlo Eq. 8."""
    _require_adam(settings, "gcl")
    objective = GCLObjective(
        problem, int(settings["num_samples"]), int(settings["resample_every"]), context.rng
    )
    return GradientEstimator(problem, objective, settings)


class MSMEstimator:
    """The Method of Simulated Moments (`gac.algos.kw.msm.MSM`): one step = `evals_per_step`
    objective evaluations, theta the best point so far; it restarts the optimizer from theta
    on resume (no state of its own)."""

    uses_adam = False

    def __init__(self, problem: KWProblem, settings: Mapping[str, Any], context: EstimatorContext):
        from gac.algos.kw.msm import METHODS, MSM

        self.optimizer = str(settings["optimizer"])
        self.evals_per_step = int(settings.get("evals_per_step", 1))
        if self.optimizer not in METHODS:  # refused before the run writes anything
            raise SettingError(
                f"MSM optimizer must be one of {', '.join(METHODS)}, got {self.optimizer!r}"
            )
        if self.evals_per_step < 1:
            raise SettingError(f"evals_per_step must be >= 1, got {self.evals_per_step}")
        self.msm = MSM(
            problem,
            context.rng,
            tuple(settings["age_bands"]),
            int(settings["num_boot"]),
            float(settings["var_floor"]),
            float(settings.get("l2", 0.0)),
        )
        bound = settings.get("bound", 50.0)
        self.bound = None if bound is None else float(bound)

    def iterate(
        self, num_steps: int, theta_start: np.ndarray | None, adam: AdamState | None
    ) -> Iterator[Item]:
        fit = self.msm.fit(
            num_steps * self.evals_per_step,
            self.optimizer,
            theta_start,
            self.bound,
            self.evals_per_step,
        )
        for i, theta, metrics in fit:
            yield i, theta, metrics, None

    def evaluate(self, theta: np.ndarray) -> dict[str, float]:
        """The moment criterion at theta, without the ridge (`train/msm_criterion`, what the
        optimizer minimises, includes it)."""
        return {"eval/msm_criterion": self.msm.criterion(theta)}

    def state_dict(self) -> None:
        return None

    def load_state_dict(self, state: dict[str, Any] | None) -> None:
        return None


def msm(problem: KWProblem, settings: Mapping[str, Any], context: EstimatorContext) -> MSMEstimator:
    """MSM, the econometric baseline."""
    return MSMEstimator(problem, settings, context)
