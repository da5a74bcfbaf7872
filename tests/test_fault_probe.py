"""The reliability probe of issue 29, repeated with real processes: each numbered failure of the
issue, tried again through the console scripts, now holds (integration tier)."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from gac.data.demos import load_demonstrations
from gac.run.checkpoint import load_checkpoint, save_checkpoint
from gac.run.logging import read_metrics
from tests.conftest import REPO
from tests.workspaces.imitation_demos import save_reach_demonstrations

pytestmark = pytest.mark.integration

BIN = Path(sys.executable).parent
GRID = ["progress=false"]
REACH_SAC = ["env=mock_reach", "algo=sac", "experiment=smoke"]
KW = ["env=kw_edu", "env.horizon=4", "env.exp_caps=2", "env.num_demos=50", "num_steps=2"]


def _cli(command: str, args: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(BIN / command), *args], capture_output=True, text=True, cwd=REPO, timeout=300,
        **kwargs,
    )  # fmt: skip


def _python(code: str) -> subprocess.CompletedProcess:
    """`code` in a fresh interpreter (to fake a fault of the machine around a real command)."""
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=300
    )


def _one_line(out: subprocess.CompletedProcess, code: int = 2) -> str:
    assert out.returncode == code, (out.returncode, out.stderr[-2000:])
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("error:")]
    assert len(errors) == 1 and "Traceback" not in out.stderr, out.stderr[-2000:]
    return errors[0]


def _train(run: Path, args: list[str]) -> subprocess.CompletedProcess:
    return _cli("gac-train", [*GRID, *args, f"hydra.run.dir={run}"])


@pytest.fixture(scope="module")
def gac_source(tmp_path_factory) -> Path:
    """A finished GAC smoke run on mock_reach, with its reward.pt."""
    root = tmp_path_factory.mktemp("source")
    demos = save_reach_demonstrations(root / "demos.pt", 2)
    run = root / "gac"
    out = _train(run, ["env=mock_reach", "algo=gac", "experiment=smoke", f"demos={demos}"])
    assert out.returncode == 0, out.stderr[-2000:]
    return run


def _copy_source(source: Path, to: Path) -> Path:
    import shutil

    shutil.copytree(source, to)
    return to


# ----- 1. one process per run directory -----------------------------------------------------
def test_1_a_second_process_on_a_run_dir_is_refused(tmp_path) -> None:
    run = tmp_path / "run"
    first = subprocess.Popen(
        [str(BIN / "gac-train"), *GRID, "num_steps=600", f"hydra.run.dir={run}"],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.time() + 120
    while not (run / ".lock").exists() and first.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    second = _train(run, ["num_steps=300"])
    _, first_err = first.communicate(timeout=300)
    assert first.returncode == 0, first_err[-2000:]
    assert "is in use by process" in _one_line(second)
    assert read_metrics(run / "metrics.jsonl")[-1]["step"] == 600
    assert json.loads((run / "metrics.json").read_text())["step"] == 600
    assert "num_steps: 600" in (run / "config.yaml").read_text()
    assert load_checkpoint(run / "checkpoints" / "latest.pt")["step"] == 600


# ----- 2. loading a file never runs it ------------------------------------------------------
class _Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_2_a_crafted_latest_pt_is_refused_unrun(tmp_path) -> None:
    run, marker = tmp_path / "run", tmp_path / "ran"
    assert _train(run, ["num_steps=60"]).returncode == 0
    torch.save({"step": 10, "payload": _Payload(marker)}, run / "checkpoints" / "latest.pt")
    assert "could run code" in _one_line(_train(run, ["num_steps=100"]))
    assert not marker.exists()


def test_2_a_reward_pt_naming_popen_is_refused_unrun(tmp_path, gac_source) -> None:
    source, marker = _copy_source(gac_source, tmp_path / "src"), tmp_path / "ran"
    state = load_checkpoint(source / "reward.pt")
    state.pop("kind", None)
    state["class"] = "subprocess.Popen"
    state["kwargs"] = {"args": ["touch", str(marker)]}
    save_checkpoint(source / "reward.pt", state)
    out = _cli("gac-transfer", [f"run={source}", "experiment=smoke", "num_steps=100",
                                f"hydra.run.dir={tmp_path / 't'}"])  # fmt: skip
    assert "names the reward 'subprocess.Popen'" in _one_line(out)
    assert not marker.exists()


# ----- 3. the error contract: one line, exit 2 ------------------------------------------------
@pytest.mark.parametrize(
    "args, message",
    [
        (["device=banana"], "device must be one of"),
        (["num_threads=-2"], "num_threads must be a positive integer"),
        ([*REACH_SAC, "rl.batch_size=-3"], "rl.batch_size must be a positive integer"),
        ([*REACH_SAC, "rl.batch_size=abc"], "rl.batch_size must be a positive integer"),
        ([*REACH_SAC, "rl.batch_size=0"], "rl.batch_size must be a positive integer"),  # 4.
        (["seed=1.5"], "seed must be an integer >= 0; got 1.5"),  # 5.
        (["num_threads=0"], "num_threads must be a positive integer; got 0"),  # 5.
        (["seed=-1"], "seed must be an integer >= 0; got -1"),  # 8.
    ]
    + ([] if torch.cuda.is_available() else [(["device=cuda"], "CUDA is not available")]),
)
def test_3_4_5_a_bad_setting_is_one_line_and_writes_nothing(tmp_path, args, message) -> None:
    run = tmp_path / "run"
    assert message in _one_line(_train(run, args))
    assert not (run / "config.yaml").exists() and not (run / "metrics.jsonl").exists()


def test_3_a_full_disk_is_one_line_with_a_resumable_status(tmp_path) -> None:
    run = tmp_path / "run"
    code = f"""
