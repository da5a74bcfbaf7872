import json
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from gac.data.demos import load_demonstrations
from gac.errors import UserError
from gac.report import write_report
from gac.report.formatting import number
from gac.report.runs import column_label, find_runs
from tests.conftest import REPO, make_run
from tests.workspaces.imitation_demos import save_reach_demonstrations


def test_seed_sweep_becomes_a_markdown_table(tmp_path, cli):
    sweep = tmp_path / "sweep"
    out = cli(
        "gac-train",
        ["-m", "seed=0,1", "experiment=smoke", "num_steps=20", f"hydra.sweep.dir={sweep}"],
        cwd=REPO,
    )
    assert out.returncode == 0, out.stderr
    report = write_report(sweep).read_text()
    assert "| gridworld |" in report and "(n=2)" in report  # two seeds aggregated
    assert (sweep / "curves_gridworld.png").exists()


def test_imitation_runs_get_an_expert_column_from_their_demonstrations(tmp_path) -> None:
    """Two seeds of one algo on one demonstration: the expert cell is that demo's return."""
    demos = save_reach_demonstrations(tmp_path / "demos.pt", 3)
    first_return = float(load_demonstrations(demos).episode_returns[0])
    for seed, final in ((0, 10.0), (1, 20.0)):
        run = tmp_path / "sweep" / f"run{seed}"
        run.mkdir(parents=True)
        cfg = {"env": {"name": "mock_reach", "family": "dmc"}, "algo": {"name": "bc"}}
        OmegaConf.save(
            {**cfg, "demos": str(demos), "num_demos": 1, "seed": seed}, run / "config.yaml"
        )
        (run / "metrics.json").write_text(json.dumps({"eval/episode_reward": final}))
        (run / "metrics.jsonl").write_text(
            json.dumps({"step": 1, "eval/episode_reward": final}) + "\n"
        )
    report = write_report(tmp_path / "sweep").read_text()
    assert "| final metric (mean ± std (seeds)) | bc | expert (demos) |" in report
    assert f"| mock_reach | 15 ± 7.1 (n=2) | {number(first_return)} (n=1) |" in report
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert doc["results"] == {"mock_reach": {"bc": [10.0, 20.0]}}  # the expert is not a result
    assert doc["expert"] == {"mock_reach": first_return}


def test_runs_with_several_numbers_of_demonstrations_get_a_cell_and_a_point_each(tmp_path) -> None:
    """Figure 2's layout: a cell per (algo, k demos), by_num_demos in the JSON, a PNG."""
    demos = save_reach_demonstrations(tmp_path / "demos.pt", 3)
    finals = {(1, 0): 10.0, (1, 1): 14.0, (3, 0): 30.0, (3, 1): 34.0}
    for (k, seed), final in finals.items():
        run = tmp_path / "sweep" / f"k{k}_s{seed}"
        run.mkdir(parents=True)
        cfg = {"env": {"name": "mock_reach", "family": "dmc"}, "algo": {"name": "dac"}}
        OmegaConf.save(
            {**cfg, "demos": str(demos), "num_demos": k, "seed": seed}, run / "config.yaml"
        )
        (run / "metrics.json").write_text(json.dumps({"eval/episode_reward": final}))
        (run / "metrics.jsonl").write_text(json.dumps({"step": 1, "eval/episode_reward": final}))
    sac = tmp_path / "sweep" / "sac"
    sac.mkdir()
    OmegaConf.save({"env": {"name": "mock_reach", "family": "dmc"}, "algo": {"name": "sac"},
                    "num_demos": 1, "seed": 0}, sac / "config.yaml")  # fmt: skip
    (sac / "metrics.json").write_text(json.dumps({"eval/episode_reward": 40.0}))
    report = write_report(tmp_path / "sweep").read_text()
    assert "| dac (1 demos) | dac (3 demos) | sac |" in report
    assert "| mock_reach | 12 ± 2.8 (n=2) | 32 ± 2.8 (n=2) | 40 (n=1) |" in report
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert doc["by_num_demos"] == {"mock_reach": {"dac": {"1": [10.0, 14.0], "3": [30.0, 34.0]}}}
    assert (tmp_path / "sweep" / "demos_mock_reach.png").stat().st_size > 1000
    assert "![demos_mock_reach](demos_mock_reach.png)" in report


