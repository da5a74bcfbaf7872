"""BC: maximum likelihood of the demonstrations' actions lowers its loss and copies the expert."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from gac.algos.bc import BC
from tests.workspaces.imitation_demos import expert_action, reach_demonstrations


def test_bc_lowers_its_loss_and_imitates_the_expert() -> None:
    demos = reach_demonstrations(2)
    agent = BC([2], 1, demos, hidden_dim=64, lr=1e-3, batch_size=64, seed=0)
    full = demos.batch()
    with torch.no_grad():
        before = agent.loss(full).item()
    for step in range(300):
        metrics = agent.update(full, step)  # the replay batch is ignored
    assert all(math.isfinite(v) for v in metrics.values())
    with torch.no_grad():
        after = agent.loss(full).item()
    assert after < before - 1.0  # nats per transition
    # deterministic actions close to the scripted expert's on its own states: MSE under a
    # fifth of the zero action's (~0.017: the expert sits at the goal after ~8 steps)
    states = demos.obs.numpy()
    mse = np.mean([(agent.act(s, True) - expert_action(s)) ** 2 for s in states])
    zero = np.mean([expert_action(s) ** 2 for s in states])
    assert mse < 0.2 * zero


def test_bc_is_seeded_and_round_trips() -> None:
    demos = reach_demonstrations(1)
    a, b = BC([2], 1, demos, seed=4), BC([2], 1, demos, seed=4)
    assert a.update(demos.batch(), 0) == b.update(demos.batch(), 0)
    c = BC([2], 1, demos, seed=5)
    import copy

    c.load_state_dict(copy.deepcopy(a.state_dict()))
    assert a.update(demos.batch(), 1) == c.update(demos.batch(), 1)
    with pytest.raises(ValueError, match="needs Demonstrations"):
        BC([2], 1, None)  # type: ignore[arg-type]
