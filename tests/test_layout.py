"""Package layout, read from the modules' import statements: gac's root holds its packages, each
of one kind, and a short list of modules (`ROOT_MODULES`); nothing under gac/envs imports the
Workspaces or the commands (environments are used by them, never the other way round); gac's
import graph has no cycle, between modules or between its top-level packages (a lazy import
inside a function is an edge too); no run-directory file name is written outside
gac.run.run_dir."""

from __future__ import annotations

import ast
from collections.abc import Callable, Mapping
from pathlib import Path

import gac

FORBIDDEN = ("gac.workspaces", "gac.workspace", "gac.commands")

# gac's root: packages by kind, and the modules every layer shares or that tie them together.
ROOT_PACKAGES = {
    "algos",  # one algorithm per file
    "commands",  # the gac-* entry points and what only they use
    "data",  # typed batches, replay, demonstrations
    "envs",  # environments (dmc, perturbations, kw, gridworld), their episodes and videos
    "estimation",  # the tabular and Keane-Wolpin estimators' shared optimizers, standard errors
    "examples",  # shipped example problems
    "experts",  # shipped SAC experts and demonstrations
    "nn",  # network builders, losses, augmentation
    "report",  # gac-report
    "run",  # a run directory's life: files, lock, checkpoints, guard, preemption, logging
    "score",  # score-learning
    "settings",  # the settings a user types: schemas, validation, resolvers, pre-flight
    "tabular",  # exact theory
    "workspaces",  # one Workspace per env family
}
ROOT_MODULES = {"__init__.py", "errors.py", "workspace.py"}


def test_the_root_holds_the_grouped_packages_and_a_short_list_of_modules() -> None:
    root = Path(gac.__file__).parent
    packages = {p.name for p in root.iterdir() if (p / "__init__.py").is_file()}
    modules = {p.name for p in root.glob("*.py")}
    assert (packages, modules) == (ROOT_PACKAGES, ROOT_MODULES)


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


def test_the_report_reads_run_directories_without_algorithms() -> None:
    """gac.report reads what runs wrote (gac.run.run_dir); it builds no algorithm, Workspace or CLI."""
    report = Path(gac.__file__).parent / "report"
    forbidden = ("gac.algos", *FORBIDDEN)
    offenders = {
        path.name: sorted(m for m in imported_modules(path) if m.startswith(forbidden))
        for path in report.glob("*.py")
    }
    assert {k: v for k, v in offenders.items() if v} == {}


def test_the_check_sees_function_level_imports(tmp_path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from gac.commands.cli import CONF_DIR\n")
    assert "gac.commands.cli" in imported_modules(probe)


def gac_modules() -> dict[str, Path]:
    """`{dotted name: file}` of every module of the gac package (a package by its __init__)."""
    root = Path(gac.__file__).parent
    modules = {}
    for path in root.rglob("*.py"):
        parts = path.relative_to(root.parent).with_suffix("").parts
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return modules


def gac_imports(path: Path, modules: Mapping[str, Path]) -> set[str]:
    """The gac modules a file imports, at any depth: `from a import b` names `a.b` when that is
    a module, else `a`; a name that is no module counts as its nearest enclosing one."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.update(
                f"{node.module}.{alias.name}"
                if f"{node.module}.{alias.name}" in modules
                else node.module
                for alias in node.names
            )
    found = set()
    for name in names:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        if name.startswith("gac"):
            found.add(name)
    return found


def import_graph(unit: Callable[[str], str] = lambda name: name) -> dict[str, set[str]]:
    """`{unit: units it imports}` over gac's modules, each module mapped to its `unit`."""
    modules = gac_modules()
    graph: dict[str, set[str]] = {unit(name): set() for name in modules}
    for name, path in modules.items():
        graph[unit(name)].update(
            unit(m) for m in gac_imports(path, modules) if unit(m) != unit(name)
        )
    return graph


def top_package(name: str) -> str:
    """`gac.algos.sac` -> `gac.algos`: the layer a module belongs to."""
    return ".".join(name.split(".")[:2])


def find_cycle(graph: Mapping[str, set[str]]) -> list[str]:
    """One cycle of `graph` as `[a, b, ..., a]`, or [] when it has none (depth-first search)."""
    state: dict[str, str] = {}  # "open" on the current path, "done" once fully explored
    path: list[str] = []

    def visit(node: str) -> list[str]:
        state[node] = "open"
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        state[node] = "done"
        path.pop()
        return []

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return []


def test_gac_modules_import_no_cycle() -> None:
    assert " -> ".join(find_cycle(import_graph())) == ""


def test_gac_packages_import_no_cycle() -> None:
    """The layers (gac.algos, gac.experts, gac.report, gac.commands, ...) form a hierarchy: a lower
    one never imports a higher, not even lazily."""
    assert " -> ".join(find_cycle(import_graph(top_package))) == ""


def test_the_cycle_check_finds_a_lazy_cycle(tmp_path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text("import gac.nn.nets\n\ndef f():\n    from gac.algos.sac import SAC\n")
    modules = {"gac.nn.nets": probe, "gac.algos": probe, "gac.algos.sac": probe}
    assert gac_imports(probe, modules) == {"gac.nn.nets", "gac.algos.sac"}
    graph = {"gac.experts": {"gac.algos"}, "gac.algos": {"gac.nn.nets", "gac.experts"}}
    assert find_cycle(graph) == ["gac.algos", "gac.experts", "gac.algos"]
    assert find_cycle({"a": {"b"}, "b": set()}) == []


# Run-directory file names: only gac.run.run_dir may write them as string literals.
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
        if path != root / "run" / "run_dir.py" and (hits := file_name_literals(path))
    }
    assert offenders == {}


def test_the_literal_check_sees_a_file_name(tmp_path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text('def f(d):\n    return d / "checkpoints" / "final.pt"\n')
    assert file_name_literals(probe) == ["2: checkpoints", "2: final.pt"]