def test_gac_columns_name_the_score_learner_and_a_non_default_reward_state() -> None:
    base = {
        "algo": {"name": "gac", "dmc": {"reward_states": "initial"}},
        "score": {"name": "learned"},
    }
    assert column_label(OmegaConf.create(base)) == "gac (learned)"
    base["algo"]["dmc"]["reward_states"] = "demonstrations"
    assert column_label(OmegaConf.create(base)) == "gac (learned, Eq. 7 at demonstrations)"
    assert column_label(OmegaConf.create({"algo": {"name": "dac"}})) == "dac"


def test_columns_name_gacs_variants_and_a_transfer_its_sources(tmp_path) -> None:
    """Each non-default GAC option (gac.run.variants) is in the column name, and a re-optimised
    reward is labelled by its source's options: from source.json, else the source's config."""
    from gac.experts import describe_source

    dmc = {"reward_optimizer": "sgd", "sac_reset_every_steps": 60000, "learner_starts": "episodes"}
    gac = OmegaConf.create({"algo": {"name": "gac", "dmc": dmc}, "score": {"name": "learned"}})
    assert column_label(gac) == "gac (learned, sgd reward steps, SAC reset every 60k)"
    beyond = {"past_learner_weight": 1.0, "reward_gradient_penalty": 0.5}
    both = OmegaConf.create({"algo": {"name": "gac", "dmc": beyond}, "score": {"name": "learned"}})
    assert column_label(both) == (
        "gac (learned, past-learner negatives x 1.0, gradient penalty x 0.5)"
    )
    source = tmp_path / "source"
    source.mkdir()
    (source / "config.yaml").write_text(
        OmegaConf.to_yaml({**OmegaConf.to_container(gac), "env": {"name": "cartpole_swingup"}})
    )
    transfer = OmegaConf.create({"algo": {"name": "transfer", "source": str(source)}})
    assert column_label(transfer) == "gac reward (sgd reward steps, SAC reset every 60k)"
    recorded = describe_source(str(source))
    assert recorded["variant"] == "sgd reward steps, SAC reset every 60k"
    moved = OmegaConf.create({"algo": {"name": "transfer", "source": str(tmp_path / "gone")}})
    assert column_label(moved, "gac", recorded["variant"]) == column_label(transfer)
    assert column_label(moved, "gac") == "gac reward"  # no record, no readable source
    hot = OmegaConf.merge(transfer, {"algo": {"dmc": {"sac": {"init_temperature": 0.1}}}})
    assert (
        column_label(hot)
        == "gac reward (sgd reward steps, SAC reset every 60k, re-optimised at temperature 0.1)"
    )
    state_only = {"algo": {"name": "gac", "dmc": {"reward_state_only": True}}, "score": gac.score}
    assert column_label(OmegaConf.create(state_only)) == "gac (learned, a state-only reward)"


def curve(*values: float) -> list[dict]:
    return [{"step": 10 * (i + 1), "eval/reward_mse": v} for i, v in enumerate(values)]


def mixed_sweep(sweep: Path) -> Path:
    """One cell with 2 finished, 1 diverged, 1 incomplete, 1 finished-without-metric run, and a
    second algo with only a diverged run."""
    make_run(sweep, "run0", {"status": "finished", "eval/reward_mse": 1.0}, curve(3.0, 1.0))
    make_run(sweep, "run1", {"eval/reward_mse": 3.0}, curve(4.0, 3.0), seed=1)  # no status: old
    diverged = {
        "status": "diverged",
        "diverged_step": 40,
        "diverged_quantity": "train/loss",
        "eval/reward_mse": None,
    }
    make_run(sweep, "run2", diverged, curve(5.0), seed=2)
    make_run(sweep, "run3", None, curve(6.0, 5.0), seed=3)  # killed: no metrics.json
    make_run(sweep, "run4", {"status": "finished", "train/loss": 0.5}, seed=4)
    make_run(sweep, "run5", {**diverged, "diverged_step": 7}, algo="irl")
    return sweep


