"""environment.json: each start of a run records its step and the software under it."""

from __future__ import annotations

import json
import subprocess

import torch

from gac.run.provenance import CPU_FLAGS, git_state, record_start
from gac.run.run_dir import ENVIRONMENT_FILE
from gac.workspace import make_workspace
from tests.conftest import REPO, compose_train

GRID = ["experiment=smoke", "progress=false"]


def test_each_start_of_a_run_appends_its_step_and_versions(tmp_path) -> None:
    make_workspace(compose_train([*GRID, "num_steps=4"]), tmp_path).train()
    make_workspace(compose_train([*GRID, "num_steps=6"]), tmp_path).train()  # resumes at 4
    starts = json.loads((tmp_path / ENVIRONMENT_FILE).read_text())["starts"]
    assert [s["step"] for s in starts] == [0, 4]
    assert starts[0]["packages"]["torch"] == torch.__version__
    assert set(starts[0]["packages"]) >= {"numpy", "mujoco", "dm-control", "gac"}
    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True, check=True
    ).stdout.strip()
    assert starts[0]["gac_commit"] == head and isinstance(starts[0]["gac_dirty"], bool)
    cpu = starts[0]["cpu"]  # what a speed choice (precision, threads) depends on
    assert cpu["native_bf16"] == bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())
    assert cpu["torch_capability"] == torch.backends.cpu.get_cpu_capability() and cpu["cores"] >= 1
    assert cpu["flags"] is None or set(cpu["flags"]) <= set(CPU_FLAGS)


def test_an_unreadable_environment_file_is_replaced_not_fatal(tmp_path) -> None:
    (tmp_path / ENVIRONMENT_FILE).write_text('{"starts": [')
    record_start(tmp_path, 7)
    (entry,) = json.loads((tmp_path / ENVIRONMENT_FILE).read_text())["starts"]
    assert entry["step"] == 7


def test_git_fields_are_null_outside_the_top_of_a_checkout(tmp_path) -> None:
    assert git_state(tmp_path) == (None, None)  # no repository at all
    assert git_state(REPO / "gac") == (None, None)  # inside one, not its top
