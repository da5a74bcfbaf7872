"""Parameter tables and the reward: 63 parameters, values by hand, exact Jacobian vs FD."""

from __future__ import annotations

import numpy as np
import pytest

from gac.envs.kw.params import NUM_ACTIONS, load_params, param_index, read_rows, resolve_table
from gac.envs.kw.reward import PERIOD_CONSTANTS, covariate, state_features


def test_table_has_63_reward_parameters_with_shared_ones_once():
    p = load_params()
    assert len(p.theta) == 63 and len(set(p.names)) == 63
    assert sum(n.startswith("common.") for n in p.names) == 3
    assert p.delta == pytest.approx(0.9371)
    assert p.school_start_prob.sum() == pytest.approx(1.0)
    # non-pecuniary values are in thousands of dollars
    assert p.theta[param_index(p.names, "nonpec_home.constant")] == pytest.approx(24.3014517)


def test_missing_table_and_unknown_parameter_are_clear_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="GAC_KW_DIR"):
        resolve_table(tmp_path / "nope.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="category,name,value"):
        read_rows(bad)
    with pytest.raises(ValueError, match="unknown KW reward parameter"):
        param_index(load_params().names, "nonpec_school.tuition")


def test_reward_by_hand(model4):
    # A type-2 agent at period 3 with 2 years wc, 0 bc, 1 mil, 12 years of school, lagged wc.
    p, rw = model4.params, model4.reward
    states = np.array([[2, 0, 1, 12, 0]], dtype=np.int16)
    r = rw.values(p.theta, rw.design(states, 3), 2)[0]
    th = dict(zip(p.names, p.theta, strict=True))
    log_wage_wc = (
        th["wage_white_collar.constant"]
        + 12 * th["wage_white_collar.exp_school"]
        + 2 * th["wage_white_collar.exp_white_collar"]
        + 0.04 * th["wage_white_collar.exp_white_collar_square"]
        + th["wage_white_collar.exp_military"]
        + th["wage_white_collar.hs_graduate"]
        + 3 * th["wage_white_collar.period"]
        + th["wage_white_collar.any_exp_white_collar"]
        + th["wage_white_collar.work_white_collar_lagged"]
        + th["wage_white_collar.type_2"]
    )
    nonpec_wc = (
        th["nonpec_white_collar.constant"]
        + th["common.common_hs_graduate"]
        + th["common.military_dropout"]
    )
    assert r[0] == pytest.approx(np.exp(log_wage_wc) / 1000 + nonpec_wc, rel=1e-12)
    school = (
        th["nonpec_school.constant"]
        + th["nonpec_school.returns_to_college"]
        + 3 * th["nonpec_school.period"]
        + th["common.common_hs_graduate"]
        + th["nonpec_school.hs_graduate"]
        + th["common.military_dropout"]
        + th["nonpec_school.type_2"]
    )
    assert r[3] == pytest.approx(school, rel=1e-12)
    home = (
        th["nonpec_home.constant"]
        + th["nonpec_home.is_young_adult"]
        + th["common.common_hs_graduate"]
        + th["common.military_dropout"]
        + th["nonpec_home.type_2"]
    )
    assert r[4] == pytest.approx(home, rel=1e-12)


@pytest.mark.parametrize("type_id", [0, 3])
def test_jacobian_matches_finite_differences(model4, type_id, rng):
    p, rw = model4.params, model4.reward
    states = model4.space.periods[3].states
    design = rw.design(states, 3)
    theta = p.theta + 0.01 * rng.standard_normal(63)
    jac = rw.jacobian(theta, design, type_id)
    assert jac.shape == (len(states), NUM_ACTIONS, 63)
    eps = 1e-6
    for j in range(63):
        e = np.zeros(63)
        e[j] = eps
        fd = rw.values(theta + e, design, type_id) - rw.values(theta - e, design, type_id)
        np.testing.assert_allclose(jac[..., j], fd / (2 * eps), rtol=1e-6, atol=1e-7)
    v = rng.standard_normal(63)
    np.testing.assert_allclose(rw.directional(theta, design, type_id, v), jac @ v, rtol=1e-10)


def test_covariates_and_state_features():
    states = np.array([[0, 3, 1, 16, 3], [1, 0, 0, 11, 4]], dtype=np.int16)
    np.testing.assert_array_equal(covariate("returns_to_college", states, 6), [0, 0])
    np.testing.assert_array_equal(covariate("returns_to_high_school", states, 6), [0, 1])
    np.testing.assert_array_equal(covariate("not_exp_blue_collar_lagged", states, 6), [1, 0])
    np.testing.assert_array_equal(covariate("military_dropout", states, 6), [1, 0])
    np.testing.assert_allclose(covariate("exp_blue_collar_square", states, 6), [0.09, 0.0])
    with pytest.raises(ValueError, match="unknown Keane-Wolpin covariate"):
        covariate("height", states, 0)
    f = state_features(states, 3, 1)
    assert f.shape == (2, 25)
    assert f[0, 0] == 3 and f[0, 11] == 1.0 and f[0, 10:14].sum() == 1.0  # period; type 1


def test_design_holds_each_distinct_state_covariate_once(model4):
    rw = model4.reward
    states = model4.space.periods[3].states
    design = rw.design(states, 3)
    names = set(c for cov in rw.wage_cov + rw.nonpec_cov for c in cov)
    # one row per distinct state function: period constants are scalars, aliases share a row
    assert set(rw.row_names) == names - set(PERIOD_CONSTANTS) - {
        "common_hs_graduate",
        "common_co_graduate",
    }
    assert design.rows.shape == (len(rw.row_names), len(states))
    for j, c in enumerate(rw.row_names):
        np.testing.assert_array_equal(design.row(j), covariate(c, states, 3))
    np.testing.assert_array_equal(
        covariate("common_hs_graduate", states, 3), design.row(rw.row_names.index("hs_graduate"))
    )
    # stored compactly: exact float32 numerators (exp^2, not exp^2 / 100), float64 products
    assert design.rows.dtype == np.float32 and design.dtype == np.float64
    assert design.divisors[rw.row_names.index("exp_white_collar_square")] == 100.0
    # each kind's covariates are one contiguous slice of the rows
    for cov, rows in ((rw.wage_cov, rw.wage_rows), (rw.nonpec_cov, rw.nonpec_rows)):
        used = {c for names in cov for c in names if c not in PERIOD_CONSTANTS}
        used = {{"common_hs_graduate": "hs_graduate"}.get(c, c) for c in used}
        used = {{"common_co_graduate": "co_graduate"}.get(c, c) for c in used}
        assert used == set(rw.row_names[rows])
    assert dict(zip(rw.constant_names, design.constants, strict=True))["period"] == 3.0


def test_a_covariate_that_is_not_an_exact_float32_keeps_the_design_in_float64():
    from gac.envs.kw.reward import Design, _compact

    exact = np.array([[0.0, 3.0, 2500.0]])
    assert _compact(exact).dtype == np.float32
    assert _compact(exact + 0.1).dtype == np.float64  # 0.1 is not a float32
    assert _compact(np.array([[2.0**25]])).dtype == np.float64
    d = Design(_compact(exact), np.array([100.0]), np.zeros(0), np.dtype(np.float64))
    np.testing.assert_array_equal(d.row(0), exact[0] / 100.0)
    blocks = list(d.blocks(chunk=2))
    assert [(lo, hi) for lo, hi, _ in blocks] == [(0, 2), (2, 3)]
    assert all(b.dtype == np.float64 for _, _, b in blocks)
