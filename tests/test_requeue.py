"""A sweep through submitit's local executor (`hydra/launcher=slurm_local`) whose job is
signalled: it checkpoints, submitit requeues it, the requeued job resumes in the same run
directory and ends as an uninterrupted run.

What submitit (1.5) does in a job: its handler for SIGUSR2 (`SUBMITIT_PREEMPT_SIGNAL`), the
signal its local controller sends `signal_delay_s` (30 s) before `timeout_min` and Slurm's
`--signal`, checkpoints the submission and exits 144, on which the controller restarts the job;
SIGTERM it only logs, and SIGUSR1 it leaves alone, so those end the job (exit 143) unrequeued.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from gac.run.checkpoint import load_checkpoint
from gac.run.logging import read_metrics
from gac.workspace import make_workspace
from tests.conftest import REPO, compose_train, records

pytestmark = pytest.mark.integration

RUN = "gridworld__gac__seed0__0"  # the sweep's one job (conf/train.yaml hydra.sweep.subdir)


def _sweep(console_script, sweep: Path, overrides: list[str]) -> subprocess.Popen:
    command = [console_script("gac-train"), "-m", "hydra/launcher=slurm_local", *overrides]
    return subprocess.Popen(
        [*command, f"hydra.sweep.dir={sweep}"],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(condition, what: str, timeout_s: float = 120) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.2)


def _job_log(sweep: Path, stream: str = "out") -> str:
    """The job's stdout (or stderr) over all its attempts: submitit appends to one file."""
    return "".join(p.read_text() for p in sweep.glob(f".submitit/*/*_0_log.{stream}"))


def _job_pid(sweep: Path) -> int:
    """The running job process (`python -m submitit.core._submit <sweep>/.submitit/%j`)."""
    for proc in Path("/proc").iterdir():
        try:
            cmdline = (proc / "cmdline").read_bytes().split(b"\0")
        except OSError:  # not a process, or one that just ended
            continue
        if b"submitit.core._submit" in cmdline and any(str(sweep).encode() in a for a in cmdline):
            return int(proc.name)
    raise AssertionError(f"no submitit job process for {sweep}")


def test_a_preempted_job_is_requeued_and_resumes_to_the_uninterrupted_result(
    tmp_path, console_script
) -> None:
    overrides = [
        "seed=0",
        "num_steps=1500",  # seconds of gridworld steps: the signal comes at the first record
        "env.log_every_steps=10",
        "env.checkpoint_every_steps=1000",  # the resume is from the preemption's checkpoint
        "progress=false",
    ]
    sweep, run = tmp_path / "sweep", tmp_path / "sweep" / RUN
    proc = _sweep(console_script, sweep, overrides)
    _wait_for(lambda: read_metrics(run / "metrics.jsonl"), "the job's first metrics")
    os.kill(_job_pid(sweep), signal.SIGUSR2)  # what the controller sends before the time limit
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    log, log_err = _job_log(sweep), _job_log(sweep, "err")
    saved = re.search(r"SIGUSR2 received: checkpoint saved at step (\d+)", log_err)
    assert saved, log_err
    step = int(saved.group(1))
    assert "this job is preempted" in log and "Requeued job" in log, log
    assert f"resuming {run} from step {step} of 1500" in log, log
    assert [p.name for p in sweep.glob("gridworld__*")] == [RUN]  # the same run directory
    assert load_checkpoint(run / "checkpoints" / "latest.pt")["step"] == 1500

    full = make_workspace(compose_train(overrides), tmp_path / "full").train()
    assert json.loads((run / "metrics.json").read_text()) == full
    assert full["status"] == "finished"
    assert records(run) == records(tmp_path / "full")  # no records lost or repeated


@pytest.mark.slow  # ~50 s: submitit's 1-minute timer and its results wait
def test_the_time_limit_requeues_the_job_and_sigterm_ends_it(tmp_path, console_script) -> None:
    overrides = [
        "hydra.launcher.timeout_min=1",  # the controller sends SIGUSR2 after 60 - 30 s
        "seed=0",
        "num_steps=1000000",  # never finishes: the test ends it
        "env.log_every_steps=10",
        "env.checkpoint_every_steps=1000000",
        "progress=false",
    ]
    sweep, run = tmp_path / "sweep", tmp_path / "sweep" / RUN
    proc = _sweep(console_script, sweep, overrides)
    _wait_for(lambda: "resuming" in _job_log(sweep), "the requeued job", timeout_s=180)
    log, log_err = _job_log(sweep), _job_log(sweep, "err")
    assert "this job is timed-out" in log and "(2 remaining timeouts)" in log, log  # 3 - 1
    step = int(re.search(r"SIGUSR2 received: checkpoint saved at step (\d+)", log_err).group(1))
    assert f"resuming {run} from step {step} of 1000000" in log

    def resumed() -> bool:  # a record past the checkpoint: the loop, in its signal guard, runs
        return max((r["step"] for r in read_metrics(run / "metrics.jsonl")), default=0) > step

    _wait_for(resumed, "a record of the resumed job")

    controller = int(next(sweep.glob(".submitit/[0-9]*")).name)  # the job id is its pid
    os.kill(controller, signal.SIGTERM)  # forwarded to the job: checkpoint, exit 143, no requeue
    _, err = proc.communicate(timeout=300)
    assert proc.returncode != 0 and "UncompletedJobError" in err  # the sweep says so
    assert "Bypassing signal SIGTERM" in _job_log(sweep, "err")  # submitit's, called by gac
    final = json.loads((run / "metrics.json").read_text())
    assert final["status"] == "preempted" and final["step"] > step
    assert load_checkpoint(run / "checkpoints" / "latest.pt")["step"] == final["step"]
