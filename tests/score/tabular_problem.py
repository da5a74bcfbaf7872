"""A small random discrete MDP with one-hot inputs and its exact Q-gradients (test helper).

Reference values come from a dense linear solve, G = (I - gamma P_pi)^{-1} grad r, which is
independent of both gac.score and gac.tabular (test_ground_truth checks it against gac.tabular).
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import torch
from torch import nn

from gac.score import DiscreteActionDist, RewardMLP, ScoreLearner, TransitionBatch, num_params


class TabularProblem(NamedTuple):
    transitions: np.ndarray  # [S, A, S], P(x'|x, a)
    gamma: float
    reward: RewardMLP  # r_theta over one-hot (state, action), P = dim theta
    jacobian: np.ndarray  # [S, A, P], grad_theta r(x, a) by autograd, one pair at a time
    behaviour: np.ndarray  # [S, A], the fixed behaviour policy of the offline data
    soft_optimal: np.ndarray  # [S, A], softmax of the soft-optimal Q of r_theta

    @property
    def num_states(self) -> int:
        return self.transitions.shape[0]

    @property
    def num_actions(self) -> int:
        return self.transitions.shape[1]


def make_problem(
    num_states: int = 6, num_actions: int = 3, gamma: float = 0.8, seed: int = 0
) -> TabularProblem:
    rng = np.random.default_rng(seed)
    transitions = rng.dirichlet(np.ones(num_states), size=(num_states, num_actions))
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        reward = RewardMLP(num_states, num_actions, 3, 1, activation=nn.Tanh, sigmoid=False)
        for p in reward.parameters():  # scale up so rewards differ enough to shape pi*
            p.data.mul_(2.0)
    jacobian = autograd_jacobian(reward, num_states, num_actions)
    with torch.no_grad():
        r = reward(*all_pairs(num_states, num_actions)).numpy().reshape(num_states, num_actions)
    behaviour = rng.dirichlet(np.ones(num_actions), size=num_states)
    return TabularProblem(
        transitions, gamma, reward, jacobian, behaviour, soft_optimal_policy(transitions, r, gamma)
    )


def all_pairs(num_states: int, num_actions: int) -> tuple[torch.Tensor, torch.Tensor]:
    """One-hot inputs of every (x, a), rows ordered x * A + a: `[S*A, S]`, `[S*A, A]`."""
    s = torch.arange(num_states).repeat_interleave(num_actions)
    a = torch.arange(num_actions).repeat(num_states)
    return (
        nn.functional.one_hot(s, num_states).float(),
        nn.functional.one_hot(a, num_actions).float(),
    )


def autograd_jacobian(reward: nn.Module, num_states: int, num_actions: int) -> np.ndarray:
    """[S, A, P]: torch.autograd.grad of each r(x, a) separately (the slow, obvious way)."""
    obs, action = all_pairs(num_states, num_actions)
    rows = []
    for i in range(obs.shape[0]):
        out = reward(obs[i : i + 1], action[i : i + 1]).sum()
        grads = torch.autograd.grad(out, list(reward.parameters()))
        rows.append(torch.cat([g.reshape(-1) for g in grads]))
    return torch.stack(rows).double().numpy().reshape(num_states, num_actions, -1)


def soft_backup(transitions: np.ndarray, r: np.ndarray, gamma: float, q: np.ndarray) -> np.ndarray:
    """One application of Eq. 2: r + gamma E_{x'}[logsumexp_a' Q(x', a')]."""
    m = q.max(axis=1, keepdims=True)
    v = (m + np.log(np.exp(q - m).sum(axis=1, keepdims=True))).ravel()
    return r + gamma * transitions @ v


def softmax(q: np.ndarray) -> np.ndarray:
    e = np.exp(q - q.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


def soft_optimal_policy(transitions: np.ndarray, r: np.ndarray, gamma: float) -> np.ndarray:
    """softmax(Q*) with Q* the fixed point of Eq. 2, by soft value iteration to 1e-12."""
    q = np.zeros_like(r)
    for _ in range(10_000):
        q_new = soft_backup(transitions, r, gamma, q)
        if np.max(np.abs(q_new - q)) < 1e-12:
            break
        q = q_new
    return softmax(q_new)


def exact_q_gradient(problem: TabularProblem, policy: np.ndarray) -> np.ndarray:
    """G [S, A, P] solving G = grad r + gamma P_pi G by a dense solve of (I - gamma P_pi)."""
    return solve_q_gradient(problem.transitions, problem.gamma, problem.jacobian, policy)


def solve_q_gradient(
    transitions: np.ndarray, gamma: float, jacobian: np.ndarray, policy: np.ndarray
) -> np.ndarray:
    """G [S, A, P] of reward Jacobian `jacobian` [S, A, P] under `policy` [S, A] (dense solve)."""
    S, A = policy.shape
    p_pi = np.einsum("xay,yb->xayb", transitions, policy).reshape(S * A, S * A)
    jac = jacobian.reshape(S * A, -1)
    return np.linalg.solve(np.eye(S * A) - gamma * p_pi, jac).reshape(S, A, -1)


def relative_error(g: np.ndarray, exact: np.ndarray) -> float:
    """||g - G||_F / ||G||_F."""
    return float(np.linalg.norm(g - exact) / np.linalg.norm(exact))


class Buffer(NamedTuple):
    """Transitions of one long run of the behaviour policy (states and actions as indices)."""

    state: np.ndarray  # [N]
    action: np.ndarray  # [N]
    next_state: np.ndarray  # [N]
    next_action: np.ndarray  # [N], the behaviour policy's action at next_state


def collect(problem: TabularProblem, num_transitions: int, seed: int) -> Buffer:
    rng = np.random.default_rng(seed)
    S, A = problem.num_states, problem.num_actions
    states = np.empty(num_transitions + 1, dtype=np.int64)
    actions = np.empty(num_transitions + 1, dtype=np.int64)
    states[0] = rng.integers(S)
    for t in range(num_transitions + 1):
        actions[t] = rng.choice(A, p=problem.behaviour[states[t]])
        if t < num_transitions:
            states[t + 1] = rng.choice(S, p=problem.transitions[states[t], actions[t]])
    return Buffer(states[:-1], actions[:-1], states[1:], actions[1:])


def make_sampler(problem: TabularProblem, buffer: Buffer, batch_size: int, seed: int):
    """buffer_sampler for score_learning: uniform minibatches as one-hot TransitionBatch."""
    gen = torch.Generator().manual_seed(seed)
    eye_s, eye_a = torch.eye(problem.num_states), torch.eye(problem.num_actions)
    obs, next_obs = eye_s[torch.as_tensor(buffer.state)], eye_s[torch.as_tensor(buffer.next_state)]
    action = eye_a[torch.as_tensor(buffer.action)]
    next_action = eye_a[torch.as_tensor(buffer.next_action)]
    ones = torch.ones(batch_size, 1)  # continuation flags: no terminals (gamma is the learner's)
    zeros = torch.zeros(batch_size, 1)  # the env reward is unused: the reward is r_theta

    def sample() -> TransitionBatch:
        idx = torch.randint(len(buffer.state), (batch_size,), generator=gen)
        return TransitionBatch(obs[idx], action[idx], zeros, next_obs[idx], ones, next_action[idx])

    return sample


def expected_policy(policy: np.ndarray):
    """pi as exact expectations: obs one-hot [B, S] -> DiscreteActionDist(actions=I, probs).

    The table is read at call time, so an `rl_step` that edits `policy` in place is seen.
    """
    actions = torch.eye(policy.shape[1])

    def act(obs: torch.Tensor) -> DiscreteActionDist:
        return DiscreteActionDist(actions, obs @ torch.as_tensor(policy, dtype=torch.float32))

    return act


def sampled_policy(policy: np.ndarray, seed: int):
    """pi as samples: obs one-hot [B, S] -> one-hot a' ~ pi(.|x') [B, A]."""
    table = torch.as_tensor(policy, dtype=torch.float32)
    gen = torch.Generator().manual_seed(seed)
    eye = torch.eye(policy.shape[1])

    def act(obs: torch.Tensor) -> torch.Tensor:
        return eye[torch.multinomial(obs @ table, 1, generator=gen).squeeze(1)]

    return act


def learned_table(learner, num_states: int, num_actions: int) -> np.ndarray:
    """g_psi on every (x, a): [S, A, P]."""
    obs, action = all_pairs(num_states, num_actions)
    return learner.q_gradient(obs, action).double().numpy().reshape(num_states, num_actions, -1)


MODES = ("offline", "online_expected", "online_sampled", "online_rl_step")


class Run(NamedTuple):
    """Everything score_learning needs for one ground-truth mode, plus the exact answer."""

    learner: ScoreLearner
    sampler: Callable[[], TransitionBatch]
    policy: Callable | None  # None: next actions from the buffer (offline)
    rl_step: Callable[[], dict[str, float]] | None
    exact: np.ndarray  # [S, A, P], the Q-gradient g_psi should converge to
    target_policy: np.ndarray  # [S, A], the policy of `exact` (for the Eq. 3 score)


def make_run(
    problem: TabularProblem,
    buffer: Buffer,
    mode: str,
    seed: int = 0,
    use_score_net: bool = False,
    precision: str = "float32",
) -> Run:
    """offline: a' from the buffer -> behaviour Q-gradient. online_expected / online_sampled:
    a' ~ pi* in exact expectation / one sample -> soft-optimal Q-gradient. online_rl_step: pi
    starts uniform and one soft Bellman backup (Eq. 2) of a tabular Q per iteration improves it
    (the RL step of Algorithm 2) -> soft-optimal Q-gradient."""
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; expected one of {MODES}")
    S, A = problem.num_states, problem.num_actions
    learner = ScoreLearner(
        S,
        A,
        num_params(problem.reward),
        problem.gamma,
        hidden_dim=128,
        hidden_depth=2,
        use_score_net=use_score_net,
        lr_q_gradient=1e-3,
        lr_score=1e-3,
        alpha_g=0.05,
        seed=seed,
        precision=precision,
    )
    sampler = make_sampler(problem, buffer, 256, seed + 2)
    if mode == "offline":
        exact = exact_q_gradient(problem, problem.behaviour)
        return Run(learner, sampler, None, None, exact, problem.behaviour)
    exact = exact_q_gradient(problem, problem.soft_optimal)
    if mode == "online_expected":
        policy = expected_policy(problem.soft_optimal)
        return Run(learner, sampler, policy, None, exact, problem.soft_optimal)
    if mode == "online_sampled":
        policy = sampled_policy(problem.soft_optimal, seed + 3)
        return Run(learner, sampler, policy, None, exact, problem.soft_optimal)
    with torch.no_grad():
        r = problem.reward(*all_pairs(S, A)).double().numpy().reshape(S, A)
    q = np.zeros((S, A))
    pi = softmax(q)

    def rl_step() -> dict[str, float]:
        q[:] = soft_backup(problem.transitions, r, problem.gamma, q)
        pi[:] = softmax(q)
        return {"train/policy_gap": float(np.abs(pi - problem.soft_optimal).max())}

    return Run(learner, sampler, expected_policy(pi), rl_step, exact, problem.soft_optimal)


class TrackingRun(NamedTuple):
    """A moving target for g_psi: the reward drifts and the policy follows it (GAC's setting)."""

    learner: ScoreLearner
    sampler: Callable[[], TransitionBatch]
    policy: Callable  # the current pi, in exact expectation
    rl_step: Callable[[], dict[str, float]]  # moves the reward (every `reward_every`), then pi
    reward: RewardMLP  # the moving reward (a copy of the problem's)
    exact_now: Callable[[], np.ndarray]  # [S, A, P], the Q-gradient of the current (r, pi)


def make_tracking_run(
    problem: TabularProblem,
    buffer: Buffer,
    seed: int = 0,
    reward_every: int = 20,
    drift: float = 0.02,
    alpha_g: float = 0.2,
) -> TrackingRun:
    """g_psi chasing GAC's moving target on the tabular problem: every `reward_every` iterations
    theta steps `drift` along a fixed random unit direction (the reward step of Algorithm 3,
    every N_theta env steps), and every iteration pi = softmax(Q) after one soft Bellman
    backup of Q under the current reward (the RL step), from uniform. `exact_now()` is the
    Q-gradient g_psi should track: that of the current reward and policy (a dense solve)."""
    S, A = problem.num_states, problem.num_actions
    reward = copy.deepcopy(problem.reward)
    gen = torch.Generator().manual_seed(seed + 7)
    direction = torch.randn(num_params(reward), generator=gen, dtype=torch.float64)
    direction /= direction.norm()
    learner = ScoreLearner(
        S,
        A,
        num_params(reward),
        problem.gamma,
        hidden_dim=128,
        hidden_depth=2,
        use_score_net=False,
        lr_q_gradient=1e-3,
        alpha_g=alpha_g,
        seed=seed,
    )
    q = np.zeros((S, A))
    pi = softmax(q)
    iteration = 0

    def reward_table() -> np.ndarray:
        with torch.no_grad():
            return reward(*all_pairs(S, A)).double().numpy().reshape(S, A)

    r = reward_table()

    def rl_step() -> dict[str, float]:
        nonlocal r, iteration
        if iteration % reward_every == 0 and iteration > 0:
            with torch.no_grad():
                offset = 0
                for p in reward.parameters():
                    n = p.numel()
                    p.add_(drift * direction[offset : offset + n].view_as(p).to(p.dtype))
                    offset += n
            r = reward_table()
        iteration += 1
        q[:] = soft_backup(problem.transitions, r, problem.gamma, q)
        pi[:] = softmax(q)
        return {}

    def exact_now() -> np.ndarray:
        jacobian = autograd_jacobian(reward, S, A)
        return solve_q_gradient(problem.transitions, problem.gamma, jacobian, pi)

    sampler = make_sampler(problem, buffer, 256, seed + 2)
    return TrackingRun(learner, sampler, expected_policy(pi), rl_step, reward, exact_now)
