"""Every mistake refused before a step is taken (issue 29, items 3-6 and 8): one typed schema of
the settings a user types, an explicit user-error type (a bug keeps its traceback), and
environment faults that leave the last good state and a resumable status."""

from __future__ import annotations

import errno
import stat
import sys
from pathlib import Path

import pytest
import torch

import gac.commands.cli
import gac.run.logging
from gac.data.demos import DemonstrationsError, load_demonstrations
from gac.errors import UserError
from gac.run.checkpoint import load_checkpoint, save_checkpoint
from gac.settings.validation import check_device, integer
from tests.workspaces.imitation_demos import save_reach_demonstrations

GRID = ["num_steps=20", "progress=false"]
REACH = ["env=mock_reach", "algo=sac", "experiment=smoke", "num_steps=150"]


def _train(monkeypatch, capsys, args: list[str], run: Path) -> tuple[int | None, list[str]]:
    """Run gac-train in-process; (exit code or None, stderr lines starting `error:`)."""
    monkeypatch.setattr(sys, "argv", ["gac-train", *args, f"hydra.run.dir={run}"])
    code = None
    try:
        gac.commands.cli.train()
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    return code, [line for line in err.splitlines() if line.startswith("error:")]


def _written(run: Path) -> list[str]:
    """Files gac wrote into `run` (Hydra's own empty job log aside)."""
    if not run.exists():
        return []
    return sorted(
        str(p.relative_to(run))
        for p in run.rglob("*")
        if p.is_file() and not (p.suffix == ".log" and p.stat().st_size == 0)
    )


@pytest.mark.parametrize(
    "args, message",
    [
        (["seed=1.5"], "seed must be an integer >= 0; got 1.5"),
        (["seed=-1"], "seed must be an integer >= 0; got -1"),
        (["seed=abc"], "seed must be an integer >= 0; got 'abc'"),
        (["num_threads=0"], "num_threads must be a positive integer; got 0"),
        (["num_threads=-2"], "num_threads must be a positive integer; got -2"),
        (["device=banana"], "device must be one of cpu, cuda"),
        (["progress=maybe"], "progress must be true, false or auto"),
        (["env.checkpoint_every_steps=0"], "env.checkpoint_every_steps must be a positive"),
        ([*REACH, "rl.batch_size=0"], "rl.batch_size must be a positive integer; got 0"),
        ([*REACH, "rl.batch_size=-3"], "rl.batch_size must be a positive integer; got -3"),
        ([*REACH, "rl.batch_size=abc"], "rl.batch_size must be a positive integer; got 'abc'"),
        ([*REACH, "rl.discount=1.5"], "rl.discount must be a number in (0.0, 1.0]"),
        ([*REACH, "rl.lr=-1"], "rl.lr must be a number in (0.0, inf]"),
        (["env=mock_reach", "algo=gac", "score=learned"], "score=learned is the generic"),
        (
            ["env=mock_reach", "algo=gac", "rl.batch_size=64", "score.batch_size=128"],
            "score.batch_size (128) must be <= rl.batch_size (64)",
        ),
        (
            ["env=cartpole_swingup", "algo=gac", "experiment=smoke", "score.guard.patience=0"],
            "score.guard.patience must be a positive integer; got 0",
        ),
        (
            ["env=mock_reach", "algo=gac", "algo.dmc.reward_update_until=500"],
            "the reward would never freeze: algo.dmc.reward_update_until=500 is step 500",
        ),
        (["env=mock_reach", "algo=gac", "demo_selection=best"], "demo_selection must be one of"),
    ],
)
def test_a_bad_setting_is_one_line_naming_the_key_before_anything_is_written(
    tmp_path, monkeypatch, capsys, args, message
) -> None:
    code, lines = _train(monkeypatch, capsys, [*GRID, *args], tmp_path / "r")
    assert code == 2 and len(lines) == 1 and message in lines[0], lines
    assert _written(tmp_path / "r") == []


