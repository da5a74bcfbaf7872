"""The main job (gac-train on the gridworld) through the real configs, resume and CLI errors."""

import json

import numpy as np
import pytest

from gac.run.checkpoint import load_checkpoint
from gac.run.logging import read_metrics
from gac.workspace import NotAvailableError, algo_section, make_workspace
from tests.conftest import REPO, compose_train


def run(tmp_path, overrides):
    cfg = compose_train(overrides)
    return make_workspace(cfg, tmp_path).train()


def test_main_job_recovers_the_reward(tmp_path):
    final = run(tmp_path, ["progress=false"])
    # 100 sampled trajectories: reported, and small on this problem
    assert final["eval/reward_mse"] < 0.01
    assert (
        final["eval/counterfactual_max_abs_log_error"]
        < final["eval/counterfactual_no_update_log_error"] / 5
    )
    records = read_metrics(tmp_path / "metrics.jsonl")
    assert records[-1]["step"] == 300 and "train/log_likelihood" in records[-1]
    assert json.loads((tmp_path / "metrics.json").read_text())["step"] == 300
    assert (tmp_path / "metrics.csv").read_text().startswith("step,")
    assert load_checkpoint(tmp_path / "checkpoints" / "latest.pt")["step"] == 300


def test_same_seed_same_metrics_and_resume_continues(tmp_path):
    fresh = run(tmp_path / "fresh", ["progress=false", "num_steps=60"])
    again = run(tmp_path / "again", ["progress=false", "num_steps=60"])
    assert fresh == again
    # a run stopped at step 30 then restarted in the same dir ends where the fresh one does
    run(tmp_path / "resumed", ["progress=false", "num_steps=30", "env.checkpoint_every_steps=10"])
    resumed = run(tmp_path / "resumed", ["progress=false", "num_steps=60"])
    assert resumed == fresh  # bit-identical
    steps = [r["step"] for r in read_metrics(tmp_path / "resumed" / "metrics.jsonl")]
    assert steps == sorted(set(steps))  # no duplicated records


def test_exact_expert_reaches_machine_precision(tmp_path):
    """With exact expert occupancies instead of samples the MSE is below 1e-8."""
    import gac.tabular as gt
    from gac.envs.gridworld import make_gridworld

    world = make_gridworld()
    expert = gt.soft_policy(gt.soft_q(world.mdp, world.reward, world.theta_true))
    result = gt.fit_maxent_irl(world.mdp, world.reward, expert, np.zeros(4), 300, lr=0.1)
    states, actions = np.indices((64, 5)).reshape(2, -1)
    mse = gt.reward_mse_after_shift(
        world.reward.values(world.theta_true), world.reward.values(result.theta), states, actions
    )
    assert mse < 1e-8


def test_learned_score_is_refused_on_tabular_envs(tmp_path):
    with pytest.raises(NotAvailableError, match="score=exact"):
        make_workspace(compose_train(["score=learned"]), tmp_path)


def test_algo_runs_what_its_family_section_declares(tmp_path):
    assert make_workspace(compose_train(["algo=gac"]), tmp_path / "gac").form == "q_gradient"
    assert make_workspace(compose_train(["algo=mle"]), tmp_path / "mle").form == "likelihood"
    # one rule on every family: no `tabular:` section, not run, and the choices listed
    cfg = compose_train(["algo=sac"])
    with pytest.raises(
        NotAvailableError, match="algo=sac does not run on tabular envs; .* gac, mle$"
    ):
        algo_section(cfg, "tabular")
    with pytest.raises(NotAvailableError, match="algo=sac does not run on tabular envs"):
        make_workspace(cfg, tmp_path / "sac")


def test_gac_train_console_script(tmp_path, cli):
    out = cli("gac-train", ["experiment=smoke", f"hydra.run.dir={tmp_path}"], cwd=REPO)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "config.yaml").exists() and (tmp_path / "metrics.json").exists()
    assert "eval/reward_mse" in out.stdout


def test_unknown_config_name_lists_the_options(tmp_path, cli):
    out = cli("gac-train", ["env=no_such_env", f"hydra.run.dir={tmp_path}"], cwd=REPO)
    assert out.returncode != 0
    assert "no_such_env" in out.stderr and "gridworld" in out.stderr


def test_evaluate_is_not_available_for_tabular_runs(tmp_path, cli):
    run(tmp_path, ["progress=false", "num_steps=10"])
    (tmp_path / "config.yaml").write_text(
        __import__("omegaconf").OmegaConf.to_yaml(compose_train(["num_steps=10"]), resolve=True)
    )
    out = cli("gac-evaluate", [f"run={tmp_path}"])
    assert out.returncode != 0 and "not available" in out.stderr


@pytest.mark.integration  # wandb
def test_wandb_logger_runs_offline_beside_the_plain_files(tmp_path, monkeypatch):
    monkeypatch.delenv("WANDB_MODE", raising=False)  # the config's default (offline) must hold
    final = run(tmp_path, ["progress=false", "num_steps=10", "logger=wandb"])
    assert final["step"] == 10
    assert list((tmp_path / "wandb").glob("offline-run-*")), "no offline wandb run written"
    assert read_metrics(tmp_path / "metrics.jsonl")[-1]["step"] == 10


def test_num_threads_sets_torch_threads(tmp_path):
    import torch

    before = torch.get_num_threads()
    try:
        # the test suite runs with one thread (tests/conftest.py), so ask for two
        make_workspace(compose_train(["num_threads=2"]), tmp_path)
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


