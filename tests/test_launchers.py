"""Sweeps through Hydra's launcher plugins (the `cluster` extra, in dev): parallel jobs on one
machine with cores shared among them, and the Slurm path (submitit) run locally."""

from __future__ import annotations

import subprocess

import pytest

from gac.report import write_report
from tests.conftest import REPO, compose_train

SWEEP = ["-m", "seed=0,1", "num_steps=20", "progress=false"]


@pytest.mark.integration
@pytest.mark.parametrize("launcher", ["parallel", "slurm_local"])
def test_a_sweep_runs_through_the_launcher(tmp_path, console_script, launcher) -> None:
    out = subprocess.run(
        [console_script("gac-train"), *SWEEP, f"hydra/launcher={launcher}",
         f"hydra.sweep.dir={tmp_path}"],
        capture_output=True, text=True, cwd=REPO, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    report = write_report(tmp_path).read_text()
    assert "(n=2)" in report  # both seeds finished
    if launcher == "parallel":  # 2 jobs on this machine's cores: cores // 2 threads each
        import os

        expected = max(1, (os.cpu_count() or 1) // 2)
        for run in tmp_path.glob("gridworld__*"):
            assert f"num_threads: {expected}" in (run / "config.yaml").read_text()


def test_the_slurm_preset_composes() -> None:
    from hydra import compose, initialize_config_dir

    from tests.conftest import CONF_DIR

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("train", ["hydra/launcher=slurm"], return_hydra_config=True)
    launcher = cfg.hydra.launcher
    assert "SlurmLauncher" in launcher._target_
    assert (launcher.gpus_per_node, launcher.timeout_min, launcher.signal_delay_s) == (1, 720, 120)
    assert compose_train([]).algo.name == "gac"  # the plain config is untouched


@pytest.mark.integration
@pytest.mark.parametrize("launcher", ["basic", "parallel"])
def test_a_failed_job_lets_the_sweep_finish_and_fails_the_command(tmp_path, console_script,
                                                                   launcher) -> None:  # fmt: skip
    """One of two jobs diverges: the other finishes, the sweep exits 2 naming the failed one,
    also when the jobs ran in other processes (the parent reads the sweep's failed_jobs.txt)."""
    command = [console_script("gac-train"), "-m", "algo.tabular.lr=0.1,1e300", "num_steps=20",
               "progress=false", f"hydra/launcher={launcher}", f"hydra.sweep.dir={tmp_path}"]  # fmt: skip
    out = subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=300)
    assert out.returncode == 2, out.stderr
    assert "error: 1 job(s) failed:" in out.stderr and "(exit 3)" in out.stderr
    lines = (tmp_path / "failed_jobs.txt").read_text().splitlines()
    assert len(lines) == 1 and "__1 (exit 3)" in lines[0]
    assert len(list(tmp_path.glob("*/metrics.json"))) == 2  # finished + diverged
    rerun = subprocess.run([*command[:3], "algo.tabular.lr=0.1", *command[4:]],
                           capture_output=True, text=True, cwd=REPO, timeout=300)  # fmt: skip
    assert rerun.returncode == 0, rerun.stderr  # a new sweep in the same dir starts clean
    assert not (tmp_path / "failed_jobs.txt").exists()
