"""GAC's options beyond the paper's Algorithm 3 (issue 28's directions) and their short labels,
read from a run's resolved config: gac-report names a column by them, and a transfer's
`source.json` records its source's, so a re-optimised reward is labelled by how it was learned.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

# (key under algo.dmc, the paper's value, label of another value)
GAC_VARIANTS: tuple[tuple[str, Any, str], ...] = (
    ("reward_states", "initial", "Eq. 7 at {}"),
    ("reward_optimizer", "adam", "{} reward steps"),
    ("learner_starts", "episodes", "g_L at the {}' x0"),
    ("sac_reset_every_steps", None, "SAC reset every {}"),
    ("sac_reset_clears_replay", False, "an empty replay at each reset"),
    ("reward_state_only", False, "a state-only reward"),
    ("past_learner_weight", 0.0, "past-learner negatives x {}"),
    ("reward_gradient_penalty", 0.0, "gradient penalty x {}"),
)


def step_label(value: Any) -> str:
    """12000 -> '12k'; other values as they are."""
    if isinstance(value, int) and not isinstance(value, bool) and value and value % 1000 == 0:
        return f"{value // 1000}k"
    return str(value)


def gac_variant(cfg: Mapping[str, Any]) -> str:
    """The run's non-default GAC options, comma-joined ('' for the paper's algorithm or for any
    other algorithm). `cfg`: a resolved run config (DictConfig or plain mapping)."""
    algo = cfg.get("algo") or {}
    if algo.get("name") != "gac":
        return ""
    section = algo.get("dmc") or {}
    labels = []
    for key, paper, label in GAC_VARIANTS:
        value = section.get(key, paper)
        if value != paper:
            labels.append(label.format(step_label(value)))
    return ", ".join(labels)
