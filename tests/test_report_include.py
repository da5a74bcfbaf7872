"""`gac-report <sweep> include=<report.json>`: an earlier report's cells join the sweep's."""

import json
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from gac.errors import UserError
from gac.report import write_report


def save_run(run: Path, algo: str, seed: int, final: float | None, num_steps: int = 100) -> None:
    """A finished (or, with `final` None, incomplete) DMC run directory with two evaluations."""
    run.mkdir(parents=True)
    cfg = {
        "env": {"name": "walker_walk_slippery", "family": "dmc"},
        "algo": {"name": algo},
        "seed": seed,
        "num_steps": num_steps,
        "protocol": {"name": "table3_cpu"},
    }
    OmegaConf.save(cfg, run / "config.yaml")
    records = [{"step": s, "eval/episode_reward": float(seed + s)} for s in (50, num_steps)]
    (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    if final is not None:
        (run / "metrics.json").write_text(json.dumps({"eval/episode_reward": final}))


def earlier_report(tmp_path: Path) -> Path:
    """The report of a first sweep (seeds 0-1 of sac and direct, one incomplete), whose run
    directories are then deleted, as on a wiped machine."""
    first = tmp_path / "first"
    save_run(first / "sac_0", "sac", 0, 900.0)
    save_run(first / "sac_1", "sac", 1, 500.0)
    save_run(first / "direct_0", "direct", 0, 950.0)
    save_run(first / "direct_1", "direct", 1, None)
    write_report(first, out=tmp_path / "first.md")
    for run in first.iterdir():
        for f in run.iterdir():
            f.unlink()
        run.rmdir()
    return tmp_path / "first.json"


def test_an_included_reports_cells_come_first_and_count_in_the_statistics(tmp_path) -> None:
    included = earlier_report(tmp_path)
    second = tmp_path / "second"
    save_run(second / "sac_2", "sac", 2, 700.0)
    save_run(second / "direct_2", "direct", 2, 940.0)
    out = write_report(second, out=tmp_path / "merged.md", include=[included])
    doc = json.loads((tmp_path / "merged.json").read_text())
    assert doc["results"]["walker_walk_slippery"] == {
        "direct": [950.0, 940.0],
        "sac": [900.0, 500.0, 700.0],
    }
    assert doc["runs"]["walker_walk_slippery"]["direct"] == {
        "finished": 2, "diverged": 0, "incomplete": 1, "missing_metric": 0
    }  # fmt: skip
    assert doc["protocol"]["seeds"] == [0, 1, 2]
    assert doc["excluded"] == [
        {
            "run": f"{tmp_path / 'first'}/direct_1",
            "env": "walker_walk_slippery",
            "algo": "direct",
            "status": "incomplete",
            "last_step": 100,  # where the killed run had got to
            "last_value": 101.0,
            "report": str(included),
        }
    ]
    assert doc["included"] == [
        {
            "report": str(included),
            "sweep": str(tmp_path / "first"),
            "runs": {"walker_walk_slippery": {"direct": 2, "sac": 2}},
        }
    ]
    assert doc["iqm"]["walker_walk_slippery"]["sac"]["n"] == 3
    text = out.read_text()
    assert "| walker_walk_slippery | 945 ± 7.1 (n=2; 1 incomplete) | 700 ± 200 (n=3) |" in text
    assert f"4 runs from `{included}`" in text and "the sweep's own runs only" in text


def test_an_included_report_with_another_budget_is_refused_and_nothing_written(tmp_path) -> None:
    included = earlier_report(tmp_path)
    second = tmp_path / "second"
    save_run(second / "sac_2", "sac", 2, 700.0, num_steps=200)
    with pytest.raises(UserError, match=r"num_steps of walker_walk_slippery / sac is 100.*200"):
        write_report(second, out=tmp_path / "merged.md", include=[included])
    assert not (tmp_path / "merged.md").exists() and not (tmp_path / "merged.json").exists()


def test_a_run_already_in_the_included_report_is_refused(tmp_path) -> None:
    included = earlier_report(tmp_path)
    second = tmp_path / "second"
    save_run(second / "sac_0", "sac", 0, 900.0)  # seed 0 again, the same final value
    with pytest.raises(UserError, match=r"walker_walk_slippery / sac already holds.*900.0"):
        write_report(second, include=[included])
    with pytest.raises(UserError, match="counted twice"):  # the same file twice
        write_report(tmp_path / "first", include=[included, included])


def test_a_file_that_is_not_a_report_is_refused_naming_it(tmp_path) -> None:
    second = tmp_path / "second"
    save_run(second / "sac_2", "sac", 2, 700.0)
    (tmp_path / "bad.json").write_text('{"results": {}}')
    with pytest.raises(UserError, match=r"bad.json is not a gac-report JSON \(no protocol, metric"):
        write_report(second, include=[tmp_path / "bad.json"])
    (tmp_path / "torn.json").write_text('{"results": ')
    with pytest.raises(UserError, match="torn.json is not JSON"):
        write_report(second, include=[tmp_path / "torn.json"])
    with pytest.raises(UserError, match="missing.json does not exist"):
        write_report(second, include=[tmp_path / "missing.json"])


def test_the_console_script_takes_a_comma_separated_include(tmp_path, cli) -> None:
    included = earlier_report(tmp_path)
    second = tmp_path / "second"
    save_run(second / "sac_2", "sac", 2, 700.0)
    out = cli("gac-report", [str(second), f"include={included},{tmp_path / 'no.json'}"])
    assert out.returncode == 2 and "no.json does not exist" in out.stderr
    out = cli("gac-report", [str(second), f"include={included}"])
    assert out.returncode == 0, out.stderr
    assert "700 ± 200 (n=3)" in out.stdout


def test_included_diagnostics_and_experts_join_the_sweeps(tmp_path) -> None:
    """GCL's effective sample size per run (Table 1's diagnostic) and an imitation report's
    expert column come through an include as they were written."""
    first, second = tmp_path / "first", tmp_path / "second"
    for sweep, seed, ess in ((first, 0, (4.0, 2.0)), (second, 1, (8.0, 6.0))):
        run = sweep / f"gcl_{seed}"
        run.mkdir(parents=True)
        cfg = {"env": {"name": "kw_edu", "family": "kw"}, "algo": {"name": "gcl"}, "seed": seed}
        OmegaConf.save(cfg, run / "config.yaml")
        records = [{"step": i, "train/effective_sample_size": v} for i, v in enumerate(ess)]
        (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
        (run / "metrics.json").write_text(json.dumps({"eval/reward_mse": 0.1 * (seed + 1)}))
    write_report(first, out=tmp_path / "first.md")
    write_report(second, out=tmp_path / "merged.md", include=[tmp_path / "first.json"])
    doc = json.loads((tmp_path / "merged.json").read_text())
    assert doc["results"] == {"kw_edu": {"gcl": [0.1, 0.2]}}
    assert doc["diagnostics"]["train/effective_sample_size"]["kw_edu"]["gcl"] == {
        "mean": [3.0, 7.0],
        "min": [2.0, 6.0],
        "last": [2.0, 6.0],
    }
    report = json.loads((tmp_path / "first.json").read_text())
    report["expert"] = {"kw_edu": 1.0}  # an expert column without its returns (older files)
    (tmp_path / "old.json").write_text(json.dumps(report))
    with pytest.raises(UserError, match="expert column for kw_edu without the demonstrations"):
        write_report(second, include=[tmp_path / "old.json"])
    report["expert_returns"] = {"kw_edu": [0.5, 1.5]}
    (tmp_path / "old.json").write_text(json.dumps(report))
    write_report(second, out=tmp_path / "merged.md", include=[tmp_path / "old.json"])
    assert json.loads((tmp_path / "merged.json").read_text())["expert"] == {"kw_edu": 1.0}


def test_a_run_incomplete_in_the_included_report_and_finished_in_the_sweep_counts_once(
    tmp_path,
) -> None:
    """direct_1 was killed when the first report was written; rerun in the same directory, it
    is the same run: its value counts, the old incomplete entry does not."""
    included = earlier_report(tmp_path)
    save_run(tmp_path / "first" / "direct_1", "direct", 1, 945.0)
    write_report(tmp_path / "first", out=tmp_path / "merged.md", include=[included])
    doc = json.loads((tmp_path / "merged.json").read_text())
    assert doc["results"]["walker_walk_slippery"]["direct"] == [950.0, 945.0]
    assert doc["runs"]["walker_walk_slippery"]["direct"]["incomplete"] == 0
    assert doc["excluded"] == []
    (entry,) = doc["included"]
    assert entry["superseded"] == [f"{tmp_path / 'first'}/direct_1"]
    assert entry["runs"]["walker_walk_slippery"] == {"direct": 1, "sac": 2}
