"""`gac-train`'s and `gac-counterfactual`'s check before Hydra starts: compose the requested
config (each combination of a command-line sweep) and validate it, so that a bad override, an
unknown group choice or a bad value is one `error:` line (exit 2) and Hydra creates nothing: no
run directory, no log.

Hydra's own messages for these span 5-40 lines (a list of a group's options, a hint about `+`, a
stack-trace note); `describe_composition_error` turns each into one line naming the key and, for
an unknown choice, the choices there are.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf.errors import OmegaConfBaseException

from gac.errors import UserError
from gac.run.run_dir import THETA_FILE
from gac.settings.schema import CounterfactualSchema
from gac.settings.validation import check_schema, validate_config

# More combinations than this in a command-line sweep: only the first this many are checked
# (each job is still validated when it starts).
MAX_CHECKED_COMBINATIONS = 64
# GAC's options that moved (issue 41: one home per setting): old path prefix -> new one.
MOVED_PREFIXES = {"rl.gac.": "algo.dmc."}
MOVED_KEYS = {"rl.gac.init_temperature": "algo.dmc.sac.init_temperature",
              "rl.gac.actor_update_every_steps": "algo.dmc.sac.actor_update_every_steps"}  # fmt: skip


def override_keys(overrides: list[str]) -> set[str]:
    """The top-level keys a user set on the command line (`demos=x`, `+a.b=c` -> demos, a)."""
    return {o.lstrip("+~").split("=", 1)[0].split(".", 1)[0] for o in overrides if "=" in o}


def moved_key_hint(key: str) -> str | None:
    """Where an option of an old path lives now, or None."""
    if key in MOVED_KEYS:
        return MOVED_KEYS[key]
    for old, new in MOVED_PREFIXES.items():
        if key.startswith(old):
            return new + key[len(old) :]
    return None


def describe_composition_error(exc: BaseException) -> str:
    """One line for a Hydra / OmegaConf composition error."""
    text = str(exc).strip()
    first = text.splitlines()[0] if text else type(exc).__name__
    missing = re.search(r"Could not find '([^']+)/([^']+)'", text)
    if missing:
        group, choice = missing.groups()
        options = re.findall(r"^\s+(\S+)\s*$", text.split("Available options", 1)[-1], re.M)
        listed = f"; the choices are {', '.join(options)}" if options else ""
        return f"{group}={choice}: no such {group} config{listed}"
    override = re.search(r"Could not override '([^']+)'", text)
    if override:
        key = override.group(1)
        moved = moved_key_hint(key)
        if moved:
            return f"{key} is now {moved} (GAC's options live under its algorithm): set {moved}=..."
        if "not in struct" in text or "To append to your config" in text:
            return (
                f"{key}: no such setting (the command's --help lists the groups; docs/runs.md "
                "the keys)"
            )
        return f"{key}: {text.splitlines()[-1].strip()}"
    if "full_key:" in text:
        key = re.search(r"full_key:\s*(\S+)", text).group(1)
        return f"{key}: {first}"
    return first


def combinations(overrides: list[str]) -> list[list[str]]:
    """The command line's overrides with each sweep (`a=1,2`, `range(...)`) expanded into one
    list per combination (the first `MAX_CHECKED_COMBINATIONS`)."""
    parsed = OverridesParser.create().parse_overrides(overrides)
    choices = []
    for override in parsed:
        if override.is_sweep_override():
            values = [
                f"{override.get_key_element()}={value}"
                for value in override.sweep_string_iterator()
            ]
        else:
            values = [override.input_line]
        choices.append(values)
    return [
        list(c) for c in itertools.islice(itertools.product(*choices), MAX_CHECKED_COMBINATIONS)
    ]


def check_request(conf_dir: str | Path, overrides: list[str]) -> None:
    """Compose and validate every combination of `overrides`; UserError (one line) for the first
    that fails."""
    try:
        jobs = combinations(overrides)
    except HydraException as exc:
        raise UserError(describe_composition_error(exc)) from None
    with initialize_config_dir(config_dir=str(conf_dir), version_base="1.3"):
        for job in jobs:
            try:
                cfg = compose("train", job)
            except (HydraException, OmegaConfBaseException) as exc:
                raise UserError(describe_composition_error(exc)) from None
            try:
                validate_config(cfg, override_keys(job))
            except OmegaConfBaseException as exc:
                raise UserError(describe_composition_error(exc)) from None


def check_counterfactual_request(conf_dir: str | Path, overrides: list[str]) -> None:
    """Compose `gac-counterfactual`'s config and check it: the schema's types, a Keane-Wolpin
    env, known scenarios; UserError (one line) otherwise."""
    from gac.envs.kw.counterfactual import SCENARIOS

    with initialize_config_dir(config_dir=str(conf_dir), version_base="1.3"):
        try:
            cfg = compose("counterfactual", overrides)
        except (HydraException, OmegaConfBaseException) as exc:
            raise UserError(describe_composition_error(exc)) from None
    check_schema(cfg, CounterfactualSchema)
    if cfg.env.get("family") != "kw":
        raise UserError(
            f"gac-counterfactual predicts Keane-Wolpin subsidies; env={cfg.env.get('name')} is a "
            f"{cfg.env.get('family')} env: choose env=kw, kw_edu or kw_mil"
        )
    theta = cfg.theta
    if not (theta is True or str(theta).lower() == "true"):
        if not (Path(str(theta)) / THETA_FILE).is_file():
            raise UserError(f"theta={theta}: no {THETA_FILE} there (use theta=true)")
    unknown = [s for s in cfg.scenarios if s not in SCENARIOS]
    if unknown:
        raise UserError(
            f"scenarios: unknown {', '.join(map(str, unknown))}; the scenarios are "
            f"{', '.join(SCENARIOS)}"
        )
