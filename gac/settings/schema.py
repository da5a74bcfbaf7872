"""The typed schemas of the settings a user types, held by Hydra's ConfigStore.

One dataclass per section of the composed `gac-train` config: the top-level keys (`TrainSchema`),
the SAC preset `rl` (conf/rl/), the Q-gradient config `score` (conf/score/), the keys every `env`
shares (conf/env/) and the DMC agents' options `algo.dmc` (GAC's, conf/algo/gac.yaml and
gac_presets/). A field's type is its declaration; its range sits beside it, written by the
helpers below into the field's metadata (`{"ge": 1}`, `{"gt": 0.0, "le": 1.0}`, `{"choices":
...}`). `gac.settings.validation.check_schema` walks the fields, so a wrong type or range is one
`UserError` naming the dotted key. The values themselves live in the YAML files only (every
default here is `???`), and a key no field names is not checked: an env's or an algorithm's
own keys compose as before.

Integers accept an integral float (`num_steps=1e5`) and are normalised to an int.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from gac.data.demos import DEMO_SELECTIONS


# ----- ranges, declared beside each field --------------------------------------------------------
def count(least: int = 1) -> Any:
    """An integer >= `least` (a count, a size, a cadence in steps)."""
    return field(default=MISSING, metadata={"ge": least})


def positive() -> Any:
    """A real number > 0 (a step size, a temperature)."""
    return field(default=MISSING, metadata={"gt": 0.0})


def nonnegative() -> Any:
    """A real number >= 0 (a weight or a step size that 0 turns off)."""
    return field(default=MISSING, metadata={"ge": 0.0})


def rate(low_inclusive: bool = False) -> Any:
    """A real number in (0, 1] (or [0, 1]): a discount, a mixing rate."""
    return field(default=MISSING, metadata={"ge" if low_inclusive else "gt": 0.0, "le": 1.0})


def above(low: float) -> Any:
    """A real number > `low`."""
    return field(default=MISSING, metadata={"gt": low})


def choice(*choices: Any) -> Any:
    """One of `choices` (compared with their types: 1 is not true)."""
    return field(default=MISSING, metadata={"choices": choices})


def given() -> Any:
    """Any value of the field's type."""
    return field(default=MISSING)


def section(schema: type) -> Any:
    """A nested section, checked when the composed config has it."""
    return field(default_factory=schema)


# ----- the sections ------------------------------------------------------------------------------
@dataclass
class RLSchema:
    """`rl`: the SAC preset (conf/rl/cpu.yaml, paper.yaml, authors_cpu.yaml; shared keys in
    conf/rl/base/common.yaml)."""

    name: str = given()  # the preset: cpu | paper | authors_cpu
    hidden_dim: int = count()  # actor and critic width
    hidden_depth: int = count(0)  # hidden layers
    batch_size: int = count()  # replay transitions per update
    lr: float = positive()  # actor, critic and temperature step size
    init_temperature: float = positive()  # SAC's initial alpha
    learn_temperature: bool = given()  # false: alpha fixed at init_temperature
    seed_steps: int = count(0)  # uniform-random steps before the first update
    tau: float = rate()  # target critic mixing rate
    target_update_every_steps: int = count()
    actor_update_every_steps: int = count()
    replay_capacity: int = count()
    discount: float = rate()  # gamma
    log_std_bounds: list[float] = given()  # the actor's [low, high] log std
    eval_every_steps: int = count()
    num_eval_episodes: int = count()
    num_final_eval_episodes: int = count(0)
    log_every_steps: int = count()
    checkpoint_every_steps: int = count()
    save_replay: bool = given()  # the replay buffer inside latest.pt
    reward_snapshot_every_steps: int | None = count()  # null: no reward snapshots
    q_gradient_check_rollouts: int = count(0)  # 0: no Monte Carlo check at evals


@dataclass
class GuardSchema:
    """`score.guard`: the Q-gradient guard (gac.score.guard.QGradientGuard)."""

    factor: float | None = above(1.0)  # x the running median that skips a step (null: watch only)
    patience: int = count()
    window: int = count()
    min_history: int = count()


@dataclass
class ScoreSchema:
    """`score`: exact or learned Q-gradients (conf/score/*.yaml; `method` is exact's, the rest
    learned's)."""

    name: str = given()  # exact | learned
    method: str = given()  # exact: solve | iteration
    preset: str | None = given()  # the rl preset or family learned_<preset> is for
    hidden_dim: int = count()  # g_psi and s_omega width
    hidden_depth: int = count(0)
    lr_q_gradient: float = positive()  # eta_psi (Eq. 4)
    lr_score: float = positive()  # eta_omega (Eq. 5)
    alpha_g: float = rate()  # target Q-gradient mixing rate
    target_update_every: int = count()
    num_q_updates: int = count()  # N_psi
    q_update_every_steps: int = count()  # GAC on DMC: the N_psi Eq. 4 steps every k env steps
    batch_size: int = count()  # transitions per Eq. 4 / Eq. 5 step
    use_score_net: bool = given()
    num_indicators: int = count(0)
    precision: str = choice("float32", "bfloat16", "auto")  # g_psi's matmuls (gac.score.precision)
    reward_grad: str = given()  # auto | func | closed_form
    discount: float = rate(low_inclusive=True)  # gamma of Eq. 4
    guard: GuardSchema = section(GuardSchema)


