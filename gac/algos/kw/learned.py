"""GAC on Keane-Wolpin with *learned* Q-gradients (Algorithm 3 with score-learning, Table 1).

The model-free route of the paper: the exact Q-gradients of Eq. 7 are replaced by networks
trained by Eq. 4 (gac.score.ScoreLearner),
- g_E, the expert's Q-gradient, offline from the demonstration transitions, bootstrapping on the
  expert's own next action (SARSA-style);
- g_L, the learner's Q-gradient, from rollouts of the current learner policy, bootstrapping on
  the exact expectation E_{a' ~ pi_theta(.|x')} (the policy is known in closed form).
The "RL step" is exact: pi_theta is the soft-optimal policy of r_theta from backward induction
(`gac.envs.kw.solve.solve`); the learner transitions are `num_rollouts` agents simulated from it,
started at the demonstrations' initial states and redrawn every `resample_every` reward steps.
The reward step (Eq. 7) every `num_score_steps` (N_theta) Eq. 4 steps is

    grad_theta = (1 / sigma) [ mean_i g_E(x_i0, a_i0) - mean_i E_{a ~ pi_theta(.|x_i0)} g_L(x_i0, a) ],

the same scaling as `gac_exact_objective`, handed to the shared `ascend` loop (Adam on scaled
coordinates u = (theta - theta_init) / scale). r_theta is the KW reward itself: the per-sample
grad_theta r of Eq. 4 is its exact Jacobian at the batch's state-actions.

Inputs x are the paper's 25-dim state vector (which includes the period); a is one-hot (5,). The
last period is a terminal (continuation 0). Networks predict Q-gradients in the scaled
coordinates, g_u = scale * g_theta, so the 63 outputs have comparable magnitudes (wage
coefficients' gradients are wage * x, up to hundreds in theta units).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch
from torch import Tensor

from gac.algos.kw.estimators import KWProblem, Step, gac_exact_objective
from gac.envs.kw.metrics import log_likelihood
from gac.envs.kw.params import NUM_ACTIONS
from gac.envs.kw.paths import PathRewards
from gac.envs.kw.reward import state_features
from gac.envs.kw.simulate import Demos, simulate
from gac.envs.kw.solve import KWModel, Solution, solve
from gac.errors import SettingError
from gac.score import DiscreteActionDist, ScoreLearner, TransitionBatch

EXPERT, LEARNER = 1, 0  # indicator ids when one g_psi holds both Q-gradients


class KWTransitions(NamedTuple):
    """All (agent, period) transitions of a set of paths, flattened agent-major (M = N * T).

    obs / next_obs: [M, 25] state vectors; action / next_action: [M, 5] one-hot (next_action is
    the path's own next action, its own action at the last period); discount: [M, 1]
    continuation, 0 at the last period. next_index: (3, M) (period, type, state) of the next
    state (the row's own at the last period), to look up pi_theta(.|x'). initial: (N,) rows of
    period 0. paths: rewards / Jacobians along the paths.
    """

    obs: Tensor
    action: Tensor
    next_obs: Tensor
    next_action: Tensor
    discount: Tensor
    next_index: np.ndarray
    initial: np.ndarray
    paths: PathRewards

    @property
    def size(self) -> int:
        return self.obs.shape[0]


def path_features(model: KWModel, paths: Demos) -> np.ndarray:
    """25-dim state vectors along the paths, (N, T, 25) float32."""
    n, t = paths.state.shape
    out = np.zeros((n, t, 25), dtype=np.float32)
    for k in range(t):
        states = model.space.periods[k].states
        for tau in np.unique(paths.type_id):
            rows = np.flatnonzero(paths.type_id == tau)
            out[rows, k] = state_features(states[paths.state[rows, k]], k, int(tau))
    return out


def kw_transitions(model: KWModel, paths: Demos) -> KWTransitions:
    """Flatten paths (N agents x T periods) into Eq. 4 transitions with a terminal at T - 1."""
    n, t = paths.state.shape
    obs = path_features(model, paths)
    next_obs = np.concatenate([obs[:, 1:], obs[:, -1:]], axis=1)
    eye = np.eye(NUM_ACTIONS, dtype=np.float32)
    action = eye[paths.action]
    next_action = np.concatenate([action[:, 1:], action[:, -1:]], axis=1)
    discount = np.ones((n, t), dtype=np.float32)
    discount[:, -1] = 0.0
    next_k = np.minimum(np.arange(t) + 1, t - 1)
    next_state = paths.state[:, next_k]
    next_index = np.stack(
        [
            np.broadcast_to(next_k, (n, t)),
            np.broadcast_to(paths.type_id[:, None], (n, t)),
            next_state,
        ]
    ).reshape(3, -1)

    def flat(x: np.ndarray) -> Tensor:
        return torch.from_numpy(np.ascontiguousarray(x.reshape(n * t, -1)))

    return KWTransitions(
        obs=flat(obs),
        action=flat(action),
        next_obs=flat(next_obs),
        next_action=flat(next_action),
        discount=flat(discount),
        next_index=next_index,
        initial=np.arange(n) * t,
        paths=PathRewards(model, paths),
    )


def row_reward_grads(paths: PathRewards, theta: np.ndarray, scale: np.ndarray) -> Tensor:
    """Per-sample grad_u r = scale * d r(s_ik, a_ik) / d theta, [N * T, d] float32 (Eq. 4's grad r)."""
    model = paths.model
    out = np.zeros((paths.shape[0] * paths.shape[1], model.num_params))
    for rows, tau, onehot, design in paths.groups:
        out[rows] = model.reward.contract(theta, design, tau, onehot)
    return torch.from_numpy((out * scale).astype(np.float32))


def policy_rows(solution: Solution, index: np.ndarray) -> Tensor:
    """pi_theta(.|x) at (period, type, state) rows `index` (3, M), [M, 5] float32."""
    probs = np.empty((index.shape[1], NUM_ACTIONS), dtype=np.float32)
    for k in np.unique(index[0]):
        cols = np.flatnonzero(index[0] == k)
        lp = solution.log_policy[k][index[1, cols], index[2, cols]]
        probs[cols] = np.exp(lp.astype(np.float64))
    return torch.from_numpy(probs)


def eq7_direction(g_expert0: Tensor, g_learner0: Tensor, scale: np.ndarray, sigma: float):
    """Eq. 7 in theta units from scaled Q-gradients at initial state-actions, (d,) float64:
    (1 / sigma) (mean g_E(x0, a0) - mean E_{a ~ pi} g_L(x0, a)) / scale (0 where scale = 0)."""
    diff = (g_expert0.double().mean(0) - g_learner0.double().mean(0)).numpy()
    return np.divide(diff, scale, out=np.zeros_like(diff), where=scale > 0) / sigma


class LearnedGACObjective:
    """Eq. 7 with Q-gradients learned by Eq. 4; one call = N_theta score-learning steps, then the
    direction at the current theta (an `Objective` for `gac.algos.kw.estimators.ascend`).

    `score_kwargs` are ScoreLearner's keyword arguments (hidden_dim, hidden_depth, lr_q_gradient,
    alpha_g, num_indicators); `num_indicators = 2` shares one g_psi between expert and learner.
    The first call runs `warmup_steps` extra Eq. 4 steps. `use_target` evaluates Eq. 7 with the
    target networks bar g_psi (Polyak averages, rate alpha_g) instead of g_psi: at a fixed theta
    this cuts the direction's step-to-step noise about 8x (kw_mil, T = 10) at no bias. `compare_exact` also computes the
    exact Eq. 7 direction (one extra Theorem 1 pass per call) and logs `train/cos_exact` and
    `train/rel_err_exact` of the learned one against it, in scaled coordinates (a diagnostic; it
    changes nothing else).
    """

    def __init__(
        self,
        problem: KWProblem,
        rng: np.random.Generator,
        score_kwargs: dict[str, Any],
        num_score_steps: int = 60,
        batch_size: int = 256,
        num_rollouts: int = 1000,
        resample_every: int = 1,
        warmup_steps: int = 0,
        seed: int = 0,
        compare_exact: bool = False,
        use_target: bool = False,
    ) -> None:
        for name, value in (
            ("num_score_steps", num_score_steps),
            ("batch_size", batch_size),
            ("num_rollouts", num_rollouts),
            ("resample_every", resample_every),
        ):
            if value < 1:
                raise SettingError(f"{name} must be >= 1, got {value}")
        if warmup_steps < 0:
            raise SettingError(f"warmup_steps must be >= 0, got {warmup_steps}")
        kwargs = {"use_score_net": False, **score_kwargs}
        num_ind = int(kwargs.pop("num_indicators", 0))
        if num_ind not in (0, 2):
            raise SettingError(f"num_indicators must be 0 (two g_psi) or 2 (shared), got {num_ind}")
        self.problem, self.rng = problem, rng
        self.num_score_steps, self.batch_size = num_score_steps, batch_size
        self.num_rollouts, self.resample_every = num_rollouts, resample_every
        self.warmup_steps = warmup_steps
        self.use_target = use_target
        self.exact = gac_exact_objective(problem) if compare_exact else None
        model = problem.model
        self.scale = np.asarray(problem.scale, dtype=np.float64)
        dims = (25, NUM_ACTIONS, model.num_params, model.delta)
        self.expert_g = ScoreLearner(*dims, num_indicators=num_ind, seed=seed, **kwargs)
        self.shared = num_ind == 2
        self.learner_g = (
            self.expert_g
            if self.shared
            else ScoreLearner(*dims, num_indicators=0, seed=seed + 1, **kwargs)
        )
        self.ind_e, self.ind_l = (EXPERT, LEARNER) if self.shared else (None, None)
        self.expert = kw_transitions(model, problem.demos)
        self.init = problem.demos.initial(model.num_types, len(model.space.periods[0].states))
        self.rollouts: Demos | None = None
        self.learner: KWTransitions | None = None
        self.calls = 0
        self.actions = torch.eye(NUM_ACTIONS)

    # ----- the RL step: learner transitions from the soft-optimal policy of r_theta --------------
    def resample(self, solution: Solution) -> None:
        """Draw `num_rollouts` learner agents from pi_theta (`solution`) at the demos' x0."""
        model = self.problem.model
        self.rollouts = simulate(model, solution, self.num_rollouts, self.rng, initial=self.init)
        self.learner = kw_transitions(model, self.rollouts)

    def _batch(self, data: KWTransitions, idx: Tensor) -> TransitionBatch:
        return TransitionBatch(
            obs=data.obs[idx],
            action=data.action[idx],
            reward=torch.zeros(len(idx), 1),
            next_obs=data.next_obs[idx],
            discount=data.discount[idx],
            next_action=data.next_action[idx],
        )

    def score_steps(
        self, theta: np.ndarray, solution: Solution, num_steps: int
    ) -> dict[str, float]:
        """`num_steps` Eq. 4 steps on g_E (demos, expert next action) and g_L (rollouts, exact
        E_{a' ~ pi_theta}) at fixed theta; returns the last losses."""
        if self.learner is None:
            raise RuntimeError("no learner rollouts yet: call the objective (or resample) first")
        grad_e = row_reward_grads(self.expert.paths, theta, self.scale)
        grad_l = row_reward_grads(self.learner.paths, theta, self.scale)
        next_pi = policy_rows(solution, self.learner.next_index)
        metrics: dict[str, float] = {}
        for _ in range(num_steps):
            idx = torch.from_numpy(self.rng.integers(self.expert.size, size=self.batch_size))
            batch = self._batch(self.expert, idx)
            m = self.expert_g.update_q_gradient(batch, batch.next_action, grad_e[idx], self.ind_e)
            metrics["train/q_gradient_loss_expert"] = m["train/q_gradient_loss"]
            idx = torch.from_numpy(self.rng.integers(self.learner.size, size=self.batch_size))
            batch = self._batch(self.learner, idx)
            dist = DiscreteActionDist(self.actions, next_pi[idx])
            m = self.learner_g.update_q_gradient(batch, dist, grad_l[idx], self.ind_l)
            metrics["train/q_gradient_loss_learner"] = m["train/q_gradient_loss"]
        return metrics

    def initial_q_gradients(self, solution: Solution) -> tuple[Tensor, Tensor]:
        """g_E(x_i0, a_i0) and E_{a ~ pi_theta(.|x_i0)} g_L(x_i0, a) at the demos' initial
        state-actions, each [N, d] in scaled coordinates."""
        rows = torch.from_numpy(self.expert.initial)
        obs = self.expert.obs[rows]
        d = self.problem.demos
        index = np.stack([np.zeros_like(d.type_id), d.type_id, d.state[:, 0]])
        dist = DiscreteActionDist(self.actions, policy_rows(solution, index))
        if not self.use_target:
            g_e = self.expert_g.q_gradient(obs, self.expert.action[rows], self.ind_e)
            return g_e, self.learner_g.q_gradient(obs, dist, self.ind_l)
        e, lrn = self.expert_g, self.learner_g
        with torch.no_grad():
            g_e = e._evaluate(e.q_gradient_target, obs, self.expert.action[rows], self.ind_e)
            return g_e, lrn._evaluate(lrn.q_gradient_target, obs, dist, self.ind_l)

    def __call__(self, theta: np.ndarray) -> Step:
        model = self.problem.model
        solution = solve(model, theta)
        if self.learner is None or self.calls % self.resample_every == 0:
            self.resample(solution)
        steps = self.num_score_steps + (self.warmup_steps if self.calls == 0 else 0)
        metrics = self.score_steps(theta, solution, steps)
        self.calls += 1
        g_e, g_l = self.initial_q_gradients(solution)
        grad = eq7_direction(g_e, g_l, self.scale, model.sigma)
        value = log_likelihood(solution, self.problem.demos, discount=model.delta)
        metrics["train/discounted_log_likelihood"] = value
        if self.exact is not None:
            ref, got = self.exact(theta).grad * self.scale, grad * self.scale
            norms = float(np.linalg.norm(ref) * np.linalg.norm(got))
            metrics["train/cos_exact"] = float(ref @ got) / norms if norms > 0 else 0.0
            metrics["train/rel_err_exact"] = float(
                np.linalg.norm(got - ref) / max(np.linalg.norm(ref), 1e-300)
            )
        return Step(value, grad, metrics)

    # ----- checkpoints ---------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Networks, optimizers, the rollouts in use, the call counter and the RNG state."""
        r = self.rollouts
        return {
            "expert_g": self.expert_g.state_dict(),
            "learner_g": None if self.shared else self.learner_g.state_dict(),
            "rollouts": None if r is None else {k: np.asarray(v) for k, v in r._asdict().items()},
            "calls": self.calls,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Inverse of `state_dict` (resume exactly where the checkpoint left off)."""
        self.expert_g.load_state_dict(state["expert_g"])
        if not self.shared:
            self.learner_g.load_state_dict(state["learner_g"])
        if state["rollouts"] is not None:
            self.rollouts = Demos(**state["rollouts"])
            self.learner = kw_transitions(self.problem.model, self.rollouts)
        self.calls = int(state["calls"])
        self.rng.bit_generator.state = state["rng"]
