"""The Workspace: seeding, construction, the train/eval loop, checkpoint and resume.

Each environment family (tabular MDPs, Keane-Wolpin, DeepMind Control) has one Workspace subclass;
the env config names it in `workspace:` so adding a family never edits this file. Only this module,
its subclasses and `gac.commands.cli` know Hydra/OmegaConf; algorithms take plain typed arguments.

The base class owns everything about a run directory, once for all families:
  - `prepare()`: takes the run directory's exclusive lock (gac.run.run_lock: a second process on the
    same directory is refused, writing nothing; held until `train()` ends or `release()`);
    if `checkpoints/latest.pt` exists, compare its recorded config with the
    requested one (only the `RESUMABLE_KEYS` may differ; else `ConfigMismatchError` naming the
    keys) and load it; nothing in the directory is written before this check passes;
  - `config.yaml` (the resolved config), written after the check; orphaned `.tmp` files of a
    killed checkpoint write removed; `resuming <dir> from step N of M` printed;
  - `save(name)`: atomic checkpoints `{**state_dict(), "step", "config"}`, after the divergence
    guard has checked the state (a non-finite state never overwrites a good checkpoint);
  - `log(metrics, step)`: the guard on every record, then the logger;
  - `train()`: the template around the family's `train_loop()`; `metrics.json` gets
    `status: finished`, or on divergence `status: diverged` with the step and the quantity;
  - `preemption_point()`: on SIGTERM / SIGUSR1 / SIGUSR2 (gac.run.preemption) the loop checkpoints
    at its next such point (the next step: a DMC loop mid-episode first puts the episode in
    progress into its state) and stops (`status: preempted`); a rerun or requeued job resumes.
Subclasses supply `state_dict()` / `load_state_dict()` (their own state, with `self.step`
restored by the base) and `train_loop()`.
"""

from __future__ import annotations

import errno
import hashlib
import random
from abc import ABC, abstractmethod
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf

from gac.errors import ConfigMismatchError, DivergenceError, UserError
from gac.experts import resolve_recorded_file
from gac.run.checkpoint import atomic_write_text, load_checkpoint, save_checkpoint
from gac.run.guard import check_metrics, check_state
from gac.run.logging import MetricsLogger
from gac.run.preemption import Preempted, PreemptionGuard
from gac.run.provenance import record_start
from gac.run.run_dir import FINAL, LATEST, RESOLVED_CONFIG, checkpoint_dir, read_run_config
from gac.run.run_lock import RunLock
from gac.run.threads import set_num_threads
from gac.settings.resolvers import steps_of

# metrics.json's status after an environment fault (a read-only or full disk): resumable.
INTERRUPTED = "interrupted"
# The errnos of environment faults (not the request's or the code's): one line, exit 2.
ENVIRONMENT_ERRNOS = frozenset({errno.EROFS, errno.EACCES, errno.EPERM, errno.ENOSPC, errno.EDQUOT})
# Config keys that may differ between a checkpoint and the run that resumes it: a larger
# budget extends the run; the rest change how it is shown, how fast it runs or how often it is
# checkpointed, not its numbers.
RESUMABLE_KEYS = (
    "num_steps",
    "progress",
    "num_threads",
    "logger",
    "env.checkpoint_every_steps",
    "rl.checkpoint_every_steps",
    "rl.reward_snapshot_every_steps",
)


class NotAvailableError(UserError):
    """A command asked for something this environment family does not provide (yet)."""


def algo_section(cfg: DictConfig, family: str) -> DictConfig:
    """What `algo=<name>` runs on an env of `family`: the `tabular:`, `kw:` or `dmc:` section of
    conf/algo/<name>.yaml (the one dispatch rule of every family; README's Layout). An
    algorithm without one does not run there: NotAvailableError listing those that do."""
    section = cfg.algo.get(family)
    if section is None:
        from gac.settings.validation import algorithms_for

        raise NotAvailableError(
            f"algo={cfg.algo.name} does not run on {family} envs; the algorithms for {family} "
            f"envs are {', '.join(algorithms_for(family))}"
        )
    return section


