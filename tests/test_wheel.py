"""The package as a wheel: built from the source tree, installed into a fresh venv (reusing this
venv's installed dependencies), and run from an unrelated directory, so nothing it needs at
run time (the Hydra configs, the shipped experts, the KW tables) lives outside the package."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from tests.conftest import REPO

pytestmark = pytest.mark.integration


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def wheel_venv(tmp_path_factory) -> Path:
    """A venv with only the gac wheel installed; its dependencies come from this venv."""
    root = tmp_path_factory.mktemp("wheel")
    build = _run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         str(REPO), "-w", str(root / "dist")],
        root,
    )  # fmt: skip
    assert build.returncode == 0, build.stderr
    (wheel,) = (root / "dist").glob("gac-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    configs = sorted(p.relative_to(REPO / "conf") for p in (REPO / "conf").rglob("*.yaml"))
    assert all(f"gac/conf/{p.as_posix()}" in names for p in configs)  # every config ships
    venv = root / "venv"
    assert _run([sys.executable, "-m", "venv", str(venv)], root).returncode == 0
    python = venv / "bin" / "python"
    purelib = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                   root).stdout.strip()  # fmt: skip
    (Path(purelib) / "gac_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    install = _run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index",
                    str(wheel)], root)  # fmt: skip
    assert install.returncode == 0, install.stderr
    return venv


@pytest.mark.parametrize(
    "args",
    [
        [],  # make run's default: exact IRL on the gridworld
        ["env=kw_edu", "env.horizon=3", "num_steps=2"],
        ["env=cartpole_swingup", "algo=gac", "experiment=smoke"],
    ],
)
def test_the_installed_wheel_runs_from_an_unrelated_directory(tmp_path, wheel_venv, args) -> None:
    where = _run([str(wheel_venv / "bin" / "python"), "-c", "import gac; print(gac.__file__)"],
                 tmp_path)  # fmt: skip
    assert str(wheel_venv) in where.stdout  # the wheel's gac, not the source tree's
    done = _run([str(wheel_venv / "bin" / "gac-train"), *args, "hydra.run.dir=run"], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "run" / "metrics.json").is_file()
    assert '"status": "finished"' in (tmp_path / "run" / "metrics.json").read_text()
