"""Gradient Actor-Critic (Algorithm 3): MaxEnt IRL along learned Q-gradients, on SAC.

Per env step (one GAC iteration with N = 1 score-learning step):
  1. `update_q_gradients`: Eq. 4 for the learner Q-gradient g_L on the replay batch
     (a' ~ pi_phi(.|x')) and for the expert Q-gradient g_E on a demonstration batch
     (a' = the expert's own next action: score-learning with phi = None), both with the
     current grad_theta r_theta from `gac.score.per_sample_reward_grad`;
  2. every N_theta steps `update_reward`: theta ascends Eq. 7,
     mean g_E(x0, a0) - mean g_L(x0~, a0~ ~ pi_phi(.|x0~)), at the demonstrations' first
     state-actions (x0, a0) and the learner's episode starts x0~;
  3. one SAC step on r_theta (the "RL" step of Algorithm 2).

Q-gradients come from `gac.score.ScoreLearner`, configured by the `score` group
(`score=learned`): one network with a learner/expert indicator (`num_indicators: 2`, both
regressions in one batched Eq. 4 step) or two networks (`num_indicators: 0`).

With `score.q_update_every_steps: k` > 1 (an option, not the default) the Eq. 4 steps of 1.
run only at every k-th env step: g_psi lags the moving reward and policy by ~k times more
steps, for a GAC step that costs SAC's plus 1/k of the Eq. 4 step (tests/score/
test_ground_truth.py measures the tracking error on the tabular ground truth at k = 1, 2, 4).

Where this differs from the paper's Algorithm 3:
  - the order inside an iteration is the authors' (Q-gradient steps, the reward step, then the
    SAC step; Algorithm 2 puts the RL step first); Algorithm 3 leaves it implicit;
  - a reward step is skipped while g_psi's Eq. 4 regression is blown up (the Q-gradient guard,
    `gac.score.guard`, `score.guard.*`; a persistent blow-up ends the run as diverged);
  - the reward step uses Adam on the ascent direction (the authors' choice, lr 1e-5) rather
    than the plain step theta + eta_r (...; `reward_optimizer="sgd"` is that plain step);
  - the rates are tied to the budget through the `rl` preset: `rl=paper` has the authors'
    (`score=learned_paper`: alpha_g 0.005; `conf/algo/gac_presets/paper.yaml`: Adam lr 1e-5 every 20 env steps);
    `rl=cpu` (`score=learned_cpu`) alpha_g 0.2 and lr 1e-4 every 20 steps, since at ~1e4 steps
    the authors' rates neither converge the Q-gradients nor move theta (docs/imitation.md
    measures the Eq. 7 direction against Monte Carlo);
  - each Eq. 4 step takes `score.batch_size` learner rows (the replay batch's first) and as many
    demonstration rows: the SAC batch in halves, as the authors split it;
  - the learner's initial observations x0~ are kept by the agent itself, in a ring filled by
    `observe_reset` (the Workspace calls it at every training episode's start, the random seed
    episodes included, as the authors' replay rows with idx % 1000 == 0). Until it holds one,
    the demonstrations' x0 stand in (the same distribution P_0 in Theorem 2).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import Tensor

from gac.algos.imitation import LearnedRewardImitation, make_sac, policy_sample
from gac.algos.reward_normalization import NORMALIZATIONS, RewardStandardizer
from gac.data.batches import TransitionBatch, concat_batches, first_rows
from gac.errors import SettingError
from gac.nn.losses import interpolation_penalty, maxent_irl_direction
from gac.score.guard import QGradientGuard
from gac.score.learner import ScoreLearner
from gac.score.monte_carlo import direction_agreement, discounted_grad_sum
from gac.score.reward_grad import num_params, per_sample_reward_grad

LEARNER, EXPERT = 0, 1  # indicator ids of the one-network form
REWARD_OPTIMIZERS = {"adam": torch.optim.Adam, "sgd": torch.optim.SGD}
_LEARNER_KEYS = (
    "hidden_dim",
    "hidden_depth",
    "use_score_net",
    "lr_q_gradient",
    "lr_score",
    "alpha_g",
    "num_indicators",
    "target_update_every",
    "precision",
)


def episode_starts(lengths: Tensor) -> Tensor:
    """Index of each episode's first transition `[E]` from `episode_lengths [E]`."""
    return torch.cumsum(lengths, 0) - lengths


