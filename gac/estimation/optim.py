"""Optimizer pieces shared by the tabular and the Keane-Wolpin loops: one NumPy Adam for
gradient *ascent* (`gac.tabular.irl.Adam`, `gac.algos.kw.estimators.adam_update`), and `stepwise`,
which turns a run-to-completion optimizer (scipy's `minimize`: L-BFGS, Powell, Nelder-Mead) into a
generator of its iterates, so a run logs, checkpoints and stops between iterations."""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Iterator
from typing import TypeVar

import numpy as np

T = TypeVar("T")


def adam_ascent_step(
    x: np.ndarray,
    grad: np.ndarray,
    m: np.ndarray,
    v: np.ndarray,
    step: int,
    lr: float,
    beta1: float = 0.9,
    beta2: float = 0.999,
    eps: float = 1e-8,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """One Adam step *up* `grad` from `x` with moments (m, v) after `step` steps; returns the
    new (x, m, v, step)."""
    step += 1
    m = beta1 * m + (1 - beta1) * grad
    v = beta2 * v + (1 - beta2) * grad**2
    m_hat = m / (1 - beta1**step)
    v_hat = v / (1 - beta2**step)
    return x + lr * m_hat / (np.sqrt(v_hat) + eps), m, v, step


class _Stopped(Exception):
    """Raised inside the optimizer's thread when the consumer of `stepwise` has gone."""


_GO, _STOP = object(), object()


def stepwise(run: Callable[[Callable[[T], None]], object]) -> Iterator[T]:
    """Yield, one at a time, the items that `run(report)` hands to `report`.

    `run` (for example a call of scipy's `minimize` whose callback is `report`) works in a
    worker thread that waits inside `report` until the consumer asks for the next item, so
    whatever the consumer does with an item (log it, checkpoint it, stop) happens before the
    optimizer moves on, exactly as if the optimizer had been written as a loop. An exception in
    `run` is raised to the consumer; closing the generator (the consumer stopped early) makes
    `report` raise in the worker, which ends `run` there.
    """
    to_consumer: queue.Queue = queue.Queue(maxsize=1)
    to_worker: queue.Queue = queue.Queue(maxsize=1)

    def report(item: T) -> None:
        to_consumer.put(("item", item))
        if to_worker.get() is _STOP:
            raise _Stopped

    def work() -> None:
        try:
            run(report)
        except _Stopped:
            return
        except BaseException as exc:  # noqa: BLE001 - handed to the consumer, raised there
            to_consumer.put(("error", exc))
            return
        to_consumer.put(("done", None))

    worker = threading.Thread(target=work, name="stepwise-optimizer", daemon=True)
    worker.start()
    finished = False
    try:
        while True:
            kind, value = to_consumer.get()
            if kind == "done":
                finished = True
                return
            if kind == "error":
                finished = True
                raise value
            yield value
            to_worker.put(_GO)
    finally:
        if not finished:  # the consumer left at a yield: the worker waits in `report`
            to_worker.put(_STOP)
        worker.join()
