"""Method of Simulated Moments on Keane-Wolpin, the econometric baseline of Table 1.

Moments (per agent, then averaged): choice shares by period (T x 5); transitions from the lagged
choice to the choice within age bands (bands x 5 x 5); mean experience in wc, bc, mil and schooling
at the start of each period (T x 4); the final schooling distribution (7..max_school). The model's
moments are the *exact* expectations from the forward occupancy recursion, started at the
demonstrations' initial states (the smooth limit of simulation with common random numbers).
The criterion is (m(theta) - m_data)' W (m(theta) - m_data) with W diagonal, the inverse bootstrap
variances of the data moments over the demonstrations (floored), minimised over
u = (theta - theta_init) / scale by a derivative-free optimizer: `least_squares` (the default:
scipy's trust-region least squares on the weighted moment gaps, its Jacobian by forward
differences, one criterion evaluation per column; the criterion is a sum of squares, so
Gauss-Newton steps use its structure, as econometric MSM codes do), `powell` or `nelder-mead`
(generic; in 63 dimensions 2000 evaluations give Powell one or two sweeps).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
from scipy.optimize import least_squares, minimize

from gac.algos.kw.estimators import KWProblem
from gac.envs.kw.occupancy import state_occupancy
from gac.envs.kw.params import NUM_ACTIONS, SCHOOL
from gac.envs.kw.simulate import Demos
from gac.envs.kw.solve import KWModel, solve
from gac.envs.kw.states import LAG, SCHOOLING
from gac.errors import SettingError
from gac.estimation.optim import stepwise


def _band_of(horizon: int, bands: tuple[int, ...]) -> np.ndarray:
    """Age band of each period k: bands are the period cut points, e.g. (5, 10) -> 3 bands."""
    return np.searchsorted(np.asarray(bands), np.arange(horizon), side="right")


def agent_moments(model: KWModel, demos: Demos, bands: tuple[int, ...]) -> np.ndarray:
    """Per-agent moment contributions, (N, M); their mean over agents is the data moment vector."""
    n, t = demos.state.shape
    band = _band_of(t, bands)
    nb = int(band.max()) + 1
    rows = np.stack([model.space.periods[k].states[demos.state[:, k]] for k in range(t)], 1)
    eye = np.eye(NUM_ACTIONS)
    choice = eye[demos.action]  # (N, T, A)
    trans = np.zeros((n, nb, NUM_ACTIONS, NUM_ACTIONS))
    counts = np.bincount(band, minlength=nb)
    for k in range(t):
        trans[np.arange(n), band[k], rows[:, k, LAG], demos.action[:, k]] += 1.0 / counts[band[k]]
    exper = rows[:, :, :4].astype(float)  # (N, T, 4)
    final = rows[:, -1, SCHOOLING] + (demos.action[:, -1] == SCHOOL)
    s_min = int(model.space.starts.min())
    school = np.eye(model.space.max_school - s_min + 1)[final - s_min]
    return np.concatenate(
        [choice.reshape(n, -1), trans.reshape(n, -1), exper.reshape(n, -1), school], axis=1
    )


def expected_moments(
    model: KWModel, log_policy: list[np.ndarray], initial: np.ndarray, bands: tuple[int, ...]
) -> np.ndarray:
    """The same moments' exact expectations under a policy from `initial` (n_types, S_0), (M,)."""
    t = model.horizon
    band = _band_of(t, bands)
    nb = int(band.max()) + 1
    counts = np.bincount(band, minlength=nb)
    occ = state_occupancy(model, log_policy, initial)
    choice = np.zeros((t, NUM_ACTIONS))
    trans = np.zeros((nb, NUM_ACTIONS, NUM_ACTIONS))
    exper = np.zeros((t, 4))
    for k in range(t):
        states = model.space.periods[k].states
        d = occ[k].sum(axis=0)
        sa = np.einsum("ts,tsa->sa", occ[k], np.exp(log_policy[k].astype(np.float64)))
        choice[k] = sa.sum(axis=0)
        lag_onehot = np.eye(NUM_ACTIONS)[states[:, LAG]]
        trans[band[k]] += lag_onehot.T @ sa / counts[band[k]]
        exper[k] = d @ states[:, :4]
    last = model.space.periods[-1].states
    sa = np.einsum("ts,tsa->sa", occ[-1], np.exp(log_policy[-1].astype(np.float64)))
    s_min = int(model.space.starts.min())
    school = np.zeros(model.space.max_school - s_min + 1)
    np.add.at(school, last[:, SCHOOLING] - s_min, sa.sum(axis=1) - sa[:, SCHOOL])
    np.add.at(
        school, np.minimum(last[:, SCHOOLING] + 1, model.space.max_school) - s_min, sa[:, SCHOOL]
    )
    return np.concatenate([choice.ravel(), trans.ravel(), exper.ravel(), school])


def bootstrap_weights(
    per_agent: np.ndarray, num_boot: int, rng: np.random.Generator, var_floor: float
) -> np.ndarray:
    """Diagonal weights 1 / max(bootstrap variance of the mean moment, var_floor), (M,)."""
    n = len(per_agent)
    means = np.stack([per_agent[rng.integers(0, n, n)].mean(axis=0) for _ in range(num_boot)])
    return 1.0 / np.maximum(means.var(axis=0), var_floor)


