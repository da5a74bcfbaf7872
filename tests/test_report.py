import json
import subprocess

from omegaconf import OmegaConf

from gac.data.demos import load_demonstrations
from gac.report import column_label, write_report
from tests.conftest import REPO
from tests.workspaces.imitation_demos import save_reach_demonstrations


def test_seed_sweep_becomes_a_markdown_table(tmp_path, console_script):
    sweep = tmp_path / "sweep"
    out = subprocess.run(
        [
            console_script("gac-train"),
            "-m",
            "seed=0,1",
            "experiment=smoke",
            "num_steps=20",
            f"hydra.sweep.dir={sweep}",
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    report = write_report(sweep).read_text()
    assert "| gridworld |" in report and "(2)" in report  # two seeds aggregated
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
    assert f"| mock_reach | 15 ± 7.1 (2) | {first_return:.4g} ± 0 (1) |" in report


def test_gac_columns_name_the_score_learner_and_a_non_default_reward_state() -> None:
    base = {
        "algo": {"name": "gac", "dmc": {"reward_states": "initial"}},
        "score": {"name": "learned"},
    }
    assert column_label(OmegaConf.create(base)) == "gac (learned)"
    base["algo"]["dmc"]["reward_states"] = "demonstrations"
    assert column_label(OmegaConf.create(base)) == "gac (learned, Eq. 7 at demonstrations)"
    assert column_label(OmegaConf.create({"algo": {"name": "dac"}})) == "dac"