def _flatten(tree: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(tree, Mapping) and tree:
        out: dict[str, Any] = {}
        for key, value in tree.items():
            out.update(_flatten(value, f"{prefix}.{key}" if prefix else str(key)))
        return out
    return {prefix: tree}


# The per-family sections of an algorithm's config (conf/algo/*.yaml): a run reads only its own
# env family's, so the others may change between a checkpoint and its resume.
FAMILY_SECTIONS = ("tabular", "kw", "dmc")


# Options added after runs began whose default is not null or false, each at the value that is
# how a run made before it ran (so such a run resumes under the new code).
ADDED_OPTIONS: dict[str, Any] = {
    "demo_selection": "first",
    "algo.dmc.past_learner_weight": 0.0,
    "algo.dmc.reward_gradient_penalty": 0.0,
    "algo.dmc.reward_ensemble_combine": "mean",
    "algo.dmc.reward_scale": 1.0,
    "algo.dmc.reward_shift": 0.0,
    "algo.dmc.reward_snapshots": "final",
    "rl.learn_temperature": True,
    "algo.dmc.sac.learn_temperature": True,  # the SAC learner inside GAC, DAC, AIRL, GCL
    "algo.dmc.learn_temperature": True,  # algo=sac, whose dmc section is the SAC learner itself
}


def _differs(saved: Mapping[str, Any], requested: Mapping[str, Any], key: str) -> bool:
    """Whether two flattened configs differ at `key`. A key only one of them holds differs
    unless it is off there (null, false, or its `ADDED_OPTIONS` value): an option added after a
    run began defaults to off, which is how the run ran."""
    if key in saved and key in requested:
        return saved[key] != requested[key]
    value = saved[key] if key in saved else requested[key]
    if key in ADDED_OPTIONS:  # absent means the value the run ran with, which may be true
        return value != ADDED_OPTIONS[key]
    return not (value is None or value is False)


# Keys of configs saved before GAC's options had one home (algo.dmc): rl.gac.<key> was echoed into
# algo.dmc (compared there), and algo.dmc.reward_update_until_step is now derived from
# algo.dmc.reward_update_until and num_steps.
RETIRED_PREFIXES = ("rl.gac.", "algo.dmc.reward_update_until_step")
# Workspace class paths of runs made before a module was renamed, and where each class is now.
LEGACY_WORKSPACES = {"gac.workspaces.rl.DMCWorkspace": "gac.workspaces.dmc.DMCWorkspace"}


def migrate_saved(flat: dict[str, Any]) -> dict[str, Any]:
    """A flattened saved config in today's keys (see `RETIRED_PREFIXES`)."""
    out = {k: v for k, v in flat.items() if not k.startswith(RETIRED_PREFIXES)}
    if flat.get("env.workspace") in LEGACY_WORKSPACES:
        out["env.workspace"] = LEGACY_WORKSPACES[flat["env.workspace"]]
    if "algo.dmc.reward_update_until_step" in flat and "algo.dmc.reward_update_until" not in flat:
        out["algo.dmc.reward_update_until"] = flat["algo.dmc.reward_update_until_step"]
    return out


def _freeze_as_step(flat: dict[str, Any]) -> dict[str, Any]:
    """`algo.dmc.reward_update_until` as the env step it names (a fraction of the config's own
    num_steps, or a step), so that 0.7 of 300k and 210000 compare equal."""
    spec = flat.get("algo.dmc.reward_update_until")
    if "num_steps" not in flat or isinstance(spec, bool) or not isinstance(spec, int | float):
        return flat
    return {**flat, "algo.dmc.reward_update_until": steps_of(int(flat["num_steps"]), spec)}


def _same_files(flat: dict[str, Any]) -> dict[str, Any]:
    """`demos` as the file it names (`expert:<env>`, or a path recorded before such names), so a
    run recorded with this machine's path resumes under its portable name."""
    if not flat.get("demos"):
        return flat
    return {**flat, "demos": str(resolve_recorded_file(flat["demos"]).resolve())}


def config_differences(saved: Mapping[str, Any], requested: Mapping[str, Any]) -> list[str]:
    """Dotted keys whose values differ between two resolved configs, `RESUMABLE_KEYS` and the
    algorithm's sections for other env families than the requested run's aside. A key one
    config lacks and the other holds as null or false is no difference (`_differs`)."""
    a = _same_files(_freeze_as_step(migrate_saved(_flatten(saved))))
    b = _same_files(_freeze_as_step(_flatten(requested)))
    family = (requested.get("env") or {}).get("family")
    unread = tuple(f"algo.{section}" for section in FAMILY_SECTIONS if family and section != family)
    allowed = (*RESUMABLE_KEYS, *unread)
    return sorted(
        key
        for key in set(a) | set(b)
        if _differs(a, b, key) and not any(key == k or key.startswith(k + ".") for k in allowed)
    )


def wandb_run_id(run_dir: Path) -> str:
    """A stable wandb run id for a run directory, so a resumed run continues the same run."""
    return hashlib.sha1(str(Path(run_dir).resolve()).encode()).hexdigest()[:16]


def seed_everything(seed: int) -> np.random.Generator:
    """Seed Python, NumPy and torch once from the config; returns the run's NumPy generator."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    return np.random.default_rng(seed)


class Workspace(ABC):
    """One run: owns the run directory, the logger, the checkpoints and the divergence guard.

    Subclasses build their environment and algorithm from `cfg` in `__init__` (writing nothing)
    and implement `state_dict`, `load_state_dict` and `train_loop`; `evaluate` and
    `make_demonstrations` are optional capabilities (reward transfer is a run of its own:
    algo=transfer / algo=direct).
    """

    def __init__(self, cfg: DictConfig, run_dir: str | Path) -> None:
        self.cfg = cfg
        self.run_dir = Path(run_dir)
        self.checkpoint_dir = checkpoint_dir(self.run_dir)
        self.rng = seed_everything(int(cfg.seed))
        self.device = torch.device(cfg.get("device", "cpu"))
        if cfg.get("num_threads"):  # small networks on a shared CPU lose much to oversubscription
            set_num_threads(int(cfg.num_threads))  # torch's and the BLAS under numpy/scipy
        self.step = 0
        self.resumed_from: int | None = None  # the checkpoint's step when `prepare` resumed
        self.logger: MetricsLogger | None = None
        self.guard = PreemptionGuard()
        self.lock = RunLock(self.run_dir)
        self._prepared = False

    @property
    def latest_checkpoint(self) -> Path:
        return self.checkpoint_dir / LATEST

    @property
    def resolved_config(self) -> dict[str, Any]:
        return OmegaConf.to_container(self.cfg, resolve=True)

    # ----- the family's part ------------------------------------------------------------------
    @abstractmethod
    def state_dict(self) -> dict[str, Any]:
        """The family's state for a checkpoint (the base adds `step` and `config`)."""

    @abstractmethod
    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict()` (the base has already set `self.step`)."""

    @abstractmethod
    def train_loop(self) -> dict[str, Any]:
        """Train from `self.step` to `cfg.num_steps`, logging with `self.log` and saving with
        `self.save`; write `final.pt`; return the final metrics."""

    # ----- the run directory ------------------------------------------------------------------
    def prepare(self) -> None:
        """Check and load `latest.pt` if present, then write `config.yaml` and append this
        start to `environment.json` (`gac.run.provenance`: the step and the library versions);
        idempotent.

        Raises ConfigMismatchError (nothing written) when the checkpoint's config differs from
        the requested one outside `RESUMABLE_KEYS`, or when num_steps is below its step.
        """
        if self._prepared:
            return
        self.lock.acquire()
        try:
            self._prepare()
        except BaseException:
            self.release()
            raise
        self._prepared = True

    def release(self) -> None:
        """Give the run directory's lock back (`train()` does at its end, on every path)."""
        self.lock.release()

    def _prepare(self) -> None:
        state = None
        if self.latest_checkpoint.is_file():
            state = load_checkpoint(self.latest_checkpoint, self.device)
            self.check_resumable(state)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.run_dir / RESOLVED_CONFIG, OmegaConf.to_yaml(self.cfg, resolve=True))
        for orphan in self.checkpoint_dir.glob(".*.tmp"):  # a checkpoint write killed midway
            orphan.unlink()
        if state is not None:
            self.step = int(state["step"])
            self.load_state_dict(state)
            self.resumed_from = self.step
            print(f"resuming {self.run_dir} from step {self.step} of {int(self.cfg.num_steps)}")
        record_start(self.run_dir, self.step)

    def check_resumable(self, state: Mapping[str, Any]) -> None:
        """Refuse a checkpoint of another config (see `prepare`)."""
        saved = state.get("config")
        if saved is None and (self.run_dir / RESOLVED_CONFIG).is_file():
            saved = OmegaConf.to_container(read_run_config(self.run_dir))
        if saved is None:
            raise ConfigMismatchError(
                f"{self.latest_checkpoint} records no config: cannot check it belongs to this "
                "run; use another hydra.run.dir"
            )
        diff = config_differences(saved, self.resolved_config)
        if diff:
            shown = ", ".join(
                f"{k} ({_flatten(saved).get(k, '<absent>')!r} -> "
                f"{_flatten(self.resolved_config).get(k, '<absent>')!r})"
                for k in diff[:8]
            )
            more = f" and {len(diff) - 8} more" if len(diff) > 8 else ""
            raise ConfigMismatchError(
                f"{self.run_dir} holds a run of another config: {shown}{more}; only "
                f"{', '.join(RESUMABLE_KEYS)} may change on resume (use another hydra.run.dir)"
            )
        if int(self.cfg.num_steps) < int(state["step"]):
            raise ConfigMismatchError(
                f"num_steps={int(self.cfg.num_steps)} is below the step of {self.latest_checkpoint}"
                f" ({int(state['step'])}); a resumed run can only be extended"
            )

    def save(self, name: str = LATEST) -> Path:
        """Checkpoint `checkpoints/<name>` atomically after the divergence guard's check."""
        state = self.state_dict()
        check_state(state, self.step)
        path = self.checkpoint_dir / name
        save_checkpoint(path, {**state, "step": self.step, "config": self.resolved_config})
        return path

    def log(self, metrics: Mapping[str, Any], step: int) -> None:
        """Log one record after the divergence guard's check of its values."""
        check_metrics(metrics, step)
        assert self.logger is not None, "log() is for use inside train_loop()"
        self.logger.log(dict(metrics), step)

    def preemption_point(self) -> None:
        """Where a family's loop may stop: on a pending SIGTERM / SIGUSR1 / SIGUSR2, checkpoint
        and raise `Preempted` (called at every point the loop could checkpoint)."""
        signum = self.guard.requested
        if signum is not None:
            self.save()
            raise Preempted(self.step, signum, self.guard.previous_handler(signum))

    def train(self) -> dict[str, Any]:
        """Prepare (lock / check / resume), run `train_loop`, write `metrics.json` with the
        status; the run directory's lock is released on every way out."""
        self.prepare()
        self.lock.acquire()  # again, for a second train() of the same Workspace
        try:
            return self._train()
        finally:
            self.release()

    def _train(self) -> dict[str, Any]:
        self.logger = self.make_logger()
        # a resumed run drops records after its checkpoint; a fresh one those of a killed attempt
        self.logger.truncate_after(-1 if self.resumed_from is None else self.resumed_from)
        try:
            with self.guard:
                final = self.train_loop()
        except Preempted as exc:
            self.logger.summary({"status": "preempted", "step": exc.step})
            self.logger.close()
            raise
        except DivergenceError as exc:
            self.logger.summary(
                {
                    "status": "diverged",
                    "diverged_step": exc.step,
                    "diverged_quantity": exc.quantity,
                    "step": exc.step,
                }
            )
            self.logger.close()
            raise
        except OSError as exc:
            if exc.errno not in ENVIRONMENT_ERRNOS:
                self._close_quietly()
                raise
            # a read-only or full disk: the last good checkpoint stands; say so if we can
            try:
                self.logger.summary({"status": INTERRUPTED, "step": self.step, "error": str(exc)})
            except OSError:
                pass
            self._close_quietly()
            raise
        except BaseException:
            self._close_quietly()
            raise
        final = {"status": "finished", **final}
        self.logger.summary(final)
        self.logger.close()
        return final

    def _close_quietly(self) -> None:
        """Close the logger on a failing path without hiding the failure behind a second one
        (a full disk fails the CSV too)."""
        assert self.logger is not None
        try:
            self.logger.close()
        except OSError:
            pass

    def make_logger(self) -> MetricsLogger:
        """The run's metrics logger, as configured by the `logger` group."""
        log_cfg = self.cfg.logger
        use_wandb = bool(log_cfg.get("wandb", False))
        wandb_kwargs = None
        if use_wandb:
            wandb_kwargs = {
                "project": log_cfg.get("project", "gac"),
                "mode": log_cfg.get("mode", "offline"),
                "name": self.run_dir.name,
                "id": wandb_run_id(self.run_dir),  # a resumed run continues the same wandb run
                "resume": "allow",
                "config": self.resolved_config,
            }
        return MetricsLogger(
            self.run_dir,
            use_wandb=use_wandb,
            wandb_kwargs=wandb_kwargs,
            console=bool(log_cfg.get("console", False)),
        )

    def save_final(self) -> None:
        """`final.pt` and `latest.pt` (the same state) at the end of a run."""
        self.save(FINAL)
        self.save(LATEST)

    def evaluate(self, num_episodes: int) -> dict[str, Any]:
        """Evaluate the run's learned policy; families without one raise `NotAvailableError`."""
        raise NotAvailableError(
            f"gac-evaluate is not available for env family {self.cfg.env.family!r} yet"
        )

    def record_video(self, num_episodes: int = 1, max_frames: int | None = None) -> dict[str, Any]:
        """MP4 + GIF of evaluation episodes of the trained policy."""
        raise NotAvailableError(
            f"video=true is for DMC runs; this is a {self.cfg.env.family!r} run"
        )

    def add_std_errors(self) -> dict[str, Any]:
        """Standard errors of the run's estimate, written beside it (Keane-Wolpin)."""
        raise NotAvailableError(
            f"std_errors=true is for Keane-Wolpin runs; this is a {self.cfg.env.family!r} run"
        )

    def check_q_gradients(self, num_rollouts: int) -> dict[str, Any]:
        """The learned Eq. 7 direction against Monte Carlo (DMC GAC runs)."""
        raise NotAvailableError(
            f"q_gradient_rollouts= is for GAC runs on DMC envs; this is a "
            f"{self.cfg.env.family!r} run"
        )

    def make_demonstrations(self, num_episodes: int, path: Path) -> Path:
        """Roll the run's policy out into a demonstrations file."""
        raise NotAvailableError(
            f"gac-demos is not available for env family {self.cfg.env.family!r} yet"
        )


def foreign_targets(tree: Any, prefix: str = "") -> list[str]:
    """`key=value` of every class path in a config (`env.workspace`, any `_target_`) that is
    not gac's own (`gac.<...>`)."""
    found = []
    if isinstance(tree, Mapping):
        for key, value in tree.items():
            path = f"{prefix}.{key}" if prefix else str(key)
            if key in ("_target_", "workspace") and isinstance(value, str):
                if value.split(".", 1)[0] != "gac":
                    found.append(f"{path}={value}")
            else:
                found += foreign_targets(value, path)
    elif isinstance(tree, list | tuple):
        for i, value in enumerate(tree):
            found += foreign_targets(value, f"{prefix}[{i}]")
    return found


def check_targets(cfg: DictConfig) -> None:
    """Refuse (UserError, nothing imported) a config naming a class outside gac: a run
    directory's config.yaml may have been copied or edited, and loading it must run only gac's
    own code."""
    found = foreign_targets(OmegaConf.to_container(cfg, resolve=False))
    if found:
        raise UserError(
            f"the config names a class outside gac ({', '.join(found)}); only gac.* classes are "
            "built (nothing was imported)"
        )


def make_workspace(cfg: DictConfig, run_dir: str | Path) -> Workspace:
    """Build the Workspace named by `cfg.env.workspace` (a dotted class path within gac; every
    `_target_` of the config must be gac's too: `check_targets`)."""
    check_targets(cfg)
    target = LEGACY_WORKSPACES.get(str(cfg.env.get("workspace")), cfg.env.get("workspace"))
    if not target:
        raise UserError(f"env config {cfg.env.get('name')!r} does not name a `workspace:` class")
    try:
        cls = get_class(target)
    except ImportError as exc:  # hydra raises ImportError for a path that names nothing
        raise UserError(f"env.workspace={target}: {exc}") from None
    if not (isinstance(cls, type) and issubclass(cls, Workspace)):
        raise UserError(f"env.workspace={target} is not a gac.workspace.Workspace")
    return cls(cfg, run_dir)
