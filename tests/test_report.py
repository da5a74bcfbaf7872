import subprocess

from gac.report import write_report
from tests.conftest import REPO


def test_seed_sweep_becomes_a_markdown_table(tmp_path, console_script):
    sweep = tmp_path / "sweep"
    out = subprocess.run(
        [
            console_script("gac-train"),
            "-m",
            "seed=0,1",
            "experiment=smoke",
            "num_steps=20",
            f"hydra.sweep.dir={sweep}",
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    report = write_report(sweep).read_text()
    assert "| gridworld |" in report and "(2)" in report  # two seeds aggregated
    assert (sweep / "curves_gridworld.png").exists()
