"""Package layout: nothing under gac/envs imports the Workspaces or the CLI (environments are
used by them, never the other way round), read from the modules' import statements."""

from __future__ import annotations

import ast
from pathlib import Path

import gac

FORBIDDEN = ("gac.workspaces", "gac.workspace", "gac.cli")


def imported_modules(path: Path) -> set[str]:
    """Every module a file imports, at any depth (function-level imports included)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def test_envs_import_no_workspace_and_no_cli() -> None:
    envs = Path(gac.__file__).parent / "envs"
    offenders = {
        str(path.relative_to(envs)): sorted(
            m for m in imported_modules(path) if m.startswith(FORBIDDEN)
        )
        for path in envs.rglob("*.py")
    }
    assert {k: v for k, v in offenders.items() if v} == {}


def test_the_check_sees_function_level_imports(tmp_path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from gac.cli import CONF_DIR\n")
    assert "gac.cli" in imported_modules(probe)


# Run-directory file names: only gac.run_dir may write them as string literals.
RUN_DIR_NAMES = (
    "config.yaml",
    "metrics.json",
    "metrics.jsonl",
    "metrics.csv",
    "reward.pt",
    "reward.npz",
    "final.pt",
    "latest.pt",
    "checkpoints",
    "source.json",
    "theta.json",
    "environment.json",
    "evaluation.json",
    "demos.npz",
)


def file_name_literals(path: Path, names: tuple[str, ...] = RUN_DIR_NAMES) -> list[str]:
    """`line: name` of every string constant in a file that is one of `names`, in order."""
    hits = [
        (node.lineno, node.col_offset, node.value)
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.Constant) and node.value in names
    ]
    return [f"{line}: {value}" for line, _, value in sorted(hits)]


def test_run_dir_file_names_are_written_only_in_gac_run_dir() -> None:
    root = Path(gac.__file__).parent
    offenders = {
        str(path.relative_to(root)): hits
        for path in sorted(root.rglob("*.py"))
        if path != root / "run_dir.py" and (hits := file_name_literals(path))
    }
    assert offenders == {}


def test_the_literal_check_sees_a_file_name(tmp_path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text('def f(d):\n    return d / "checkpoints" / "final.pt"\n')
    assert file_name_literals(probe) == ["2: checkpoints", "2: final.pt"]
