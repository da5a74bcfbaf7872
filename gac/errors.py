"""Errors that mean "the user asked for something wrong", and divergence.

The `gac-*` commands print a `UserError` as one line, `error: <message>`, and exit with code 2
(`GAC_DEBUG=1` shows the traceback). A `DivergenceError` ends a run whose loss, parameters or
metrics became non-finite (exit code 3); anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class UserError(Exception):
    """A mistake in the request: a bad value, a missing or mismatched file, an unknown option."""


class SettingError(UserError, ValueError):
    """A setting outside its domain, refused by the component that reads it (an algorithm's or
    learner's constructor): one `error:` line for a command, a ValueError for library callers."""


class ConfigMismatchError(UserError):
    """A run directory holds a checkpoint of another config."""


class DivergenceError(RuntimeError):
    """A non-finite loss, parameter or metric at `step`; `quantity` names it."""

    def __init__(self, step: int, quantity: str, value: object) -> None:
        self.step, self.quantity, self.value = int(step), quantity, value
        super().__init__(f"run diverged at step {step}: {quantity} = {value}")


def warn(message: str) -> None:
    """One `warning: <message>` line on stderr: something a result lacks, said, not hidden."""
    import sys

    print(f"warning: {message}", file=sys.stderr)
