"""Shipped experts: a trained SAC actor and 10 demonstration episodes per DMC task.

`gac/experts/<env>/` holds, for cartpole_swingup, ball_in_cup_catch and walker_walk:

| file | what |
| --- | --- |
| `actor.pt` | the expert's SAC actor (`{"format": "gac.expert_actor", "kwargs", "state_dict"}`) |
| `demos_10.pt` | 10 deterministic episodes of it, a `gac.data.demos` file (schema version 1) |
| `expert.json` | where it came from (run, algo, steps, seed, its final evaluation) and the demos' returns |

Imitation runs given no `demos=` use the env's shipped demonstrations (and say so); DIRECT
(`algo=direct`) takes `algo.source=expert:<env>` for the shipped expert's policy. The files
are written from a trained run by `gac-demos run=<expert run> ship=true`.

A transfer or DIRECT run's source is a run directory or `expert:<env>`; `describe_source` says
what either is (the run's `source.json`). This module sits below the algorithms: it builds the
actor from `gac.nn.nets`, never from `gac.algos`.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import torch

from gac.errors import UserError
from gac.nn.nets import Actor, mean_action
from gac.run.checkpoint import (
    CheckpointError,
    atomic_write_text,
    load_checkpoint,
    read_json_object,
    save_checkpoint,
    tensors_digest,
)
from gac.run.logging import read_metrics
from gac.run.run_dir import (
    METRICS_FINAL,
    METRICS_JSONL,
    RESOLVED_CONFIG,
    REWARD_FILE,
    reward_snapshot_path,
    run_config_dict,
)
from gac.run.variants import gac_variant

EXPERTS_DIR = Path(__file__).resolve().parent
ACTOR_FILE, DEMOS_FILE, INFO_FILE = "actor.pt", "demos_10.pt", "expert.json"
ACTOR_FORMAT = "gac.expert_actor"
EXPERT_SOURCE_PREFIX = "expert:"  # a run source naming a shipped expert: expert:<env>


def shipped_envs() -> list[str]:
    """Env names that have shipped expert files."""
    return sorted(p.name for p in EXPERTS_DIR.iterdir() if (p / INFO_FILE).is_file())


def shipped_demonstrations(env_name: str) -> Path | None:
    """The env's shipped demonstrations file, or None."""
    path = EXPERTS_DIR / env_name / DEMOS_FILE
    return path if path.is_file() else None


def shipped_demos_name(env_name: str) -> str:
    """How a run records the env's shipped demonstrations: `expert:<env>`, a name that holds on
    any machine (never this one's absolute path)."""
    return f"{EXPERT_SOURCE_PREFIX}{env_name}"


# The tail of an absolute path to a shipped file, as runs made before `expert:` names recorded it.
_SHIPPED_TAIL = re.compile(r"(?:^|/)gac/experts/([^/]+)/([^/]+)$")


def resolve_recorded_file(value: str | Path) -> Path:
    """The file a run's config names: `expert:<env>` is that env's shipped demonstrations; an
    absolute path into another machine's `gac/experts/` is this install's copy of that file;
    anything else is the path itself (relative paths from the working directory)."""
    text = str(value)
    env = expert_source_env(text)
    if env is not None:
        return EXPERTS_DIR / env / DEMOS_FILE
    path = Path(text)
    if not path.exists() and (shipped := _SHIPPED_TAIL.search(text)) is not None:
        return EXPERTS_DIR / shipped.group(1) / shipped.group(2)
    return path


def run_demonstrations(cfg: Any, path: str | Path | None = None, **checks: Any):
    """The demonstrations a run's config names (`demos`, or `path` when given), as the run chose
    them: `num_demos` episodes by `demo_selection` and `seed` (`Demonstrations.choose`);
    `checks` (env_name, obs_shape, action_dim) go to `load_demonstrations`. The one reader for
    the workspace, a transfer's source and the report."""
    from gac.data.demos import load_demonstrations

    num = cfg.get("num_demos")
    return load_demonstrations(
        resolve_recorded_file(cfg.get("demos") if path is None else path),
        num_episodes=None if num is None else int(num),
        selection=str(cfg.get("demo_selection") or "first"),
        seed=int(cfg.get("seed") or 0),
        **checks,
    )


