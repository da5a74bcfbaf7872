"""OmegaConf resolvers the configs use; registered when `gac` is imported.

- `${run_id:}`: six random hex digits, cached per config, so run directories of runs started
  in the same second differ (`hydra.run.dir`, `hydra.sweep.dir` in conf/train.yaml).
- `${steps_of:<total>,<spec>}`: a step count from a spec: null stays null, a value in (0, 1] is
  that fraction of `total`, a larger value is a step count (for budget-relative schedules such
  as `algo.dmc.reward_update_until: 0.6`).
"""

from __future__ import annotations

import secrets

from omegaconf import OmegaConf


def steps_of(total: int | float, spec: int | float | None) -> int | None:
    """`spec` as a number of steps of a `total` budget (see module doc)."""
    if spec is None:
        return None
    spec = float(spec)
    if spec <= 0:
        raise ValueError(
            f"a step spec must be positive (a fraction in (0, 1] or steps); got {spec}"
        )
    return int(round(spec * float(total))) if spec <= 1 else int(spec)


def register() -> None:
    """Register the resolvers once (idempotent)."""
    if not OmegaConf.has_resolver("run_id"):
        OmegaConf.register_new_resolver("run_id", lambda: secrets.token_hex(3), use_cache=True)
    if not OmegaConf.has_resolver("steps_of"):
        OmegaConf.register_new_resolver("steps_of", steps_of)