class MSM:
    """MSM criterion and its derivative-free minimisation for one `KWProblem`."""

    def __init__(
        self,
        problem: KWProblem,
        rng: np.random.Generator,
        bands: tuple[int, ...] = (5, 10),
        num_boot: int = 200,
        var_floor: float = 1e-4,
        l2: float = 0.0,
    ) -> None:
        self.problem = problem
        self.bands = tuple(int(b) for b in bands)
        model, demos = problem.model, problem.demos
        per_agent = agent_moments(model, demos, self.bands)
        self.data = per_agent.mean(axis=0)
        self.weights = bootstrap_weights(per_agent, num_boot, rng, var_floor)
        self.initial = demos.initial(model.num_types, len(model.space.periods[0].states))
        # The criterion is on the -2 log-likelihood scale, so the likelihood methods' ridge
        # (l2 / 2) |u|^2 per agent becomes N * l2 * |u|^2 here: the same prior.
        self.penalty = float(l2) * demos.num_agents

    def weighted_gaps(self, theta: np.ndarray) -> np.ndarray:
        """W^(1/2) (m(theta) - m_data), (M,): the criterion is their sum of squares."""
        sol = solve(self.problem.model, theta)
        gap = expected_moments(self.problem.model, sol.log_policy, self.initial, self.bands)
        return np.sqrt(self.weights) * (gap - self.data)

    def criterion(self, theta: np.ndarray) -> float:
        """(m(theta) - m_data)' W (m(theta) - m_data)."""
        gaps = self.weighted_gaps(theta)
        return float(gaps @ gaps)

    def u_of(self, theta: np.ndarray) -> np.ndarray:
        """The free parameters' scaled offsets from theta_init (what the optimizer moves)."""
        p = self.problem
        free = p.scale > 0
        return ((np.asarray(theta) - p.theta_init) / np.where(free, p.scale, 1.0))[free]

    def theta_of(self, u: np.ndarray) -> np.ndarray:
        """The inverse of `u_of`: theta_init moved by u along the free parameters."""
        p = self.problem
        free = p.scale > 0
        theta = p.theta_init.copy()
        theta[free] += p.scale[free] * u
        return theta

    def objective(self, theta: np.ndarray) -> float:
        """What `fit` minimises: the criterion plus the ridge `N * l2 * |u|^2`."""
        residuals = self.residuals(theta, self.u_of(theta))
        return float(residuals @ residuals)

    def residuals(self, theta: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The weighted gaps and the ridge's `sqrt(N * l2) * u`: `objective` is their sum of
        squares (what `least_squares` fits)."""
        return np.concatenate([self.weighted_gaps(theta), np.sqrt(self.penalty) * u])

    def fit(
        self,
        max_evals: int,
        method: str = "least_squares",
        theta_start: np.ndarray | None = None,
        bound: float | None = 50.0,
        evals_per_step: int = 1,
    ) -> Iterator[tuple[int, np.ndarray, dict[str, float]]]:
        """Minimise the criterion (ridge included) with at most `max_evals` evaluations, those of
        the finite-difference Jacobian included, inside the box |u| <= bound (least_squares and
        Powell; weakly identified directions otherwise run off). Yields (step, theta, metrics)
        after every `evals_per_step` evaluations (and after the last), theta the best point
        evaluated so far, while the optimizer waits (`gac.estimation.optim.stepwise`): a run logs and
        checkpoints between steps, and a resumed one restarts the optimizer from that point."""
        if method not in METHODS:
            raise SettingError(f"MSM optimizer must be one of {', '.join(METHODS)}, got {method!r}")
        if evals_per_step < 1:
            raise SettingError(f"evals_per_step must be >= 1, got {evals_per_step}")
        u0 = self.u_of(self.problem.theta_init if theta_start is None else theta_start)
        best = {"n": 0, "value": np.inf, "u": u0}

        def item() -> tuple[int, np.ndarray, dict[str, float]]:
            n = best["n"]
            metrics = {"train/msm_criterion": best["value"], "train/evaluations": n}
            return -(-n // evals_per_step), self.theta_of(best["u"]), metrics

        def run(report: Callable[[tuple[int, np.ndarray, dict[str, float]]], None]) -> None:
            def residuals(u: np.ndarray) -> np.ndarray:
                if best["n"] >= max_evals:
                    raise _BudgetSpent
                r = self.residuals(self.theta_of(u), u)
                value = float(r @ r)
                best["n"] += 1
                if value < best["value"]:
                    best["value"], best["u"] = value, u.copy()
                if best["n"] % evals_per_step == 0:
                    report(item())
                return r

            box = None if bound is None else (-bound, bound)
            try:
                if method == "least_squares":
                    lo, hi = box or (-np.inf, np.inf)
                    start = np.clip(u0, lo, hi)
                    least_squares(
                        residuals, start, jac="2-point", method="trf", bounds=(lo, hi),
                        max_nfev=max_evals, xtol=1e-8, ftol=1e-8, gtol=1e-8,
                    )  # fmt: skip
                else:
                    minimize(
                        lambda u: float(np.square(residuals(u)).sum()),
                        u0,
                        method="Powell" if method == "powell" else "Nelder-Mead",
                        bounds=None if box is None or method != "powell" else [box] * len(u0),
                        options={"maxfev": max_evals, "xtol": 1e-3, "ftol": 1e-6},
                    )
            except _BudgetSpent:
                pass
            if best["n"] % evals_per_step:  # a part step: converged early
                report(item())

        yield from stepwise(run)


METHODS = ("least_squares", "powell", "nelder-mead")


class _BudgetSpent(Exception):
    """The evaluation budget is spent (scipy's `maxfev` is checked only between iterations)."""
