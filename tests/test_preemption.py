"""Preemption-safe runs: SIGTERM / SIGUSR1 make a run checkpoint at its next consistent point
and exit 143 (`status: preempted`); the rerun resumes and ends as an uninterrupted run."""

from __future__ import annotations

import json
import signal
import subprocess
import time

import pytest

from gac.checkpoint import load_checkpoint
from gac.logging import read_metrics
from gac.preemption import PREEMPTED_EXIT, Preempted, PreemptionGuard
from gac.workspace import make_workspace
from tests.conftest import REPO, compose_train
from tests.workspaces.test_rl import SMOKE, _records


def test_the_guard_records_the_signal_and_restores_handlers() -> None:
    before = signal.getsignal(signal.SIGUSR1)
    with PreemptionGuard() as guard:
        signal.raise_signal(signal.SIGUSR1)
        assert guard.requested == signal.SIGUSR1
    assert signal.getsignal(signal.SIGUSR1) is before


def test_a_preempted_dmc_run_resumes_to_the_uninterrupted_result(tmp_path) -> None:
    full = make_workspace(compose_train(SMOKE), tmp_path / "full").train()
    ws = make_workspace(compose_train(SMOKE), tmp_path / "run")
    update = ws.agent.update

    def signal_midway(batch, step):
        if step == 120:  # mid-episode: the run stops at the episode end, step 150
            signal.raise_signal(signal.SIGTERM)
        return update(batch, step)

    ws.agent.update = signal_midway
    with pytest.raises(Preempted) as exc:
        ws.train()
    assert exc.value.step == 150 and exc.value.signum == signal.SIGTERM
    assert load_checkpoint(tmp_path / "run" / "checkpoints" / "latest.pt")["step"] == 150
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["status"] == "preempted"
    resumed = make_workspace(compose_train(SMOKE), tmp_path / "run").train()
    assert resumed == full
    assert _records(tmp_path / "run") == _records(tmp_path / "full")  # no duplicates either


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGUSR1])
def test_a_signal_to_a_real_run_checkpoints_and_the_rerun_resumes(tmp_path, console_script, sig):
    run = tmp_path / "run"
    command = [
        console_script("gac-train"),
        "num_steps=100000",  # far more than the test waits for
        "env.log_every_steps=5",
        "env.checkpoint_every_steps=1000",
        "progress=false",
        f"hydra.run.dir={run}",
    ]
    proc = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while not read_metrics(run / "metrics.jsonl") and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == PREEMPTED_EXIT, err.decode()
    assert "checkpoint saved at step" in err.decode() and "Traceback" not in err.decode()
    step = load_checkpoint(run / "checkpoints" / "latest.pt")["step"]
    assert json.loads((run / "metrics.json").read_text()) == {"status": "preempted", "step": step}
    assert step >= max(r["step"] for r in read_metrics(run / "metrics.jsonl"))
    rerun = subprocess.run(
        [*command[:1], "num_steps=" + str(step + 10), *command[2:]],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert rerun.returncode == 0, rerun.stderr
    assert f"resuming {run} from step {step} of {step + 10}" in rerun.stdout