import errno, sys
import gac.commands.cli, gac.run.logging
real = gac.run.logging.MetricsLogger.log
def log(self, metrics, step):
    if step >= 70:
        raise OSError(errno.ENOSPC, "No space left on device", str(self.jsonl_path))
    real(self, metrics, step)
gac.run.logging.MetricsLogger.log = log
sys.argv = ["gac-train", "progress=false", "num_steps=120", "hydra.run.dir={run}"]
gac.commands.cli.train()
"""
    assert "No space left on device" in _one_line(_python(code))
    assert json.loads((run / "metrics.json").read_text())["status"] == "interrupted"
    assert not list(run.rglob("*.tmp"))
    assert _train(run, ["num_steps=120"]).returncode == 0  # resumes


def test_3_a_read_only_run_dir_is_one_line(tmp_path) -> None:
    run = tmp_path / "run"
    assert _train(run, ["num_steps=60"]).returncode == 0
    if os.geteuid() == 0:  # root writes through mode bits: fake the file system's answer
        code = f"""
import errno, os, sys
import gac.commands.cli
real = os.open
def ro(path, flags, *a, **k):
    if str(path).startswith("{run}") and flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT):
        raise OSError(errno.EROFS, "Read-only file system", str(path))
    return real(path, flags, *a, **k)
