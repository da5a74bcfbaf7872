"""One process per run directory (issue 29, item 1): a second run on a directory in use is
refused in one line, writing nothing; the lock goes with its process, however it ends."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import gac.commands.cli
from gac.run.run_dir import LOCK_FILE
from gac.run.run_lock import RunLock, RunLockedError
from gac.workspace import make_workspace
from tests.conftest import compose_train

GRID = ["num_steps=20", "progress=false"]


def _snapshot(run_dir: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p.relative_to(run_dir)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in sorted(run_dir.rglob("*"))
        if p.is_file() and p.name != LOCK_FILE
    }


def test_a_second_lock_on_a_run_dir_is_refused_naming_the_holder(tmp_path) -> None:
    with RunLock(tmp_path / "run"):
        with pytest.raises(RunLockedError, match=f"in use by process {os.getpid()}"):
            RunLock(tmp_path / "run").acquire()
    assert not (tmp_path / "run" / LOCK_FILE).exists()  # released: the file goes
    assert not (tmp_path / "run").exists()  # the lock made the dir, the run left it empty
    with RunLock(tmp_path / "run"):
        pass


def test_the_lock_of_a_killed_process_is_taken_over(tmp_path) -> None:
    run = tmp_path / "run"
    code = (
        "import sys, time; from gac.run.run_lock import RunLock; "
        f"RunLock({str(run)!r}).acquire(); print('held', flush=True); time.sleep(60)"
    )
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "held"
        with pytest.raises(RunLockedError, match=f"process {child.pid}"):
            RunLock(run).acquire()
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    assert (run / LOCK_FILE).exists()  # left behind by SIGKILL, but no longer locked
    with RunLock(run):
        pass


def test_a_second_workspace_on_a_run_dir_in_use_writes_nothing(tmp_path) -> None:
    first = make_workspace(compose_train(GRID), tmp_path)
    first.train()  # a finished run ...
    first.prepare()
    first.lock.acquire()  # ... held again, as a resumed run would hold it
    before = _snapshot(tmp_path)
    second = make_workspace(compose_train([*GRID[:-1], "num_steps=30"]), tmp_path)
    with pytest.raises(RunLockedError):
        second.train()
    assert _snapshot(tmp_path) == before
    first.release()
    second.train()  # free again: the extension runs
    assert not (tmp_path / LOCK_FILE).exists()


def test_the_lock_is_released_when_the_run_fails(tmp_path) -> None:
    ws = make_workspace(compose_train(GRID), tmp_path)

    def boom() -> dict:
        raise RuntimeError("a bug")

    ws.train_loop = boom
    with pytest.raises(RuntimeError, match="a bug"):
        ws.train()
    assert not ws.lock.held
    with RunLock(tmp_path):
        pass


def test_gac_train_on_a_locked_run_dir_is_one_line_exit_2(tmp_path, monkeypatch, capsys) -> None:
    run = tmp_path / "run"
    argv = ["gac-train", *GRID, f"hydra.run.dir={run}"]
    with RunLock(run):
        monkeypatch.setattr(sys, "argv", argv)
        with pytest.raises(SystemExit) as exc:
            gac.commands.cli.train()
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "is in use by process" in err[0]
    # nothing but Hydra's own job log, which it opens before gac's code runs (left empty)
    assert [(name, size) for name, (size, _) in _snapshot(run).items()] in ([], [("cli.log", 0)])
    monkeypatch.setattr(sys, "argv", argv)
    gac.commands.cli.train()  # once released, the same command runs
    assert (run / "metrics.json").is_file() and not (run / LOCK_FILE).exists()
