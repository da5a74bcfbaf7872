"""The parameter tables ship inside the package, and malformed tables are refused when read."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gac
from gac.envs.kw import params as kwp
from gac.envs.kw.params import TABLES, kw_data_dir, load_params, resolve_table

PACKAGE_DIR = Path(gac.__file__).resolve().parent
TABLE_DIR = PACKAGE_DIR / "envs" / "kw" / "tables"


@pytest.fixture
def no_env(monkeypatch):
    monkeypatch.delenv("GAC_KW_DIR", raising=False)


def test_default_table_loads_from_the_package_folder(no_env):
    assert kw_data_dir().resolve() == TABLE_DIR
    path = resolve_table("reestimated").resolve()
    assert path.is_relative_to(PACKAGE_DIR) and path.parent == TABLE_DIR
    p = load_params()
    assert p.theta.shape == (63,) and np.isfinite(p.theta).all()
    assert 0.0 < p.delta < 1.0


@pytest.mark.parametrize("name", sorted(TABLES))
def test_both_named_tables_load_from_the_package(no_env, name):
    assert resolve_table(name).resolve() == TABLE_DIR / TABLES[name]
    p = load_params(name)
    assert p.theta.shape == (63,) and np.isfinite(p.theta).all()
    assert 0.0 < p.delta < 1.0
    assert p.school_start_prob.sum() == pytest.approx(1.0)


def test_published_table_keeps_minus_1e300_as_an_impossible_choice(no_env):
    # the published table marks "lagged school at 7 years of schooling" with -1e300
    assert (TABLE_DIR / TABLES["published"]).read_text().count(",-1e300\n") == 1
    p = load_params("published")
    assert p.lag_logits[0, 0] == -np.inf
    assert np.isfinite(np.delete(p.lag_logits.ravel(), 0)).all()


def test_gac_kw_dir_overrides_the_package_folder(monkeypatch, tmp_path):
    (tmp_path / TABLES["reestimated"]).write_text(
        (TABLE_DIR / TABLES["reestimated"])
        .read_text()
        .replace("delta,delta,0.9371", "delta,delta,0.9")
    )
    monkeypatch.setenv("GAC_KW_DIR", str(tmp_path))
    assert kw_data_dir() == tmp_path
    assert load_params().delta == 0.9
    with pytest.raises(FileNotFoundError, match="GAC_KW_DIR"):
        load_params("published")  # not in the override folder


def _lines() -> list[str]:
    return (TABLE_DIR / TABLES["reestimated"]).read_text().splitlines(keepends=True)


def _write(tmp_path: Path, lines: list[str]) -> Path:
    path = tmp_path / "broken_table.csv"
    path.write_text("".join(lines))
    return path


def _set_value(lines: list[str], category: str, name: str, value: str) -> list[str]:
    prefix = f"{category},{name},"
    idx = [i for i, ln in enumerate(lines) if ln.startswith(prefix)]
    assert len(idx) == 1, prefix
    out = list(lines)
    out[idx[0]] = f"{prefix}{value}\n"
    return out


@pytest.mark.parametrize(
    ("category", "name", "value", "problem"),
    [
        ("wage_white_collar", "exp_school", "nan", "not finite"),
        ("nonpec_home", "constant", "inf", "not finite"),
        ("lagged_choice_1_school", "seven_years_of_schooling", "-inf", "not finite"),
        ("delta", "delta", "NaN", "not finite"),
        ("nonpec_school", "constant", "12o0", "not a number"),
        ("wage_military", "constant", "", "not a number"),
    ],
)
def test_bad_values_are_refused_naming_file_and_row(tmp_path, category, name, value, problem):
    path = _write(tmp_path, _set_value(_lines(), category, name, value))
    with pytest.raises(ValueError) as err:
        load_params(path)
    msg = str(err.value)
    assert str(path) in msg and problem in msg
    assert f"({category}, {name})" in msg


def test_minus_1e300_in_a_copy_is_accepted(tmp_path):
    lines = _set_value(_lines(), "lagged_choice_1_school", "eight_years_of_schooling", "-1e300")
    p = load_params(_write(tmp_path, lines))
    assert p.lag_logits[1, 0] == -np.inf


def test_removed_reward_row_is_refused(tmp_path):
    lines = [ln for ln in _lines() if not ln.startswith("wage_blue_collar,exp_school,")]
    assert len(lines) == len(_lines()) - 1
    path = _write(tmp_path, lines)
    with pytest.raises(ValueError, match="expected 63 reward parameters, found 62") as err:
        load_params(path)
    assert str(path) in str(err.value)


def test_removed_row_of_a_shared_coefficient_is_refused(tmp_path):
    # still 63 distinct parameters: only one alternative loses the shared term
    lines = [ln for ln in _lines() if not ln.startswith("nonpec_home,common_hs_graduate,")]
    path = _write(tmp_path, lines)
    with pytest.raises(
        ValueError, match=r"missing reward row\(s\) \(nonpec_home, common_hs_graduate\)"
    ) as err:
        load_params(path)
    assert str(path) in str(err.value)


def test_removed_initial_condition_row_is_refused(tmp_path):
    lines = [ln for ln in _lines() if not ln.startswith("maximum_exp,school,")]
    path = _write(tmp_path, lines)
    with pytest.raises(ValueError, match="missing row") as err:
        load_params(path)
    assert str(path) in str(err.value)


@pytest.mark.parametrize(
    "prefix", ["nonpec_white_collar,constant,", "delta,delta,", "type_1,up_to_nine_years_school,"]
)
def test_duplicated_row_is_refused(tmp_path, prefix):
    lines = _lines()
    (row,) = [ln for ln in lines if ln.startswith(prefix)]
    path = _write(tmp_path, [*lines, row])
    with pytest.raises(ValueError, match="duplicated row") as err:
        load_params(path)
    assert str(path) in str(err.value)
    cat, name = prefix.split(",")[:2]
    assert f"({cat}, {name})" in str(err.value)


def test_duplicated_row_with_a_different_value_is_refused(tmp_path):
    lines = _lines()
    path = _write(tmp_path, [*lines, "nonpec_home,constant,0\n"])
    with pytest.raises(ValueError, match="duplicated row"):
        load_params(path)


def test_short_row_is_refused(tmp_path):
    path = _write(tmp_path, [*_lines(), "nonpec_home,extra\n"])
    with pytest.raises(ValueError, match="expected 3 fields") as err:
        kwp.read_rows(path)
    assert str(path) in str(err.value)
