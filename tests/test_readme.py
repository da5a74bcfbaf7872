"""The README's first commands run as written, in order, from a checkout (integration tier).

Each command of the README's "First commands" block runs in a fresh working directory that holds
the checkout's `gac/`, `docs/` and `.venv` (links), so its relative paths resolve as in a clone
and its run directories land in the test's folder. The two DeepMind Control lines keep every
argument and get their budget cut (`num_steps=20000` -> a few hundred steps with one evaluation
episode), the only change made to any command: their full length is what the README says.
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest

from tests.conftest import REPO

pytestmark = pytest.mark.integration

SHORT_BUDGET = (
    "num_steps=300 rl.seed_steps=100 rl.eval_every_steps=300 rl.num_eval_episodes=1 "
    "rl.num_final_eval_episodes=1"
)


def first_commands(readme: str) -> list[str]:
    """The shell commands of the README's first-commands block: continuation lines joined,
    comments dropped, `a && b` split into two."""
    block = re.search(r"## First commands\n\n```bash\n(.*?)```", readme, re.S)
    assert block, "README.md has no '## First commands' bash block"
    joined = re.sub(r"\\\n\s*", " ", block.group(1))
    commands = []
    for line in joined.splitlines():
        line = line.split(" # ")[0].strip()
        if line and not line.startswith("#"):
            commands += [part.strip() for part in line.split("&&")]
    return commands


def test_the_block_is_read_as_the_commands_a_user_types() -> None:
    commands = first_commands((REPO / "README.md").read_text())
    assert len(commands) >= 5 and all(c.startswith(".venv/bin/gac-") for c in commands)
    assert any("gac-transfer" in c for c in commands) and any(" -m " in c for c in commands)


def test_the_readme_first_commands_run_as_written(tmp_path: Path) -> None:
    for name in ("gac", "docs", ".venv"):
        (tmp_path / name).symlink_to(REPO / name)
    for command in first_commands((REPO / "README.md").read_text()):
        command = command.replace("num_steps=20000", SHORT_BUDGET)
        done = subprocess.run(
            command, shell=True, cwd=tmp_path, capture_output=True, text=True, timeout=900
        )
        assert done.returncode == 0, f"{command}\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
        noise = [line for line in (done.stdout + done.stderr).splitlines() if "][INFO] - " in line]
        assert not noise, f"{command} printed library INFO lines: {noise[:3]}"
    outputs = tmp_path / "outputs"
    finals = sorted(outputs.rglob("metrics.json"))
    statuses = [json.loads(p.read_text()).get("status") for p in finals]
    assert len(finals) >= 10 and set(statuses) == {"finished"}, dict(
        zip(finals, statuses, strict=True)
    )
    assert (outputs / "multirun" / "first" / "report.md").is_file()
    assert next(outputs.rglob("theta.json"))  # the bus engine's estimate, with its errors
