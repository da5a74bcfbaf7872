"""Thin console entry points: resolve the run dir, build a Workspace, run it.

`gac-train` is a Hydra app (config groups env/, algo/, score/, rl/, logger/, experiment/).
The other commands take `key=value` arguments and act on an existing run directory.

Every command reports a user error (a bad value or option, a missing or mismatched file, a run
directory of another config) as one line `error: <message>` on stderr with exit code 2, and a
diverged run as `error: run diverged at step N: <quantity> = nan` with exit code 3;
`GAC_DEBUG=1` shows their tracebacks. Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import inspect
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import InstantiationException
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import MissingMandatoryValue

from gac.errors import DivergenceError, UserError
from gac.run.checkpoint import atomic_write_text
from gac.run.preemption import PREEMPTED_EXIT, Preempted
from gac.run.run_dir import (
    EVALUATION_FILE,
    HYDRA_CONFIG,
    HYDRA_DIR,
    HYDRA_OVERRIDES,
    HYDRA_SETTINGS,
    PIXEL_DEMOS_FILE,
    STATE_DEMOS_FILE,
    read_run_config,
)
from gac.run.run_lock import RunLock
from gac.settings.conf_dir import CONF_DIR
from gac.settings.preflight import check_counterfactual_request, check_request, override_keys
from gac.settings.validation import integer, validate_config
from gac.workspace import ENVIRONMENT_ERRNOS, Workspace, make_workspace

# gac/conf: the repo's conf/, shipped in the package
USER_ERROR_EXIT, DIVERGED_EXIT = 2, 3


def fail(message: str, code: int = USER_ERROR_EXIT) -> None:
    """Print `error: <message>` to stderr and exit with `code`."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(code)


def _debug() -> bool:
    return os.environ.get("GAC_DEBUG", "") not in ("", "0")


def run_reporting_errors(fn: Callable[[], Any], setup: bool = True) -> Any:
    """Run `fn`; a `UserError` (raised by validation and by the checks of files and options), a
    missing `???` value, an environment fault (`ENVIRONMENT_ERRNOS`) and divergence become one
    line and an exit code, unless GAC_DEBUG is set. Anything else is a bug: its traceback
    shows. (`setup` is kept for callers; both phases expect the same types.)"""
    try:
        return fn()
    except Preempted as exc:
        print(f"preempted: {exc}", file=sys.stderr)
        if exc.previous_handler is not None:  # e.g. submitit's: requeues the job
            exc.previous_handler(exc.signum, None)
        raise SystemExit(PREEMPTED_EXIT) from None
    except DivergenceError as exc:
        if _debug():
            raise
        fail(str(exc), DIVERGED_EXIT)
    except InstantiationException as exc:  # Hydra's wrapper around an algorithm's own error
        if _debug() or not isinstance(exc.__cause__, UserError | MissingMandatoryValue):
            raise
        fail(_describe(exc.__cause__))
    except (UserError, MissingMandatoryValue) as exc:
        if _debug():
            raise
        fail(_describe(exc))
    except OSError as exc:
        if _debug() or exc.errno not in ENVIRONMENT_ERRNOS:
            raise
        fail(_describe_os_error(exc))


def _describe_os_error(exc: OSError) -> str:
    where = f": {exc.filename}" if exc.filename else ""
    return f"{exc.strerror or exc}{where} (nothing was lost: rerun the command to resume)"


def _describe(exc: BaseException) -> str:
    """One line for a user error: a missing config value names its key."""
    if isinstance(exc, MissingMandatoryValue):
        return (
            f"the config value {exc.full_key} is missing (`???`): give it, e.g. {exc.full_key}=..."
        )
    return str(exc)


