"""The typed schemas (gac.settings.schema) that validation walks: Hydra's ConfigStore holds them, a wrong
type or range of a key of each is one line naming it, every field names a key the shipped
configs hold, and gac/settings/validation.py keeps no hand list of keys."""

from __future__ import annotations

import ast
import dataclasses
import re
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

import gac.settings.validation
from gac.errors import UserError
from gac.settings.schema import SCHEMAS, TrainSchema
from gac.settings.validation import check_schema, validate_config
from tests.conftest import CONF_DIR, compose_train

REACH_SAC = ["env=mock_reach", "algo=sac"]
REACH_GAC = ["env=mock_reach", "algo=gac"]
KW_GAC = ["env=kw_edu", "algo=gac", "score=learned_kw"]


def schema_keys(schema: type = TrainSchema, prefix: str = "") -> list[str]:
    """The dotted keys a schema's fields name (its sections' recursively)."""
    keys = []
    for spec in dataclasses.fields(schema):
        default = spec.default_factory() if spec.default_factory is not dataclasses.MISSING else 0
        if dataclasses.is_dataclass(default):
            keys += schema_keys(type(default), f"{prefix}{spec.name}.")
        else:
            keys.append(f"{prefix}{spec.name}")
    return keys


def test_the_config_store_holds_the_schemas_and_hydra_finds_them() -> None:
    assert set(SCHEMAS) == {
        "train_schema",
        "counterfactual_schema",
        "env_schema",
        "rl_schema",
        "score_schema",
        "algo_dmc_schema",
    }
    store = ConfigStore.instance()
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):  # a filesystem dir
        for name, schema in SCHEMAS.items():
            fields = [f.name for f in dataclasses.fields(schema)]
            assert list(store.load(f"{name}.yaml").node.keys()) == fields
            assert list(compose(name).keys()) == fields
    assert OmegaConf.get_type(store.load("rl_schema.yaml").node) is SCHEMAS["rl_schema"]


def test_no_group_gains_a_choice() -> None:
    """The schemas sit outside the config groups: `rl=`, `score=`, ... list only the YAML files."""
    assert all("/" not in name for name in SCHEMAS)
    for group in ("env", "algo", "rl", "score"):
        assert group not in ConfigStore.instance().repo


@pytest.mark.parametrize(
    "overrides, message",
    [
        # the top-level train keys
        (["num_threads=abc"], "num_threads must be a positive integer; got 'abc'"),
        (["num_threads=0"], "num_threads must be a positive integer; got 0"),
        (["seed=2.5"], "seed must be an integer >= 0; got 2.5"),
        (["progress=1"], "progress must be true, false or auto; got 1"),
        (["demo_selection=last"], "demo_selection must be one of first, random; got 'last'"),
        # env
        (["env.log_every_steps=1.5"], "env.log_every_steps must be a positive integer; got 1.5"),
        (["env.horizon=0"], "env.horizon must be a positive integer; got 0"),
        (["env.gamma=1.5"], "env.gamma must be a number in [0.0, 1.0]; got 1.5"),
        (["env=kw_edu", "env.eval_every_steps=abc"], "env.eval_every_steps must be a positive"),
        ([*REACH_SAC, "env.from_pixels=maybe"], "env.from_pixels must be true or false"),
        # rl
        ([*REACH_SAC, "rl.tau=abc"], "rl.tau must be a number in (0.0, 1.0]; got 'abc'"),
        ([*REACH_SAC, "rl.tau=0"], "rl.tau must be a number in (0.0, 1.0]; got 0"),
        ([*REACH_SAC, "rl.hidden_depth=-1"], "rl.hidden_depth must be an integer >= 0; got -1"),
        ([*REACH_SAC, "rl.save_replay=1"], "rl.save_replay must be true or false; got 1"),
        ([*REACH_SAC, "rl.batch_size=null"], "rl.batch_size must be a positive integer; got None"),
        ([*REACH_SAC, "rl.log_std_bounds=[a,2]"], "rl.log_std_bounds[0] must be a number"),
        ([*REACH_SAC, "rl.name=3"], "rl.name must be a string; got 3"),
        # score
        ([*REACH_GAC, "score.alpha_g=high"], "score.alpha_g must be a number in (0.0, 1.0]"),
        ([*REACH_GAC, "score.alpha_g=1.5"], "score.alpha_g must be a number in (0.0, 1.0]"),
        ([*REACH_GAC, "score.num_indicators=-1"], "score.num_indicators must be an integer >= 0"),
        ([*REACH_GAC, "score.guard.factor=1"], "score.guard.factor must be a number in (1.0, inf]"),
        ([*KW_GAC, "score.hidden_dim=wide"], "score.hidden_dim must be a positive integer"),
        # algo.dmc (GAC's, and the imitation agents' keys of the same name)
        ([*REACH_GAC, "algo.dmc.warmup_updates=abc"], "algo.dmc.warmup_updates must be an integer"),
        ([*REACH_GAC, "algo.dmc.initial_batch_size=0"], "algo.dmc.initial_batch_size must be a"),
        ([*REACH_GAC, "algo.dmc.past_learner_weight=-1"], "algo.dmc.past_learner_weight must be"),
        ([*REACH_GAC, "algo.dmc.reward_sigmoid=yes"], "algo.dmc.reward_sigmoid must be true or"),
        ([*REACH_GAC, "algo.dmc.reward_update_until=0"], "algo.dmc.reward_update_until must be"),
        ([*REACH_GAC, "algo.dmc.sac.init_temperature=0"], "algo.dmc.sac.init_temperature must"),
        (["env=mock_reach", "algo=dac", "algo.dmc.reward_lr=-1"], "algo.dmc.reward_lr must be a"),
    ],
)
def test_a_wrong_type_or_range_is_one_line_naming_the_key(overrides, message) -> None:
    with pytest.raises(UserError) as info:
        validate_config(compose_train(overrides), set())
    text = str(info.value)
    assert message in text and "\n" not in text
    assert text.startswith(message.split(" ", 1)[0]), text


