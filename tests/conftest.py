"""Shared helpers: compose the real Hydra configs (conf/) the way `gac-train` does, run a console
entry point in this process, and the small configs and helpers several test modules use.

Tiers (pyproject.toml, Makefile): `make test` runs everything not marked `integration`, `slow`
or `gpu`; `make test-all` adds `integration` (real subprocesses, launchers, preemption and
requeue, transfer end to end, the KW identification runs and coverage replications, pixel
trainings, wandb) and `slow`."""

from __future__ import annotations

import copy
import json
import logging
import os
import subprocess
import sys
import time
import traceback
from collections import defaultdict
from importlib.metadata import entry_points
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig, OmegaConf

import gac  # noqa: F401  (registers the config resolvers, as gac-train does)
from gac.data.demos import Demonstrations
from gac.data.replay import ReplayBuffer
from gac.run.logging import read_metrics
from gac.run.threads import set_blas_threads

REPO = Path(__file__).resolve().parent.parent
CONF_DIR = str(REPO / "conf")
BIN = REPO / ".venv" / "bin"

# ----- shared configs ---------------------------------------------------------------------------
# smoke-sized SAC run on the mock task: 50-step episodes, checkpoints at steps 100, 200, ...
SMOKE = ["env=mock_reach", "algo=sac", "experiment=smoke", "num_steps=300", "progress=false"]
# a tiny Keane-Wolpin problem (3 periods, 30 agents) for the resume and preemption tests
KW = ["env=kw_edu", "env.horizon=3", "env.num_demos=30", "env.eval_every_steps=2", "progress=false"]
# The KW estimators whose optimizer is scipy's (L-BFGS, least squares, Powell), paused by
# gac.estimation.optim.stepwise.
KW_SCIPY = {
    "mle": ["algo=mle", "algo.kw.std_errors=false", "env.free=nonpec"],
    "msm": ["algo=msm", "algo.kw.evals_per_step=5", "algo.kw.num_boot=20"],
    "msm_powell": ["algo=msm", "algo.kw.optimizer=powell", "algo.kw.evals_per_step=5",
                   "algo.kw.num_boot=20"],
}  # fmt: skip
# the SAC learner of the imitation agents' unit tests
SAC_SMALL = {"hidden_dim": 32, "hidden_depth": 2}
# GAC's score learner (the score group's keys) at a unit test's size
SCORE = {
    "name": "learned",
    "hidden_dim": 64,
    "hidden_depth": 2,
    "lr_q_gradient": 1e-3,
    "alpha_g": 0.05,
    "num_q_updates": 1,
    "batch_size": 64,
    "use_score_net": False,
    "num_indicators": 2,
    "reward_grad": "auto",
    "discount": 0.9,
}


_COMPOSED: dict[tuple[str, ...], DictConfig] = {}


def compose_train(overrides: list[str]) -> DictConfig:
    """The `gac-train` config for `overrides`, without the hydra section. Composing takes a
    fifth of a second and many tests compose the same overrides: each list is composed once
    per session, and every call gets its own deep copy."""
    key = tuple(overrides)
    if key not in _COMPOSED:
        with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
            _COMPOSED[key] = compose(config_name="train", overrides=list(overrides))
    return copy.deepcopy(_COMPOSED[key])


def random_replay(num: int = 256, seed: int = 0) -> ReplayBuffer:
    """Uniformly random mock_reach-shaped transitions (obs [2], action [1])."""
    rng = np.random.default_rng(seed)
    replay = ReplayBuffer((2,), 1, num)
    for _ in range(num):
        obs = rng.uniform(-1, 1, 2).astype(np.float32)
        replay.add(obs, rng.uniform(-1, 1, 1).astype(np.float32), 0.0, obs, 1.0)
    return replay


def pixel_demos(
    n: int = 24, obs_shape: tuple[int, ...] = (6, 32, 32), env: str = "test"
) -> Demonstrations:
    """One episode of `n` random uint8 frames with random actions (a schema-valid file); the
    default shape is two stacked 32x32 RGB frames."""
    gen = torch.Generator().manual_seed(0)
    frames = torch.randint(0, 256, (n + 1, *obs_shape), generator=gen, dtype=torch.uint8)
    action = torch.rand(n + 1, 1, generator=gen) * 2 - 1
    return Demonstrations(
        env_name=env,
        obs=frames[:-1],
        action=action[:-1],
        reward=torch.zeros(n),
        next_obs=frames[1:],
        next_action=action[1:],
        discount=torch.ones(n),
        episode_lengths=torch.tensor([n]),
        episode_returns=torch.tensor([0.0], dtype=torch.float64),
        metadata={"from_pixels": True},
    )


