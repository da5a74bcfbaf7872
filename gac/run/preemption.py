"""Preemption-safe runs: SIGTERM (a scheduler's preemption), SIGUSR1 and SIGUSR2 (a warning
before a time limit; SIGUSR2 is submitit's preemption / time-out signal, sent by `sbatch
--signal=USR2@signal_delay_s` and by its local executor) ask a run to stop at its next
consistent point.

`PreemptionGuard` installs the handlers for the duration of a run and remembers the ones it
replaced. The Workspace asks `requested` at its checkpoint points (every step for tabular and KW
runs, every agent step for DMC runs: mid-episode the checkpoint also holds the episode in
progress, gac.workspaces.dmc), saves `latest.pt` and raises `Preempted`: within one step of the
signal. The CLI then hands the signal to the handler that was there before (submitit's: on
SIGUSR2 it requeues the job and exits, locally with code 144; on SIGTERM it only logs) or exits
with `PREEMPTED_EXIT` (143, as a SIGTERM-killed process); the requeued or rerun job resumes from
the checkpoint.
"""

from __future__ import annotations

import signal
from collections.abc import Callable
from types import FrameType
from typing import Any

PREEMPTED_EXIT = 143
# SIGUSR2: submitit (JobEnvironment.USR_SIG, `SUBMITIT_PREEMPT_SIGNAL`, default USR2) binds its
# checkpoint-and-requeue handler to it and only logs SIGTERM; without the guard on SIGUSR2 that
# handler would exit the job from the middle of a step.
SIGNALS = (signal.SIGTERM, signal.SIGUSR1, signal.SIGUSR2)


class Preempted(Exception):  # noqa: N818 (a request, not an error)
    """A run stopped at `step` on a signal, after checkpointing."""

    def __init__(self, step: int, signum: int, previous_handler: Callable | None = None) -> None:
        self.step, self.signum = int(step), int(signum)
        self.previous_handler = previous_handler  # the handler the guard replaced, if callable
        super().__init__(
            f"{signal.Signals(signum).name} received: checkpoint saved at step {step}; "
            "rerun the same command (or let the scheduler requeue it) to resume"
        )


class PreemptionGuard:
    """Context manager: while active, `SIGNALS` set `requested` instead of killing."""

    def __init__(self) -> None:
        self.requested: int | None = None
        self.previous: dict[int, Any] = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.requested = signum

    def __enter__(self) -> PreemptionGuard:
        for sig in SIGNALS:
            try:
                self.previous[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: leave signals alone
                break
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        self.previous.clear()

    def previous_handler(self, signum: int) -> Callable[[int, FrameType | None], Any] | None:
        """The handler replaced for `signum`, if it was a Python callable (e.g. submitit's)."""
        handler = self.previous.get(signum)
        return handler if callable(handler) else None