class GAC(LearnedRewardImitation):
    """GAC over SAC (see module doc).

    Args (besides `LearnedRewardImitation`'s):
        score: the `score` config group as a mapping; must be `name: learned` (ScoreLearner
            sizes, learning rates, alpha_g, num_indicators, num_q_updates, batch_size,
            reward_grad, discount; on DMC `score=learned_<rl preset>`, the one place of GAC's
            Q-gradient settings).
        initial_batch_size: learner initial state-actions per reward step.
        initial_capacity: learner initial observations kept (a ring).
        reward_states: "initial" (Algorithm 3: Eq. 7 at x0) or "demonstrations" (a variant, not
            the paper's: Eq. 7 with the demonstrations' states as start states, the expert's
            g_E(x_t, a_t) against g_L(x_t, a~ ~ pi(.|x_t)) at the same x_t, `initial_batch_size`
            of them per step; Theorem 2 holds for any start distribution, so this ascends the
            likelihood of the demonstration's suffixes).
        learner_starts: where Eq. 7's learner term starts with `reward_states: initial`:
            "episodes" (Algorithm 3: x0~ from the learner's own episode starts, draws of P_0)
            or "demonstrations" (a variant: x0~ are the demonstrations' first states, so with
            few demonstrations g_E and g_L are compared at the same starts instead of g_E at
            the demonstrations' x0 against g_L averaged over P_0).
        past_learner_weight: lambda of a term beyond the paper (0: Algorithm 3): the reward
            step also ascends lambda / (1 - gamma) (mean grad r on demonstration transitions -
            mean grad r on the replay batch). The replay holds every learner transition since
            step 0 (it is never emptied here, and its capacity exceeds the budget), so this is
            Eq. 7 with the learner's occupancy replaced by that of all past learners: the reward
            is pushed down wherever any learner has been (on the floor, in a crouch) and not
            only where the current one goes. lambda = 1 weighs it as Eq. 7's own term.
        reward_gradient_penalty: lambda_gp of a second term beyond the paper (0: none): the
            reward step also descends lambda_gp / (1 - gamma) grad_theta of the WGAN-GP penalty
            mean (||grad_(x, a) logit r(x^, a^)|| - 1)^2 at interpolates of demonstration and
            replay transitions (`gac.nn.losses.interpolation_penalty`, DAC's): the reward's
            logit rises at unit slope between where the learners have been and where the
            expert goes, instead of jumping at the demonstrations. States only.
        reward_update_until_step: env step after which the reward is frozen (None: never; the
            authors' GAC stops at 2e6 of 8e6 steps).
        reward_lr_decay: "constant" or "linear" (the reward's lr falls linearly from
            `reward_lr` at step 0 to 0 at `reward_update_until_step`).
        warmup_updates: the first `warmup_updates` calls of `update` run only `update_models`
            (the Q-gradient networks), no reward or SAC step (the authors' 100).
        reward_normalization: "none" (SAC maximises `policy_reward`) or "standardize" (SAC
            maximises it standardised by EMA batch statistics, gac.algos.reward_normalization,
            with `reward_normalization_momentum`).
        reward_optimizer: "adam" (each parameter steps ~`reward_lr` whatever the direction's
            size) or "sgd" (theta + reward_lr * direction, Algorithm 3's own step, which
            shrinks with the direction as the learner matches the expert).
        sac_reset_every_steps: a variant, not the paper's: every this many env steps while the
            reward still learns (before `reward_update_until_step`), SAC's actor, critic,
            temperature and optimizers restart from fresh weights (a new seed) while the reward
            and the other learned networks persist, so the reward keeps meeting a learner that
            explores afresh (None: never). States only.
        sac_reset_clears_replay: with `sac_reset_every_steps`, also empty the replay at each
            restart and take the seed steps again (`restart_point`), so each restarted SAC
            learns from scratch exactly as a re-optimisation of the reward would, and the
            reward meets the states such a learner explores (False: the replay is kept, and the
            fresh SAC learns from the old policy's transitions too).
    """

    name = "gac"

    def __init__(
        self,
        *args: Any,
        score: Mapping[str, Any],
        initial_batch_size: int = 64,
        initial_capacity: int = 1000,
        reward_states: str = "initial",
        learner_starts: str = "episodes",
        past_learner_weight: float = 0.0,
        reward_gradient_penalty: float = 0.0,
        reward_update_until_step: int | None = None,
        reward_lr_decay: str = "constant",
        warmup_updates: int = 0,
        reward_normalization: str = "none",
        reward_normalization_momentum: float = 0.99,
        reward_optimizer: str = "adam",
        sac_reset_every_steps: int | None = None,
        sac_reset_clears_replay: bool = False,
        **kwargs: Any,
    ) -> None:
        score = dict(score)
        if score.get("name") != "learned":
            raise SettingError(
                f"algo=gac on a DMC env needs score=learned (score-learning, Algorithm 2); got "
                f"score={score.get('name')!r}: exact Q-gradients need a known tabular model"
            )
        if int(score.get("num_indicators", 0)) not in (0, 2):
            raise SettingError(
                "score.num_indicators must be 0 (two Q-gradient networks) or 2 (one network with "
                f"a learner/expert indicator); got {score.get('num_indicators')}"
            )
        if int(score.get("num_q_updates", 1)) < 1:
            raise SettingError(f"score.num_q_updates must be >= 1; got {score['num_q_updates']}")
        if int(score.get("q_update_every_steps", 1)) < 1:
            raise SettingError(
                f"score.q_update_every_steps must be >= 1; got {score['q_update_every_steps']}"
            )
        self.score_cfg = score
        self.initial_batch_size = int(initial_batch_size)
        self.initial_capacity = int(initial_capacity)
        if reward_states not in ("initial", "demonstrations"):
            raise SettingError(
                f"reward_states must be 'initial' or 'demonstrations'; got {reward_states!r}"
            )
        self.reward_states = reward_states
        if learner_starts not in ("episodes", "demonstrations"):
            raise SettingError(
                f"learner_starts must be 'episodes' or 'demonstrations'; got {learner_starts!r}"
            )
        self.learner_starts = learner_starts
        if not float(past_learner_weight) >= 0:
            raise SettingError(f"past_learner_weight must be >= 0; got {past_learner_weight}")
        if float(past_learner_weight) > 0 and sac_reset_clears_replay:
            raise SettingError(
                "past_learner_weight takes its negatives from the replay, which "
                "sac_reset_clears_replay empties: use one or the other"
            )
        self.past_learner_weight = float(past_learner_weight)
        if not float(reward_gradient_penalty) >= 0:
            raise SettingError(
                f"reward_gradient_penalty must be >= 0; got {reward_gradient_penalty}"
            )
        self.reward_gradient_penalty = float(reward_gradient_penalty)
        self.check_schedule(reward_update_until_step, reward_lr_decay, warmup_updates)
        self.reward_update_until_step = (
            None if reward_update_until_step is None else int(reward_update_until_step)
        )
        self.reward_lr_decay = reward_lr_decay
        self.warmup_updates = int(warmup_updates)
        if reward_optimizer not in REWARD_OPTIMIZERS:
            raise SettingError(
                f"reward_optimizer must be one of {', '.join(REWARD_OPTIMIZERS)}; got "
                f"{reward_optimizer!r}"
            )
        self.reward_optimizer = reward_optimizer
        if sac_reset_every_steps is not None and int(sac_reset_every_steps) < 1:
            raise SettingError(f"sac_reset_every_steps must be >= 1; got {sac_reset_every_steps}")
        if sac_reset_clears_replay and sac_reset_every_steps is None:
            raise SettingError("sac_reset_clears_replay needs sac_reset_every_steps (a restart)")
        self.sac_reset_every_steps = (
            None if sac_reset_every_steps is None else int(sac_reset_every_steps)
        )
        self.sac_reset_clears_replay = bool(sac_reset_clears_replay)
        if reward_normalization not in NORMALIZATIONS:
            raise SettingError(
                f"reward_normalization must be one of {', '.join(NORMALIZATIONS)}; got "
                f"{reward_normalization!r}"
            )
        super().__init__(*args, **kwargs)
        if self.sac_reset_every_steps is not None and self.from_pixels:
            raise SettingError(
                "sac_reset_every_steps works on state observations: from pixels the reward reads "
                "SAC's encoder, which a reset would replace"
            )
        if self.reward_gradient_penalty > 0 and self.from_pixels:
            raise SettingError(
                "reward_gradient_penalty works on state observations: from pixels the reward "
                "reads SAC's encoder features"
            )
        self.reward_normalizer = (
            RewardStandardizer(reward_normalization_momentum)
            if reward_normalization == "standardize"
            else None
        )
        if self.reward_normalizer is not None:
            self.sac.reward_fn = self.sac_reward

    @staticmethod
    def check_schedule(until: int | None, decay: str, warmup_updates: int) -> None:
        """Refuse a reward schedule that cannot run (SettingError naming the option)."""
        if decay not in ("constant", "linear"):
            raise SettingError(f"reward_lr_decay must be constant or linear; got {decay!r}")
        if decay == "linear" and until is None:
            raise SettingError("reward_lr_decay=linear needs reward_update_until_step")
        if until is not None and until < 1:
            raise SettingError(f"reward_update_until_step must be >= 1; got {until}")
        if warmup_updates < 0:
            raise SettingError(f"warmup_updates must be >= 0; got {warmup_updates}")

    def build(self, seed: int) -> None:
        cfg = self.score_cfg
        kwargs = {k: cfg[k] for k in _LEARNER_KEYS if k in cfg}
        common = {
            "obs_dim": self.feature_dim,
            "action_dim": self.action_dim,
            "param_dim": num_params(self.reward_net),
            "gamma": float(cfg.get("discount", self.sac.gamma)),
            "device": self.device,
        }
        self.one_network = int(cfg.get("num_indicators", 0)) == 2
        self.learners = [ScoreLearner(**common, **kwargs, seed=seed + 10)]
        if not self.one_network:  # g_L, g_E as two networks
            self.learners.append(ScoreLearner(**common, **kwargs, seed=seed + 11))
        self.num_q_updates = int(cfg.get("num_q_updates", 1))
        self.q_update_every = int(cfg.get("q_update_every_steps", 1))
        self.last_q_metrics: dict[str, float] = {}
        self.score_batch_size = int(cfg.get("batch_size", 256))
        self.guard = QGradientGuard(**dict(cfg.get("guard") or {}))
        self.reward_grad_method = str(cfg.get("reward_grad", "auto"))
        starts = episode_starts(self.demos.episode_lengths)
        self.expert_x0 = self.demos.obs[starts].float().to(self.device)
        self.expert_a0 = self.demos.action[starts].to(self.device)
        obs_dtype = np.uint8 if self.from_pixels else np.float32  # pixels: as the env gives them
        self.initial_obs = np.zeros((self.initial_capacity, *self.obs_shape), obs_dtype)
        self.num_initial = 0

    def make_reward_optimizer(self, lr: float) -> torch.optim.Optimizer:
        """Adam or SGD (`reward_optimizer`) over the reward's parameters."""
        return REWARD_OPTIMIZERS[self.reward_optimizer](self.reward_parameters(), lr=lr)

    # ----- the reward's schedule and SAC's restarts -------------------------------------------
    def reward_lr_at(self, step: int) -> float:
        """The reward's step size at env step `step` (0 once the reward is frozen)."""
        until = self.reward_update_until_step
        if until is not None and step >= until:
            return 0.0
        if self.reward_lr_decay == "linear":
            return self.reward_lr * (1.0 - step / until)
        return self.reward_lr

    def sac_reward(self, obs: Tensor, action: Tensor, next_obs: Tensor) -> Tensor:
        """`policy_reward` standardised (reward_normalization=standardize) `[B, 1]`."""
        assert self.reward_normalizer is not None
        return self.reward_normalizer(self.policy_reward(obs, action, next_obs))

    def resets_sac_at(self, step: int) -> bool:
        """Whether SAC restarts at env step `step` (`sac_reset_every_steps`, while the reward
        learns)."""
        every, until = self.sac_reset_every_steps, self.reward_update_until_step
        if every is None or step <= 0 or step % every != 0:
            return False
        return until is None or step < until

    def restart_point(self, step: int) -> bool:
        """With `sac_reset_clears_replay`: restart SAC at a reset step before it acts, and ask
        the Workspace for an empty replay and fresh seed steps (True)."""
        if not (self.sac_reset_clears_replay and self.resets_sac_at(step)):
            return False
        self.reset_sac(step)
        return True

    def reset_sac(self, step: int) -> None:
        """A fresh SAC (new weights, temperature, optimizers and noise, seeded by `step`) on the
        same reward; the reward and the other learned networks are kept, and the replay too
        unless `sac_reset_clears_replay` (then the Workspace empties it, `restart_point`)."""
        reward_fn = self.sac.reward_fn
        seed = self.seed + 1_000_003 * step
        self.sac = make_sac(self.obs_shape, self.action_dim, self.sac_kwargs, self.device, seed)
        self.sac.reward_fn = reward_fn

    def update(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """The shared update (`LearnedRewardImitation.update`), after SAC's restart at a
        `sac_reset_every_steps` step; during the first `warmup_updates` calls only
        `update_models` (the Q-gradient networks)."""
        if self.resets_sac_at(step) and not self.sac_reset_clears_replay:
            self.reset_sac(step)  # (with an empty replay `restart_point` restarted it)
        if self.num_updates < self.warmup_updates:
            self.num_updates += 1
            return self.update_models(batch, step)
        return super().update(batch, step)

    # ----- Q-gradients ------------------------------------------------------------------------
    def q_gradient(self, obs: Tensor, action: Tensor, who: int) -> Tensor:
        """g_L (who = LEARNER) or g_E (who = EXPERT) at (x, a): `[B, P]`, no grad."""
        if self.one_network:
            return self.learners[0].q_gradient(obs, action, indicator=who)
        return self.learners[who].q_gradient(obs, action)

    def update_q_gradients(self, batch: TransitionBatch) -> dict[str, float]:
        """One Eq. 4 step each for g_L (replay, a' ~ pi) and g_E (demos, a' = expert's).

        `score.batch_size` rows each: the learner's are the first rows of the replay batch, so
        with `score.batch_size` = half the SAC batch both regressions together see one SAC
        batch of rows (the authors' split).
        """
        expert = self.featurize(self.sample_expert(self.score_batch_size), augment=True)
        learner = first_rows(batch, self.score_batch_size)
        next_action = policy_sample(self.sac, learner.next_obs)  # pi acts on what it observes
        learner = self.featurize(learner, augment=True)._replace(next_action=next_action)
        if self.one_network:  # both regressions in one batched step of the indicator network
            both = concat_batches(learner, expert)
            ids = torch.cat(
                [
                    torch.full((learner.obs.shape[0],), LEARNER, dtype=torch.long),
                    torch.full((expert.obs.shape[0],), EXPERT, dtype=torch.long),
                ]
            ).to(self.device)
            grad = per_sample_reward_grad(
                self.reward_net, both.obs, both.action, self.reward_grad_method
            )
            return self.learners[0].update_q_gradient(both, both.next_action, grad, indicator=ids)
        metrics = {}
        for who, part in ((LEARNER, learner), (EXPERT, expert)):
            grad = per_sample_reward_grad(
                self.reward_net, part.obs, part.action, self.reward_grad_method
            )
            out = self.learners[who].update_q_gradient(part, part.next_action, grad)
            tag = "learner" if who == LEARNER else "expert"
            metrics.update({k.replace("train/", f"train/{tag}_"): v for k, v in out.items()})
        return metrics

    def observe_reset(self, obs: np.ndarray) -> None:
        """Keep a training episode's first observation: a learner draw x0~ of P_0."""
        self.initial_obs[self.num_initial % self.initial_capacity] = np.asarray(obs, np.float32)
        self.num_initial += 1

    def update_models(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """N_psi Q-gradient steps (on the same replay batch), at env steps that are multiples
        of `score.q_update_every_steps` (and at every warm-up update); at the others none, and
        the last steps' metrics are repeated."""
        warming_up = self.num_updates <= self.warmup_updates
        if step % self.q_update_every and not warming_up:
            return dict(self.last_q_metrics)
        metrics: dict[str, float] = {}
        for _ in range(self.num_q_updates):
            metrics = self.update_q_gradients(batch)
            self.guard.observe(
                max(v for k, v in metrics.items() if k.endswith("q_gradient_loss")),
                max(v for k, v in metrics.items() if k.endswith("q_gradient_target_norm")),
            )
        self.last_q_metrics = metrics
        return metrics

    # ----- the reward step (Eq. 7) ------------------------------------------------------------
    def learner_initial_obs(self) -> Tensor:
        """`initial_batch_size` learner episode starts x0~ (the expert's x0 until one is seen,
        and always with `learner_starts: demonstrations`)."""
        held = min(self.num_initial, self.initial_capacity)
        if held == 0 or self.learner_starts == "demonstrations":
            idx = self.rng.integers(0, self.expert_x0.shape[0], size=self.initial_batch_size)
            return self.expert_x0[torch.as_tensor(idx)]
        idx = self.rng.integers(0, held, size=self.initial_batch_size)
        return torch.as_tensor(self.initial_obs[idx], device=self.device)

    def update_reward(self, batch: TransitionBatch, step: int) -> dict[str, float]:
        """theta <- Adam step up mean g_E(x0, a0) - mean g_L(x0~, a0~) (Algorithm 3, Eq. 7),
        unless the Q-gradient guard (gac.score.guard) finds g_psi blown up since the last one."""
        if not self.guard.allow_reward_step(step):
            return {**self.last_reward_metrics, **self.guard.metrics()}
        if self.reward_states == "demonstrations":
            expert = self.sample_expert(self.initial_batch_size)
            expert_x, expert_a, x0 = expert.obs, expert.action, expert.obs
        else:
            expert_x, expert_a, x0 = self.expert_x0, self.expert_a0, self.learner_initial_obs()
        a0 = policy_sample(self.sac, x0)
        expert_x, x0 = self.features(expert_x), self.features(x0)
        g_expert = self.q_gradient(expert_x, expert_a, EXPERT)
        g_learner = self.q_gradient(x0, a0, LEARNER)
        direction = maxent_irl_direction(g_expert, g_learner)
        extra: dict[str, float] = {}
        if self.past_learner_weight > 0:
            past = self.past_learner_direction(batch)
            scale = self.past_learner_weight / (1.0 - self.learners[0].gamma)
            extra["train/past_learner_step_norm"] = float(scale * past.norm())
            direction = direction + scale * past
        if self.reward_gradient_penalty > 0:
            penalty, penalty_grad = self.interpolation_penalty_grad(batch)
            scale = self.reward_gradient_penalty / (1.0 - self.learners[0].gamma)
            extra["train/gradient_penalty"] = penalty
            extra["train/gradient_penalty_step_norm"] = float(scale * penalty_grad.norm())
            direction = direction - scale * penalty_grad
        self.ascend_reward(direction)
        with torch.no_grad():
            r_expert = self.reward_net(expert_x, expert_a).mean()
            r_learner = self.reward_net(x0, a0).mean()
        return {
            "train/reward_step_norm": float(direction.norm()),
            "train/reward_expert_x0": float(r_expert),
            "train/reward_learner_x0": float(r_learner),
            "train/num_initial_obs": float(self.num_initial),
            **extra,
            **self.guard.metrics(),
        }

    def past_learner_direction(self, batch: TransitionBatch) -> Tensor:
        """mean grad r on as many demonstration transitions as `batch` has rows - mean grad r
        on `batch` (a uniform draw of the replay: every past learner) `[P]`."""
        demos = self.sample_expert(batch.obs.shape[0])
        method = self.reward_grad_method
        expert = per_sample_reward_grad(
            self.reward_net, self.features(demos.obs), demos.action, method
        )
        learner = per_sample_reward_grad(
            self.reward_net, self.features(batch.obs), batch.action, method
        )
        return maxent_irl_direction(expert, learner)

    def interpolation_penalty_grad(self, batch: TransitionBatch) -> tuple[float, Tensor]:
        """The WGAN-GP penalty at demonstration-replay interpolates (as many demonstration
        transitions as `batch` has rows) and its gradient in theta `[P]`."""
        demos = self.sample_expert(batch.obs.shape[0])
        expert = self.reward_net.inputs(self.features(demos.obs), demos.action)
        learner = self.reward_net.inputs(self.features(batch.obs), batch.action)
        penalty = interpolation_penalty(self.reward_net.logit, expert, learner, self.generator)
        params = list(self.reward_net.parameters())
        # (the output bias moves no slope: its gradient is zero, not part of the graph)
        grads = torch.autograd.grad(penalty, params, allow_unused=True)
        flat = [torch.zeros_like(p) if g is None else g for p, g in zip(params, grads, strict=True)]
        return float(penalty.detach()), torch.cat([g.reshape(-1) for g in flat])

    # ----- diagnostics ------------------------------------------------------------------------
    def check_q_gradients(self, rollouts: list[tuple[Tensor, Tensor]]) -> dict[str, float]:
        """The learned Eq. 7 direction against Monte Carlo (gac.score.monte_carlo).

        `rollouts`: learner episodes from P_0 as (obs `[T, D]`, action `[T, A]`), actions
        sampled from pi. Expert side: each demonstration's discounted sum of grad r against
        g_E at its first state-action; learner side: each rollout's against g_L at its first.
        """
        if not rollouts:
            raise ValueError("check_q_gradients needs at least one learner rollout")
        gamma = self.learners[0].gamma
        starts = episode_starts(self.demos.episode_lengths)

        def grad_sum(obs: Tensor, action: Tensor) -> Tensor:
            obs = self.features(obs.float().to(self.device))
            return discounted_grad_sum(self.reward_net, obs, action.to(self.device), gamma)

        mc_expert = torch.stack(
            [
                grad_sum(self.demos.obs[s : s + n], self.demos.action[s : s + n])
                for s, n in zip(starts.tolist(), self.demos.episode_lengths.tolist(), strict=True)
            ]
        ).mean(0)
        mc_learner = torch.stack([grad_sum(obs, act) for obs, act in rollouts]).mean(0)
        x0 = self.features(torch.stack([obs[0] for obs, _ in rollouts]).float().to(self.device))
        a0 = torch.stack([act[0] for _, act in rollouts]).to(self.device)
        g_expert = self.q_gradient(self.features(self.expert_x0), self.expert_a0, EXPERT).mean(0)
        g_learner = self.q_gradient(x0, a0, LEARNER).mean(0)
        return direction_agreement(
            g_expert.cpu(), g_learner.cpu(), mc_expert.cpu(), mc_learner.cpu()
        )

    # ----- checkpoints ------------------------------------------------------------------------
    def extra_state(self) -> dict[str, Any]:
        return {
            "score_learners": [learner.state_dict() for learner in self.learners],
            "initial_obs": self.initial_obs.copy(),
            "num_initial": self.num_initial,
            "q_gradient_guard": self.guard.state_dict(),
            "reward_normalizer": (
                None if self.reward_normalizer is None else self.reward_normalizer.state_dict()
            ),
        }

    def load_extra_state(self, state: dict[str, Any]) -> None:
        if len(state["score_learners"]) != len(self.learners):
            raise ValueError("checkpoint and agent disagree on one vs two Q-gradient networks")
        for learner, learner_state in zip(self.learners, state["score_learners"], strict=True):
            learner.load_state_dict(learner_state)
        self.initial_obs[:] = state["initial_obs"]
        self.num_initial = int(state["num_initial"])
        if "q_gradient_guard" in state:  # (absent from checkpoints made before the guard)
            self.guard.load_state_dict(state["q_gradient_guard"])
        if self.reward_normalizer is not None and state.get("reward_normalizer") is not None:
            self.reward_normalizer.load_state_dict(state["reward_normalizer"])
