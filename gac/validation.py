"""The settings a user types, checked before a run builds or writes anything.

`validate_config(cfg, explicit)` checks one typed schema: integers are integers (`seed=1.5` and
`rl.batch_size=abc` are refused, not truncated or met 100 steps in), counts and sizes are
positive, rates lie in their ranges, the device exists on this machine, named files exist.
Every mistake is a `UserError` naming the key, so `gac-*` print it as one line and exit 2;
an error raised anywhere else is a bug and keeps its traceback.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf

from gac.conf_dir import CONF_DIR
from gac.data.demos import DEMO_SELECTIONS
from gac.errors import UserError
from gac.experts import resolve_recorded_file
from gac.resolvers import steps_of

_ABSENT = object()

# key: least value (integers; a key absent from the composed config is not checked).
INTEGERS: dict[str, int] = {
    "num_steps": 1,
    "num_demos": 1,
    "num_threads": 1,
    "env.log_every_steps": 1,
    "env.checkpoint_every_steps": 1,
    "env.eval_every_steps": 1,
    "env.num_demos": 1,
    "rl.batch_size": 1,
    "env.horizon": 1,
    "rl.seed_steps": 0,
    "rl.replay_capacity": 1,
    "rl.hidden_dim": 1,
    "rl.hidden_depth": 0,
    "rl.eval_every_steps": 1,
    "rl.num_eval_episodes": 1,
    "rl.num_final_eval_episodes": 0,
    "rl.log_every_steps": 1,
    "rl.checkpoint_every_steps": 1,
    "rl.target_update_every_steps": 1,
    "rl.actor_update_every_steps": 1,
    "rl.q_gradient_check_rollouts": 0,
    "rl.reward_snapshot_every_steps": 1,
    "score.batch_size": 1,
    "algo.dmc.reward_update_every_steps": 1,
    "algo.dmc.sac.actor_update_every_steps": 1,
    "score.target_update_every": 1,
    "score.hidden_dim": 1,
    "algo.dmc.initial_batch_size": 1,
    "algo.dmc.warmup_updates": 0,
    "score.guard.patience": 1,
    "score.guard.window": 1,
    "score.guard.min_history": 1,
}
# key: (low, high, low inclusive): real numbers in a range.
REALS: dict[str, tuple[float, float, bool]] = {
    "rl.lr": (0.0, math.inf, False),
    "rl.tau": (0.0, 1.0, False),
    "rl.discount": (0.0, 1.0, False),
    "rl.init_temperature": (0.0, math.inf, False),
    "score.alpha_g": (0.0, 1.0, False),
    "algo.dmc.reward_lr": (0.0, math.inf, True),
    "score.lr_q_gradient": (0.0, math.inf, False),
    "score.guard.factor": (1.0, math.inf, False),
    "algo.dmc.past_learner_weight": (0.0, math.inf, True),
}
BOOLEANS = ("rl.save_replay",)
DEVICE_TYPES = ("cpu", "cuda", "mps")


def _get(cfg: DictConfig, key: str) -> Any:
    return OmegaConf.select(cfg, key, default=_ABSENT, throw_on_missing=False)


def integer(value: Any, name: str, least: int = 1) -> int:
    """`value` as an int >= `least`, else UserError naming `name`. An integral float (1e5) is
    accepted, a fractional one (1.5), a bool or a string is not."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        number = None
    elif isinstance(value, float):
        number = int(value) if math.isfinite(value) and value == int(value) else None
    else:
        number = value
    if number is None or number < least:
        kind = "a positive integer" if least == 1 else f"an integer >= {least}"
        raise UserError(f"{name} must be {kind}; got {value!r}")
    return number


def real(value: Any, name: str, low: float, high: float, low_inclusive: bool) -> float:
    """`value` as a finite float in (low, high] (or [low, high]), else UserError naming it."""
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if ok:
        ok = (value >= low if low_inclusive else value > low) and value <= high
    if not ok:
        bracket = "[" if low_inclusive else "("
        raise UserError(f"{name} must be a number in {bracket}{low}, {high}]; got {value!r}")
    return float(value)


