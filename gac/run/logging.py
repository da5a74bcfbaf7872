"""Run metrics: JSON lines and CSV always, wandb (offline by default) when enabled.

Metrics are returned by algorithms and handed here by the Workspace; nothing else sees the logger.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any

from gac.run.checkpoint import atomic_write_text
from gac.run.run_dir import METRICS_CSV, METRICS_FINAL, METRICS_JSONL


def _plain(value: Any) -> Any:
    """Turn numpy/torch scalars into JSON-friendly floats; non-finite floats become None."""
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class MetricsLogger:
    """Writes one JSON object per `log` call to `metrics.jsonl`, a CSV at `close`, and wandb.

    Each record is `{"step": int, "<prefix>/<name>": value, ...}`; keys carry a prefix such as
    `train/` or `eval/`. A resumed run calls `truncate_after(step)` so records written after the
    last checkpoint are dropped rather than duplicated.
    """

    def __init__(
        self,
        run_dir: str | Path,
        use_wandb: bool = False,
        wandb_kwargs: dict[str, Any] | None = None,
        console: bool = False,
    ) -> None:
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.jsonl_path = self.run_dir / METRICS_JSONL
        self.console = console
        self._file = open(self.jsonl_path, "a", encoding="utf-8")  # noqa: SIM115
        self._wandb_run = None
        if use_wandb:
            self._wandb_run = _start_wandb(self.run_dir, wandb_kwargs or {})

    def log(self, metrics: dict[str, Any], step: int) -> None:
        """Append a record for `step`; flushes so a killed run keeps what it logged."""
        record = {"step": int(step), **{k: _plain(v) for k, v in metrics.items()}}
        self._file.write(json.dumps(record) + "\n")
        self._file.flush()
        if self._wandb_run is not None:
            self._wandb_run.log({k: v for k, v in record.items() if k != "step"}, step=int(step))
        if self.console:
            shown = ", ".join(
                f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in record.items()
            )
            print(shown)

    def summary(self, metrics: dict[str, Any]) -> None:
        """Write the final metrics to `metrics.json` (atomically) and to the wandb summary."""
        plain = {k: _plain(v) for k, v in metrics.items()}
        atomic_write_text(self.run_dir / METRICS_FINAL, json.dumps(plain, indent=2) + "\n")
        if self._wandb_run is not None:
            for k, v in plain.items():
                self._wandb_run.summary[k] = v

    def truncate_after(self, step: int) -> None:
        """Drop records with `step > step` (used when resuming from a checkpoint at `step`)."""
        self._file.close()
        kept = [r for r in read_metrics(self.jsonl_path) if r.get("step", 0) <= step]
        atomic_write_text(self.jsonl_path, "".join(json.dumps(r) + "\n" for r in kept))
        self._file = open(self.jsonl_path, "a", encoding="utf-8")  # noqa: SIM115

    def close(self) -> None:
        """Close files, write `metrics.csv` (union of keys), finish wandb."""
        if not self._file.closed:
            self._file.close()
        write_csv(read_metrics(self.jsonl_path), self.run_dir / METRICS_CSV)
        if self._wandb_run is not None:
            self._wandb_run.finish()
            self._wandb_run = None


def read_metrics(path: str | Path) -> list[dict[str, Any]]:
    """Read a `metrics.jsonl` file; a truncated last line (a killed run) is skipped."""
    path = Path(path)
    if not path.exists():
        return []
    records = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return records


def write_csv(records: list[dict[str, Any]], path: str | Path) -> None:
    """Write records as CSV with the union of their keys as columns (`step` first)."""
    keys: list[str] = ["step"]
    for r in records:
        keys.extend(k for k in r if k not in keys)
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=keys)
    writer.writeheader()
    writer.writerows(records)
    atomic_write_text(path, text.getvalue())  # a failed write (a full disk) leaves no .tmp


def _start_wandb(run_dir: Path, kwargs: dict[str, Any]):
    """Start a wandb run; offline unless `mode` says otherwise (no account or network needed)."""
    os.environ.setdefault("WANDB_SILENT", "true")
    import wandb

    kwargs = dict(kwargs)
    kwargs.setdefault("mode", "offline")
    kwargs.setdefault("dir", str(run_dir))
    return wandb.init(**kwargs)


def show_progress(setting: object) -> bool:
    """Whether a run draws its tqdm bar: `progress: true` / `false`, or `auto` (the default):
    on when stderr is a terminal, off in a log file (a background job, a sweep's log)."""
    if setting == "auto" or setting is None:
        import sys

        return sys.stderr.isatty()
    return bool(setting)
