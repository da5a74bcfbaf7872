"""A Rust (1987)-style bus-engine replacement model, the textbook dynamic discrete choice problem,
as a tabular model file and a choice file (`docs/tabular.md`'s formats), for the README's first
`env=tabular_file` command:

    gac-train env=tabular_file env.path=gac/examples/bus_engine/model.npz \
        env.demos=gac/examples/bus_engine/choices.csv algo=mle

States: mileage bins 0..S-1. Actions: 0 keep (the engine wears: +0, +1 or +2 bins with
probabilities 0.3, 0.5, 0.2, capped at the last bin) and 1 replace (back to bin 0, then the
same wear). Reward: keep costs `maintenance` per bin of mileage (x / (S - 1) scaled to [0, 1]),
replace costs `replacement`: r(x, keep) = -maintenance * x / (S - 1), r(x, replace) =
-replacement. gamma 0.95, infinite horizon. The choices are 200 buses x 40 months simulated from
the soft-optimal policy of `THETA_TRUE` (recorded in the model file as `theta_true`, so a run
also reports how well it recovers it). `python -m gac.examples.bus_engine` rewrites both files
(deterministic: the same bytes every time).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MODEL_FILE, CHOICES_FILE = HERE / "model.npz", HERE / "choices.csv"
NUM_BINS, GAMMA = 12, 0.95
WEAR = (0.3, 0.5, 0.2)  # P(+0, +1, +2 bins) in a month
NAMES = ("maintenance", "replacement")
THETA_TRUE = np.array([4.0, 2.5])
NUM_BUSES, NUM_MONTHS, SEED = 200, 40, 0


def transitions(num_bins: int = NUM_BINS) -> np.ndarray:
    """P(x' | x, a) `(S, 2, S)`."""
    P = np.zeros((num_bins, 2, num_bins))
    for x in range(num_bins):
        for a, start in ((0, x), (1, 0)):
            for step, p in enumerate(WEAR):
                P[x, a, min(start + step, num_bins - 1)] += p
    return P


def features(num_bins: int = NUM_BINS) -> np.ndarray:
    """`(S, 2, 2)`: keep -> (-x / (S - 1), 0), replace -> (0, -1)."""
    F = np.zeros((num_bins, 2, 2))
    F[:, 0, 0] = -np.arange(num_bins) / (num_bins - 1)
    F[:, 1, 1] = -1.0
    return F


def build() -> tuple:
    """The problem and the simulated choices."""
    import gac.tabular as gt
    from gac.tabular.soft_vi import soft_policy, soft_q

    initial = np.zeros(NUM_BINS)
    initial[0] = 1.0  # every bus starts new
    mdp = gt.TabularMDP(transitions(), initial, gamma=GAMMA)
    reward = gt.LinearReward(features())
    problem = gt.make_problem(mdp, reward, NAMES, THETA_TRUE)
    policy = soft_policy(soft_q(mdp, reward, THETA_TRUE))
    demos = gt.sample_demonstrations(
        mdp, policy, NUM_BUSES, np.random.default_rng(SEED), length=NUM_MONTHS
    )
    return problem, demos


def write(model: Path = MODEL_FILE, choices: Path = CHOICES_FILE) -> tuple[Path, Path]:
    """Write the model file and the choice file."""
    import gac.tabular as gt

    problem, demos = build()
    gt.save_tabular_problem(model, problem)
    demos.save(choices)
    return model, choices
