"""The settings a user types, checked before a run builds or writes anything.

`validate_config(cfg, explicit)` checks the config against the typed schemas of `gac.settings.schema`
(dataclasses held by Hydra's ConfigStore): `check_schema` walks their fields, so integers are
integers (`seed=1.5` and `rl.batch_size=abc` are refused, not truncated or met 100 steps in),
counts and sizes are positive, rates lie in their ranges and choices are among theirs; then the
device exists on this machine, combinations of settings can run and named files exist.
Every mistake is a `UserError` naming the key, so `gac-*` print it as one line and exit 2;
an error raised anywhere else is a bug and keeps its traceback.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, ListConfig, OmegaConf

from gac.errors import UserError
from gac.experts import resolve_recorded_file
from gac.settings.conf_dir import CONF_DIR
from gac.settings.resolvers import steps_of
from gac.settings.schema import TrainSchema

_ABSENT = object()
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


def _one_of(choices: tuple[Any, ...]) -> str:
    """`true, false or auto`; `one of first, random`."""
    words = [str(c).lower() if isinstance(c, bool) else str(c) for c in choices]
    if any(isinstance(c, bool) for c in choices):
        return ", ".join(words[:-1]) + " or " + words[-1]
    return "one of " + ", ".join(words)


def check_value(value: Any, name: str, kind: Any, bounds: typing.Mapping[str, Any]) -> Any:
    """`value` checked against a schema field's type `kind` and its metadata `bounds` (`ge`,
    `gt`, `le`, `choices`), else UserError naming `name`; an int field's value as an int."""
    union = (
        typing.get_args(kind) if typing.get_origin(kind) in (typing.Union, types.UnionType) else ()
    )
    if value is None and type(None) in union:
        return value  # `X | None`: null is one of its values
    kinds = [k for k in union if k is not type(None)] if union else [kind]
    if "choices" in bounds:
        if not any(type(value) is type(c) and value == c for c in bounds["choices"]):
            raise UserError(f"{name} must be {_one_of(bounds['choices'])}; got {value!r}")
        return value
    if len(kinds) != 1 or kinds[0] is Any:
        return value
    kind = kinds[0]
    if kind is int:
        return integer(value, name, bounds.get("ge", 1))
    if kind is float:
        low, low_inclusive = (bounds["ge"], True) if "ge" in bounds else (bounds.get("gt"), False)
        if low is None:
            low, low_inclusive = -math.inf, True
        return real(value, name, low, bounds.get("le", math.inf), low_inclusive)
    if kind is bool and not isinstance(value, bool):
        raise UserError(f"{name} must be true or false; got {value!r}")
    if kind is str and not isinstance(value, str):
        raise UserError(f"{name} must be a string; got {value!r}")
    if typing.get_origin(kind) is list:
        if not isinstance(value, ListConfig | list):
            raise UserError(f"{name} must be a list; got {value!r}")
        (item,) = typing.get_args(kind) or (Any,)
        for i, element in enumerate(value):
            check_value(element, f"{name}[{i}]", item, {})
    return value


def check_schema(cfg: DictConfig, schema: type = TrainSchema, prefix: str = "") -> None:
    """Check each key a field of `schema` (a `gac.settings.schema` dataclass, its sections recursively)
    names in `cfg`: its type and the range beside it. A key the config lacks or leaves `???`
    is not checked here (`_check_missing` names a required one); an integral float given to an
    int field (`1e5`) becomes the int."""
    hints = typing.get_type_hints(schema)
    for spec in dataclasses.fields(schema):
        key = f"{prefix}{spec.name}"
        value = _get(cfg, key)
        if value is _ABSENT:
            continue
        kind = hints[spec.name]
        if dataclasses.is_dataclass(kind):
            if isinstance(value, DictConfig):
                check_schema(cfg, kind, f"{key}.")
            continue
        checked = check_value(value, key, kind, spec.metadata)
        if isinstance(value, float) and isinstance(checked, int):
            OmegaConf.update(cfg, key, checked)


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
        step = steps_of(int(cfg.num_steps), float(until))  # a number > 0: check_schema's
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
    check_device(_get(cfg, "device") if _get(cfg, "device") is not _ABSENT else "cpu")
    check_schema(cfg)
    cfg.num_steps = integer(cfg.num_steps, "num_steps")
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
