"""Shared small Keane-Wolpin models for the tests (short horizons keep the suite fast)."""

from __future__ import annotations

import numpy as np
import pytest

from gac.envs.kw.solve import KWModel, make_model


@pytest.fixture(scope="session")
def model4() -> KWModel:
    """T = 4 (415 core states per type), float64."""
    return make_model(horizon=4)


@pytest.fixture(scope="session")
def model6() -> KWModel:
    return make_model(horizon=6)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(0)
