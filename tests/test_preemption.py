"""Preemption-safe runs: SIGTERM / SIGUSR1 make a run checkpoint at its next consistent point
and exit 143 (`status: preempted`); the rerun resumes and ends as an uninterrupted run (a DMC
run mid-episode in detail: tests/workspaces/test_preempt_mid_episode.py)."""

from __future__ import annotations

import json
import signal
import subprocess

import pytest

from gac.run.checkpoint import load_checkpoint
from gac.run.logging import read_metrics
from gac.run.preemption import PREEMPTED_EXIT, Preempted, PreemptionGuard
from gac.workspace import make_workspace
from tests.conftest import KW, KW_SCIPY, REPO, SMOKE, compose_train, records, signal_real_run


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
        if step == 120:  # mid-episode: the run stops at the next step, keeping the episode
            signal.raise_signal(signal.SIGTERM)
        return update(batch, step)

    ws.agent.update = signal_midway
    with pytest.raises(Preempted) as exc:
        ws.train()
    assert exc.value.step == 121 and exc.value.signum == signal.SIGTERM
    assert load_checkpoint(tmp_path / "run" / "checkpoints" / "latest.pt")["step"] == 121
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["status"] == "preempted"
    resumed = make_workspace(compose_train(SMOKE), tmp_path / "run").train()
    assert resumed == full
    assert records(tmp_path / "run") == records(tmp_path / "full")  # no duplicates either


@pytest.mark.integration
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
    proc, _ = signal_real_run(command, run, sig, past_step=0, timeout=120)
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


KW_SCIPY_BUDGET = {"mle": 200, "msm": 40, "msm_powell": 40}  # mle converges before 200


@pytest.mark.integration  # three KW runs to convergence, each twice
@pytest.mark.parametrize("algo", sorted(KW_SCIPY))
def test_an_lbfgs_or_msm_run_checkpoints_while_it_runs_and_resumes(tmp_path, algo) -> None:
    """The bug this guards: L-BFGS (mle) and MSM's optimizer ran whole inside scipy and only then
    handed over their iterates, so a long run wrote no checkpoint and ignored SIGTERM."""
    cfg = compose_train([*KW, *KW_SCIPY[algo], f"num_steps={KW_SCIPY_BUDGET[algo]}"])
    full = make_workspace(cfg, tmp_path / "full").train()
    run = tmp_path / "run"
    ws = make_workspace(cfg, run)
    seen: dict[str, int] = {}

    def signal_at_the_first_checkpoint(evaluate):
        def wrapped(theta):
            ckpt = run / "checkpoints" / "latest.pt"
            if ckpt.exists() and not seen:  # written mid-run, while the optimizer waits
                seen["step"] = load_checkpoint(ckpt)["step"]
                signal.raise_signal(signal.SIGTERM)
            return evaluate(theta)

        return wrapped

    if algo == "mle":
        ws.estimator.objective = signal_at_the_first_checkpoint(ws.estimator.objective)
    else:
        msm = ws.estimator.msm  # every criterion evaluation goes through its weighted gaps
        msm.weighted_gaps = signal_at_the_first_checkpoint(msm.weighted_gaps)
    with pytest.raises(Preempted) as exc:
        ws.train()
    assert seen["step"] >= 2 and exc.value.step in (seen["step"], seen["step"] + 1)
    assert exc.value.step < full["step"]  # stopped at the next iterate, not the end
    assert load_checkpoint(run / "checkpoints" / "latest.pt")["step"] == exc.value.step
    assert json.loads((run / "metrics.json").read_text())["status"] == "preempted"
    resumed = make_workspace(cfg, run).train()  # the optimizer restarts from the checkpoint
    steps = [r["step"] for r in read_metrics(run / "metrics.jsonl")]
    assert steps == sorted(set(steps)) and steps[-1] == resumed["step"]
    assert json.loads((run / "metrics.json").read_text())["status"] == "finished"
    if algo == "mle":  # the restarted L-BFGS reaches the same optimum
        assert resumed["eval/log_likelihood"] == pytest.approx(full["eval/log_likelihood"], 1e-4)
    else:
        assert resumed["step"] == full["step"] == 40  # the budget, in steps