def records(run_dir: Path) -> list[dict]:
    """A run's metrics.jsonl without wall-clock keys."""
    return [
        {k: v for k, v in r.items() if k != "train/steps_per_second"}
        for r in read_metrics(run_dir / "metrics.jsonl")
    ]


def eval_returns_by_hand(ws, step: int, num_episodes: int) -> list[float]:
    """The returns a DMC workspace's `run_eval(num_episodes, step)` should log, recomputed with a
    plain loop: deterministic actions in a fresh env seeded like the evaluation at `step`."""
    from gac.workspaces.dmc import EVAL_SEED_OFFSET

    env = ws.make_env(int(ws.cfg.seed) + EVAL_SEED_OFFSET + step)
    returns = []
    for _ in range(num_episodes):
        time_step, total = env.reset(), 0.0
        while not time_step.last():
            time_step = env.step(ws.agent.act(time_step.observation, eval_mode=True))
            total += float(time_step.reward)
        returns.append(total)
    return returns


def make_run(
    sweep: Path,
    name: str,
    final: dict | None,
    records: tuple[dict, ...] | list[dict] = (),
    env: str = "gridworld",
    algo: str = "maxent",
    seed: int = 0,
) -> Path:
    """A fake run directory: config.yaml, metrics.json (`final`, none if None), metrics.jsonl."""
    run = sweep / name
    (run / ".hydra").mkdir(parents=True)
    cfg = {"env": {"name": env, "family": "tabular"}, "algo": {"name": algo}, "seed": seed}
    OmegaConf.save(cfg, run / "config.yaml")
    OmegaConf.save({"hydra_only": True}, run / ".hydra" / "config.yaml")
    if final is not None:
        (run / "metrics.json").write_text(json.dumps(final))
    (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return run


# ----- console scripts ----------------------------------------------------------------------------
@pytest.fixture
def console_script():
    """Path of an installed console script (gac-train, ...), from the venv running the tests."""

    def path(name: str) -> str:
        candidate = Path(sys.executable).parent / name
        return str(candidate if candidate.exists() else BIN / name)

    return path


class CliResult(NamedTuple):
    """What a console script's process would give: exit code, stdout, stderr (the names of
    `subprocess.CompletedProcess`, so one assertion helper reads both)."""

    returncode: int
    stdout: str
    stderr: str


def flush_log_handlers(handler_refs=()) -> None:
    """`logging.shutdown` without the closing: flush the (weakly referenced) handlers and leave
    their streams open."""
    for ref in handler_refs:
        try:
            if (handler := ref()) is not None:
                handler.flush()
        except (OSError, ValueError):
            pass


@pytest.fixture(autouse=True)
def _keep_log_streams_open(monkeypatch):
    """Every in-process gac command runs Hydra's logging set-up, whose `logging.shutdown` closes
    each live handler, absl's (from dm_control) among them, and with it the stream pytest
    captures: in tests it only flushes."""
    monkeypatch.setattr(logging, "shutdown", flush_log_handlers)


@pytest.fixture
def cli(monkeypatch, capsys):
    """Run a console script's entry point (pyproject's [project.scripts]) in this process:
    `cli("gac-train", [args], cwd=None, env=None) -> CliResult`. sys.argv, the working directory
    and the environment are set for the call; an exit becomes its code, an uncaught exception
    code 1 with its traceback on stderr, as the interpreter would. Hydra's logging set-up
    (gac-train, gac-counterfactual) is undone after each call (and `_keep_log_streams_open`
    keeps it from closing other handlers' streams)."""
    scripts = {ep.name: ep for ep in entry_points(group="console_scripts")}

    def run(
        name: str, args: list[str], cwd: Path | None = None, env: dict[str, str] | None = None
    ) -> CliResult:
        main = scripts[name].load()
        capsys.readouterr()
        with monkeypatch.context() as patch:
            patch.setattr(sys, "argv", [name, *map(str, args)])
            if cwd is not None:
                patch.chdir(cwd)
            for key, value in (env or {}).items():
                patch.setenv(key, value)
            root = logging.getLogger()
            handlers, level = root.handlers[:], root.level
            code = 0
            try:
                main()
            except SystemExit as exc:
                if isinstance(exc.code, str):
                    print(exc.code, file=sys.stderr)
                code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
            except Exception:  # noqa: BLE001  (a bug: the interpreter prints it and exits 1)
                traceback.print_exc()
                code = 1
            finally:
                for handler in root.handlers:
                    if handler not in handlers:
                        handler.close()
                root.handlers[:] = handlers
                root.setLevel(level)
        out = capsys.readouterr()
        return CliResult(code, out.out, out.err)

    return run


@pytest.fixture(params=["in_process", pytest.param("subprocess", marks=pytest.mark.integration)])
def command(request, cli, console_script):
    """A console script run both ways: in this process (the fast tier, as `cli`) and, in the
    integration tier, as the installed script in a child process (`subprocess.run`). Same
    signature and result fields; one test per console script uses it."""
    if request.param == "in_process":
        return cli

    def run(
        name: str, args: list[str], cwd: Path | None = None, env: dict[str, str] | None = None
    ) -> subprocess.CompletedProcess:
        return subprocess.run(
            [console_script(name), *map(str, args)],
            capture_output=True,
            text=True,
            cwd=cwd,
            env={**os.environ, **(env or {})},
            timeout=300,
        )

    return run


def one_error_line(out, code: int = 2) -> str:
    """The one `error: ...` line of a command that failed with `code`, and no traceback."""
    assert out.returncode == code, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    return lines[0]


# ----- the test process ---------------------------------------------------------------------------
@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Tests run tiny networks: one intra-op thread is fastest and does not oversubscribe a
    shared 2-core machine (with the default count and a loaded CPU some ran 20x slower)."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(autouse=True, scope="session")
def _one_blas_thread():
    """And one OpenBLAS thread under numpy/scipy (gac.run.threads: its default threads spin
    against other jobs on a loaded machine)."""
    set_blas_threads(1)
    yield


@pytest.fixture(autouse=True)
def _quiet_wandb(monkeypatch):
    monkeypatch.setenv("WANDB_MODE", os.environ.get("WANDB_MODE", "offline"))


# ----- where the time goes: `--durations-by-file` (make test-durations) ----------------------------
def pytest_addoption(parser):
    parser.addoption(
        "--durations-by-file",
        action="store_true",
        help="after the run, a table of the seconds per test file and tier",
    )


_SECONDS: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
_TIERS = ("fast", "integration", "slow")


def _tier(item) -> str:
    for marker in ("slow", "integration"):
        if item.get_closest_marker(marker) is not None:
            return marker
    return "fast"


def pytest_collection_modifyitems(config, items):
    for item in items:
        item.user_properties.append(("tier", _tier(item)))


def pytest_runtest_logreport(report):
    tier = dict(report.user_properties).get("tier", "fast")
    _SECONDS[report.nodeid.split("::")[0]][tier] += report.duration


def pytest_terminal_summary(terminalreporter, config):
    if not config.getoption("--durations-by-file") or not _SECONDS:
        return
    write = terminalreporter.write_line
    terminalreporter.section("seconds per file (setup + call + teardown), by tier")
    write(f"{'total':>8} {'fast':>8} {'integr.':>8} {'slow':>8}  file")
    totals = dict.fromkeys(_TIERS, 0.0)
    for path, tiers in sorted(_SECONDS.items(), key=lambda kv: -sum(kv[1].values())):
        cells = " ".join(f"{tiers.get(t, 0.0):8.1f}" for t in _TIERS)
        write(f"{sum(tiers.values()):8.1f} {cells}  {path}")
        for t in _TIERS:
            totals[t] += tiers.get(t, 0.0)
    cells = " ".join(f"{totals[t]:8.1f}" for t in _TIERS)
    write(f"{sum(totals.values()):8.1f} {cells}  (all files)")


def signal_real_run(
    command: list[str], run: Path, sig: int, past_step: int = 0, timeout: float = 180.0
) -> tuple[subprocess.Popen, float]:
    """Start `command` (a console script writing into `run`), wait until its metrics.jsonl
    logs a step above `past_step` (or it exits, or `timeout` s pass) and send it `sig`;
    returns the process and the monotonic time the signal was sent."""
    proc = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if any(r["step"] > past_step for r in read_metrics(run / "metrics.jsonl")):
            break
        time.sleep(0.2)
    sent = time.monotonic()
    proc.send_signal(sig)
    return proc, sent
