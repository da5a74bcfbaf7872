"""A tabular decision problem (MDP, linear reward, parameter names, optional true theta) and its
`.npz` file, so that users bring their own model: `gac-train env=tabular_file env.path=<file>`.

File keys (NumPy arrays; `np.savez`):
- `transitions`: dense `(S, A, S)` with `transitions[x, a, x'] = P(x'|x, a)`; or, for large
  sparse models, `transition_rows`, `transition_cols`, `transition_probs` (COO entries of the
  `(S*A, S)` matrix, rows `x * A + a`; A from `features`);
- `initial` `(S,)`: P_0; `features` `(S, A, d)`: r_theta(x, a) = features[x, a] . theta;
- `gamma` (scalar); `horizon` (optional scalar T >= 0; absent or negative: infinite horizon);
- `feature_names` (optional, d strings; default `theta_0`, ...); `theta_true` (optional `(d,)`:
  the truth of a simulation study, enabling identification metrics and sampled demonstrations).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from gac.run.checkpoint import atomic_write
from gac.tabular.mdp import TabularMDP
from gac.tabular.rewards import LinearReward

REQUIRED_KEYS = ("initial", "features", "gamma")
SPARSE_KEYS = ("transition_rows", "transition_cols", "transition_probs")


class TabularProblem(NamedTuple):
    """What the tabular workspace estimates: the domain, the reward model and its parameters."""

    mdp: TabularMDP
    reward: LinearReward
    feature_names: tuple[str, ...]  # (d,) one name per theta coordinate
    theta_true: np.ndarray | None  # (d,) in a simulation study, else None


def make_problem(
    mdp: TabularMDP,
    reward: LinearReward,
    feature_names: list[str] | tuple[str, ...] | None = None,
    theta_true: np.ndarray | list[float] | None = None,
) -> TabularProblem:
    """Check that the parts fit together (state and action counts, d names, theta_true (d,))."""
    S, A, d = reward.features.shape
    if (S, A) != (mdp.num_states, mdp.num_actions):
        raise ValueError(
            f"features have shape (S, A, d)={reward.features.shape} but the MDP has "
            f"S={mdp.num_states}, A={mdp.num_actions}"
        )
    if not np.all(np.isfinite(reward.features)):
        raise ValueError("features contain NaN or infinite entries")
    names = tuple(f"theta_{k}" for k in range(d)) if feature_names is None else feature_names
    names = tuple(str(n) for n in names)
    if len(names) != d or len(set(names)) != d:
        raise ValueError(f"feature_names must be {d} distinct names, got {list(names)}")
    if theta_true is not None:
        theta_true = np.asarray(theta_true, dtype=np.float64)
        if theta_true.shape != (d,) or not np.all(np.isfinite(theta_true)):
            raise ValueError(f"theta_true must be {d} finite numbers, got shape {theta_true.shape}")
    return TabularProblem(mdp, reward, names, theta_true)


def _transitions(data, num_states: int, num_actions: int):
    """The file's transitions: the dense array, or a CSR matrix from the COO keys."""
    if "transitions" in data:
        return data["transitions"]
    if all(k in data for k in SPARSE_KEYS):
        rows, cols, probs = (np.asarray(data[k]) for k in SPARSE_KEYS)
        if not (rows.shape == cols.shape == probs.shape and rows.ndim == 1):
            raise ValueError(f"{', '.join(SPARSE_KEYS)} must be 1-D arrays of one length")
        if rows.size and (rows.min() < 0 or rows.max() >= num_states * num_actions):
            raise ValueError(f"transition_rows must lie in [0, S*A={num_states * num_actions})")
        if cols.size and (cols.min() < 0 or cols.max() >= num_states):
            raise ValueError(f"transition_cols must lie in [0, S={num_states})")
        shape = (num_states * num_actions, num_states)
        return sp.csr_matrix((probs.astype(np.float64), (rows, cols)), shape=shape)
    raise ValueError(f"no transitions: give `transitions` (S, A, S) or {', '.join(SPARSE_KEYS)}")


def load_tabular_problem(path: str | os.PathLike) -> TabularProblem:
    """Read a problem file (keys in the module docstring); ValueError naming the file and the
    problem when it is missing, unreadable, lacks a key or its arrays do not fit together."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"tabular problem file {path} not found")
    try:
        data = dict(np.load(path, allow_pickle=False))
    except (OSError, ValueError, EOFError) as exc:
        raise ValueError(f"cannot read tabular problem file {path}: {exc}") from exc
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:
        raise ValueError(f"{path} lacks {missing} (a problem file needs {list(REQUIRED_KEYS)})")
    try:
        features = np.asarray(data["features"], dtype=np.float64)
        if features.ndim != 3:
            raise ValueError(f"features must have shape (S, A, d), got {features.shape}")
        initial = np.asarray(data["initial"], dtype=np.float64)
        transitions = _transitions(data, initial.shape[0], features.shape[1])
        horizon = int(data["horizon"]) if "horizon" in data else -1
        mdp = TabularMDP(
            transitions, initial, float(data["gamma"]), None if horizon < 0 else horizon
        )
        names = data["feature_names"].tolist() if "feature_names" in data else None
        return make_problem(mdp, LinearReward(features), names, data.get("theta_true"))
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{path}: {exc}") from exc


def save_tabular_problem(path: str | os.PathLike, problem: TabularProblem) -> Path:
    """Write `problem` to `path` (.npz; sparse COO transitions), atomically (a temporary file
    renamed), so an existing file is replaced whole or not at all."""
    path = Path(path)
    mdp = problem.mdp
    coo = mdp.P.tocoo()
    arrays = {
        "transition_rows": coo.row.astype(np.int64),
        "transition_cols": coo.col.astype(np.int64),
        "transition_probs": coo.data,
        "initial": mdp.initial,
        "features": problem.reward.features,
        "gamma": np.float64(mdp.gamma),
        "horizon": np.int64(-1 if mdp.horizon is None else mdp.horizon),
        "feature_names": np.array(problem.feature_names),
    }
    if problem.theta_true is not None:
        arrays["theta_true"] = problem.theta_true
    atomic_write(path, lambda f: np.savez(f, **arrays))
    return path
