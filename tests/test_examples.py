"""The shipped bus-engine example (gac.examples.bus_engine): the files are what its module writes,
and the README's `env=tabular_file` command on them recovers the simulation's truth within its
standard errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gac.examples import bus_engine
from gac.tabular import Demonstrations, load_tabular_problem
from gac.workspace import make_workspace
from tests.conftest import compose_train


def test_the_shipped_files_are_what_the_module_writes(tmp_path) -> None:
    model, choices = bus_engine.write(tmp_path / "model.npz", tmp_path / "choices.csv")
    assert choices.read_text() == bus_engine.CHOICES_FILE.read_text()
    fresh, shipped = load_tabular_problem(model), load_tabular_problem(bus_engine.MODEL_FILE)
    assert (fresh.mdp.P != shipped.mdp.P).nnz == 0 and fresh.mdp.gamma == shipped.mdp.gamma
    np.testing.assert_array_equal(fresh.reward.features, shipped.reward.features)
    assert shipped.feature_names == bus_engine.NAMES
    np.testing.assert_array_equal(shipped.theta_true, bus_engine.THETA_TRUE)
    demos = Demonstrations.load(bus_engine.CHOICES_FILE)
    assert demos.states.shape == (bus_engine.NUM_BUSES, bus_engine.NUM_MONTHS)


def test_the_readme_command_recovers_the_truth(tmp_path) -> None:
    cfg = compose_train(
        [
            "env=tabular_file",
            f"env.path={bus_engine.MODEL_FILE}",
            f"env.demos={bus_engine.CHOICES_FILE}",
            "algo=mle",
            "progress=false",
        ]
    )
    make_workspace(cfg, tmp_path).train()
    theta = json.loads((tmp_path / "theta.json").read_text())
    assert theta["names"] == list(bus_engine.NAMES)
    for hat, true, se in zip(
        theta["theta_hat"], theta["theta_true"], theta["std_err_sandwich"], strict=True
    ):
        assert abs(hat - true) < 3 * se and se < 0.5, (hat, true, se)
    assert theta["theta_true"] == pytest.approx(list(bus_engine.THETA_TRUE))