def expert_info(env_name: str) -> dict[str, Any]:
    """The env's `expert.json` (UserError listing the shipped envs if there is none)."""
    path = EXPERTS_DIR / env_name / INFO_FILE
    if not path.is_file():
        raise UserError(f"no shipped expert for {env_name!r}; shipped: {', '.join(shipped_envs())}")
    return json.loads(path.read_text())


class ExpertPolicy:
    """A shipped SAC actor acting deterministically: a = tanh(mu(x))."""

    def __init__(self, actor: torch.nn.Module) -> None:
        self.actor = actor.eval()

    def act(self, obs: np.ndarray, eval_mode: bool = True) -> np.ndarray:
        return mean_action(self.actor, obs)


def expert_source_env(source: str | Path) -> str | None:
    """The env named by a source `expert:<env>`, or None for any other source (a run dir)."""
    text = str(source)
    return text[len(EXPERT_SOURCE_PREFIX) :] if text.startswith(EXPERT_SOURCE_PREFIX) else None


def snapshot_step(source: str | Path, reward_file: str | Path | None) -> int | None:
    """The env step of `reward_file` when it is one of `source`'s reward snapshots
    (`<source>/rewards/reward_<step>.pt`), else None."""
    if reward_file is None:
        return None
    step = Path(reward_file).stem.removeprefix("reward_")
    if not step.isdigit():
        return None
    same = reward_snapshot_path(source, int(step)).resolve() == Path(reward_file).resolve()
    return int(step) if same else None


def eval_return_at(run_dir: str | Path, step: int) -> float | None:
    """A run's `eval/episode_reward` logged at env step `step` (None when it logged none)."""
    for record in read_metrics(Path(run_dir) / METRICS_JSONL):
        if record.get("step") == step and "eval/episode_reward" in record:
            return float(record["eval/episode_reward"])
    return None


def reward_digest(path: str | Path) -> str | None:
    """`tensors_digest` of a saved reward's network (None when the file is missing or
    unreadable): one reward, whatever directory or copy it was re-optimised from."""
    try:
        state = load_checkpoint(path).get("state_dict")
    except CheckpointError:
        return None
    return tensors_digest(state) if isinstance(state, dict) else None


def describe_source(source: str, reward_file: str | None = None) -> dict[str, Any]:
    """What a transfer or DIRECT run is built from (its `source.json`): `{"run", "env", "algo",
    "variant", "num_demos", "return"}` of a source run directory (`variant`: its GAC options,
    `gac.run.variants`; `return`: its own final `eval/episode_reward`; null fields when
    unreadable), or of a shipped expert (`expert:<env>`) its env, `<algo> (shipped expert)` and
    return; `reward_sha256`: `reward_digest` of the reward it hands on (its `reward.pt`, or
    `reward_file`). With `reward_file` (a reward other than the run's `reward.pt`) also `reward_file`,
    and for one of the run's snapshots `reward_step`, with `return` the run's evaluation at
    that step. A `reward_file` from outside the run (another source's, a reference reward) is
    `external_reward: true` with no algorithm, variant, demonstrations or return: the run only
    lends its settings."""
    entry: dict[str, Any] = {
        "run": source,
        "env": None,
        "algo": None,
        "variant": "",
        "num_demos": None,
    }
    if (expert_env := expert_source_env(source)) is not None:
        info = expert_info(expert_env)
        entry.update(env=info["env"], algo=f"{info['algo']} (shipped expert)")
        entry["return"] = info.get("eval_return")
        return entry
    path = Path(source)
    if (path / RESOLVED_CONFIG).is_file():
        cfg = run_config_dict(path)
        env, algo = str(cfg["env"]["name"]), str(cfg["algo"]["name"])
        entry.update(env=env, algo=algo, num_demos=cfg.get("num_demos"), variant=gac_variant(cfg))
    entry["return"] = (read_json_object(path / METRICS_FINAL) or {}).get("eval/episode_reward")
    entry["reward_sha256"] = reward_digest(
        path / REWARD_FILE if reward_file is None else reward_file
    )
    if reward_file is not None:
        entry["reward_file"] = str(reward_file)
        entry["reward_step"] = step = snapshot_step(path, reward_file)
        if step is not None:
            entry["return"] = eval_return_at(path, step)
        elif not is_inside(reward_file, path):  # a reward from elsewhere: the run only
            entry.update(external_reward=True, variant="", algo=None, num_demos=None)  # lends
            entry["return"] = None  # its settings (temperature, demonstrations, env)
    return entry


