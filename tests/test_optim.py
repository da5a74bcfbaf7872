"""`gac.estimation.optim.stepwise`: a run-to-completion optimizer as a generator that waits at each item,
raises the optimizer's errors to the consumer and stops the optimizer when the consumer does."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from scipy.optimize import minimize

from gac.estimation.optim import stepwise


def test_items_arrive_in_order_and_the_worker_waits_for_each() -> None:
    done = []

    def run(report) -> None:
        for i in range(5):
            done.append(i)
            report(i)

    seen = []
    for item in stepwise(run):
        assert done == list(range(item + 1))  # nothing ran ahead of the consumer
        seen.append(item)
    assert seen == list(range(5))


def test_the_optimizer_error_is_raised_to_the_consumer() -> None:
    def run(report) -> None:
        report(1)
        raise FloatingPointError("objective is NaN")

    items = stepwise(run)
    assert next(items) == 1
    with pytest.raises(FloatingPointError, match="objective is NaN"):
        next(items)


def test_closing_the_generator_stops_the_optimizer_and_its_thread() -> None:
    evaluations = []

    def fun(x: np.ndarray) -> float:
        evaluations.append(x.copy())
        return float(np.sum((x - 3.0) ** 2))

    def run(report) -> None:
        minimize(fun, np.zeros(4), method="L-BFGS-B", callback=lambda x: report(x.copy()))

    before = threading.active_count()
    items = stepwise(run)
    first = next(items)
    count = len(evaluations)
    items.close()
    assert len(evaluations) == count  # no evaluation after the consumer left
    assert threading.active_count() == before
    assert first.shape == (4,)


def test_the_iterates_are_those_of_the_uninterrupted_optimizer() -> None:
    def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
        return float(np.sum((x - 1.0) ** 4 + x**2)), 4 * (x - 1.0) ** 3 + 2 * x

    direct = []
    minimize(
        fun, np.zeros(3), jac=True, method="L-BFGS-B", callback=lambda x: direct.append(x.copy())
    )

    def run(report) -> None:
        minimize(fun, np.zeros(3), jac=True, method="L-BFGS-B", callback=lambda x: report(x.copy()))

    stepped = list(stepwise(run))
    assert len(stepped) == len(direct) > 2
    for a, b in zip(stepped, direct, strict=True):
        np.testing.assert_array_equal(a, b)