def test_runs_are_found_by_config_not_by_metrics_skipping_hydra_and_wandb(tmp_path) -> None:
    sweep = mixed_sweep(tmp_path / "sweep")
    wandb_files = sweep / "run0" / "wandb" / "offline-run-1" / "files"
    wandb_files.mkdir(parents=True)
    (wandb_files / "config.yaml").write_text("_wandb: {}\n")
    assert [p.name for p in find_runs(sweep)] == [f"run{i}" for i in range(6)]


def test_cell_statistics_are_over_finished_runs_and_count_the_rest(tmp_path) -> None:
    sweep = mixed_sweep(tmp_path / "sweep")
    report = write_report(sweep).read_text()
    assert "| gridworld | - (n=0; 1 diverged) | 2 ± 1.4 (n=2; 1 diverged, 1 incomplete, " in report
    assert "1 missing metric) |" in report
    assert "| final metric (mean ± std (seeds)) | irl | maxent |" in report
    assert "6 runs: 3 finished (1 without the metric), 2 diverged, 1 incomplete." in report
    assert "Statistics are over finished runs only" in report
    assert "- `run2` (gridworld, maxent): diverged at step 40 (train/loss)" in report
    assert "- `run3` (gridworld, maxent): incomplete (last logged 5 at step 20)" in report
    assert "- `run4` (gridworld, maxent): finished without eval/reward_mse" in report
    assert "- `run5` (gridworld, irl): diverged at step 7 (train/loss)" in report
    assert "`run0`" not in report and "`run1`" not in report
    doc = json.loads((sweep / "report.json").read_text())
    assert doc["results"]["gridworld"]["maxent"] == [1.0, 3.0]
    assert doc["runs"]["gridworld"]["maxent"] == {
        "finished": 2,
        "diverged": 1,
        "incomplete": 1,
        "missing_metric": 1,
    }
    assert doc["runs"]["gridworld"]["irl"] == {
        "finished": 0,
        "diverged": 1,
        "incomplete": 0,
        "missing_metric": 0,
    }
    assert (sweep / "curves_gridworld.png").exists()


def test_report_json_has_the_documented_shape(tmp_path) -> None:
    sweep = mixed_sweep(tmp_path / "sweep")
    nested = tmp_path / "new" / "folder" / "table.md"  # out's folder is created
    assert write_report(sweep, out=nested) == nested and nested.with_suffix(".json").exists()
    out = write_report(sweep, out=tmp_path / "out" / "table.md")
    assert out == tmp_path / "out" / "table.md"
    text = (tmp_path / "out" / "table.json").read_text()
    doc = json.loads(text)
    assert set(doc) == {  # no demos: no expert, no aggregate; no gac column: no improvement
        "sweep", "protocol", "metric", "results", "results_last3", "runs", "excluded", "iqm"
    }  # fmt: skip
    assert doc["protocol"]["seeds"] == sorted(doc["protocol"]["seeds"])
    assert set(doc["results_last3"]["gridworld"]) == {"irl", "maxent"}
    assert len(doc["results_last3"]["gridworld"]["maxent"]) == 2  # one entry per counted run
    assert doc["sweep"] == str(sweep)
    assert doc["metric"] == {"gridworld": "eval/reward_mse"}
    assert doc["results"] == {"gridworld": {"irl": [], "maxent": [1.0, 3.0]}}
    assert set(doc["runs"]["gridworld"]) == {"irl", "maxent"}
    assert doc["excluded"] == [
        {
            "run": "run2",
            "env": "gridworld",
            "algo": "maxent",
            "status": "diverged",
            "diverged_step": 40,
            "diverged_quantity": "train/loss",
        },
        {
            "run": "run3",
            "env": "gridworld",
            "algo": "maxent",
            "status": "incomplete",
            "last_step": 20,
            "last_value": 5.0,
        },
        {
            "run": "run4",
            "env": "gridworld",
            "algo": "maxent",
            "status": "finished",
            "missing_metric": "eval/reward_mse",
        },
        {
            "run": "run5",
            "env": "gridworld",
            "algo": "irl",
            "status": "diverged",
            "diverged_step": 7,
            "diverged_quantity": "train/loss",
        },
    ]
    write_report(sweep, out=tmp_path / "out" / "table.md")
    assert (tmp_path / "out" / "table.json").read_text() == text  # deterministic
    # figures carry the out stem, so reports written into one folder keep them apart
    assert (tmp_path / "out" / "table_curves_gridworld.png").exists()
    assert (
        "![table_curves_gridworld](table_curves_gridworld.png)"
        in (tmp_path / "out" / "table.md").read_text()
    )


