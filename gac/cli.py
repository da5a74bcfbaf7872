"""Thin console entry points: resolve the run dir, build a Workspace, run it.

`gac-train` is a Hydra app (config groups env/, algo/, score/, rl/, logger/, experiment/).
The other commands take `key=value` arguments and act on an existing run directory.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from gac.checkpoint import atomic_write_text
from gac.workspace import NotAvailableError, make_workspace

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")
RESOLVED_CONFIG = "config.yaml"


@hydra.main(config_path=CONF_DIR, config_name="train", version_base="1.3")
def _train(cfg: DictConfig) -> dict[str, Any]:
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    atomic_write_text(run_dir / RESOLVED_CONFIG, OmegaConf.to_yaml(cfg, resolve=True))
    workspace = make_workspace(cfg, run_dir)
    metrics = workspace.train()
    print(f"run dir: {run_dir}")
    print(json.dumps(metrics, indent=2, default=float))
    return metrics


def train() -> None:
    """`gac-train [overrides]`: compose the config and run the job."""
    _train()


def _parse_args(argv: list[str], required: tuple[str, ...], defaults: dict[str, Any]) -> DictConfig:
    args = OmegaConf.merge(OmegaConf.create(defaults), OmegaConf.from_dotlist(argv))
    missing = [k for k in required if args.get(k) in (None, "")]
    if missing:
        raise SystemExit(f"missing argument(s): {', '.join(f'{k}=...' for k in missing)}")
    return args


def load_run(run: str | Path):
    """Rebuild the Workspace of an existing run directory from its resolved config."""
    run_dir = Path(run)
    config_path = run_dir / RESOLVED_CONFIG
    if not config_path.is_file():
        raise SystemExit(f"{run_dir} is not a gac run directory (no {RESOLVED_CONFIG})")
    cfg = OmegaConf.load(config_path)
    return make_workspace(cfg, run_dir)


def _run_command(fn) -> None:
    try:
        fn(sys.argv[1:])
    except NotAvailableError as exc:
        raise SystemExit(f"error: {exc}") from None


def evaluate() -> None:
    """`gac-evaluate run=<run dir> num_episodes=20 [q_gradient_rollouts=0]`: mean and std of
    the true return; for a GAC run with `q_gradient_rollouts=k > 0` also its learned Eq. 7
    direction against Monte Carlo on k sampled episodes (`q_gradient_check`)."""

    def main(argv: list[str]) -> None:
        args = _parse_args(
            argv, ("run",), {"run": None, "num_episodes": 20, "q_gradient_rollouts": 0}
        )
        ws = load_run(args.run)
        result = ws.evaluate(int(args.num_episodes))
        if int(args.q_gradient_rollouts) > 0:
            result["q_gradient_check"] = ws.check_q_gradients(int(args.q_gradient_rollouts))
        atomic_write_text(Path(args.run) / "evaluation.json", json.dumps(result, indent=2) + "\n")
        print(json.dumps(result, indent=2))

    _run_command(main)


def demos() -> None:
    """`gac-demos run=<run dir> num_episodes=10 [out=<file>]`: roll the expert out to a file."""

    def main(argv: list[str]) -> None:
        args = _parse_args(argv, ("run",), {"run": None, "num_episodes": 10, "out": None})
        out = Path(args.out) if args.out else Path(args.run) / "demos.pt"
        path = load_run(args.run).make_demonstrations(int(args.num_episodes), out)
        print(f"wrote {path}")

    _run_command(main)


def transfer() -> None:
    """`gac-transfer run=<run dir> env=<env config> num_steps=N`: re-optimise a learned reward."""

    def main(argv: list[str]) -> None:
        args = _parse_args(argv, ("run", "env"), {"run": None, "env": None, "num_steps": None})
        workspace = load_run(args.run)
        env_path = Path(CONF_DIR) / "env" / f"{args.env}.yaml"
        if not env_path.is_file():
            options = sorted(p.stem for p in (Path(CONF_DIR) / "env").glob("*.yaml"))
            raise SystemExit(f"unknown env {args.env!r}; options: {', '.join(options)}")
        result = workspace.transfer(OmegaConf.load(env_path), args.num_steps)
        print(json.dumps(result, indent=2))

    _run_command(main)


def report() -> None:
    """`gac-report <sweep dir> [out=<file.md>] [metric=<key>]`: Markdown table (mean ± std over
    seeds) of the final `metric` (default: eval/reward_mse or eval/episode_reward by family)."""
    from gac.report import write_report

    argv = sys.argv[1:]
    if not argv:
        raise SystemExit("usage: gac-report <sweep dir> [out=<file.md>] [metric=<key>]")
    args = _parse_args(argv[1:], (), {"out": None, "metric": None})
    path = write_report(Path(argv[0]), Path(args.out) if args.out else None, args.metric)
    print(path.read_text())
