"""How `gac-transfer` builds its run: the `gac-train` overrides of a transfer or DIRECT run from
a source run directory (or a shipped expert, `expert:<env>`) and the target env.

`gac.commands.cli.transfer` parses its own `key=value` arguments (`TRANSFER_ARGS`), hands the rest to
`gac-train` unchanged (`split_argv`), and runs `gac-train` with `transfer_overrides`. The agents
themselves are `gac.algos.transfer`'s.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from gac.envs.configs import load_env_config
from gac.errors import UserError
from gac.experts import expert_info, expert_source_env
from gac.run.run_dir import reward_snapshot_path, reward_snapshot_steps, run_config_dict

# gac-transfer's modes and the algo config each runs: the reward re-optimised from scratch, the
# same from the source's own SAC, or DIRECT (the source's policy, no training).
TRANSFER_MODES = {"reward": "transfer", "finetune": "transfer_finetune", "direct": "direct"}
# gac-transfer's own arguments and their defaults; any other argument is gac-train's.
TRANSFER_ARGS: dict[str, Any] = {
    "run": None,
    "env": None,
    "num_steps": None,
    "seed": None,
    "mode": "reward",
    "reward": None,
}


def split_argv(argv: list[str]) -> tuple[list[str], list[str]]:
    """(gac-transfer's own `key=value` arguments, the rest: gac-train overrides), in order."""
    own = [a for a in argv if a.split("=", 1)[0] in TRANSFER_ARGS]
    return own, [a for a in argv if a not in own]


def portable_path(path: str | Path) -> Path:
    """`path` as a run records it: relative to the working directory when it lies inside it (a
    clone of the repo and its outputs/ move together), else absolute."""
    resolved = Path(path).resolve()
    try:
        return resolved.relative_to(Path.cwd().resolve())
    except ValueError:
        return resolved


def source_reward_file(source: Path, reward: Any) -> Path:
    """The reward file `reward=` names: a step of the source's snapshots
    (`rewards/reward_<step>.pt`, `rl.reward_snapshot_every_steps`) or a file's path."""
    text = str(reward).strip()
    if text.isdigit():
        path = reward_snapshot_path(source, int(text))
        if not path.is_file():
            steps = reward_snapshot_steps(source)
            have = ", ".join(map(str, steps)) if steps else "none (rl.reward_snapshot_every_steps)"
            raise UserError(
                f"reward={text}: {source} saved no reward at step {text}; it has {have}"
            )
        return path
    path = Path(text)
    if not path.is_file():
        raise UserError(f"reward={text}: no such reward file")
    return portable_path(path)


def transfer_overrides(
    args: Mapping[str, Any], extra: list[str], conf_dir: str | Path
) -> list[str]:
    """The `gac-train` overrides of a transfer run (see `gac.commands.cli.transfer`): `args` holds
    `TRANSFER_ARGS` (`env` filled in here when not given: the source's own), `extra` the user's
    gac-train overrides (kept, last), `conf_dir` the configs (conf/env/<target>.yaml)."""
    if args["mode"] not in TRANSFER_MODES:
        raise UserError(f"mode must be one of {', '.join(TRANSFER_MODES)}; got {args['mode']!r}")
    if (expert_env := expert_source_env(args["run"])) is not None:  # DIRECT from a shipped expert
        if args["mode"] != "direct":
            raise UserError(
                f"run={args['run']} is a shipped expert: a policy (mode=direct), no learned reward"
                " to transfer"
            )
        info = expert_info(expert_env)
        source: Path | str = args["run"]
        src = {"rl": {"name": info["rl"]}, "seed": 0, "algo": {"name": "expert"}}
    else:
        source = portable_path(args["run"])
        src = run_config_dict(source, role="transfer source")
        if src["env"].get("family") != "dmc":
            raise UserError(f"transfer source {source} is not a DMC run")
    reward_file = None
    if args.get("reward") not in (None, ""):
        if args["mode"] == "direct" or expert_env is not None:
            raise UserError(
                "reward=... names a learned reward to re-optimise; mode=direct has none"
            )
        reward_file = source_reward_file(Path(source), args["reward"])
    if args["env"] in (None, ""):  # re-optimisation in the source's own env: the reward's test
        if expert_env is not None:
            raise UserError(f"run={args['run']} is a shipped expert: name its target env=...")
        args["env"] = str(src["env"]["name"])
    env = args["env"]
    if load_env_config(conf_dir, env).get("family") != "dmc":
        raise UserError(f"transfer target {env!r} is not a DMC env")
    overrides = [
        f"env={env}",
        f"algo={TRANSFER_MODES[args['mode']]}",
        f"algo.source={source}",
        f"rl={src['rl']['name']}",
    ]
    if reward_file is not None:
        overrides.append(f"algo.reward_file={reward_file}")
    overrides.append(f"seed={args['seed'] if args['seed'] is not None else src['seed']}")
    protocol = any(o.startswith(("experiment=", "+experiment=")) for o in extra)
    if args["mode"] == "direct":  # one episode of acting, then the final evaluation
        overrides.append("num_steps=1000")
    elif args["num_steps"] or not protocol:  # else the experiment's budget
        overrides.append(f"num_steps={args['num_steps'] or src['num_steps']}")
    if not any(o.startswith("hydra.run.dir=") for o in extra):
        overrides.append(
            f"hydra.run.dir=outputs/transfer/{env}/{src['algo']['name']}"
            "/${now:%Y-%m-%d_%H-%M-%S}_${run_id:}"
        )
    return overrides + extra