@pytest.mark.parametrize(
    "args, message",
    [
        (["env=gridworld"], "env=gridworld is a tabular env: choose env=kw, kw_edu or kw_mil"),
        (["amounts=abc"], "amounts must be a list; got 'abc'"),
        (["amounts=[1000,x]"], "amounts[1] must be a number"),
        (
            ["scenarios=[housing]"],
            "scenarios: unknown housing; the scenarios are tuition, military",
        ),
        (["env.horizon=ten"], "env.horizon must be a positive integer; got 'ten'"),
        (["theta=/no/such/run"], "theta=/no/such/run: no theta.json there (use theta=true)"),
        (["progress=maybe"], "progress must be true, false or auto"),
        (["scenario=tuition"], "scenario: no such setting"),
    ],
)
def test_a_bad_counterfactual_request_is_one_line_and_writes_nothing(
    tmp_path, monkeypatch, capsys, args, message
) -> None:
    run = tmp_path / "cf"
    monkeypatch.setattr(sys, "argv", ["gac-counterfactual", *args, f"hydra.run.dir={run}"])
    with pytest.raises(SystemExit) as exit_:
        gac.commands.cli.counterfactual()
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error:")]
    assert exit_.value.code == 2 and len(lines) == 1 and message in lines[0], lines
    assert not run.exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (
            [
                "env=cartpole_swingup",
                "algo=gac",
                "experiment=smoke",
                "algo.dmc.reward_optimizer=rmsprop",
            ],
            "reward_optimizer must be one of adam, sgd; got 'rmsprop'",
        ),
        (
            ["env=kw_edu", "env.horizon=3", "algo=msm", "algo.kw.optimizer=foo"],
            "MSM optimizer must be one of",
        ),
    ],
)
def test_a_setting_an_algorithm_refuses_is_one_line(
    tmp_path, monkeypatch, capsys, args, message
) -> None:
    """Refused by the algorithm's constructor (a SettingError), not by the schema: still one
    `error:` line, exit 2, and no run files (Hydra's log of the set-up aside)."""
    code, lines = _train(monkeypatch, capsys, [*GRID, *args], tmp_path / "r")
    assert code == 2 and len(lines) == 1 and message in lines[0], lines
    assert set(_written(tmp_path / "r")) <= {"cli.log"}


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
def test_cuda_on_a_machine_without_it_is_a_user_error() -> None:
    with pytest.raises(UserError, match="device=cuda: CUDA is not available"):
        check_device("cuda")
    assert check_device("cpu") == torch.device("cpu")


def test_integers_are_integers() -> None:
    assert integer(100000.0, "n") == 100000 and integer(3, "n") == 3  # 1e5 on a command line
    for bad in (1.5, True, "3", float("nan"), 0):
        with pytest.raises(UserError, match="n must be a positive integer"):
            integer(bad, "n")


def test_a_bug_during_setup_keeps_its_traceback(tmp_path, monkeypatch, cli) -> None:
    def broken(*args, **kwargs):
        raise ValueError("a bug in our code")

    monkeypatch.setattr(gac.commands.cli, "make_workspace", broken)
    # Hydra prints the traceback and exits 1 (under a tracer such as coverage it re-raises;
    # the cli fixture then does what the interpreter would)
    out = cli("gac-train", [*GRID, f"hydra.run.dir={tmp_path / 'r'}"])
    err = out.stderr
    assert out.returncode == 1 and "Traceback" in err and "ValueError: a bug in our code" in err
    assert "error: a bug" not in err


def test_evaluate_q_gradient_rollouts_on_a_kw_run_is_a_user_error(tmp_path) -> None:
    from gac.workspace import NotAvailableError, make_workspace
    from tests.conftest import compose_train

    kw = ["env=kw_edu", "env.horizon=4", "env.exp_caps=2", "env.num_demos=50", "num_steps=2"]
    ws = make_workspace(compose_train([*kw, "algo=mle", "progress=false"]), tmp_path)
    with pytest.raises(NotAvailableError, match="q_gradient_rollouts"):
        ws.check_q_gradients(2)


def _write_unchecked(path: Path, demos) -> Path:
    """A demonstrations file as a foreign tool might write it (save_demonstrations would refuse)."""
    from gac.data.demos import FORMAT, VERSION

    save_checkpoint(path, {"format": FORMAT, "version": VERSION, **demos._asdict()})
    return path


def _demos_with(tmp_path: Path, **change) -> Path:
    demos = load_demonstrations(save_reach_demonstrations(tmp_path / "ok.pt", 1))
    return _write_unchecked(tmp_path / "bad.pt", demos._replace(**change))


def test_demonstrations_with_nan_returns_or_actions_outside_the_spec_are_refused(tmp_path):
    demos = load_demonstrations(save_reach_demonstrations(tmp_path / "ok.pt", 1))
    with pytest.raises(DemonstrationsError, match="episode_returns holds non-finite"):
        load_demonstrations(
            _demos_with(tmp_path, episode_returns=torch.full_like(demos.episode_returns, torch.nan))
        )
    with pytest.raises(DemonstrationsError, match="action lies outside the action spec"):
        load_demonstrations(_demos_with(tmp_path, action=demos.action * 0 + 3.0))
    assert issubclass(DemonstrationsError, UserError)


