"""Score-learning (Algorithm 2): learn g_psi by Eq. 4 and s_omega by Eq. 5 from a buffer.

`ScoreLearner` holds g_psi, its target bar g_psi, s_omega and one optimizer each; its two
update steps return metrics. `score_learning` is the loop of Algorithm 2 around them.

Next actions a' (Eq. 4) and contrast actions (Eq. 5) come from a `policy`: a callable
`obs [B, obs_dim] -> actions [B, action_dim]` (a sample a' ~ pi) or `-> DiscreteActionDist`
(exact expectation over a finite action set). Without a policy, a' is the buffer's next action
(offline, e.g. the expert's own next action) and the score network is not updated.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

import torch
from torch import Tensor, nn

from gac.errors import SettingError
from gac.nn.nets import adam
from gac.score.batch import DiscreteActionDist, TransitionBatch, check_batch
from gac.score.losses import (
    expected_over_actions,
    q_gradient_loss,
    q_gradient_target,
    score_loss,
    score_target,
    soft_update,
)
from gac.score.networks import QGradientNet, ScoreNet
from gac.score.precision import matmul_precision, resolve_precision
from gac.score.reward_grad import GradMethod, per_sample_reward_grad

ActionFn = Callable[[Tensor], "Tensor | DiscreteActionDist"]
# rows of the Eq. 4 batch `precision: auto` times the output layer at (the cpu preset's 128 + 128)
AUTO_PRECISION_ROWS = 256


class ScoreLearner:
    """g_psi (with target bar g_psi, mixing rate alpha_g every `target_update_every` Eq. 4
    steps: the authors' GAC mixes 0.005 every 2) and the optional score network s_omega.

    `precision`: "float32" (default), "bfloat16" or "auto" (`gac.score.precision`: bf16 only
    where it measures faster here): the networks' matmuls (forward, target and backward passes)
    in bf16 under autocast, weights, optimizer state, losses and the returned Q-gradients in
    float32. The dim-theta output layer is GAC's main cost, and bf16 makes it several times
    cheaper on CPUs with AVX512-BF16/AMX and on GPUs and many times dearer on CPUs without
    (bench/bench_algos.py); tests/score/test_ground_truth.py checks it converges to the exact
    Q-gradient as float32 does. `self.precision` is the one in use.
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        param_dim: int,
        gamma: float,
        hidden_dim: int = 1024,
        hidden_depth: int = 2,
        use_score_net: bool = True,
        lr_q_gradient: float = 3e-4,
        lr_score: float = 3e-4,
        alpha_g: float = 0.005,
        num_indicators: int = 0,
        target_update_every: int = 1,
        device: str | torch.device = "cpu",
        seed: int = 0,
        precision: str = "float32",
    ) -> None:
        if target_update_every < 1:
            raise SettingError(f"target_update_every must be >= 1; got {target_update_every}")
        if not 0.0 <= gamma < 1.0:
            raise SettingError(f"gamma must be in [0, 1) (infinite-horizon Eq. 4); got {gamma}")
        if not 0.0 < alpha_g <= 1.0:
            raise SettingError(f"alpha_g must be in (0, 1]; got {alpha_g}")
        if lr_q_gradient <= 0 or lr_score <= 0:
            raise SettingError(f"learning rates must be positive; got {lr_q_gradient}, {lr_score}")
        self.device = torch.device(device)
        self.precision = resolve_precision(
            precision, self.device, AUTO_PRECISION_ROWS, hidden_dim, param_dim
        )
        self.param_dim = param_dim
        self.alpha_g = alpha_g
        self.target_update_every = int(target_update_every)
        self.gamma = gamma
        with torch.random.fork_rng(devices=[]):  # explicit seed, global RNG left untouched
            torch.manual_seed(seed)
            self.q_gradient_net = QGradientNet(
                obs_dim, action_dim, param_dim, hidden_dim, hidden_depth, num_indicators
            ).to(self.device)
            self.score_net: ScoreNet | None = None
            if use_score_net:
                self.score_net = ScoreNet(
                    obs_dim, action_dim, param_dim, hidden_dim, hidden_depth
                ).to(self.device)
        self.q_gradient_target = copy.deepcopy(self.q_gradient_net).requires_grad_(False)
        # fused Adam (gac.nn.nets.adam): on CPU 7x faster than the default for the 6M-parameter
        # g_psi of quadruped (bench/bench_score.py)
        self.q_gradient_opt = adam(self.q_gradient_net.parameters(), lr_q_gradient, self.device)
        self.score_opt: torch.optim.Optimizer | None = None
        if self.score_net is not None:
            self.score_opt = adam(self.score_net.parameters(), lr_score, self.device)
        self.num_q_updates = 0
        self.num_score_updates = 0

    # ----- evaluation -------------------------------------------------------------------------
    def q_gradient(
        self,
        obs: Tensor,
        action: Tensor | DiscreteActionDist,
        indicator: int | Tensor | None = None,
    ) -> Tensor:
        """g_psi(x, a) `[B, P]` (or E_{a~pi}[g_psi(x, a)] for a DiscreteActionDist), no grad."""
        with torch.no_grad():
            return self._evaluate(self.q_gradient_net, obs, action, indicator)

    def score(self, obs: Tensor, action: Tensor) -> Tensor:
        """s_omega(x, a) `[B, P]`, no grad."""
        if self.score_net is None:
            raise ValueError("this ScoreLearner has no score network (use_score_net=False)")
        with torch.no_grad():
            return self._forward(self.score_net, obs, action)

    def _evaluate(
        self,
        net: nn.Module,
        obs: Tensor,
        action: Tensor | DiscreteActionDist,
        indicator: int | Tensor | None,
    ) -> Tensor:
        kwargs = {} if indicator is None else {"indicator": indicator}
        if isinstance(action, Tensor):
            return self._forward(net, obs, action, **kwargs)
        batch, num_actions = action.probs.shape
        if action.actions.shape[0] != num_actions or obs.shape[0] != batch:
            raise ValueError(
                f"DiscreteActionDist: actions {tuple(action.actions.shape)}, probs "
                f"{tuple(action.probs.shape)} and obs {tuple(obs.shape)} disagree"
            )
        if isinstance(indicator, Tensor) and indicator.ndim == 1:
            kwargs["indicator"] = indicator.repeat_interleave(num_actions)
        values = self._forward(
            net,
            obs.repeat_interleave(num_actions, dim=0),
            action.actions.repeat(batch, 1),
            **kwargs,
        )
        return expected_over_actions(values.view(batch, num_actions, -1), action.probs)

    def _forward(self, net: nn.Module, obs: Tensor, action: Tensor, **kwargs: Any) -> Tensor:
        """`net(obs, action, ...)` in this learner's precision, returned as float32."""
        with matmul_precision(self.device, self.precision):
            return net(obs, action, **kwargs).float()

    # ----- updates ----------------------------------------------------------------------------
    def update_q_gradient(
        self,
        batch: TransitionBatch,
        next_action: Tensor | DiscreteActionDist,
        reward_grad: Tensor,
        indicator: int | Tensor | None = None,
    ) -> dict[str, float]:
        """One step on Eq. 4, then (every `target_update_every` steps) the soft target update
        with rate alpha_g.

        Args:
            batch: transitions (x, a, x', continuation); next_action: a' `[B, action_dim]` or
                pi(.|x') as a DiscreteActionDist; reward_grad: grad_theta r(x, a) `[B, P]`.
        The bootstrap discount is gamma * batch.discount (0 at true terminals).
        """
        check_batch(batch)
        if reward_grad.shape != (batch.obs.shape[0], self.param_dim):
            raise ValueError(
                f"reward_grad must be [{batch.obs.shape[0]}, {self.param_dim}]; "
                f"got {tuple(reward_grad.shape)}"
            )
        with torch.no_grad():
            next_g = self._evaluate(self.q_gradient_target, batch.next_obs, next_action, indicator)
            target = q_gradient_target(reward_grad, next_g, self.gamma * batch.discount)
        kwargs = {} if indicator is None else {"indicator": indicator}
        g = self._forward(self.q_gradient_net, batch.obs, batch.action, **kwargs)
        loss = q_gradient_loss(g, target)
        self.q_gradient_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.q_gradient_opt.step()
        self.num_q_updates += 1
        if self.num_q_updates % self.target_update_every == 0:
            soft_update(self.q_gradient_target, self.q_gradient_net, self.alpha_g)
        return {
            "train/q_gradient_loss": loss.item(),
            "train/q_gradient_target_norm": target.norm(dim=-1).mean().item(),
        }

    def update_score(
        self,
        obs: Tensor,
        action: Tensor,
        contrast_action: Tensor | DiscreteActionDist,
        indicator: int | Tensor | None = None,
    ) -> dict[str, float]:
        """One step on Eq. 5: regress s_omega(x, a) to g_psi(x, a) - g_psi(x, a'), a' ~ pi(.|x).

        `indicator` selects which Q-gradient of a shared g_psi the score is taken from.
        """
        if self.score_net is None or self.score_opt is None:
            raise ValueError("this ScoreLearner has no score network (use_score_net=False)")
        with torch.no_grad():
            target = score_target(
                self._evaluate(self.q_gradient_net, obs, action, indicator),
                self._evaluate(self.q_gradient_net, obs, contrast_action, indicator),
            )
        loss = score_loss(self._forward(self.score_net, obs, action), target)
        self.score_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.score_opt.step()
        self.num_score_updates += 1
        return {"train/score_loss": loss.item()}

    # ----- checkpoints ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Networks, optimizers and counters, for gac.run.checkpoint.save_checkpoint."""
        state: dict[str, Any] = {
            "q_gradient": self.q_gradient_net.state_dict(),
            "q_gradient_target": self.q_gradient_target.state_dict(),
            "q_gradient_opt": self.q_gradient_opt.state_dict(),
            "num_q_updates": self.num_q_updates,
            "num_score_updates": self.num_score_updates,
        }
        if self.score_net is not None and self.score_opt is not None:
            state["score"] = self.score_net.state_dict()
            state["score_opt"] = self.score_opt.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Inverse of state_dict; raises ValueError if the score network presence differs."""
        if ("score" in state) != (self.score_net is not None):
            raise ValueError("checkpoint and ScoreLearner disagree on having a score network")
        self.q_gradient_net.load_state_dict(state["q_gradient"])
        self.q_gradient_target.load_state_dict(state["q_gradient_target"])
        self.q_gradient_opt.load_state_dict(state["q_gradient_opt"])
        if self.score_net is not None and self.score_opt is not None:
            self.score_net.load_state_dict(state["score"])
            self.score_opt.load_state_dict(state["score_opt"])
        self.num_q_updates = int(state["num_q_updates"])
        self.num_score_updates = int(state["num_score_updates"])


def score_learning(
    reward_net: nn.Module,
    learner: ScoreLearner,
    buffer_sampler: Callable[[], TransitionBatch],
    num_steps: int,
    policy: ActionFn | None = None,
    rl_step: Callable[[], dict[str, float]] | None = None,
    num_q_updates: int = 1,
    reward_grad_method: GradMethod = "auto",
    indicator: int | None = None,
    update_every: int = 1,
) -> dict[str, float]:
    """Algorithm 2 (SCORELEARNING) for `num_steps` iterations; returns the last metrics.

    Each iteration: `rl_step()` (the policy update, skipped when None); `num_q_updates` (N_psi)
    Eq. 4 steps on fresh batches, with a' from `policy(x')` or, when `policy` is None, from the
    buffer; one Eq. 5 step with contrast a' from `policy(x)` (skipped without a policy or a
    score network). `rl_step` may move the reward too (`reward_net` is read at every Eq. 4
    step). `indicator` picks the Q-gradient of a shared g_psi (e.g. 0 = learner, 1 = expert).
    `update_every` > 1 (an approximation, GAC's `score.q_update_every_steps`): the Eq. 4 and
    Eq. 5 steps run only at every `update_every`-th iteration (the first included), the RL step
    at every one.
    """
    if num_steps < 0 or num_q_updates < 1 or update_every < 1:
        raise ValueError(
            f"need num_steps >= 0, num_q_updates >= 1 and update_every >= 1; got {num_steps}, "
            f"{num_q_updates}, {update_every}"
        )
    metrics: dict[str, float] = {}
    for iteration in range(num_steps):
        if rl_step is not None:
            metrics.update(rl_step())
        if iteration % update_every:
            continue
        for _ in range(num_q_updates):
            batch = buffer_sampler()
            if policy is None:
                check_batch(batch, need_next_action=True)
                next_action = batch.next_action
            else:
                next_action = policy(batch.next_obs)
            reward_grad = per_sample_reward_grad(
                reward_net, batch.obs, batch.action, reward_grad_method
            ).to(learner.device)
            metrics.update(learner.update_q_gradient(batch, next_action, reward_grad, indicator))
        if policy is not None and learner.score_net is not None:
            batch = buffer_sampler()
            contrast = policy(batch.obs)
            metrics.update(learner.update_score(batch.obs, batch.action, contrast, indicator))
    metrics["train/num_q_updates"] = float(learner.num_q_updates)
    return metrics
