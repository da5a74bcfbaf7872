"""Inputs of score-learning: transition batches (gac.data's TransitionBatch) and discrete pi(.|x).

Score-learning reads `obs, action, next_obs, discount` (the continuation flag, multiplied by
gamma inside the learner) and, for offline targets, `next_action` of a `gac.data.TransitionBatch`;
its `reward` field is not used (the reward is r_theta).
"""

from __future__ import annotations

from typing import NamedTuple

from torch import Tensor

from gac.data.batches import TransitionBatch

__all__ = ["DiscreteActionDist", "TransitionBatch", "check_batch"]


class DiscreteActionDist(NamedTuple):
    """pi(.|x) over a finite action set, for exact expectations E_{a'~pi}[.] in Eqs. 4 and 5."""

    actions: Tensor  # [A, action_dim], e.g. the identity for one-hot actions
    probs: Tensor  # [B, A], rows sum to 1


def check_batch(batch: TransitionBatch, need_next_action: bool = False) -> None:
    """Raise ValueError naming the field whose shape is inconsistent (or a missing next_action)."""
    size = batch.obs.shape[0]
    fields = [("obs", batch.obs), ("action", batch.action), ("next_obs", batch.next_obs)]
    for name, value in fields:
        if value.ndim != 2 or value.shape[0] != size:
            raise ValueError(
                f"TransitionBatch.{name} must be [B={size}, dim]; got {tuple(value.shape)}"
            )
    if batch.next_obs.shape != batch.obs.shape:
        raise ValueError(f"next_obs {tuple(batch.next_obs.shape)} != obs {tuple(batch.obs.shape)}")
    if batch.discount.shape not in ((size,), (size, 1)):
        raise ValueError(
            f"TransitionBatch.discount must be [B] or [B, 1]; got {tuple(batch.discount.shape)}"
        )
    if need_next_action:
        if batch.next_action is None:
            raise ValueError(
                "offline score-learning (policy=None) needs TransitionBatch.next_action, the "
                "buffer's action at next_obs; this batch has next_action=None"
            )
        if batch.next_action.shape != batch.action.shape:
            raise ValueError(
                f"next_action {tuple(batch.next_action.shape)} != action "
                f"{tuple(batch.action.shape)}"
            )
