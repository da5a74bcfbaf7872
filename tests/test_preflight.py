"""gac-train refuses a bad request before Hydra starts (gac.settings.preflight, issue 41): a bad override,
an unknown group choice, a value of the wrong type, a missing required value, an algorithm that
does not run on the env's family, a bad value inside a command-line sweep, an option's old path:
each is one `error:` line (exit 2) naming the key or listing the choices, and no run directory
(no Hydra log) is created."""

from __future__ import annotations

import sys

import pytest

import gac.commands.cli
from gac.settings.preflight import combinations, moved_key_hint


def _refused(monkeypatch, capsys, tmp_path, args: list[str]) -> str:
    run = tmp_path / "run"
    sweep = tmp_path / "sweep"
    argv = ["gac-train", *args, f"hydra.run.dir={run}", f"hydra.sweep.dir={sweep}"]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit) as info:
        gac.commands.cli.train()
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert info.value.code == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert not run.exists() and not sweep.exists()  # nothing written: no run dir, no cli.log
    return lines[0]


@pytest.mark.parametrize(
    "args, expected",
    [
        (["algo=gacc"], "algo=gacc: no such algo config; the choices are airl, bc, dac"),
        (["env=walker_run"], "env=walker_run: no such env config; the choices are"),
        (["experiment=table9"], "experiment=table9: no such experiment config"),
        (["env=walker_walk", "algo.dmc.reward_lr=abc"], "algo.dmc.reward_lr must be a number"),
        (["env=kw_edu", "env.horizon=ten"], "env.horizon must be a positive integer; got 'ten'"),
        (["env=tabular_file", "algo=mle"], "env.path is missing (`???`): give it, e.g. env.path="),
        (["env=walker_walk", "algo=transfer"], "algo.source is missing"),
        (["env=walker_walk", "algo=mle"], "algo=mle does not run on env=walker_walk (a dmc env)"),
        (["env=kw_edu", "algo=bc"], "the algorithms for kw envs are gac, gcl, mle, msm"),
        (["env=walker_walk", "nonsense_key=3"], "nonsense_key: no such setting"),
        (
            ["env=walker_walk", "rl.gac.reward_lr=1e-4"],
            "rl.gac.reward_lr is now algo.dmc.reward_lr",
        ),
        (["-m", "seed=0,1", "algo=gac,mlee"], "algo=mlee: no such algo config"),
        (["-m", "seed=0,-1"], "seed must be an integer >= 0; got -1"),
    ],
)
def test_a_bad_request_is_one_line_and_writes_nothing(
    monkeypatch, capsys, tmp_path, args, expected
) -> None:
    assert expected in _refused(monkeypatch, capsys, tmp_path, args)


def test_sweeps_expand_to_every_combination() -> None:
    jobs = combinations(["seed=0,1", "algo=gac,mle", "env=gridworld"])
    assert jobs == [
        ["seed=0", "algo=gac", "env=gridworld"],
        ["seed=0", "algo=mle", "env=gridworld"],
        ["seed=1", "algo=gac", "env=gridworld"],
        ["seed=1", "algo=mle", "env=gridworld"],
    ]


def test_old_paths_name_their_new_home() -> None:
    assert moved_key_hint("rl.gac.sac_reset_every_steps") == "algo.dmc.sac_reset_every_steps"
    assert moved_key_hint("rl.gac.init_temperature") == "algo.dmc.sac.init_temperature"
    assert moved_key_hint("rl.lr") is None