os.open = ro
sys.argv = ["gac-train", "progress=false", "num_steps=100", "hydra.run.dir={run}"]
gac.commands.cli.train()
"""
        out = _python(code)
    else:
        run.chmod(stat.S_IRUSR | stat.S_IXUSR)
        try:
            out = _train(run, ["num_steps=100"])
        finally:
            run.chmod(0o755)
    assert "Read-only file system" in _one_line(out) or "Permission denied" in _one_line(out)
    assert load_checkpoint(run / "checkpoints" / "latest.pt")["step"] == 60


@pytest.mark.parametrize(
    "change, message",
    [
        ({"kwargs": {"obs_dim": 2, "action_dim": 1, "width": 3}}, "unknown ['width']"),
        ({"nan": True}, "= nan (not finite)"),  # 4.: not a divergence
    ],
)
def test_3_4_a_reward_pt_that_does_not_fit_is_one_line(tmp_path, gac_source, change, message):
    source = _copy_source(gac_source, tmp_path / "src")
    state = load_checkpoint(source / "reward.pt")
    if change.pop("nan", False):
        next(iter(state["state_dict"].values())).view(-1)[0] = float("nan")
    state.update(change)
    save_checkpoint(source / "reward.pt", state)
    out = _cli("gac-transfer", [f"run={source}", "experiment=smoke", "num_steps=100",
                                f"hydra.run.dir={tmp_path / 't'}"])  # fmt: skip
    assert message in _one_line(out)
    assert not (tmp_path / "t" / "metrics.json").exists()


def test_3_gac_transfer_refuses_unknown_extra_keys(tmp_path, gac_source) -> None:
    out = _cli("gac-transfer", [f"run={gac_source}", "no_such_key=1",
                                f"hydra.run.dir={tmp_path / 't'}"])  # fmt: skip
    assert "Could not override 'no_such_key'" in _one_line(out)


def test_3_gac_report_skips_a_malformed_config(tmp_path) -> None:
    for name in ("a", "b"):
        assert _train(tmp_path / "sweep" / name, ["num_steps=20"]).returncode == 0
    (tmp_path / "sweep" / "b" / "config.yaml").write_text("env: [unclosed\n")
    out = _cli("gac-report", [str(tmp_path / "sweep")])
    assert out.returncode == 0, out.stderr[-2000:]
    assert "Unreadable runs (skipped)" in out.stdout and "(n=1)" in out.stdout


def _write_unchecked(path: Path, demos) -> Path:
    """A demonstrations file as a foreign tool might write it (save_demonstrations would refuse)."""
    from gac.data.demos import FORMAT, VERSION

    save_checkpoint(path, {"format": FORMAT, "version": VERSION, **demos._asdict()})
    return path


# ----- 5. demonstrations are checked ------------------------------------------------------------
@pytest.mark.parametrize("field", ["episode_returns", "action"])
def test_5_bad_demonstrations_are_refused(tmp_path, field) -> None:
    demos = load_demonstrations(save_reach_demonstrations(tmp_path / "ok.pt", 1))
    bad = {"episode_returns": demos.episode_returns * float("nan"), "action": demos.action + 5}
    path = _write_unchecked(tmp_path / "bad.pt", demos._replace(**{field: bad[field]}))
    args = ["env=mock_reach", "algo=gac", "experiment=smoke", f"demos={path}"]
    assert str(path) in _one_line(_train(tmp_path / "run", args))


# ----- 6. a bug keeps its traceback; KW's evaluate ---------------------------------------------
def test_6_a_bug_during_setup_keeps_its_traceback(tmp_path) -> None:
    run = tmp_path / "run"
    code = f"""
import sys
import gac.commands.cli
def broken(*args, **kwargs):
    raise ValueError("a bug in our code")
gac.commands.cli.make_workspace = broken
sys.argv = ["gac-train", "progress=false", "hydra.run.dir={run}"]
gac.commands.cli.train()
"""
    out = _python(code)
    assert out.returncode == 1 and "Traceback" in out.stderr and "error: a bug" not in out.stderr


def test_6_evaluate_q_gradient_rollouts_on_a_kw_run_is_one_line(tmp_path) -> None:
    run = tmp_path / "kw"
    assert _train(run, [*KW, "algo=mle"]).returncode == 0
    out = _cli("gac-evaluate", [f"run={run}", "num_episodes=2", "q_gradient_rollouts=2"])
    assert "q_gradient_rollouts= is for GAC runs on DMC envs" in _one_line(out)


# ----- 7. one torch thread by default ---------------------------------------------------------
def test_7_num_threads_defaults_to_one(tmp_path) -> None:
    assert _train(tmp_path / "run", ["num_steps=20"]).returncode == 0
    assert "num_threads: 1\n" in (tmp_path / "run" / "config.yaml").read_text()


# ----- 8. usage on --help; one file mode ----------------------------------------------------------
@pytest.mark.parametrize("command", ["gac-evaluate", "gac-demos", "gac-transfer", "gac-report"])
def test_8_help_prints_usage(command) -> None:
    out = _cli(command, ["--help"])
    assert out.returncode == 0 and out.stdout.startswith(f"usage: `{command}") and not out.stderr


def test_8_run_files_share_one_mode(tmp_path) -> None:
    run = tmp_path / "run"
    assert _train(run, ["num_steps=20"]).returncode == 0
    modes = {
        p.name: stat.S_IMODE(p.stat().st_mode)
        for p in run.iterdir()
        if p.suffix in (".yaml", ".json", ".csv", ".jsonl")
    }
    assert len(set(modes.values())) == 1, modes
