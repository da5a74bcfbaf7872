"""DeepMind Control Suite environments, from states or from pixels, built straight on dm_control.

`make_env(domain, task, seed)` returns a `dm_env.Environment` whose observations are
  - states: `obs[D]` float32, the observation dict flattened in spec order;
  - pixels: `obs[3 * frame_stack, H, W]` uint8, the standard visual-control protocol
    (84x84x3 frames, 3 stacked, action repeat 2; Yarats et al., 2022);
and whose actions are float32 in [-1, 1]^A (rescaled to the task's bounds). Episodes last
1000 simulator steps (1000 / action_repeat agent steps); the time limit gives
`step_type=LAST` with `discount=1`, i.e. it is *not* a terminal state. `env.get_state()` /
`env.set_state()` snapshot an episode in progress (`gac.envs.wrappers`). The domain `mock`
(task `reach`) is a tiny pure-numpy env for fast tests (`gac.envs.mock`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must precede the mujoco import

import dm_env  # noqa: E402
import numpy as np  # noqa: E402

from gac.envs import wrappers  # noqa: E402
from gac.envs.mock import ReachEnv  # noqa: E402

# Cameras used for pixels, following the visual-control protocol (quadruped's tracking camera).
_CAMERA_IDS = {"quadruped": 2}


def make_env(
    domain: str,
    task: str,
    seed: int,
    from_pixels: bool = False,
    action_repeat: int = 1,
    frame_stack: int = 3,
    image_size: int = 84,
    perturb: Mapping[str, float] | None = None,
) -> dm_env.Environment:
    """Build a seeded DMC env; see the module docstring for observation and action conventions.

    `perturb`: multiplicative factors on the MuJoCo model, keys `surface_friction`,
    `joint_friction`, `joint_damping` (`gac.envs.perturb`; the friction-perturbed tasks of
    Table 3), applied to the physics right after `suite.load`; the model keeps them across
    resets. None / empty: the nominal task. ValueError for unknown keys, non-positive factors,
    or a non-empty `perturb` on the mock domain.
    """
    from gac.envs.perturb import apply_perturbation, validate_perturbation

    factors = validate_perturbation(perturb)
    if domain == "mock":
        if from_pixels:
            raise ValueError("the mock env has no pixel observations")
        if factors:
            raise ValueError("the mock env has no physics to perturb (perturb must be empty)")
        env: dm_env.Environment = ReachEnv(task=task, seed=seed)
    else:
        from dm_control import suite

        if (domain, task) not in suite.ALL_TASKS:
            raise ValueError(f"unknown dm_control task {domain}_{task}")
        env = suite.load(domain, task, task_kwargs={"random": int(seed)})
        if factors:
            apply_perturbation(env.physics, **factors)
        env = wrappers.ControlState(env)
    env = wrappers.ActionRepeat(env, action_repeat)
    env = wrappers.ActionRescale(env)
    env = wrappers.ActionCheck(env)
    if from_pixels:
        camera_id = _CAMERA_IDS.get(domain, 0)
        env = wrappers.PixelObservation(env, image_size=image_size, camera_id=camera_id)
        env = wrappers.FrameStack(env, frame_stack)
    else:
        env = wrappers.FlattenObservation(env)
    return env


def unwrapped(env: dm_env.Environment) -> dm_env.Environment:
    """The environment at the bottom of a wrapper chain (dm_control's, or the mock's)."""
    while isinstance(env, wrappers.Wrapper):
        env = env.env
    return env


def random_state(env: dm_env.Environment) -> np.random.RandomState:
    """The RandomState that drives the env's initial states (saved in checkpoints)."""
    inner = unwrapped(env)
    return getattr(inner, "task", inner).random


def obs_shape(env: dm_env.Environment) -> tuple[int, ...]:
    """Shape of one observation: `(D,)` from states, `(3 * frame_stack, H, W)` from pixels."""
    return tuple(int(n) for n in env.observation_spec().shape)


def action_dim(env: dm_env.Environment) -> int:
    """Number of action dimensions `A` (actions live in [-1, 1]^A)."""
    spec = env.action_spec()
    if not (np.all(spec.minimum == -1.0) and np.all(spec.maximum == 1.0)):
        raise ValueError(f"expected actions in [-1, 1], got [{spec.minimum}, {spec.maximum}]")
    return int(np.prod(spec.shape))
