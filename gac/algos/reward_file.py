"""The learned-reward file, `reward.pt`: what a learned-reward run leaves for `gac-transfer`.

`{format: "gac.learned_reward", kind, kwargs, state_dict}`, written atomically. A file names its
network by a registered kind (`REWARD_KINDS`: `reward_mlp`, gac.score.networks.RewardMLP, from
states; `encoded_reward`, gac.algos.encoded_reward.EncodedReward, from pixels), never by an
importable class path; loading rebuilds that kind from checked sizes and refuses weights that do
not fit it or are not finite, so a crafted file runs no code (issue 29).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from torch import nn

from gac.algos.encoded_reward import EncodedReward
from gac.errors import UserError
from gac.run.checkpoint import load_checkpoint, save_checkpoint
from gac.run.run_dir import REWARD_FILE, checkpoint_dir, checkpoint_path
from gac.score.networks import RewardMLP

REWARD_FORMAT = "gac.learned_reward"

# The reward networks a `reward.pt` may name, by kind (never by an importable class path), and
# the class paths that files written before kinds existed name, mapped to their kind.
REWARD_KINDS: dict[str, type[nn.Module]] = {
    "reward_mlp": RewardMLP,
    "encoded_reward": EncodedReward,
}
LEGACY_REWARD_CLASSES = {
    "gac.score.networks.RewardMLP": "reward_mlp",
    "gac.algos.imitation.EncodedReward": "encoded_reward",
}


def _reward_kind(net: nn.Module) -> str:
    for kind, cls in REWARD_KINDS.items():
        if type(net) is cls:
            return kind
    raise TypeError(f"{type(net).__qualname__} is not a registered reward kind ({REWARD_KINDS})")


def save_reward_file(path: str | Path, reward_net: nn.Module, kwargs: dict[str, Any]) -> Path:
    """Write `reward.pt`: {format, kind, kwargs, state_dict} (atomic), for `gac-transfer`."""
    state = {
        "format": REWARD_FORMAT,
        "kind": _reward_kind(reward_net),
        "kwargs": dict(kwargs),
        "state_dict": {k: v.detach().cpu() for k, v in reward_net.state_dict().items()},
    }
    path = Path(path)
    save_checkpoint(path, state)
    return path


def _reward_mlp_kwargs(kwargs: Any, where: str) -> dict[str, Any]:
    """RewardMLP's arguments from a file, checked: positive int sizes, a bool `sigmoid`."""
    if not isinstance(kwargs, dict):
        raise UserError(f"{where}: kwargs must be a dict; got {type(kwargs).__name__}")
    sizes = {"obs_dim": 1, "action_dim": 1, "hidden_dim": 1, "hidden_depth": 0}
    unknown = sorted(set(kwargs) - set(sizes) - {"sigmoid", "state_only"})
    missing = sorted({"obs_dim", "action_dim"} - set(kwargs))
    if unknown or missing:
        raise UserError(
            f"{where}: the reward's kwargs do not fit {RewardMLP.__name__} (unknown "
            f"{unknown or 'none'}, missing {missing or 'none'})"
        )
    out: dict[str, Any] = {}
    for key, least in sizes.items():
        if key in kwargs:
            value = kwargs[key]
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise UserError(
                    f"{where}: kwargs.{key} must be an integer >= {least}; got {value!r}"
                )
            out[key] = value
    for flag in ("sigmoid", "state_only"):
        if flag in kwargs:
            if not isinstance(kwargs[flag], bool):
                raise UserError(f"{where}: kwargs.{flag} must be true or false")
            out[flag] = kwargs[flag]
    return out


def _build_reward(kind: str, kwargs: Any, where: str) -> nn.Module:
    if kind == "reward_mlp":
        return RewardMLP(**_reward_mlp_kwargs(kwargs, where))
    if not isinstance(kwargs, dict) or set(kwargs) != {"obs_shape", "reward"}:
        raise UserError(f"{where}: an encoded_reward's kwargs are {{obs_shape, reward}}")
    shape = kwargs["obs_shape"]
    if not (
        isinstance(shape, list | tuple)
        and len(shape) == 3
        and all(isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in shape)
    ):
        raise UserError(f"{where}: kwargs.obs_shape must be 3 positive integers; got {shape!r}")
    return EncodedReward(list(shape), _reward_mlp_kwargs(kwargs["reward"], where))


def load_reward_file(path: str | Path) -> nn.Module:
    """Rebuild the reward network saved by `save_reward_file`, from its registered kind (a
    file of an older format names its class: only `LEGACY_REWARD_CLASSES` are accepted) with
    checked sizes; every weight must fit the network's shape and be finite (else UserError)."""
    state = load_checkpoint(path)  # tensors and plain containers only; finite
    if state.get("format") != REWARD_FORMAT:
        raise UserError(f"{path} is not a gac learned-reward file (no format={REWARD_FORMAT!r})")
    kind = state.get("kind", LEGACY_REWARD_CLASSES.get(str(state.get("class"))))
    if kind not in REWARD_KINDS:
        named = state.get("kind", state.get("class"))
        raise UserError(
            f"{path} names the reward {named!r}; the kinds are {', '.join(REWARD_KINDS)}"
        )
    net = _build_reward(kind, state.get("kwargs"), str(path))
    weights = state.get("state_dict")
    if not isinstance(weights, dict) or not all(
        isinstance(v, torch.Tensor) for v in weights.values()
    ):
        raise UserError(f"{path}: state_dict must map names to tensors")
    expected = net.state_dict()
    if set(weights) != set(expected):
        raise UserError(
            f"{path}: the weights do not fit a {kind} of these kwargs (missing "
            f"{sorted(set(expected) - set(weights)) or 'none'}, unexpected "
            f"{sorted(set(weights) - set(expected)) or 'none'})"
        )
    for key, value in weights.items():
        if value.shape != expected[key].shape:
            raise UserError(
                f"{path}: {key} has shape {tuple(value.shape)}; the kwargs give "
                f"{tuple(expected[key].shape)}"
            )
    net.load_state_dict(weights)
    return net


def export_reward(run_dir: str | Path) -> Path:
    """Write `<run dir>/reward.pt` from the run's final (else latest) checkpoint."""
    ckpt = checkpoint_path(run_dir)
    if ckpt is None:
        raise UserError(f"no checkpoint in {checkpoint_dir(run_dir)}")
    agent = load_checkpoint(ckpt)["agent"]
    if "reward" not in agent or "reward_kwargs" not in agent:
        raise UserError(f"{ckpt} holds no learned reward (not an imitation run)")
    kwargs = _reward_mlp_kwargs(agent["reward_kwargs"], str(ckpt))
    net = RewardMLP(**kwargs)
    net.load_state_dict(agent["reward"])
    return save_reward_file(Path(run_dir) / REWARD_FILE, net, kwargs)
