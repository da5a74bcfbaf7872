"""Friction-perturbed DMC envs (Table 3, reward transfer): model arrays, resets, specs, dynamics,
the four env configs through DMCWorkspace, and the errors."""

from __future__ import annotations

import numpy as np
import pytest

from gac.envs import wrappers
from gac.envs.dmc import make_env
from gac.envs.perturb import apply_perturbation, floor_geoms, robot_joint_dofs
from tests.conftest import compose_train

# config name -> (domain, task, perturb block of the config)
CONFIGS = {
    "walker_walk_slippery": ("walker", "walk", {"surface_friction": 0.2}),
    "walker_walk_stiff": ("walker", "walk", {"joint_friction": 2.5}),
    "cheetah_run_slippery": ("cheetah", "run", {"surface_friction": 0.2}),
    "cheetah_run_stiff": ("cheetah", "run", {"joint_friction": 2.5}),
}
ARRAYS = ("geom_friction", "geom_priority", "dof_damping", "dof_frictionloss")


def physics(env):
    while isinstance(env, wrappers.Wrapper):
        env = env.env
    return env.physics


def arrays(env) -> dict[str, np.ndarray]:
    model = physics(env).model
    return {name: np.array(getattr(model, name), copy=True) for name in ARRAYS}


def expected(nominal: dict[str, np.ndarray], env, perturb: dict[str, float]) -> dict:
    """nominal * factors on exactly the intended elements (built independently of perturb.py)."""
    model = physics(env).model
    names = [model.id2name(i, "geom") for i in range(model.ngeom)]
    floor = [i for i, n in enumerate(names) if n in ("floor", "ground")]
    joints = [model.id2name(int(j), "joint") for j in model.dof_jntid]
    legs = [i for i, n in enumerate(joints) if not n.startswith("root")]
    out = {k: v.copy() for k, v in nominal.items()}
    s = perturb.get("surface_friction", 1.0)
    if s != 1.0:
        out["geom_friction"][floor, 0] *= s
        out["geom_priority"][floor] = 1
    jf, jd = perturb.get("joint_friction", 1.0), perturb.get("joint_damping", 1.0)
    out["dof_damping"][legs] *= jf * jd
    out["dof_frictionloss"][legs] *= jf
    return out


def rollout(env, steps: int = 50, seed: int = 0) -> np.ndarray:
    """qpos / qvel along a fixed seeded random action sequence."""
    rng = np.random.RandomState(seed)
    env.reset()
    shape = env.action_spec().shape
    states = []
    for _ in range(steps):
        env.step(rng.uniform(-1.0, 1.0, size=shape).astype(np.float32))
        states.append(physics(env).get_state().copy())
    return np.stack(states)


@pytest.fixture(scope="module")
def nominal_envs():
    return {d: make_env(d, t, seed=0) for d, t in (("walker", "walk"), ("cheetah", "run"))}


def test_nominal_models_are_as_documented(nominal_envs) -> None:
    walker, cheetah = (physics(nominal_envs[d]).named.model for d in ("walker", "cheetah"))
    assert walker.geom_friction["floor"].tolist() == [0.7, 0.1, 0.1]
    assert cheetah.geom_friction["ground"].tolist() == [1.0, 0.005, 0.0001]
    legs = ["right_hip", "right_knee", "right_ankle", "left_hip", "left_knee", "left_ankle"]
    np.testing.assert_array_equal(walker.dof_damping[legs], 0.1)
    np.testing.assert_array_equal(
        cheetah.dof_damping[["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"]],
        [6.0, 4.5, 3.0, 4.5, 3.0, 1.5],
    )
    for named in (walker, cheetah):
        np.testing.assert_array_equal(named.dof_damping[["rootx", "rootz", "rooty"]], 0.0)
        assert not np.any(named.dof_frictionloss)  # why joint_friction acts through damping
    for domain in ("walker", "cheetah"):
        model = physics(nominal_envs[domain]).model
        assert floor_geoms(model).tolist() == [0]
        assert robot_joint_dofs(model).tolist() == [3, 4, 5, 6, 7, 8]  # not the 3 root dofs


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_factor_applied_once_to_the_intended_elements_and_survives_resets(
    name: str, nominal_envs
) -> None:
    domain, task, perturb = CONFIGS[name]
    nominal = arrays(nominal_envs[domain])
    env = make_env(domain, task, seed=0, perturb=perturb)
    want = expected(nominal, env, perturb)
    for _ in range(3):
        got = arrays(env)
        for key in ARRAYS:
            np.testing.assert_allclose(got[key], want[key], rtol=1e-12, err_msg=key)
        env.reset()
        env.step(np.zeros(env.action_spec().shape, dtype=np.float32))
    changed = {k for k in ARRAYS if not np.array_equal(want[k], nominal[k])}
    if "surface_friction" in perturb:
        assert changed == {"geom_friction", "geom_priority"}
    else:  # frictionloss is 0 in these models: only the damping moves
        assert changed == {"dof_damping"}
    # applying again (same or new factors) does not compound: always nominal * factors
    apply_perturbation(physics(env), **perturb)
    apply_perturbation(physics(env), **perturb)
    for key in ARRAYS:
        np.testing.assert_allclose(arrays(env)[key], want[key], rtol=1e-12, err_msg=key)
    apply_perturbation(physics(env))  # all factors 1: the nominal model exactly
    for key in ARRAYS:
        np.testing.assert_array_equal(arrays(env)[key], nominal[key], err_msg=key)