def test_main_job_writes_theta_with_standard_errors(tmp_path):
    run(tmp_path, ["progress=false", "num_steps=100"])
    record = json.loads((tmp_path / "theta.json").read_text())
    assert record["names"] == ["color_0", "color_1", "color_2", "goal"]
    assert record["fixed"] == ["color_0"] and record["theta_hat"][0] == 0.0  # held at 0
    assert record["std_err_sandwich"][0] is None  # fixed: no standard error (JSON null)
    assert record["cov_sandwich"][0] == [None] * 4
    sandwich = np.array(record["std_err_sandwich"][1:])
    assert np.all((sandwich > 0) & (sandwich < 1))
    assert record["std_err_bhhh"] is None  # GAC's Eq. 7 is not a likelihood
    assert record["contrasts"]["color_1_minus_color_2"]["std_err_sandwich"] > 0


def test_plain_likelihood_mle_also_gets_bhhh(tmp_path):
    run(tmp_path, ["progress=false", "num_steps=100", "algo=mle", "algo.tabular.discounted=false"])
    record = json.loads((tmp_path / "theta.json").read_text())
    bhhh, sandwich = (np.array(record[k][1:]) for k in ("std_err_bhhh", "std_err_sandwich"))
    assert np.all(bhhh > 0) and np.all(sandwich > 0)
    np.testing.assert_allclose(bhhh, sandwich, rtol=0.5)  # equal in the limit


def test_without_a_normalisation_the_run_keeps_its_estimate_and_says_why(tmp_path):
    final = run(tmp_path, ["progress=false", "num_steps=50", "env.fixed_params=[]"])
    assert final["eval/theta_error"] < 1.0  # measured after the unidentified constant shift
    record = json.loads((tmp_path / "theta.json").read_text())
    assert (
        record["std_errors"].startswith("not computed: the ") and "singular" in record["std_errors"]
    )
    assert len(record["theta_hat"]) == 4


def test_a_problem_file_runs_like_the_gridworld_it_was_saved_from(tmp_path):
    from gac.envs.gridworld import make_gridworld
    from gac.tabular.problem import save_tabular_problem

    path = save_tabular_problem(tmp_path / "model.npz", make_gridworld())
    common = ["progress=false", "num_steps=40"]
    grid = run(tmp_path / "grid", common)
    from_file = run(
        tmp_path / "file",
        [
            *common,
            "env=tabular_file",
            f"env.path={path}",
            "env.fixed_params=[color_0]",
            "env.counterfactual_delta=[0,0,0,0.2]",
        ],
    )
    assert from_file == grid


def test_a_users_problem_and_csv_choices_without_a_truth(tmp_path):
    import gac.tabular as gt
    from gac.envs.gridworld import make_gridworld
    from gac.tabular.problem import make_problem, save_tabular_problem

    world = make_gridworld()
    policy = gt.soft_policy(gt.soft_q(world.mdp, world.reward, world.theta_true))
    demos = gt.sample_demonstrations(world.mdp, policy, 80, np.random.default_rng(0), length=60)
    demos.save(tmp_path / "choices.csv")
    unknown = make_problem(world.mdp, world.reward, world.feature_names)  # no theta_true
    path = save_tabular_problem(tmp_path / "model.npz", unknown)
    overrides = ["progress=false", "num_steps=60", "algo=mle", "algo.tabular.discounted=false"]
    overrides += ["env=tabular_file"]
    overrides += [f"env.path={path}", f"env.demos={tmp_path / 'choices.csv'}"]
    final = run(tmp_path / "run", [*overrides, "env.fixed_params=[color_0]"])
    assert "eval/log_likelihood" in final and "eval/reward_mse" not in final
    record = json.loads((tmp_path / "run" / "theta.json").read_text())
    assert record["theta_true"] is None and np.all(np.array(record["std_err_bhhh"][1:]) > 0)
    with pytest.raises(ValueError, match="no demonstrations: give env.demos"):
        run(tmp_path / "nodemos", [*overrides[:-1], "env.fixed_params=[color_0]"])  # no demos
    bad = gt.Demonstrations(demos.states + 64, demos.actions)  # states beyond S = 64
    bad.save(tmp_path / "bad.csv")
    bad_overrides = [*overrides[:-1], f"env.demos={tmp_path / 'bad.csv'}"]
    with pytest.raises(ValueError, match="bad.csv do not fit the model: demonstration states"):
        run(tmp_path / "bad", [*bad_overrides, "env.fixed_params=[color_0]"])
    with pytest.raises(ValueError, match="'colour_9' is not one of"):
        run(tmp_path / "badfixed", [*overrides, "env.fixed_params=[colour_9]"])


def test_a_counterfactual_delta_of_the_wrong_length_is_refused_before_training(tmp_path):
    with pytest.raises(ValueError, match="counterfactual_delta must have 4 entries"):
        make_workspace(compose_train(["env.counterfactual_delta=[0.1,0.2]"]), tmp_path)


def test_a_missing_problem_file_is_named(tmp_path):
    with pytest.raises(Exception, match="no_such.npz not found"):
        run(tmp_path, ["env=tabular_file", f"env.path={tmp_path / 'no_such.npz'}"])


def test_a_problem_file_env_without_its_path_says_so(tmp_path, cli):
    out = cli("gac-train", ["env=tabular_file", f"hydra.run.dir={tmp_path / 'run'}"], cwd=REPO)
    assert out.returncode == 2 and "env.path is missing (`???`): give it" in out.stderr
    assert (
        out.stderr.count("\n") == 1 and not (tmp_path / "run").exists()
    )  # one line, nothing written
