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