def test_an_explicit_metric_is_reported_for_every_env(tmp_path) -> None:
    sweep = mixed_sweep(tmp_path / "sweep")
    report = write_report(sweep, metric="train/loss").read_text()
    assert "| train/loss | irl | maxent |" in report
    assert "0.5 (n=1; 1 diverged, 1 incomplete, 2 missing metric)" in report
    doc = json.loads((sweep / "report.json").read_text())
    assert doc["metric"] == {"gridworld": "train/loss"}
    assert doc["results"]["gridworld"]["maxent"] == [0.5]


def test_an_unknown_metric_raises_and_writes_nothing(tmp_path) -> None:
    sweep = mixed_sweep(tmp_path / "sweep")
    previous = b"# an earlier report\n"
    (sweep / "report.md").write_bytes(previous)
    before = sorted(p.relative_to(sweep) for p in sweep.rglob("*"))
    try:
        write_report(sweep, metric="eval/reward_mes")
    except UserError as exc:
        message = str(exc)
    else:
        raise AssertionError("an unknown metric must raise ValueError")
    assert "'eval/reward_mes'" in message
    assert "available metrics: eval/reward_mse, train/loss" in message
    assert (sweep / "report.md").read_bytes() == previous
    assert sorted(p.relative_to(sweep) for p in sweep.rglob("*")) == before  # no PNG, no JSON


def test_the_console_script_exits_2_on_an_unknown_metric(tmp_path, command) -> None:
    sweep = mixed_sweep(tmp_path / "sweep")
    out = command("gac-report", [str(sweep), "metric=eval/nope"])
    assert out.returncode == 2, out.stderr
    assert out.stderr.startswith("error: ") and "eval/reward_mse" in out.stderr
    assert "Traceback" not in out.stderr
    assert not (sweep / "report.md").exists() and not (sweep / "report.json").exists()
    ok = command("gac-report", [str(sweep)])
    assert ok.returncode == 0, ok.stderr
    assert "(n=2; 1 diverged, 1 incomplete, 1 missing metric)" in ok.stdout


def test_protocol_records_an_algorithms_own_section_per_env_from_its_runs_only() -> None:
    from gac.report.runs import Run, protocol_of

    def run(env: str, algo: str, until: float) -> Run:
        cfg = OmegaConf.create(
            {
                "env": {"name": env},
                "algo": {"name": algo, "dmc": {"until": until, "obs_shape": "???"}},
                "seed": 0,
            }
        )
        return Run(Path(env + algo), cfg, "finished", {}, [])

    doc = protocol_of([run("a", "gac", 0.7), run("b", "gac", 0.6), run("a", "dac", 0.1)])
    assert doc["gac"] == {"a": {"until": 0.7}, "b": {"until": 0.6}}  # not DAC's unused 0.1
    assert "algo.dmc" not in doc
    assert "gac" not in protocol_of([run("a", "dac", 0.1)])


def test_a_keane_wolpin_protocol_records_each_estimators_section_and_no_rl_preset() -> None:
    """Table 1's report names what its numbers depend on (optimizer, l2, the data settings),
    not the RL preset its configs carry unused."""
    from gac.report.runs import Run, protocol_of

    def run(env: str, algo: str, l2: float) -> Run:
        cfg = {
            "env": {"name": env, "family": "kw", "num_demos": 100, "init_noise": 2.0},
            "algo": {"name": algo, "kw": {"optimizer": "lbfgs", "l2": l2}},
            "rl": {"name": "cpu", "gac": {"alpha_g": 0.2}},
            "seed": 0,
        }
        return Run(Path(env + algo), OmegaConf.create(cfg), "finished", {}, [])

    doc = protocol_of([run("kw_edu", "gac", 0.0025), run("kw_edu", "mle", 0.0)])
    assert doc["gac"] == {"kw_edu": {"optimizer": "lbfgs", "l2": 0.0025}}
    assert doc["mle"] == {"kw_edu": {"optimizer": "lbfgs", "l2": 0.0}}
    assert doc["env.num_demos"] == 100 and doc["env.init_noise"] == 2.0
    assert not any(key.startswith("rl.") for key in doc)


