"""TransitionBatch helpers: to_batch shapes, first_rows and concat_batches."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from gac.data.batches import TransitionBatch, concat_batches, first_rows, to_batch


def _batch(num: int, start: float = 0.0, next_action: bool = True) -> TransitionBatch:
    rows = np.arange(num, dtype=np.float32)[:, None] + start
    arrays = {
        "obs": np.repeat(rows, 3, axis=1),
        "action": rows,
        "reward": rows[:, 0],
        "next_obs": np.repeat(rows + 1, 3, axis=1),
        "discount": np.ones(num, np.float32),
        "next_action": rows + 1 if next_action else None,
    }
    return to_batch(arrays)


def test_to_batch_makes_reward_and_discount_columns_and_names_a_missing_field() -> None:
    batch = _batch(4)
    assert batch.reward.shape == (4, 1) and batch.discount.shape == (4, 1)
    with pytest.raises(ValueError, match="missing field 'obs'"):
        to_batch({"action": np.zeros((2, 1))})


def test_first_rows_takes_a_prefix_of_every_field_and_all_rows_when_short() -> None:
    batch = _batch(6)
    head = first_rows(batch, 2)
    for full, part in zip(batch, head, strict=True):
        torch.testing.assert_close(part, full[:2])
    assert first_rows(batch, 10).obs.shape[0] == 6
    assert first_rows(_batch(3, next_action=False), 2).next_action is None


def test_concat_batches_stacks_rows_and_drops_next_action_unless_both_have_it() -> None:
    a, b = _batch(2), _batch(3, start=10.0)
    both = concat_batches(a, b)
    torch.testing.assert_close(both.obs, torch.cat([a.obs, b.obs]))
    torch.testing.assert_close(both.next_action, torch.cat([a.next_action, b.next_action]))
    assert concat_batches(a, _batch(1, next_action=False)).next_action is None
