"""Gradient-based reward estimators on Keane-Wolpin: GAC (exact scores), exact MLE, and GCL.

All three maximise a demonstration log-likelihood by gradient ascent over theta (63,) with one
shared loop (`ascend`); they differ only in the gradient they hand it:
- `gac` (score=exact): Theorem 2, the gradient of the discounted log-likelihood
  (1/N) sum_i sum_k delta^k log pi_k(a_ik | s_ik), by one of two equal routes (`form`):
  "q_gradient" (Eq. 7, exact Q-gradients from the fused backward pass)
      (1 / sigma) [ (1/N) sum_i sum_k delta^k dr(s_ik, a_ik) - (1/N) sum_i Gbar_0(s_i0) ],
  "occupancy" (Eq. 8, `gac.envs.kw.occupancy`): the learner term as
      sum_k delta^k E_{d_k, pi_k}[dr] from the demos' empirical (type, initial state)
      distribution: one backward solve, one scalar forward pass, one contraction per period;
- `mle`: the nested-fixed-point oracle, the plain log-likelihood with the exact Bellman scores
      (1/N) sum_i sum_k (1 / sigma) (G_k(s_ik, a_ik) - Gbar_k(s_ik)),
  also by both routes: "occupancy" uses the signed forward measure of `gac.envs.kw.occupancy`;
- `gcl`: the sample-based Monte Carlo estimate of Eq. 8: learner trajectories drawn from the
  soft-optimal policy of an earlier theta_q, reweighted by self-normalised importance weights
  w_j ~ exp((R_theta(tau_j) - R_theta_q(tau_j)) / sigma), R = sum_k delta^k r.
Work is in scaled coordinates u = (theta - theta_init) / scale so one step size fits all
parameters; `l2` is a ridge on u (a prior toward theta_init).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from scipy.optimize import minimize

from gac.envs.kw.metrics import log_likelihood
from gac.envs.kw.occupancy import log_likelihood_gradient
from gac.envs.kw.paths import PathRewards, discount_weights
from gac.envs.kw.simulate import Demos, simulate
from gac.envs.kw.solve import KWModel, backward_pass, solve
from gac.errors import SettingError
from gac.estimation.optim import adam_ascent_step, stepwise


class KWProblem(NamedTuple):
    """One identification problem: the model, the demonstrations and the starting point."""

    model: KWModel
    demos: Demos
    paths: PathRewards  # rewards along the demonstrations
    theta_init: np.ndarray  # (63,)
    scale: np.ndarray  # (63,) step scale per parameter


class Step(NamedTuple):
    """Objective value and gradient w.r.t. theta at one point, plus metrics to log."""

    value: float
    grad: np.ndarray  # (63,)
    metrics: dict[str, float]


Objective = Callable[[np.ndarray], Step]


@runtime_checkable
class StatefulObjective(Protocol):
    """An `Objective` with state a checkpoint must carry (GCL's samples and RNG, learned GAC's
    networks); the exact objectives are plain functions of theta."""

    def __call__(self, theta: np.ndarray) -> Step: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


FORMS = ("q_gradient", "occupancy")


def _check_form(form: str) -> None:
    if form not in FORMS:
        raise SettingError(f"form must be one of {FORMS}, got {form!r}")


def occupancy_objective(problem: KWProblem, discounted: bool) -> Objective:
    """The (discounted or plain) per-agent log-likelihood and its exact gradient by the occupancy
    route: one backward solve without Q-gradients that keeps pi itself (so the forward pass
    needs no exponentials) and the exact log pi at the demos, then `log_likelihood_gradient`."""
    model, demos = problem.model, problem.demos
    discount = model.delta if discounted else 1.0
    key = "train/discounted_log_likelihood" if discounted else "train/log_likelihood"
    query = demos.query()

    def objective(theta: np.ndarray) -> Step:
        res = backward_pass(model, theta, query=query, policy_as="probability", keep_wages=True)
        # the policy is not needed after the gradient: its memory holds the flows
        grad = log_likelihood_gradient(
            model, theta, res.policy, demos, problem.paths, discounted,
            log=False, overwrite=True, wages=res.wages,
        )  # fmt: skip
        value = log_likelihood(res, demos, discount=discount)
        return Step(value, grad, {key: value})

    return objective


def gac_exact_objective(problem: KWProblem, form: str = "q_gradient") -> Objective:
    """Theorem 2: gradient of the per-agent discounted log-likelihood, by Eq. 7 with exact
    Q-gradients (`form="q_gradient"`) or by Eq. 8's occupancy route (`form="occupancy"`)."""
    _check_form(form)
    if form == "occupancy":
        return occupancy_objective(problem, discounted=True)
    model, demos = problem.model, problem.demos
    n, t = demos.state.shape
    disc = np.tile(discount_weights(t, model.delta), (n, 1)) / n
    init = demos.initial(model.num_types, len(model.space.periods[0].states))

    def objective(theta: np.ndarray) -> Step:
        res = backward_pass(model, theta, keep_policy=True, gradient=True)
        expert = problem.paths.gradient(theta, disc)  # (1/N) sum_i sum_k delta^k dr
        learner = np.einsum("ts,tsd->d", init, res.gbar0)  # E_{s0}[Gbar_0(s0)]
        grad = (expert - learner) / model.sigma
        value = log_likelihood(res, demos, discount=model.delta)
        return Step(value, grad, {"train/discounted_log_likelihood": value})

    return objective