# ----- gac-train ----------------------------------------------------------------------------
def share_cores(cfg: DictConfig, hydra_cfg: DictConfig) -> None:
    """Under a parallel launcher (joblib: several jobs in one machine), give each job
    cores // n_jobs torch threads unless num_threads is set, so jobs x threads <= cores."""
    launcher = str(OmegaConf.select(hydra_cfg, "launcher._target_", default=""))
    if "joblib" not in launcher.lower() or cfg.get("num_threads") is not None:
        return
    cores = os.cpu_count() or 1
    n_jobs = int(OmegaConf.select(hydra_cfg, "launcher.n_jobs", default=-1) or -1)
    n_jobs = cores if n_jobs < 1 else n_jobs
    cfg.num_threads = max(1, cores // n_jobs)


def write_hydra_files(run_dir: Path, cfg: DictConfig) -> None:
    """Hydra's own record of the run (`.hydra/config.yaml` unresolved, `overrides.yaml`,
    `hydra.yaml`), written by us after the run directory's checks: train.yaml sets
    `hydra.output_subdir: null`, so Hydra writes nothing into a run directory before them."""
    hydra_cfg = HydraConfig.get()
    out = run_dir / HYDRA_DIR
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / HYDRA_CONFIG, OmegaConf.to_yaml(cfg))
    overrides = OmegaConf.to_container(hydra_cfg.overrides.task)
    atomic_write_text(out / HYDRA_OVERRIDES, OmegaConf.to_yaml(overrides))
    atomic_write_text(out / HYDRA_SETTINGS, OmegaConf.to_yaml({"hydra": hydra_cfg}))


FAILED_JOBS_FILE = "failed_jobs.txt"  # in the sweep directory: a line per failed job


def record_failed_job(sweep_dir: Path, line: str) -> None:
    """Append `line` to the sweep's failed-jobs file (one short write: atomic on POSIX), so the
    sweep's parent process learns of a failure in a job that ran in another process (joblib,
    submitit)."""
    sweep_dir.mkdir(parents=True, exist_ok=True)
    with open(sweep_dir / FAILED_JOBS_FILE, "a", encoding="utf-8") as f:
        f.write(line.replace("\n", " ") + "\n")


class FailedJobsCallback(Callback):
    """Hydra callback in the sweep's parent process (conf/train.yaml `hydra.callbacks`): clears
    the failed-jobs file when a sweep starts (a rerun resumes the same directory) and reads it
    when the sweep ends, for `train` to report the failures and exit 2."""

    failures: list[str] = []

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        FailedJobsCallback.failures = []
        (Path(config.hydra.sweep.dir) / FAILED_JOBS_FILE).unlink(missing_ok=True)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        path = Path(config.hydra.sweep.dir) / FAILED_JOBS_FILE
        lines = path.read_text(encoding="utf-8").splitlines() if path.is_file() else []
        FailedJobsCallback.failures = [line for line in lines if line.strip()]


@hydra.main(config_path=CONF_DIR, config_name="train", version_base="1.3")
def _train(cfg: DictConfig) -> dict[str, Any] | None:
    hydra_cfg = HydraConfig.get()
    run_dir = Path(hydra_cfg.runtime.output_dir)
    multirun = hydra_cfg.mode == RunMode.MULTIRUN

    def setup() -> Workspace:
        lock = RunLock(run_dir)  # first: a refused run builds nothing (no env's log lines)
        lock.acquire()
        try:
            validate_config(cfg, override_keys(list(hydra_cfg.overrides.task)))
            share_cores(cfg, hydra_cfg)
            workspace = make_workspace(cfg, run_dir)
            workspace.lock = lock  # held until the run ends; prepare() checks a checkpoint's
            workspace.prepare()  # config before anything is written
            write_hydra_files(run_dir, cfg)
        except BaseException:
            lock.release()
            raise
        return workspace

    try:
        workspace = run_reporting_errors(setup, setup=True)
        metrics = run_reporting_errors(workspace.train, setup=False)
    except SystemExit as exc:
        # A failed job (a user error, a divergence) lets the sweep go on; any other exit is a
        # preemption's and ends the job: 143, or the replaced handler's own (submitit exits 144
        # locally, -1 on Slurm, for its launcher to requeue the job).
        if not multirun or exc.code not in (USER_ERROR_EXIT, DIVERGED_EXIT):
            raise
        record_failed_job(Path(hydra_cfg.sweep.dir), f"{run_dir} (exit {exc.code})")
        return None  # the sweep goes on
    print(f"run dir: {run_dir}")
    print(json.dumps(metrics, indent=2, default=float))
    return metrics


