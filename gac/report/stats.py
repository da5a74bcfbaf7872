"""Robust aggregate statistics for reports (Agarwal et al., 2021, "Deep RL at the edge of the
statistical precipice"), implemented with numpy from the definitions, following `rliable`:

- `iqm`: interquartile mean, the mean of the middle 50% of the pooled scores
  (`scipy.stats.trim_mean(scores, 0.25, axis=None)`: `int(0.25 n)` scores cut from each end);
- `stratified_bootstrap_ci`: percentile interval of a statistic of `{task: scores of its runs}`,
  resampling runs with replacement within each task (tasks are never resampled);
- `normalize`: `(score - low) / (high - low)`, so that scores of different tasks can be pooled;
- `performance_profile`: fraction of the pooled runs with a score above each threshold tau
  (rliable's run-score distribution), with stratified-bootstrap bands;
- `probability_of_improvement`: P(X > Y), the mean over tasks of the Mann-Whitney U statistic
  over `n * m` (ties count 1/2), with a bootstrap interval resampling the runs of X and of Y
  independently within each task;
- `mean_ci`: a (vectorised) bootstrap interval of a plain mean, for learning-curve bands;
- `correlation`: Pearson's r of two samples (NaN when either is constant: it is undefined), the
  one the runs log (`eval/reward_corr_*`) and `gac-reward-probe` reports.

Randomness comes only from `np.random.default_rng(seed)`: a result is a function of its inputs
(tasks in the mapping's order) and the seed.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

Scores = Mapping[Hashable, ArrayLike]  # {task: scores of its runs}
Statistic = Callable[..., ArrayLike]  # of one or more resampled `{task: np.ndarray}`

DEFAULT_REPS = 2000
DEFAULT_ALPHA = 0.05
# The reports' intervals (gac.report.aggregate, gac.report.plots): 95% percentile intervals of 2000
# bootstrap resamples drawn with seed 0.
CI_LEVEL = 1 - DEFAULT_ALPHA
BOOTSTRAP_REPS = DEFAULT_REPS
BOOTSTRAP_SEED = 0


def correlation(a: ArrayLike, b: ArrayLike) -> float:
    """Pearson correlation of two equal-length samples; NaN when either is constant (the
    metrics logger writes it as null)."""
    a, b = np.asarray(a, dtype=np.float64).ravel(), np.asarray(b, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(f"correlation needs samples of one length; got {a.size} and {b.size}")
    if not (a.std() > 0 and b.std() > 0):
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


class Interval(NamedTuple):
    """A point estimate and its percentile interval `[lo, hi]`."""

    estimate: float
    lo: float
    hi: float


class Profile(NamedTuple):
    """A performance profile: the fraction of runs above each tau, with its band."""

    taus: np.ndarray
    fraction: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def _as_tasks(scores: Scores | ArrayLike) -> dict[Hashable, np.ndarray]:
    """`{task: 1-d float array}`; a bare array is one task; an empty task is a ValueError."""
    if not isinstance(scores, Mapping):
        scores = {0: scores}
    tasks = {task: np.asarray(s, dtype=float).ravel() for task, s in scores.items()}
    if not tasks:
        raise ValueError("no tasks")
    for task, s in tasks.items():
        if s.size == 0:
            raise ValueError(f"task {task!r} has no scores")
    return tasks


def pooled(scores: Scores | ArrayLike) -> np.ndarray:
    """All scores as one flat array (the runs x tasks pool of rliable's aggregates)."""
    if isinstance(scores, Mapping):
        return np.concatenate([np.asarray(s, dtype=float).ravel() for s in scores.values()])
    return np.asarray(scores, dtype=float).ravel()


def iqm(scores: Scores | ArrayLike) -> float:
    """Interquartile mean of the pooled scores: `int(n / 4)` cut from each end, the rest averaged."""
    x = np.sort(pooled(scores))
    if x.size == 0:
        raise ValueError("iqm of no scores")
    cut = int(0.25 * x.size)
    return float(x[cut : x.size - cut].mean())


def normalize(scores: ArrayLike, low: float, high: float) -> np.ndarray:
    """`(scores - low) / (high - low)`: 0 at the low reference, 1 at the high one."""
    if not np.isfinite(low) or not np.isfinite(high) or high == low:
        raise ValueError(f"normalisation needs finite, distinct references; got {low}, {high}")
    return (np.asarray(scores, dtype=float) - low) / (high - low)


def _bootstrap(
    groups: Sequence[dict[Hashable, np.ndarray]], statistic: Statistic, reps: int, seed: int
) -> np.ndarray:
    """`statistic(*groups)` on `reps` stratified resamples, stacked (reps, ...); each group's
    runs are resampled with replacement within each task, independently of the other groups."""
    if reps < 1:
        raise ValueError(f"reps must be positive, got {reps}")
    rng = np.random.default_rng(seed)
    draws = [
        {task: rng.integers(0, s.size, size=(reps, s.size)) for task, s in group.items()}
        for group in groups
    ]
    stats = []
    for r in range(reps):
        resampled = [
            {task: s[idx[task][r]] for task, s in group.items()}
            for group, idx in zip(groups, draws, strict=True)
        ]
        stats.append(np.asarray(statistic(*resampled), dtype=float))
    return np.stack(stats)


def _percentiles(stats: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """The `alpha / 2` and `1 - alpha / 2` percentiles over the first axis."""
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must be in (0, 1), got {alpha}")
    lo, hi = np.percentile(stats, [100 * alpha / 2, 100 * (1 - alpha / 2)], axis=0)
    return lo, hi


def stratified_bootstrap_ci(
    scores: Scores | ArrayLike,
    statistic: Callable[[dict[Hashable, np.ndarray]], float] = iqm,
    reps: int = DEFAULT_REPS,
    alpha: float = DEFAULT_ALPHA,
    seed: int = 0,
) -> Interval:
    """`statistic(scores)` and its `1 - alpha` percentile interval over `reps` resamples of the
    runs within each task (`scores` a `{task: runs}` mapping, or one task's array)."""
    tasks = _as_tasks(scores)
    lo, hi = _percentiles(_bootstrap([tasks], statistic, reps, seed), alpha)
    return Interval(float(statistic(tasks)), float(lo), float(hi))


def run_score_distribution(scores: Scores | ArrayLike, taus: ArrayLike) -> np.ndarray:
    """Fraction of the pooled runs with a score strictly above each tau."""
    x = pooled(scores)
    return (x[None, :] > np.asarray(taus, dtype=float).ravel()[:, None]).mean(axis=1)


def performance_profile(
    scores: Scores | ArrayLike,
    taus: ArrayLike,
    reps: int = DEFAULT_REPS,
    alpha: float = DEFAULT_ALPHA,
    seed: int = 0,
) -> Profile:
    """The run-score distribution at `taus` with stratified-bootstrap `1 - alpha` bands."""
    tasks = _as_tasks(scores)
    taus = np.asarray(taus, dtype=float).ravel()
    stats = _bootstrap([tasks], lambda s: run_score_distribution(s, taus), reps, seed)
    lo, hi = _percentiles(stats, alpha)
    return Profile(taus, run_score_distribution(tasks, taus), lo, hi)


def mann_whitney_fraction(x: ArrayLike, y: ArrayLike) -> float:
    """U / (n m): the fraction of pairs with x > y, ties counting 1/2."""
    x = np.asarray(x, dtype=float).ravel()[:, None]
    y = np.asarray(y, dtype=float).ravel()[None, :]
    return float(np.mean(x > y) + 0.5 * np.mean(x == y))


def _improvement(x: dict[Hashable, np.ndarray], y: dict[Hashable, np.ndarray]) -> float:
    """Mean over the tasks of x of the per-task Mann-Whitney fraction."""
    return float(np.mean([mann_whitney_fraction(x[task], y[task]) for task in x]))


def probability_of_improvement(
    x: Scores,
    y: Scores,
    reps: int = DEFAULT_REPS,
    alpha: float = DEFAULT_ALPHA,
    seed: int = 0,
) -> Interval:
    """P(X > Y) averaged over the tasks (both must have the same tasks), with a `1 - alpha`
    interval resampling the runs of x and of y independently within each task."""
    xs, ys = _as_tasks(x), _as_tasks(y)
    if set(xs) != set(ys):
        names = sorted(map(str, xs)), sorted(map(str, ys))
        raise ValueError(f"x and y need the same tasks, got {names[0]} and {names[1]}")
    ys = {task: ys[task] for task in xs}
    lo, hi = _percentiles(_bootstrap([xs, ys], _improvement, reps, seed), alpha)
    return Interval(_improvement(xs, ys), float(lo), float(hi))


def mean_ci(
    values: ArrayLike, reps: int = DEFAULT_REPS, alpha: float = DEFAULT_ALPHA, seed: int = 0
) -> Interval:
    """The mean of `values` and its `1 - alpha` bootstrap percentile interval (vectorised)."""
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("mean of no values")
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(reps, x.size))].mean(axis=1)
    lo, hi = _percentiles(means, alpha)
    return Interval(float(x.mean()), float(lo), float(hi))