def test_slippery_floor_contacts_get_the_scaled_friction() -> None:
    """MuJoCo takes max(geom frictions) at equal priority: the floor priority makes it bite."""
    for domain, task, floor in (("walker", "walk", 0.7), ("cheetah", "run", 1.0)):
        env = make_env(domain, task, seed=0, perturb={"surface_friction": 0.2})
        p = physics(env)
        env.reset()
        seen = set()
        for _ in range(200):
            env.step(np.zeros(env.action_spec().shape, dtype=np.float32))
            for c in p.data.contact[: p.data.ncon]:
                if 0 in (c.geom1, c.geom2):
                    seen.add(round(float(c.friction[0]), 6))
        assert seen == {round(0.2 * floor, 6)}, domain


def test_joint_damping_and_both_joint_keys_multiply(nominal_envs) -> None:
    nominal = arrays(nominal_envs["cheetah"])
    env = make_env("cheetah", "run", seed=0, perturb={"joint_friction": 2.0, "joint_damping": 1.5})
    got = arrays(env)
    np.testing.assert_allclose(got["dof_damping"][3:], nominal["dof_damping"][3:] * 3.0)
    np.testing.assert_array_equal(got["dof_damping"][:3], 0.0)
    env = make_env("walker", "walk", seed=0, perturb={"joint_damping": 4.0})
    np.testing.assert_allclose(arrays(env)["dof_damping"][3:], 0.4)


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_specs_unchanged_and_dynamics_differ(name: str, nominal_envs) -> None:
    domain, task, perturb = CONFIGS[name]
    nominal_a = make_env(domain, task, seed=0)
    nominal_b = make_env(domain, task, seed=0, perturb={})
    perturbed = make_env(domain, task, seed=0, perturb=perturb)
    assert perturbed.observation_spec() == nominal_a.observation_spec()
    assert perturbed.action_spec() == nominal_a.action_spec()
    base = rollout(nominal_a)
    np.testing.assert_array_equal(base, rollout(nominal_b))  # same seed + actions: same states
    moved = np.abs(rollout(perturbed) - base).max()
    assert moved > 1e-3, f"{name}: max |state difference| {moved}"


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_configs_build_the_perturbed_env_through_the_workspace(name: str, tmp_path) -> None:
    from gac.workspaces.dmc import DMCWorkspace

    domain, task, perturb = CONFIGS[name]
    cfg = compose_train([f"env={name}", "algo=sac"])
    assert (cfg.env.name, cfg.env.domain, cfg.env.task) == (name, domain, task)
    assert dict(cfg.env.perturb) == perturb
    workspace = DMCWorkspace(cfg, tmp_path)
    nominal = arrays(make_env(domain, task, seed=0))
    for env in (workspace.env, workspace.make_env(0), workspace.make_env(100_000)):  # train, eval
        want = expected(nominal, env, perturb)
        got = arrays(env)
        for key in ARRAYS:
            np.testing.assert_allclose(got[key], want[key], rtol=1e-12, err_msg=key)


def test_base_config_is_nominal_and_command_line_perturb(tmp_path) -> None:
    from gac.workspaces.dmc import DMCWorkspace

    nominal = arrays(make_env("walker", "walk", seed=0))
    cfg = compose_train(["env=walker_walk", "algo=sac"])
    assert "perturb" not in cfg.env
    for key, value in arrays(DMCWorkspace(cfg, tmp_path / "a").make_env(0)).items():
        np.testing.assert_array_equal(value, nominal[key])
    cfg = compose_train(["env=walker_walk", "algo=sac", "+env.perturb.surface_friction=0.5"])
    got = arrays(DMCWorkspace(cfg, tmp_path / "b").make_env(0))
    assert got["geom_friction"][0, 0] == pytest.approx(0.35)
    np.testing.assert_array_equal(got["geom_friction"][1:], nominal["geom_friction"][1:])


def test_errors() -> None:
    with pytest.raises(ValueError, match="surface_friction, joint_friction, joint_damping"):
        make_env("walker", "walk", seed=0, perturb={"friction": 0.5})
    for bad in (0.0, -1.0, float("nan"), "x"):
        with pytest.raises(ValueError, match="surface_friction"):
            make_env("walker", "walk", seed=0, perturb={"surface_friction": bad})
    with pytest.raises(ValueError, match="mock"):
        make_env("mock", "reach", seed=0, perturb={"joint_friction": 2.5})
    make_env("mock", "reach", seed=0, perturb={})  # empty: fine
    make_env("mock", "reach", seed=0, perturb=None)