def test_null_is_a_value_only_where_the_schema_says_so() -> None:
    cfg = compose_train(
        [*REACH_GAC, "score.guard.factor=null", "algo.dmc.sac_reset_every_steps=null"]
    )
    validate_config(cfg, set())
    validate_config(compose_train(["env=walker_walk", "algo=transfer", "algo.source=x"]), set())


def test_integral_floats_are_counts_and_become_ints() -> None:
    cfg = compose_train([*REACH_SAC, "num_steps=1e3", "rl.batch_size=64.0", "seed=1.0"])
    validate_config(cfg, set())
    assert (cfg.num_steps, cfg.rl.batch_size, cfg.seed) == (1000, 64, 1)
    assert all(type(v) is int for v in (cfg.num_steps, cfg.rl.batch_size, cfg.seed))


def test_every_field_names_a_key_of_a_shipped_config() -> None:
    """A field whose key no config holds (a typo, a retired option) would check nothing."""
    configs = [compose_train(o) for o in (REACH_GAC, ["env=gridworld", "algo=gac"], KW_GAC)]
    absent = object()
    unused = [
        key
        for key in schema_keys()
        if all(OmegaConf.select(c, key, default=absent) is absent for c in configs)
    ]
    assert unused == []


def test_the_shipped_run_configs_pass_the_schema() -> None:
    """Saved runs (docs/results/runs/**/config.yaml, read by gac-evaluate, gac-transfer and
    gac-report) still satisfy the schemas."""
    paths = sorted((Path(CONF_DIR).parent / "docs" / "results").rglob("config.yaml"))
    for path in paths:
        check_schema(OmegaConf.load(path))


def test_validation_keeps_no_hand_list_of_keys() -> None:
    """No literal dict, tuple, list or set of config keys in gac/settings/validation.py: the keys, their
    types and ranges are the schemas' fields."""
    keys = set(schema_keys())
    dotted = re.compile(r"^[a-z_]+(\.[a-z_]+)+$")
    tree = ast.parse(Path(gac.settings.validation.__file__).read_text())
    for node in tree.body:  # module level: no collection naming schema keys
        if isinstance(node, ast.Assign | ast.AnnAssign) and isinstance(
            node.value, ast.Dict | ast.Tuple | ast.List | ast.Set
        ):
            names = {
                n.value
                for n in ast.walk(node.value)
                if isinstance(n, ast.Constant) and isinstance(n.value, str)
            }
            assert not names & keys, names & keys
    for node in ast.walk(tree):  # anywhere: no collection of dotted keys
        if isinstance(node, ast.Dict | ast.Tuple | ast.List | ast.Set):
            items = node.keys if isinstance(node, ast.Dict) else node.elts
            strings = [
                n.value for n in items if isinstance(n, ast.Constant) and isinstance(n.value, str)
            ]
            assert not [s for s in strings if dotted.match(s)], strings
