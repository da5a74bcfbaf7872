"""Table 1 at T = 10 as an experiment config that reproduces the committed tables' protocol."""

from __future__ import annotations

import json

import pytest
from omegaconf import OmegaConf

from tests.conftest import REPO, compose_train

# algo.kw.learned keys the committed tables recorded that now live in score=learned_kw only
MOVED_TO_SCORE = ("hidden_dim", "alpha_g")


@pytest.mark.parametrize(
    ("results", "overrides"),
    [
        ("table1_t10.json", []),
        ("table1_t10_l2.json", ["protocol.name=table1_t10_l2", "protocol.l2=0.0025"]),
    ],
)
def test_table1_t10_composes_the_committed_protocol(results: str, overrides: list[str]) -> None:
    protocol = json.loads((REPO / "docs" / "results" / results).read_text())["protocol"]
    for env in ("kw_edu", "kw_mil"):
        for algo in ("gac", "mle", "gcl", "msm"):
            cfg = compose_train(["experiment=table1_t10", f"env={env}", f"algo={algo}", *overrides])
            assert cfg.env.horizon == 10 and cfg.num_steps == protocol["num_steps"][env]
            assert cfg.score.name == "exact"
            committed = json.loads(json.dumps(protocol[algo][env]))
            for key in MOVED_TO_SCORE:  # unread by these score=exact runs; now score=learned_kw's
                committed.get("learned", {}).pop(key, None)
            composed = OmegaConf.to_container(cfg.algo.kw, resolve=True)
            composed.pop("_target_")  # a class path, not a setting: reports leave it out
            assert composed == committed, algo
            for key in ("env.table", "env.sigma", "env.num_demos", "env.init_noise"):
                assert OmegaConf.select(cfg, key) == protocol[key], key