def train() -> None:
    """`gac-train [overrides]`: compose the config and run the job (or the sweep with -m); a bad
    request is refused in one line before Hydra starts (`gac.settings.preflight`)."""
    FailedJobsCallback.failures = []
    argv = sys.argv[1:]
    if not any(a.startswith("-") and a not in ("-m", "--multirun") for a in argv):
        overrides = [a for a in argv if a not in ("-m", "--multirun")]
        run_reporting_errors(lambda: check_request(CONF_DIR, overrides))
    _train()
    failed = FailedJobsCallback.failures
    if failed:
        print(f"error: {len(failed)} job(s) failed:", file=sys.stderr)
        for job in failed:
            print(f"  {job}", file=sys.stderr)
        raise SystemExit(USER_ERROR_EXIT)


# ----- commands on a run directory ------------------------------------------------------------
def parse_args(argv: list[str], required: tuple[str, ...], defaults: dict[str, Any]) -> DictConfig:
    """`key=value` arguments over `defaults`; unknown keys and missing required ones are
    UserErrors naming them."""
    bad = [a for a in argv if "=" not in a]
    if bad:
        raise UserError(f"arguments must be key=value; got {' '.join(bad)}")
    args = OmegaConf.from_dotlist(argv)
    unknown = sorted(set(args) - set(defaults))
    if unknown:
        raise UserError(
            f"unknown argument(s) {', '.join(unknown)}; this command takes "
            f"{', '.join(f'{k}=' for k in defaults)}"
        )
    args = OmegaConf.merge(OmegaConf.create(defaults), args)
    missing = [k for k in required if args.get(k) in (None, "")]
    if missing:
        raise UserError(f"missing argument(s): {', '.join(f'{k}=...' for k in missing)}")
    return args


def load_run(run: str | Path) -> Workspace:
    """Rebuild the Workspace of an existing run directory from its resolved config."""
    run_dir = Path(run)
    return make_workspace(read_run_config(run_dir), run_dir)


def print_usage_on_help(command: Callable[[], None]) -> None:
    """`-h` / `--help` anywhere in the arguments: print the command's docstring (its usage)
    and exit 0."""
    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        print("usage: " + inspect.cleandoc(command.__doc__ or ""))
        raise SystemExit(0)


def _run_command(main: Callable[[list[str]], None]) -> None:
    run_reporting_errors(lambda: main(sys.argv[1:]), setup=True)


def evaluate() -> None:
    """`gac-evaluate run=<run dir> num_episodes=20 [q_gradient_rollouts=0] [video=true
    video_episodes=1 video_frames=N] [std_errors=true]`: mean and std of the true return; for a
    GAC run with `q_gradient_rollouts=k > 0` also its learned Eq. 7 direction against Monte Carlo
    on k sampled episodes (`q_gradient_check`); `video=true` (DMC) writes an MP4 and a GIF of
    evaluation episodes, named by their return; `std_errors=true` (Keane-Wolpin mle and exact
    gac) computes the estimate's standard errors and writes them into its theta.json."""

    def main(argv: list[str]) -> None:
        defaults = {"run": None, "num_episodes": 20, "q_gradient_rollouts": 0}
        defaults.update({"video": False, "video_episodes": 1, "video_frames": None})
        defaults["std_errors"] = False
        args = parse_args(argv, ("run",), defaults)
        num_episodes = integer(args.num_episodes, "num_episodes")
        ws = load_run(args.run)
        result = ws.evaluate(num_episodes)
        if args.std_errors:
            result["std_errors"] = ws.add_std_errors()
        if int(args.q_gradient_rollouts) > 0:
            result["q_gradient_check"] = ws.check_q_gradients(int(args.q_gradient_rollouts))
        if args.video:
            frames = (
                None if args.video_frames is None else integer(args.video_frames, "video_frames")
            )
            result["video"] = ws.record_video(
                integer(args.video_episodes, "video_episodes"), frames
            )
        atomic_write_text(Path(args.run) / EVALUATION_FILE, json.dumps(result, indent=2) + "\n")
        print(json.dumps(result, indent=2))

    print_usage_on_help(evaluate)
    _run_command(main)


