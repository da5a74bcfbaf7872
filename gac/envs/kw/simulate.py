"""Initial conditions, simulation of N agents, and exact occupancies for Keane-Wolpin.

Initial conditions at age 16: schooling s0 in 7..11 with the table's probabilities; the latent type
from a logit on (s0 <= 9, s0 >= 10) (type 0 the reference); the lagged choice school or home from
the logits `lagged_choice_1_*` given s0. Type and lagged choice are independent given s0.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gac.envs.kw.params import HOME, NUM_ACTIONS, SCHOOL
from gac.envs.kw.solve import KWModel, ScoreQuery, Solution
from gac.envs.kw.states import LAG, SCHOOLING


class Demos(NamedTuple):
    """N simulated life cycles of T periods.

    type_id: (N,) latent type. state: (N, T) core-state index at each period. action: (N, T).
    """

    type_id: np.ndarray
    state: np.ndarray
    action: np.ndarray

    @property
    def num_agents(self) -> int:
        return len(self.type_id)

    def query(self) -> ScoreQuery:
        """Every demonstrated (period, type, state, action), flattened agent-major, (N*T,)."""
        n, t = self.state.shape
        return ScoreQuery(
            period=np.tile(np.arange(t), n),
            type_id=np.repeat(self.type_id, t),
            state=self.state.ravel(),
            action=self.action.ravel(),
        )

    def initial(self, num_types: int, num_initial: int) -> np.ndarray:
        """Empirical distribution of (type, period-0 state), (n_types, S_0)."""
        out = np.zeros((num_types, num_initial))
        np.add.at(out, (self.type_id, self.state[:, 0]), 1.0 / self.num_agents)
        return out


def _softmax(x: np.ndarray) -> np.ndarray:
    z = np.exp(x - x.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)


def initial_distribution(model: KWModel) -> np.ndarray:
    """P_0 over (type, period-0 state), (n_types, S_0); sums to 1."""
    p = model.params
    states0 = model.space.periods[0].states
    out = np.zeros((model.num_types, len(states0)))
    type_p = _softmax(p.type_logits)  # (5, n_types)
    lag_p = _softmax(p.lag_logits)  # (5, 2): [school, home]
    for i, row in enumerate(states0):
        j = int(np.flatnonzero(p.school_start == row[SCHOOLING])[0])
        lag = int(row[LAG])
        p_lag = lag_p[j, 0] if lag == SCHOOL else lag_p[j, 1] if lag == HOME else 0.0
        out[:, i] = p.school_start_prob[j] * type_p[j] * p_lag
    return out


def simulate(
    model: KWModel,
    solution: Solution,
    num_agents: int,
    rng: np.random.Generator,
    initial: np.ndarray | None = None,
) -> Demos:
    """Roll `num_agents` agents out of the soft-optimal policy from `initial` (default P_0)."""
    if solution.log_policy is None:
        raise ValueError("simulate needs a solution with log_policy")
    if num_agents < 1:
        raise ValueError(f"num_agents must be >= 1, got {num_agents}")
    init = initial_distribution(model) if initial is None else initial
    flat = rng.choice(init.size, size=num_agents, p=init.ravel() / init.sum())
    type_id, s = np.divmod(flat, init.shape[1])
    t = model.horizon
    state = np.zeros((num_agents, t), dtype=np.int64)
    action = np.zeros((num_agents, t), dtype=np.int64)
    for k in range(t):
        state[:, k] = s
        pi = np.exp(solution.log_policy[k][type_id, s].astype(np.float64))
        cdf = np.cumsum(pi, axis=1)
        u = rng.random(num_agents)[:, None] * cdf[:, -1:]
        a = np.minimum((u > cdf).sum(axis=1), NUM_ACTIONS - 1)
        action[:, k] = a
        s = model.space.periods[k].child[s, a]
    return Demos(type_id=type_id, state=state, action=action)


def action_shares(log_policy: list[np.ndarray], occupancy: list[np.ndarray]) -> np.ndarray:
    """Share of each action by period, (T, A): sum_s d_k(s) pi_k(a|s) / sum_s d_k(s)."""
    rows = []
    for lp, d in zip(log_policy, occupancy, strict=True):
        mass = np.einsum("ts,tsa->a", d, np.exp(lp.astype(np.float64)))
        rows.append(mass / max(d.sum(), 1e-300))
    return np.array(rows)


def save_demos(path, demos: Demos) -> None:
    """Write demonstrations to an .npz file (type_id (N,), state (N, T), action (N, T))."""
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.npz")
    np.savez(tmp, type_id=demos.type_id, state=demos.state, action=demos.action)
    tmp.replace(path)


def load_demos(path) -> Demos:
    """Read demonstrations written by `save_demos`; raises ValueError naming a bad file."""
    try:
        with np.load(path) as f:
            return Demos(type_id=f["type_id"], state=f["state"], action=f["action"])
    except (OSError, KeyError, ValueError) as exc:
        raise ValueError(f"{path}: not a Keane-Wolpin demonstrations file ({exc})") from None