def mle_objective(problem: KWProblem, form: str = "q_gradient") -> Objective:
    """The exact maximum-likelihood gradient: (1/N) sum of Bellman scores along the demos
    (`form="q_gradient"`), or the same by the signed-occupancy route (`form="occupancy"`)."""
    _check_form(form)
    if form == "occupancy":
        return occupancy_objective(problem, discounted=False)
    model, demos = problem.model, problem.demos
    query = demos.query()

    def objective(theta: np.ndarray) -> Step:
        res = backward_pass(model, theta, keep_policy=True, gradient=True, query=query)
        grad = (res.query_g - res.query_gbar).sum(axis=0) / (model.sigma * demos.num_agents)
        value = log_likelihood(res, demos)
        return Step(value, grad, {"train/log_likelihood": value})

    return objective


class GCLObjective:
    """Monte Carlo Eq. 8 with importance-weighted learner samples (Finn et al., 2016).

    Every `resample_every` calls, `num_samples` learner paths are drawn from the soft-optimal
    policy of the current theta (started from the demos' initial states); in between, the same
    samples are reused with self-normalised weights w_j ~ exp((R_theta - R_theta_q)(tau_j) / sigma).
    """

    def __init__(
        self, problem: KWProblem, num_samples: int, resample_every: int, rng: np.random.Generator
    ) -> None:
        if num_samples < 1 or resample_every < 1:
            raise SettingError("num_samples and resample_every must be >= 1")
        self.problem = problem
        self.num_samples = num_samples
        self.resample_every = resample_every
        self.rng = rng
        model, demos = problem.model, problem.demos
        n, t = demos.state.shape
        self.disc = discount_weights(t, model.delta)
        self.expert_w = np.tile(self.disc, (n, 1)) / n
        self.init = demos.initial(model.num_types, len(model.space.periods[0].states))
        self.calls = 0
        self.samples: PathRewards | None = None
        self.sample_paths: Demos | None = None
        self.sample_theta = np.zeros(0)  # theta_q the samples were drawn from
        self.sample_return = np.zeros(0)

    def _resample(self, theta: np.ndarray) -> None:
        model = self.problem.model
        sol = solve(model, theta)
        paths = simulate(model, sol, self.num_samples, self.rng, initial=self.init)
        self._use_samples(paths, theta)

    def _use_samples(self, paths: Demos, theta_q: np.ndarray) -> None:
        self.sample_paths, self.sample_theta = paths, np.array(theta_q, dtype=np.float64)
        self.samples = PathRewards(self.problem.model, paths)
        self.sample_return = self.samples.values(self.sample_theta) @ self.disc

    def state_dict(self) -> dict:
        """The samples in use, their theta_q, the call counter and the RNG state (for resume)."""
        p = self.sample_paths
        return {
            "paths": None if p is None else {k: np.asarray(v) for k, v in p._asdict().items()},
            "theta_q": self.sample_theta,
            "calls": self.calls,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        """Inverse of `state_dict`: a resumed run draws the same samples as an uninterrupted one."""
        if state["paths"] is not None:
            self._use_samples(Demos(**state["paths"]), np.asarray(state["theta_q"]))
        self.calls = int(state["calls"])
        self.rng.bit_generator.state = state["rng"]

    def __call__(self, theta: np.ndarray) -> Step:
        if self.samples is None or self.calls % self.resample_every == 0:
            self._resample(theta)
        self.calls += 1
        sigma = self.problem.model.sigma
        log_w = (self.samples.values(theta) @ self.disc - self.sample_return) / sigma
        w = np.exp(log_w - log_w.max())
        w /= w.sum()
        learner = self.samples.gradient(theta, w[:, None] * self.disc[None, :])
        expert = self.problem.paths.gradient(theta, self.expert_w)
        ess = 1.0 / float(np.sum(w**2))
        # Logged value: the discounted return gap between the expert and the weighted learner.
        expert_return = float((self.problem.paths.values(theta) * self.expert_w).sum())
        value = (expert_return - float(w @ (self.samples.values(theta) @ self.disc))) / sigma
        return Step(value, (expert - learner) / sigma, {"train/effective_sample_size": ess})


class AdamState(NamedTuple):
    """Adam moments over the scaled coordinates u, the step counter, and the iterate u itself
    (so a resumed run continues from the exact u, not from u recomputed from theta)."""

    m: np.ndarray
    v: np.ndarray
    step: int
    u: np.ndarray | None = None


def adam_update(
    u: np.ndarray, grad_u: np.ndarray, state: AdamState, lr: float
) -> tuple[np.ndarray, AdamState]:
    """One Adam *ascent* step on u with its state as an `AdamState` (gac.estimation.optim's step)."""
    u, m, v, step = adam_ascent_step(u, grad_u, state.m, state.v, state.step, lr)
    return u, AdamState(m, v, step)


def ascend(
    objective: Objective,
    theta_init: np.ndarray,
    scale: np.ndarray,
    num_steps: int,
    lr: float,
    optimizer: str = "adam",
    l2: float = 0.0,
    theta_start: np.ndarray | None = None,
    adam_state: AdamState | None = None,
) -> Iterator[tuple[int, np.ndarray, dict[str, float], AdamState | None]]:
    """Maximise objective(theta) - (l2 / 2) |u|^2 over u = (theta - theta_init) / scale.

    Yields (step, theta, metrics, adam_state) after every step (`adam`) or every L-BFGS iteration
    (`lbfgs`, which stops early at convergence; scipy's L-BFGS-B, paused at each iterate by
    `gac.estimation.optim.stepwise`). `theta_start` / `adam_state` resume a run. The metrics: the
    objective's own (e.g. the log-likelihood), `train/objective` (the maximised one, penalty
    included) and `train/grad_norm` (its gradient in u).
    """
    if optimizer not in ("adam", "lbfgs"):
        raise SettingError(f"optimizer must be 'adam' or 'lbfgs', got {optimizer!r}")
    theta_init = np.asarray(theta_init, dtype=np.float64)
    start = theta_init if theta_start is None else np.asarray(theta_start, dtype=np.float64)
    scale = np.asarray(scale, dtype=np.float64)
    # scale 0 freezes a parameter (e.g. wage coefficients when only non-pecuniary ones are free)
    u = np.divide(start - theta_init, scale, out=np.zeros_like(scale), where=scale > 0)

    def evaluate(u_: np.ndarray) -> tuple[float, np.ndarray, dict[str, float]]:
        """The maximised objective (the estimator's value less the ridge penalty), its gradient
        in u and the step's metrics."""
        step = objective(theta_init + scale * u_)
        value = step.value - 0.5 * l2 * float(u_ @ u_)
        grad_u = step.grad * scale - l2 * u_
        metrics = {
            **step.metrics,
            "train/objective": value,
            "train/grad_norm": float(np.linalg.norm(grad_u)),
        }
        return value, grad_u, metrics

    if optimizer == "adam":
        state = adam_state or AdamState(np.zeros_like(u), np.zeros_like(u), 0)
        if state.u is not None:
            u = np.array(state.u, dtype=np.float64)
        for i in range(state.step, num_steps):
            _, grad_u, metrics = evaluate(u)
            u, state = adam_update(u, grad_u, state, lr)
            state = state._replace(u=u.copy())
            yield i + 1, theta_init + scale * u, metrics, state
        return
    recent: deque[tuple[np.ndarray, dict[str, float]]] = deque(maxlen=32)  # latest evaluations

    def fun(u_: np.ndarray) -> tuple[float, np.ndarray]:
        value, grad_u, metrics = evaluate(u_)
        recent.append((u_.copy(), metrics))
        return -value, -grad_u

    def run(report: Callable[[np.ndarray], None]) -> None:
        minimize(
            fun,
            u,
            jac=True,
            method="L-BFGS-B",
            callback=lambda x: report(x.copy()),
            options={"maxiter": num_steps, "gtol": 1e-8, "ftol": 1e-12},
        )

    # One item per L-BFGS iteration, handed over before the next begins (gac.estimation.optim.stepwise),
    # so the Workspace logs and checkpoints while L-BFGS runs.
    for i, x in enumerate(stepwise(run)):
        metrics = next((m for hu, m in reversed(recent) if np.array_equal(hu, x)), {})
        yield i + 1, theta_init + scale * x, metrics, None