def is_inside(file: str | Path, run_dir: str | Path) -> bool:
    """Whether `file` lies inside the run directory `run_dir`."""
    try:
        Path(file).resolve().relative_to(Path(run_dir).resolve())
    except ValueError:
        return False
    return True


def load_expert_actor(env_name: str) -> torch.nn.Module:
    """The env's shipped SAC actor (`gac.nn.nets.Actor`), in eval mode."""
    expert_info(env_name)  # a clear error if there is none
    state = load_checkpoint(EXPERTS_DIR / env_name / ACTOR_FILE)
    if state.get("format") != ACTOR_FORMAT:
        raise UserError(f"{EXPERTS_DIR / env_name / ACTOR_FILE} is not a {ACTOR_FORMAT} file")
    actor = Actor(**state["kwargs"])
    actor.load_state_dict(state["state_dict"])
    return actor.eval()


def load_expert_policy(env_name: str) -> ExpertPolicy:
    """The env's shipped expert actor, acting deterministically."""
    return ExpertPolicy(load_expert_actor(env_name))


def ship_expert(workspace: Any, num_episodes: int = 10) -> Path:
    """Write `gac/experts/<env>/` from a trained SAC run's Workspace (states only)."""
    cfg = workspace.cfg
    if str(cfg.algo.name) != "sac" or cfg.env.get("from_pixels", False):
        raise UserError("ship=true takes a SAC run on a state-based DMC env")
    from gac.data.demos import load_demonstrations

    out = EXPERTS_DIR / str(cfg.env.name)
    step = workspace.load_policy()
    actor = workspace.agent.actor
    kwargs = {
        "feature_dim": int(workspace.obs_shape[0]),
        "action_dim": int(workspace.action_dim),
        "hidden_dim": int(cfg.algo.dmc.hidden_dim),
        "hidden_depth": int(cfg.algo.dmc.hidden_depth),
        "log_std_bounds": tuple(float(v) for v in cfg.algo.dmc.log_std_bounds),
    }
    state_dict = {k: v.detach().cpu().clone() for k, v in actor.state_dict().items()}
    save_checkpoint(
        out / ACTOR_FILE, {"format": ACTOR_FORMAT, "kwargs": kwargs, "state_dict": state_dict}
    )
    demos_path = workspace.make_demonstrations(num_episodes, out / DEMOS_FILE)
    returns = [float(r) for r in load_demonstrations(demos_path).episode_returns]
    final_path = Path(workspace.run_dir) / METRICS_FINAL
    final = json.loads(final_path.read_text()) if final_path.is_file() else {}
    info = {
        "env": str(cfg.env.name),
        "algo": "sac",
        "rl": str(cfg.rl.name),
        "seed": int(cfg.seed),
        "train_steps": step,
        "eval_return": final.get("eval/episode_reward"),
        "demo_returns": returns,
        "mean_demo_return": float(np.mean(returns)),
        "command": f"gac-train env={cfg.env.name} algo=sac rl={cfg.rl.name} seed={cfg.seed} "
        f"num_steps={step}",
    }
    atomic_write_text(out / INFO_FILE, json.dumps(info, indent=2) + "\n")
    return out