def demos() -> None:
    """`gac-demos run=<run dir> num_episodes=10 [out=<file>]`: roll the expert out to a file
    (default `<run>/demos.pt`); `ship=true` writes the SAC run's actor, 10 episodes and
    expert.json into gac/experts/<env>/ (the files imitation runs use when given no demos=).

    `pixels=true` with `run=<DMC state run>` or `expert=<env>` (the shipped actor
    gac/experts/<env>/actor.pt): pixel demonstrations without a pixel expert. The state expert
    acts on the flattened state at every agent step while the file records the pixels of the
    same episodes under the protocol of conf/env/<env>_pixels.yaml (gac.data.pixel_demos): env
    `<env>_pixels`, returns the true ones under that protocol (action repeat included), seed
    the expert's seed + DEMO_SEED_OFFSET. Default out `<run>/demos_pixels.pt`, or
    `outputs/demos/<env>_pixels_<num_episodes>.pt` for expert=; `max_steps=N` cuts episodes to N
    agent steps (quick checks; recorded in the file's metadata)."""

    def main(argv: list[str]) -> None:
        defaults = {"run": None, "expert": None, "num_episodes": 10, "out": None}
        defaults.update({"ship": False, "pixels": False, "max_steps": None})
        args = parse_args(argv, (), defaults)
        num_episodes = integer(args.num_episodes, "num_episodes")
        for key in ("ship", "pixels"):
            if not isinstance(args[key], bool):
                raise UserError(f"{key} must be true or false; got {args[key]!r}")
        if args.run and args.expert:
            raise UserError("give run=<run dir> or expert=<env name>, not both")
        (_pixel_demos if args.pixels else _state_demos)(args, num_episodes)

    print_usage_on_help(demos)
    _run_command(main)


def _state_demos(args: DictConfig, num_episodes: int) -> None:
    """`gac-demos run=... [ship=true]`: the run's own policy in its own env."""
    if args.expert or args.max_steps is not None:
        key = "expert" if args.expert else "max_steps"
        raise UserError(f"{key}= takes pixels=true (state demonstrations come from run=)")
    if not args.run:
        raise UserError("missing argument(s): run=...")
    if args.ship:
        from gac.experts import ship_expert

        print(f"wrote {ship_expert(load_run(args.run), num_episodes)}")
        return
    out = Path(args.out) if args.out else Path(args.run) / STATE_DEMOS_FILE
    print(f"wrote {load_run(args.run).make_demonstrations(num_episodes, out)}")


def _pixel_demos(args: DictConfig, num_episodes: int) -> None:
    """`gac-demos pixels=true run=... | expert=...`: a state expert, pixels recorded."""
    from gac.data.demos import save_demonstrations
    from gac.data.pixel_demos import make_pixel_demonstrations
    from gac.workspaces.demonstration_files import pixel_demo_source

    if args.ship:
        raise UserError("ship=true ships a state expert; it does not take pixels=true")
    if not args.run and not args.expert:
        raise UserError("pixels=true takes run=<state expert run dir> or expert=<env name>")
    max_steps = None if args.max_steps is None else integer(args.max_steps, "max_steps")
    policy, protocol, seed, metadata = pixel_demo_source(args.run, args.expert, CONF_DIR)
    if args.out:
        out = Path(args.out)
    elif args.run:
        out = Path(args.run) / PIXEL_DEMOS_FILE
    else:
        out = Path("outputs") / "demos" / f"{protocol.env_name}_{num_episodes}.pt"
    demos = make_pixel_demonstrations(policy, protocol, num_episodes, seed, metadata, max_steps)
    path = save_demonstrations(out, demos)
    returns = demos.episode_returns
    print(
        f"wrote {path}: {demos.num_episodes} episodes, returns mean {returns.mean():.1f} "
        f"({returns.min():.1f}, {returns.max():.1f})"
    )