def test_protocol_gives_a_budget_per_column_where_an_envs_runs_differ_in_it() -> None:
    """Table 3: DIRECT's 1000 steps beside the 60k-step runs of the same target env."""
    from gac.report.runs import Run, protocol_of

    def run(env: str, algo: str, num_steps: int, seed: int = 0) -> Run:
        cfg = {"env": {"name": env}, "algo": {"name": algo}, "seed": seed, "num_steps": num_steps}
        return Run(Path(f"{env}{algo}{seed}"), OmegaConf.create(cfg), "finished", {}, [])

    runs = [run("slip", "sac", 60000), run("slip", "direct", 1000), run("stiff", "sac", 60000)]
    doc = protocol_of(runs + [run("stiff", "sac", 60000, seed=1)])
    assert doc["num_steps"] == {"slip": {"sac": 60000, "direct": 1000}, "stiff": 60000}
    assert doc["eval_every_steps"] == {"slip": None, "stiff": None}
    mixed = protocol_of([run("stiff", "sac", 60000), run("stiff", "sac", 30000, seed=1)])
    assert mixed["num_steps"] == {"stiff": [60000, 30000]}  # one column's runs differ


def test_an_envs_runs_at_several_horizons_get_a_cell_per_horizon(tmp_path) -> None:
    """Table 1 at mixed horizons: each cell states its T; an env at one horizon keeps plain cells."""
    runs = {("kw_edu", "gac", 50): 1.0, ("kw_edu", "msm", 30): 3.0, ("kw_mil", "gac", 10): 5.0}
    for (env, algo, horizon), mse in runs.items():
        run = tmp_path / "sweep" / f"{env}_{algo}"
        run.mkdir(parents=True)
        cfg = {"env": {"name": env, "family": "kw", "horizon": horizon}, "algo": {"name": algo}}
        OmegaConf.save({**cfg, "seed": 0}, run / "config.yaml")
        (run / "metrics.json").write_text(json.dumps({"eval/reward_mse": mse}))
        (run / "metrics.jsonl").write_text(json.dumps({"step": 1, "eval/reward_mse": mse}))
    write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert doc["results"] == {
        "kw_edu": {"gac (T = 50)": [1.0], "msm (T = 30)": [3.0]},
        "kw_mil": {"gac": [5.0]},
    }


def test_runs_that_log_their_start_get_the_final_metric_relative_to_it(tmp_path) -> None:
    """Keane-Wolpin's reward MSE grows with T: cells at several horizons compare by final / start."""
    runs = {
        ("gac", 50, 0): (4.0, 1600.0),
        ("gac", 50, 1): (2.0, 400.0),
        ("msm", 30, 0): (3.0, 300.0),
    }
    for (algo, horizon, seed), (mse, start) in runs.items():
        run = tmp_path / "sweep" / f"{algo}_{seed}"
        run.mkdir(parents=True)
        cfg = {
            "env": {"name": "kw_edu", "family": "kw", "horizon": horizon},
            "algo": {"name": algo},
        }
        OmegaConf.save({**cfg, "seed": seed}, run / "config.yaml")
        final = {"eval/reward_mse": mse, "eval/init_reward_mse": start}
        (run / "metrics.json").write_text(json.dumps(final))
        (run / "metrics.jsonl").write_text(json.dumps({"step": 1, "eval/reward_mse": mse}))
    make_run(tmp_path / "sweep", "no_start", {"eval/reward_mse": 1.0}, env="gridworld")
    out = write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert doc["results_relative_to_start"] == {  # runs without a logged start are left out
        "kw_edu": {"gac (T = 50)": [0.0025, 0.005], "msm (T = 30)": [0.01]}
    }
    text = out.read_text()
    assert "relative to the start (eval/reward_mse / eval/init_reward_mse" in text
    assert "| kw_edu | 0.00375 ± 0.0018 (n=2) | 0.01 (n=1) |" in text
    make_run(tmp_path / "plain", "run0", {"eval/reward_mse": 1.0}, curve(1.0))
    write_report(tmp_path / "plain")
    assert "results_relative_to_start" not in json.loads(
        (tmp_path / "plain" / "report.json").read_text()
    )