@dataclass
class EnvSchema:
    """`env`: the keys the env configs share (conf/env/*.yaml, base/); a family's own keys are
    its workspace's to check."""

    name: str = given()
    family: str = given()  # tabular | kw | dmc
    workspace: str = given()  # the Workspace class that runs the family
    num_steps: int = count()  # the family's default budget
    log_every_steps: int = count()
    checkpoint_every_steps: int = count()
    eval_every_steps: int = count()
    num_demos: int = count()  # demonstrations the env simulates (tabular, KW)
    horizon: int | None = count()  # periods; tabular null: infinite horizon
    gamma: float = rate(low_inclusive=True)  # tabular discount (0: myopic)
    from_pixels: bool = given()  # DMC
    action_repeat: int = count()  # DMC


@dataclass
class GACSACSchema:
    """`algo.dmc.sac`: GAC's changes to the shared SAC learner (conf/algo/base/sac_learner.yaml)."""

    init_temperature: float | None = positive()  # null (algo=transfer): the source run's
    actor_update_every_steps: int = count()


@dataclass
class GACDMCSchema:
    """`algo.dmc`: GAC's options on DMC (conf/algo/gac.yaml, gac_presets/, gac_protocols/). The
    imitation agents on SAC name their reward's options alike (dac, airl, gcl: reward_lr,
    reward_update_every_steps, ...), so these fields check theirs too; a key an agent lacks is
    not checked."""

    reward_hidden_dim: int = count()
    reward_hidden_depth: int = count(0)
    reward_sigmoid: bool = given()
    reward_state_only: bool = given()
    reward_lr: float = nonnegative()  # eta_r (0: a frozen reward)
    reward_update_every_steps: int = count()  # N_theta
    reward_update_until: float | None = positive()  # an env step, or a fraction <= 1 of num_steps
    reward_lr_decay: str = given()  # constant | linear
    warmup_updates: int = count(0)
    reward_normalization: str = given()  # none | standardize
    expert_batch_size: int | None = count()  # null: the replay batch size
    initial_batch_size: int = count()
    initial_capacity: int = count()
    reward_states: str = given()  # initial | demonstrations
    learner_starts: str = given()  # episodes | demonstrations
    reward_optimizer: str = given()  # adam | sgd (the agent checks the name)
    sac_reset_every_steps: int | None = count()  # null: SAC never restarts
    past_learner_weight: float = nonnegative()
    reward_gradient_penalty: float = nonnegative()
    sac_reset_clears_replay: bool = given()
    sac: GACSACSchema = section(GACSACSchema)


@dataclass
class AlgoSchema:
    """`algo`: its name; its DMC section is `GACDMCSchema` (the tabular and KW sections are the
    estimators' to check)."""

    name: str = given()
    dmc: GACDMCSchema = section(GACDMCSchema)


@dataclass
class TrainSchema:
    """The `gac-train` config (conf/train.yaml): its top-level keys and the sections above."""

    seed: int = count(0)
    num_steps: int = count()  # the run's budget (1e5 is accepted: 100000)
    device: str = given()  # cpu | cuda | cuda:<n> | mps (gac.settings.validation.check_device)
    num_threads: int | None = count()  # torch's and the BLAS's (gac.run.threads); null: theirs
    progress: bool | str | None = choice(True, False, "auto")
    demos: str | None = given()
    num_demos: int | None = count()  # null: all
    demo_selection: str | None = choice(*DEMO_SELECTIONS)  # null: first
    env: EnvSchema = section(EnvSchema)
    algo: AlgoSchema = section(AlgoSchema)
    rl: RLSchema = section(RLSchema)
    score: ScoreSchema = section(ScoreSchema)


@dataclass
class CounterfactualSchema:
    """The `gac-counterfactual` config (conf/counterfactual.yaml); its env is a KW env
    (`gac.settings.preflight.check_counterfactual_request` checks the family and scenarios)."""

    theta: bool | str = given()  # true | <run dir> with a theta.json
    scenarios: list[str] = given()  # tuition | military (gac.envs.kw.counterfactual.SCENARIOS)
    amounts: list[float] = given()  # dollars per year
    sweep: list[float] = given()
    progress: bool | str | None = choice(True, False, "auto")
    num_threads: int | None = count()  # torch's and the BLAS's (gac.run.threads); null: theirs
    env: EnvSchema = section(EnvSchema)


# ConfigStore names: one per section (none in a config group, so no group gains a choice).
SCHEMAS: dict[str, type] = {
    "train_schema": TrainSchema,
    "counterfactual_schema": CounterfactualSchema,
    "env_schema": EnvSchema,
    "rl_schema": RLSchema,
    "score_schema": ScoreSchema,
    "algo_dmc_schema": GACDMCSchema,
}


def register() -> None:
    """Store the schemas in Hydra's ConfigStore (idempotent; done at import)."""
    store = ConfigStore.instance()
    for name, schema in SCHEMAS.items():
        store.store(name=name, node=schema)


register()