def test_a_full_disk_mid_run_is_one_line_and_the_run_resumes(tmp_path, monkeypatch, capsys):
    run = tmp_path / "r"
    args = ["num_steps=120", "progress=false"]
    real_log = gac.run.logging.MetricsLogger.log

    def log(self, metrics, step):
        if step >= 70:
            raise OSError(errno.ENOSPC, "No space left on device", str(self.jsonl_path))
        real_log(self, metrics, step)

    monkeypatch.setattr(gac.run.logging.MetricsLogger, "log", log)
    code, lines = _train(monkeypatch, capsys, args, run)
    assert code == 2 and len(lines) == 1 and "No space left on device" in lines[0], lines
    final = (run / "metrics.json").read_text()
    assert '"status": "interrupted"' in final
    assert not list(run.rglob("*.tmp")) and not list(run.rglob(".*.tmp"))
    assert load_checkpoint(run / "checkpoints" / "latest.pt")["step"] == 50  # the last good one
    monkeypatch.setattr(gac.run.logging.MetricsLogger, "log", real_log)
    code, lines = _train(monkeypatch, capsys, args, run)
    assert code is None and lines == []
    assert '"status": "finished"' in (run / "metrics.json").read_text()


def test_a_read_only_run_dir_is_one_line(tmp_path, monkeypatch, capsys) -> None:
    import gac.workspace

    def read_only(path, text):
        raise OSError(errno.EROFS, "Read-only file system", str(path))

    monkeypatch.setattr(gac.workspace, "atomic_write_text", read_only)
    code, lines = _train(monkeypatch, capsys, GRID, tmp_path / "r")
    assert code == 2 and len(lines) == 1 and "Read-only file system" in lines[0], lines


def test_run_files_share_one_mode(tmp_path, monkeypatch, capsys) -> None:
    code, _ = _train(monkeypatch, capsys, GRID, tmp_path / "r")
    assert code is None
    modes = {
        p.name: stat.S_IMODE(p.stat().st_mode)
        for p in (tmp_path / "r").iterdir()
        if p.is_file() and p.suffix in (".yaml", ".json", ".csv", ".jsonl")
    }
    assert len(set(modes.values())) == 1 and set(modes.values()) != {0o600}, modes


def test_gac_report_skips_an_unreadable_run_and_lists_it(tmp_path, monkeypatch, capsys) -> None:
    from gac.report import write_report

    for name in ("a", "b"):
        code, _ = _train(monkeypatch, capsys, GRID, tmp_path / "sweep" / name)
        assert code is None
    (tmp_path / "sweep" / "b" / "config.yaml").write_text("env: [unclosed\n")
    text = write_report(tmp_path / "sweep").read_text()
    assert "## Unreadable runs (skipped)" in text and str(tmp_path / "sweep" / "b") in text
    assert "(n=1)" in text  # the readable run is reported


@pytest.mark.parametrize("command", ["evaluate", "demos", "transfer", "report"])
def test_help_prints_usage(monkeypatch, capsys, command) -> None:
    monkeypatch.setattr(sys, "argv", [f"gac-{command}", "--help"])
    with pytest.raises(SystemExit) as exc:
        getattr(gac.commands.cli, command)()
    out = capsys.readouterr()
    assert exc.value.code == 0 and out.out.startswith(f"usage: `gac-{command}") and not out.err


@pytest.mark.parametrize("command", ["train", "counterfactual"])
def test_the_hydra_commands_help_is_a_page_naming_the_command(cli, command) -> None:
    out = cli(f"gac-{command}", ["--help"])
    assert out.returncode == 0 and out.stdout.startswith(f"gac-{command}: "), out.stdout[:200]
    assert "Usage: gac-" in out.stdout and "powered by Hydra" not in out.stdout
    assert len(out.stdout.splitlines()) <= 30


def test_gac_transfer_refuses_unknown_extra_keys_in_one_line(monkeypatch) -> None:
    with pytest.raises(UserError, match="Could not override 'no_such_key'"):
        gac.commands.cli.check_overrides(["env=mock_reach", "algo=transfer", "no_such_key=1"])
    gac.commands.cli.check_overrides(["env=mock_reach", "algo=transfer", "hydra.run.dir=x"])