def check_overrides(overrides: list[str]) -> None:
    """Compose gac-train's config with `overrides` (its `hydra.*` and `-` flags aside): an
    unknown key or a bad value is a UserError, before a run directory is made."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    plain = [o for o in overrides if not o.startswith(("hydra.", "hydra/", "-"))]
    try:
        with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
            compose(config_name="train", overrides=plain)
    except (HydraException, OmegaConfBaseException) as exc:
        raise UserError(str(exc).splitlines()[0]) from None


def transfer() -> None:
    """`gac-transfer run=<source run> [env=<target env>] [num_steps=N] [seed=k]
    [mode=reward|finetune|direct] [reward=<step>|<file>] [gac-train overrides]`: a new run in
    `outputs/transfer/<target>/<source algo>/<time>_<id>` that trains SAC from scratch on the
    source run's frozen learned reward in the target env (`algo=transfer`; num_steps defaults to
    the source's, or an `experiment=` override's budget; without `env` the target is the
    source's own env: re-optimisation, the test of a learned reward,
    `experiment=reward_reopt_cpu`), with `mode=finetune` the same from the source's own SAC
    (`algo=transfer_finetune`), or with `mode=direct` evaluates the
    source's policy there without training (`algo=direct`; `run=expert:<env>`: the env's
    shipped expert). `reward=<step>` re-optimises the source's reward as saved at that step
    (`rewards/reward_<step>.pt`, `rl.reward_snapshot_every_steps`), `reward=<file>` any saved
    reward file, instead of its final `reward.pt`. Its `eval/episode_reward` is the target
    env's true return; resume, gac-evaluate and gac-report treat it as any run."""
    from gac.commands.transfer_run import TRANSFER_ARGS, split_argv, transfer_overrides

    print_usage_on_help(transfer)
    mine, extra = split_argv(sys.argv[1:])

    def build() -> list[str]:
        args = parse_args(mine, ("run",), TRANSFER_ARGS)
        overrides = transfer_overrides(args, extra, CONF_DIR)
        check_overrides(overrides)
        return overrides

    overrides = run_reporting_errors(build, setup=True)
    sys.argv = [sys.argv[0], *overrides]
    train()


def report() -> None:
    """`gac-report <sweep dir> [out=<file.md>] [metric=<key>] [include=<report.json>,...]`:
    Markdown tables of the final `metric` over seeds (default: eval/reward_mse or
    eval/episode_reward by family): mean ± std, IQM with stratified-bootstrap 95% intervals,
    probability of improvement; a `.json` twin and PNG curves; `include` adds the cells of earlier
    reports (whose run directories are gone) to the sweep's. A metric no run reports, or an
    included file that cannot be merged, exits 2 with `error: ...`, writing nothing."""
    from gac.report import write_report

    usage = "usage: gac-report <sweep dir> [out=<file.md>] [metric=<key>] [include=<a.json>,...]"

    def main(argv: list[str]) -> None:
        if not argv or "=" in argv[0]:
            raise UserError(usage)
        args = parse_args(argv[1:], (), {"out": None, "metric": None, "include": None})
        include = [Path(p) for p in str(args.include).split(",") if p] if args.include else []
        out = Path(args.out) if args.out else None
        path = write_report(Path(argv[0]), out, args.metric, include)
        print(path.read_text())

    print_usage_on_help(report)
    _run_command(main)


# ----- gac-counterfactual -------------------------------------------------------------------
@hydra.main(config_path=CONF_DIR, config_name="counterfactual", version_base="1.3")
def _counterfactual(cfg: DictConfig) -> None:
    from gac.workspaces.kw import run_counterfactual

    hydra_cfg = HydraConfig.get()
    out_dir = Path(hydra_cfg.runtime.output_dir)
    command = "gac-counterfactual " + " ".join(hydra_cfg.overrides.task)
    run_reporting_errors(lambda: run_counterfactual(cfg, out_dir, command), setup=True)


def counterfactual() -> None:
    """`gac-counterfactual [overrides]`: first-order (Eq. 9) vs re-solved KW subsidy
    counterfactuals (conf/counterfactual.yaml; docs/kw.md); a bad request is refused in one line
    before Hydra starts."""
    argv = sys.argv[1:]
    if not any(a.startswith("-") for a in argv):
        run_reporting_errors(lambda: check_counterfactual_request(CONF_DIR, argv))
    _counterfactual()