def check_device(value: Any) -> torch.device:
    """The torch device `value` names, if it exists on this machine, else UserError."""
    try:
        device = torch.device(str(value))
    except (RuntimeError, ValueError):
        device = None
    if device is None or device.type not in DEVICE_TYPES:
        raise UserError(f"device must be one of cpu, cuda, cuda:<n>, mps; got {value!r}")
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise UserError(f"device={value}: CUDA is not available on this machine; use cpu")
        if device.index is not None and device.index >= torch.cuda.device_count():
            raise UserError(
                f"device={value}: this machine has {torch.cuda.device_count()} CUDA device(s)"
            )
    if device.type == "mps" and not torch.backends.mps.is_available():
        raise UserError(f"device={value}: MPS is not available on this machine; use cpu")
    return device


def _check_files(cfg: DictConfig, demonstrations: bool) -> None:
    demos = _get(cfg, "demos")
    if (
        demonstrations
        and demos not in (None, _ABSENT)
        and not resolve_recorded_file(demos).is_file()
    ):
        raise UserError(f"demos={demos}: demonstrations file not found: {demos}")
    family = _get(cfg, "env.family")
    if family == "tabular":
        path = _get(cfg, "env.demos")
        if path not in (None, _ABSENT) and not Path(str(path)).is_file():
            raise UserError(f"env.demos={path}: file not found")
    if family == "kw" and _get(cfg, "env.table") not in (None, _ABSENT):
        from gac.envs.kw.params import resolve_table

        try:
            resolve_table(str(cfg.env.table))
        except FileNotFoundError as exc:
            raise UserError(f"env.table: {exc}") from None


# `???` values the Workspace fills at run time (the env's shapes, the loaded demonstrations).
RUNTIME_FILLED = ("obs_shape", "action_dim", "demonstrations")


def missing_values(node: Any, prefix: str = "") -> list[str]:
    """Dotted keys of `???` values in a config (unresolved; `RUNTIME_FILLED` leaves aside)."""
    found = []
    if isinstance(node, DictConfig):
        for key in node.keys():
            path = f"{prefix}.{key}" if prefix else str(key)
            child = node._get_node(key)
            if child is not None and child._is_missing():
                if key not in RUNTIME_FILLED:
                    found.append(path)
            elif isinstance(child, DictConfig):
                found += missing_values(child, path)
    return found


def _check_missing(cfg: DictConfig) -> None:
    """A required value left `???` (env.path of env=tabular_file, algo.source of a transfer) is
    one line naming it; the algorithm's sections for other env families are not read."""
    family = _get(cfg, "env.family")
    other_sections = tuple(f"algo.{f}." for f in ("tabular", "kw", "dmc") if f != family)
    for key in missing_values(cfg):
        if not key.startswith(other_sections):
            raise UserError(f"the config value {key} is missing (`???`): give it, e.g. {key}=...")


def algorithms_for(family: str) -> list[str]:
    """The algo configs (conf/algo/*.yaml) with a section for env family `family`."""
    names = []
    for path in sorted((Path(CONF_DIR) / "algo").glob("*.yaml")):
        if family in (OmegaConf.load(path) or {}):
            names.append(path.stem)
    return names


