"""Friction-perturbed DeepMind Control environments, for reward transfer (Table 3 of the paper).

The paper's perturbed tasks: SLIPPERY WALKER / CHEETAH has about 80% less friction on the
walking surface; STIFF WALKER / CHEETAH has roughly 150% more friction on the robot's joints.
`apply_perturbation(physics, **factors)` realises them as *multiplicative factors* on the
compiled MuJoCo model (`physics.model`) of a dm_control env; `make_env(..., perturb={...})`
(`gac.envs.dmc`) calls it right after `suite.load`, so training, evaluation and demo envs (all
built by `make_env`) get the same model. Every factor defaults to 1.0 (no change).

Keys (the same names in `make_env(perturb=...)` and in `env.perturb` of a config):

``surface_friction``
    Sliding friction (column 0 of `geom_friction`) of the floor geom(s): geoms of type plane
    and/or named "floor" / "ground" (walker: `floor`, cheetah: `ground`; the only plane in each).
    Torsional / rolling friction (columns 1, 2) are untouched: these models use condim=3 contacts,
    which only have sliding friction.
    MuJoCo combines the frictions of two contacting geoms of equal `geom_priority` by taking the
    *maximum*, so scaling the floor alone would do nothing on walker (floor 0.7, robot geoms 0.7)
    and only reach max(0.2, 0.4) = 0.4 (-60%, not -80%) on cheetah (ground 1.0, robot 0.4). So
    when `surface_friction != 1`, the floor geoms also get `geom_priority` = 1 + the largest
    priority of the other geoms: MuJoCo then takes a floor contact's parameters from the floor
    geom alone, i.e. the contact friction is exactly `nominal floor friction * factor`. Every
    geom of these models has the same solref / solimp (and margin 0), so priority changes nothing
    but the friction (and at factor 1 the contact friction, max(floor, robot) = floor, is
    nominal anyway). Robot-robot contacts keep their friction.

``joint_friction``
    Passive resistance in the robot's joints. In dm_control's walker and cheetah the joints'
    Coulomb friction `dof_frictionloss` is 0 (a multiplicative factor on it would do nothing);
    their only joint friction is the viscous `dof_damping` (torque -damping * qvel). So
    `joint_friction` multiplies **both** `dof_damping` and `dof_frictionloss` of the robot joint
    dofs: in walker / cheetah it acts through `dof_damping` alone (frictionloss stays 0), and on
    a model with Coulomb joint friction it scales that too. `dof_armature` (rotor inertia) is not
    friction and is left alone.

``joint_damping``
    Multiplies `dof_damping` alone of the robot joint dofs (`dof_frictionloss` untouched). With
    both keys, `dof_damping = nominal * joint_friction * joint_damping`.

Robot joint dofs: the dofs of joints on a body whose parent is not the world body. This excludes
the root dofs that attach the torso to the world (walker: rootz, rootx slide + rooty hinge;
cheetah: rootx, rootz slide + rooty hinge; a free joint elsewhere): they are the planar base's
degrees of freedom, not joints of the robot, and damping them would be a drag on the whole body
through the world, not joint friction. (Their nominal damping / frictionloss is 0 here, so
scaling them would change nothing anyway; the rule keeps that true for other models.)

No compounding: the nominal arrays are recorded (on the physics object, keyed to its compiled
model) the first time a model is perturbed, and every application sets `nominal * factor`, so
applying the same factors twice, or new factors after old ones, gives `nominal * new factors`;
factors of 1 restore the nominal model exactly (priority included). The model arrays persist
across `env.reset()` in dm_control suite tasks (a reset re-initialises `physics.data`, not the
model; `tests/envs/test_perturb.py` checks it), so a perturbation applied once holds for the
env's whole life.

Measured nominal values (dm_control suite, MuJoCo 4.0.1):
  - walker:  floor `geom_friction[floor] = (0.7, 0.1, 0.1)`, robot geoms 0.7; `dof_damping`
    0.1 on the six leg hinges (right/left hip, knee, ankle), 0 on rootz/rootx/rooty;
    `dof_frictionloss` 0 everywhere; condim 3, timestep 0.0025.
  - cheetah: ground `geom_friction[ground] = (1.0, 0.005, 0.0001)`, robot geoms 0.4;
    `dof_damping` bthigh 6.0, bshin 4.5, bfoot 3.0, fthigh 4.5, fshin 3.0, ffoot 1.5, 0 on
    rootx/rootz/rooty; `dof_frictionloss` 0 everywhere; condim 3, timestep 0.01.

The four configs (conf/env/):
  - walker_walk_slippery:  surface_friction 0.2 -> floor contacts' friction 0.7 -> 0.14 (-80%);
  - cheetah_run_slippery:  surface_friction 0.2 -> ground contacts' friction 1.0 -> 0.2 (-80%);
  - walker_walk_stiff:     joint_friction 2.5 -> leg hinge damping 0.1 -> 0.25 (+150%);
  - cheetah_run_stiff:     joint_friction 2.5 -> leg hinge damping x2.5 (6.0 -> 15.0, ...,
    1.5 -> 3.75) (+150%).
Any other DMC env takes the same keys from the command line, e.g.
`gac-train env=walker_walk +env.perturb.surface_friction=0.5` (the `+`: the base env configs
have no `perturb` key; no `env.perturb` means no change).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

PERTURBATION_KEYS = ("surface_friction", "joint_friction", "joint_damping")

_FLOOR_NAMES = ("floor", "ground")
_PLANE = 0  # mjtGeom.mjGEOM_PLANE
_NOMINAL_ATTR = "_gac_perturb_nominal"


def validate_perturbation(perturb: Mapping[str, Any] | None) -> dict[str, float]:
    """`perturb` as a {key: float} dict; ValueError for unknown keys or non-positive factors."""
    if not perturb:
        return {}
    unknown = sorted(str(k) for k in perturb if k not in PERTURBATION_KEYS)
    if unknown:
        raise ValueError(
            f"unknown perturbation key(s) {unknown}; allowed: {', '.join(PERTURBATION_KEYS)}"
        )
    factors: dict[str, float] = {}
    for key, value in perturb.items():
        try:
            factor = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"perturbation {key}={value!r} is not a number") from None
        if not math.isfinite(factor) or factor <= 0.0:
            raise ValueError(f"perturbation {key}={value!r} must be a positive finite factor")
        factors[str(key)] = factor
    return factors


def floor_geoms(model) -> np.ndarray:
    """Ids of the floor geoms: type plane and/or named "floor" / "ground"."""
    ids = []
    for i in range(int(model.ngeom)):
        name = model.id2name(i, "geom") or ""
        if int(model.geom_type[i]) == _PLANE or name.lower() in _FLOOR_NAMES:
            ids.append(i)
    return np.asarray(ids, dtype=np.int64)


def robot_joint_dofs(model) -> np.ndarray:
    """Ids of the dofs of robot joints: joints on a body whose parent is not the world body."""
    dof_body = np.asarray(model.dof_bodyid)
    parent = np.asarray(model.body_parentid)[dof_body]
    return np.flatnonzero(parent != 0).astype(np.int64)


def _nominal(physics) -> dict[str, np.ndarray]:
    """The nominal arrays of `physics.model`, recorded the first time it is perturbed."""
    model = physics.model
    ptr = getattr(model, "ptr", model)  # the compiled mujoco.MjModel behind dm_control's wrapper
    stored = getattr(physics, _NOMINAL_ATTR, None)
    if stored is not None and stored[0] is model and stored[1] is ptr:
        return stored[2]
    nominal = {
        "geom_friction": np.array(model.geom_friction, copy=True),
        "geom_priority": np.array(model.geom_priority, copy=True),
        "dof_damping": np.array(model.dof_damping, copy=True),
        "dof_frictionloss": np.array(model.dof_frictionloss, copy=True),
    }
    setattr(physics, _NOMINAL_ATTR, (model, ptr, nominal))
    return nominal


def apply_perturbation(
    physics,
    surface_friction: float = 1.0,
    joint_friction: float = 1.0,
    joint_damping: float = 1.0,
) -> None:
    """Set `physics.model`'s arrays to nominal * factors (see the module docstring), in place."""
    validate_perturbation(
        {
            "surface_friction": surface_friction,
            "joint_friction": joint_friction,
            "joint_damping": joint_damping,
        }
    )
    model = physics.model
    nominal = _nominal(physics)
    floors = floor_geoms(model)
    if surface_friction != 1.0 and floors.size == 0:
        raise ValueError("surface_friction: the model has no floor geom (plane / floor / ground)")
    dofs = robot_joint_dofs(model)
    if (joint_friction != 1.0 or joint_damping != 1.0) and dofs.size == 0:
        raise ValueError("joint_friction / joint_damping: the model has no robot joint dofs")

    friction = nominal["geom_friction"].copy()
    priority = nominal["geom_priority"].copy()
    if surface_friction != 1.0:
        friction[floors, 0] *= surface_friction
        others = np.setdiff1d(np.arange(int(model.ngeom)), floors)
        top = int(priority[others].max()) if others.size else 0
        priority[floors] = np.maximum(priority[floors], top + 1)
    damping = nominal["dof_damping"].copy()
    frictionloss = nominal["dof_frictionloss"].copy()
    damping[dofs] *= joint_friction * joint_damping
    frictionloss[dofs] *= joint_friction

    model.geom_friction[:] = friction
    model.geom_priority[:] = priority
    model.dof_damping[:] = damping
    model.dof_frictionloss[:] = frictionloss