def test_diagnostic_traces_are_summarised_per_cell(tmp_path) -> None:
    """GCL's effective sample size per horizon: each counted run's mean / min / last."""
    ess = {10: [60.0, 30.0, 45.0], 50: [3.0, 1.0, 1.5]}
    for horizon, values in ess.items():
        for seed in (0, 1):
            run = tmp_path / "sweep" / f"gcl_T{horizon}_{seed}"
            run.mkdir(parents=True)
            cfg = {"env": {"name": "kw_edu", "family": "kw", "horizon": horizon}}
            OmegaConf.save({**cfg, "algo": {"name": "gcl"}, "seed": seed}, run / "config.yaml")
            (run / "metrics.json").write_text(json.dumps({"eval/reward_mse": 1.0}))
            records = [
                {"step": i, "train/effective_sample_size": v + seed} for i, v in enumerate(values)
            ]
            records.append({"step": 3, "eval/reward_mse": 1.0})
            (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    out = write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    cells = doc["diagnostics"]["train/effective_sample_size"]["kw_edu"]
    assert cells["gcl (T = 10)"] == {
        "mean": [45.0, 46.0],
        "min": [30.0, 31.0],
        "last": [45.0, 46.0],
    }
    assert cells["gcl (T = 50)"]["min"] == [1.0, 2.0]
    assert cells["gcl (T = 50)"]["mean"] == [pytest.approx(5.5 / 3), pytest.approx(8.5 / 3)]
    assert "| train/effective_sample_size | kw_edu | gcl (T = 50) |" in out.read_text()
    figure = "diagnostics_train_effective_sample_size_kw_edu.png"  # the traces against the step
    assert (tmp_path / "sweep" / figure).is_file() and f"({figure})" in out.read_text()
    # a report whose runs log no such trace has no diagnostics entry
    make_run(tmp_path / "plain", "run0", {"eval/reward_mse": 1.0}, curve(1.0))
    write_report(tmp_path / "plain")
    assert not list((tmp_path / "plain").glob("diagnostics_*.png"))
    assert "diagnostics" not in json.loads((tmp_path / "plain" / "report.json").read_text())


def test_an_envs_runs_under_several_perturbations_get_a_cell_per_perturbation(tmp_path) -> None:
    """A perturbation-strength sweep of one target env: each cell states its factors."""
    for name, perturb in {"a": {"surface_friction": 0.05}, "b": {"surface_friction": 0.2}}.items():
        run = tmp_path / "sweep" / name
        run.mkdir(parents=True)
        env = {"name": "walker_walk_slippery", "family": "dmc", "perturb": perturb}
        OmegaConf.save({"env": env, "algo": {"name": "sac"}, "seed": 0}, run / "config.yaml")
        (run / "metrics.json").write_text(json.dumps({"eval/episode_reward": 10.0 * len(name)}))
        (run / "metrics.jsonl").write_text(json.dumps({"step": 1, "eval/episode_reward": 10.0}))
    write_report(tmp_path / "sweep")
    doc = json.loads((tmp_path / "sweep" / "report.json").read_text())
    assert set(doc["results"]["walker_walk_slippery"]) == {
        "sac (surface_friction x0.05)",
        "sac (surface_friction x0.2)",
    }


def test_table3_columns_come_in_the_papers_order_and_others_stay_alphabetical() -> None:
    from gac.report.runs import ordered_columns

    table3 = ["sac", "gac reward", "direct (expert)", "airl reward", "direct", "gcl reward"]
    assert ordered_columns(table3) == [
        "direct",
        "direct (expert)",
        "airl reward",
        "gcl reward",
        "gac reward",
        "sac",
    ]
    variants = ["sac (T = 5)", "gac reward (T = 5)", "direct (T = 5)"]
    assert ordered_columns(variants) == ["direct (T = 5)", "gac reward (T = 5)", "sac (T = 5)"]
    table2 = ["sac", "gac (learned)", "bc", "airl"]
    assert ordered_columns(table2) == ["airl", "bc", "gac (learned)", "sac"]
