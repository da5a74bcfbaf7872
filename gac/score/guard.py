"""The Q-gradient guard: a g_psi blow-up skips the reward steps it would corrupt.

GAC steps theta along g_E - g_L (Eq. 7). While g_psi's Eq. 4 regression blows up (its loss or
its bootstrap target's norm jumps orders of magnitude above their usual level), every reward
step follows a wrong direction, and a reward frozen afterwards keeps it. `QGradientGuard`
watches both numbers after each Eq. 4 step and, at each reward step, compares the largest of
them since the previous reward step with their running medians: above `factor` times either
median the reward step is skipped (counted in `train/reward_steps_skipped`), and after
`patience` skipped reward steps in a row the run stops as diverged, naming the quantity, its
ratio to the median and the step. Skipped values stay out of the medians, so a blow-up that
persists cannot become the norm.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from gac.errors import DivergenceError, SettingError

WATCHED = ("q_gradient_loss", "q_gradient_target_norm")


class QGradientGuard:
    """Running medians of g_psi's Eq. 4 loss and target norm, and the skip / stop decision.

    Args:
        factor: a reward step is skipped when either watched quantity since the previous one
            exceeds `factor` x its running median (None: the guard only watches, never skips).
        patience: this many skipped reward steps in a row end the run (DivergenceError).
        window: how many accepted Eq. 4 steps the medians are taken over.
        min_history: accepted Eq. 4 steps before the guard judges anything.
    """

    def __init__(
        self,
        factor: float | None = 20.0,
        patience: int = 250,
        window: int = 2000,
        min_history: int = 500,
    ) -> None:
        if factor is not None and not float(factor) > 1.0:
            raise SettingError(f"score.guard.factor must be > 1 (or null: off); got {factor}")
        if int(patience) < 1:
            raise SettingError(f"score.guard.patience must be >= 1; got {patience}")
        if int(window) < 1 or int(min_history) < 1 or int(min_history) > int(window):
            raise SettingError(
                f"score.guard needs 1 <= min_history <= window; got {min_history}, {window}"
            )
        self.factor = None if factor is None else float(factor)
        self.patience = int(patience)
        self.min_history = int(min_history)
        self.history = {name: deque(maxlen=int(window)) for name in WATCHED}
        self.pending = {name: 0.0 for name in WATCHED}
        self.num_pending = 0
        self.skipped = 0
        self.in_a_row = 0
        self.last_ratio = 0.0

    def observe(self, loss: float, target_norm: float) -> None:
        """Record one Eq. 4 step (its loss and mean target norm)."""
        for name, value in zip(WATCHED, (loss, target_norm), strict=True):
            self.pending[name] = max(self.pending[name], float(value))
        self.num_pending += 1
        if len(self.history[WATCHED[0]]) < self.min_history:
            self._accept()

    def _accept(self) -> None:
        if self.num_pending:
            for name in WATCHED:
                self.history[name].append(self.pending[name])
        self._clear()

    def _clear(self) -> None:
        self.pending = {name: 0.0 for name in WATCHED}
        self.num_pending = 0

    def ratios(self) -> dict[str, float]:
        """Each watched quantity's largest value since the last reward step over its median."""
        out = {}
        for name in WATCHED:
            median = float(np.median(self.history[name])) if self.history[name] else 0.0
            out[name] = self.pending[name] / median if median > 0 else 0.0
        return out

    def allow_reward_step(self, step: int) -> bool:
        """Whether the reward may step now; raises DivergenceError after `patience` refusals in a
        row. Call once per reward step, after that step's Eq. 4 updates."""
        if self.num_pending == 0 or len(self.history[WATCHED[0]]) < self.min_history:
            self._clear()
            self.last_ratio = 0.0
            return True
        ratios = self.ratios()
        worst = max(ratios, key=ratios.get)
        self.last_ratio = ratios[worst]
        if self.factor is None or self.last_ratio <= self.factor:
            self.in_a_row = 0
            self._accept()
            return True
        self.skipped += 1
        self.in_a_row += 1
        if self.in_a_row >= self.patience:
            median = float(np.median(self.history[worst]))
            raise DivergenceError(
                step,
                f"{worst} (the Q-gradient guard: {self.in_a_row} reward steps in a row above "
                f"{self.factor:g}x its running median {median:.4g}, now {self.last_ratio:.3g}x)",
                self.pending[worst],
            )
        self._clear()
        return False

    def metrics(self) -> dict[str, float]:
        return {
            "train/reward_steps_skipped": float(self.skipped),
            "train/q_gradient_guard_ratio": float(self.last_ratio),
        }

    def state_dict(self) -> dict[str, Any]:
        return {
            "history": {name: list(values) for name, values in self.history.items()},
            "skipped": self.skipped,
            "in_a_row": self.in_a_row,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        for name in WATCHED:
            self.history[name].clear()
            self.history[name].extend(float(v) for v in state["history"][name])
        self.skipped = int(state["skipped"])
        self.in_a_row = int(state["in_a_row"])
        self._clear()