def _check_rules(cfg: DictConfig) -> None:
    """Combinations of settings that cannot run."""
    family, algo = _get(cfg, "env.family"), _get(cfg, "algo.name")
    if family not in (_ABSENT, None) and _get(cfg, f"algo.{family}") is _ABSENT:
        raise UserError(
            f"algo={algo} does not run on env={_get(cfg, 'env.name')} (a {family} env); the "
            f"algorithms for {family} envs are {', '.join(algorithms_for(str(family)))}"
        )
    selection = _get(cfg, "demo_selection")
    if selection not in (_ABSENT, None) and selection not in DEMO_SELECTIONS:
        raise UserError(
            f"demo_selection must be one of {', '.join(DEMO_SELECTIONS)}; got {selection!r}"
        )
    score = _get(cfg, "score.name")
    if algo == "gac" and family == "dmc" and score not in ("learned", _ABSENT):
        raise UserError(
            f"algo=gac on a DMC env needs score=learned (score-learning, Algorithm 2); got "
            f"score={score!r}: exact Q-gradients need a known tabular model"
        )
    if algo == "gac" and family == "dmc" and score == "learned" and not _get(cfg, "score.preset"):
        raise UserError(
            "score=learned is the generic score-learning config the presets build on; on DMC "
            "the env picks score=learned_<rl> (learned_cpu, learned_paper) with the preset's "
            "Q-gradient settings: drop score=learned, or name one of those"
        )
    score_batch, sac_batch = _get(cfg, "score.batch_size"), _get(cfg, "rl.batch_size")
    if algo == "gac" and family == "dmc" and _ABSENT not in (score_batch, sac_batch):
        if int(score_batch) > int(sac_batch):
            raise UserError(
                f"score.batch_size ({score_batch}) must be <= rl.batch_size ({sac_batch}): g_L's "
                "Eq. 4 rows are the first rows of SAC's replay batch"
            )
    until = _get(cfg, "algo.dmc.reward_update_until")
    if family == "dmc" and until not in (_ABSENT, None):
        step = steps_of(
            int(cfg.num_steps), real(until, "algo.dmc.reward_update_until", 0, math.inf, False)
        )
        if step > int(cfg.num_steps):
            raise UserError(
                f"the reward would never freeze: algo.dmc.reward_update_until={until} is step "
                f"{step}, past num_steps={cfg.num_steps} (a fraction <= 1 of the budget, or null "
                "for never)"
            )
    if (
        algo == "gac"
        and family == "kw"
        and score == "learned"
        and _get(cfg, "score.preset") != "kw"
    ):
        raise UserError(
            "score=learned is the generic score-learning config; on Keane-Wolpin name "
            "score=learned_kw (Table 1's g_psi width and target rate), and set score.<key>=... "
            "to change one of its values"
        )


def takes_demonstrations(cfg: DictConfig) -> bool:
    """Whether the chosen algorithm on the chosen env family reads `demos=`."""
    family = cfg.env.get("family")
    section = cfg.algo.get(family) if family else None
    return isinstance(section, DictConfig) and "demonstrations" in section.keys()


def validate_config(cfg: DictConfig, explicit: set[str] | None = None) -> None:
    """Refuse values and options the run cannot use, before anything is built or written
    (`UserError` naming the key). `cfg.num_steps` is normalised to an int (1e5 -> 100000).

    `explicit`: the keys set on the command line; `demos=` / `num_demos=` typed for an
    algorithm that takes no demonstrations is an error (an experiment preset's, as in the
    Table 2 sweep's SAC column, is not: it is simply unused). None: check every key."""
    seed = _get(cfg, "seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise UserError(f"seed must be an integer >= 0; got {seed!r}")
    for key, least in INTEGERS.items():
        value = _get(cfg, key)
        if value not in (None, _ABSENT):
            integer(value, key, least)
    cfg.num_steps = integer(cfg.num_steps, "num_steps")
    for key, bounds in REALS.items():
        value = _get(cfg, key)
        if value not in (None, _ABSENT):
            real(value, key, *bounds)
    for key in BOOLEANS:
        value = _get(cfg, key)
        if value is not _ABSENT and not isinstance(value, bool):
            raise UserError(f"{key} must be true or false; got {value!r}")
    progress = _get(cfg, "progress")
    if progress not in (_ABSENT, None, "auto") and not isinstance(progress, bool):
        raise UserError(f"progress must be true, false or auto; got {progress!r}")
    check_device(_get(cfg, "device") if _get(cfg, "device") is not _ABSENT else "cpu")
    _check_rules(cfg)
    _check_missing(cfg)
    demonstrations = takes_demonstrations(cfg)
    for key in ("demos", "num_demos"):
        if demonstrations or cfg.get(key) is None:
            continue
        if explicit is None or key in explicit:
            raise UserError(
                f"{key}= is not used by algo={cfg.algo.name} on env={cfg.env.name} (only "
                "the imitation algorithms bc, dac, airl, gcl, gac on DMC envs take "
                "demonstrations); remove it"
            )
    _check_files(cfg, demonstrations)
