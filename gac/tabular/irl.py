"""MaxEnt IRL on tabular MDPs: the gradient of Theorem 2 and exact gradient ascent on Eq. 6.

The objective is the discounted log-likelihood of the demonstrations,
    L(theta) = E_{tau ~ p*}[ sum_k gamma^k log pi^soft_{theta, T-k}(a_k | x_k) ],
whose gradient (Theorem 2) is, in its two forms,
    Eq. 7:  E_{x~P0, a~pi*_T, a'~pi_theta,T}[ grad Q_{pi*,T}(x, a) - grad Q_{theta,T}(x, a') ]
    Eq. 8:  E_{rho_{pi*,T}}[ grad r ] - E_{rho_{pi_theta,T}}[ grad r ].
(With gamma = 1 this is the plain likelihood.) The expert side comes either from an exact expert
policy (exact occupancies / exact expert Q-gradients) or from sampled demonstrations (Monte Carlo:
grad Q_{pi*}(x_0, a_0) is estimated by sum_k gamma^k grad r(x_k, a_k) along the trajectory). Both
forms use the same expert estimate and the MDP's P_0 on the learner side, so they agree exactly.
For an infinite horizon, sampled trajectories of length L truncate the expert sums at L: a bias of
order gamma^L (use L with gamma^L negligible).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from gac.estimation.optim import adam_ascent_step
from gac.tabular.demonstrations import (
    Demonstrations,
    along_demonstrations,
    demo_log_likelihood,
    discount_weights,
)
from gac.tabular.mdp import TabularMDP, check_policy
from gac.tabular.occupancy import occupancy, state_marginals
from gac.tabular.rewards import Reward
from gac.tabular.score import policy_q_gradient, score_from_q_gradient
from gac.tabular.soft_vi import log_soft_policy, soft_policy, soft_q

Expert = Demonstrations | np.ndarray  # sampled trajectories, or the expert's exact policy


def _initial_q_gradient(mdp: TabularMDP, g: np.ndarray) -> np.ndarray:
    """The Q-gradient with all T steps remaining (finite) or the stationary one: (S, A, d)."""
    return g[-1] if mdp.finite else g


def _initial_policy(mdp: TabularMDP, policy: np.ndarray) -> np.ndarray:
    return policy[mdp.horizon] if mdp.finite else policy


def expert_contributions(mdp: TabularMDP, jac: np.ndarray, demos: Demonstrations) -> np.ndarray:
    """sum_k gamma^k grad r(x_k, a_k) per demonstration, (N, d): Eq. 8's empirical occupancy
    term, which is also Eq. 7's Monte Carlo expert Q-gradient at each (x_0, a_0)."""
    demos.validate(mdp)
    w = discount_weights(mdp, demos.length)
    return np.einsum("k,nkd->nd", w, jac[demos.states, demos.actions])


def likelihood_contributions(
    mdp: TabularMDP,
    jac: np.ndarray,
    policy: np.ndarray,
    demos: Demonstrations,
    discounted: bool = True,
) -> np.ndarray:
    """sum_k w_k s_{T-k}(x_k, a_k) per demonstration, (N, d): the gradient of each trajectory's
    (discounted, or with `discounted=False` plain) log-likelihood by its Bellman scores."""
    demos.validate(mdp)
    score = score_from_q_gradient(policy_q_gradient(mdp, jac, policy), policy)
    w = discount_weights(mdp, demos.length, discounted)
    return np.einsum("k,nkd->nd", w, along_demonstrations(mdp, score, demos))


def expert_term(mdp: TabularMDP, jac: np.ndarray, expert: Expert, form: str) -> np.ndarray:
    """The expert half of Theorem 2, (d,).

    "occupancy" (Eq. 8): E_{rho_{pi*}}[grad r]; "q_gradient" (Eq. 7): E_{x~P0, a~pi*}[grad Q_{pi*}(x, a)].
    """
    if isinstance(expert, Demonstrations):
        return expert_contributions(mdp, jac, expert).mean(axis=0)
    policy = np.asarray(expert, dtype=np.float64)
    if form == "occupancy":
        return np.einsum("sa,sad->d", occupancy(mdp, policy), jac)
    g_expert = _initial_q_gradient(mdp, policy_q_gradient(mdp, jac, policy))
    pi0 = _initial_policy(mdp, policy)
    return np.einsum("s,sa,sad->d", mdp.initial, pi0, g_expert)


def learner_term(
    mdp: TabularMDP, jac: np.ndarray, policy: np.ndarray, form: str, g: np.ndarray | None = None
) -> np.ndarray:
    """The learner half of Theorem 2, (d,), for the soft-optimal `policy` of r_theta."""
    if form == "occupancy":
        return np.einsum("sa,sad->d", occupancy(mdp, policy), jac)
    if g is None:
        g = policy_q_gradient(mdp, jac, policy)
    pi0 = _initial_policy(mdp, policy)
    return np.einsum("s,sa,sad->d", mdp.initial, pi0, _initial_q_gradient(mdp, g))


def maxent_irl_gradient(
    mdp: TabularMDP,
    reward: Reward,
    theta: np.ndarray,
    expert: Expert,
    form: str = "q_gradient",
    q: np.ndarray | None = None,
    discounted: bool = True,
) -> np.ndarray:
    """Theorem 2: the gradient of the MaxEnt IRL objective (Eq. 6) at theta, shape (d,).

    Args:
        expert: `Demonstrations` (sampled trajectories), or the expert policy ((S, A), or
            (T+1, S, A) for a finite horizon) for the exact expectation.
        form: "q_gradient" (Eq. 7, Q-gradients at initial state-actions), "occupancy" (Eq. 8), or
            "likelihood": the exact gradient of the *sampled* demonstrations' discounted
            log-likelihood, sum_k gamma^k s_{T-k}(x_k, a_k) (equal to the others in expectation).
        q: the soft-optimal Q-values of r_theta if the caller has them (skips one soft VI).
        discounted: form="likelihood" only; False gives the plain (undiscounted) likelihood's.
    """
    if form not in ("q_gradient", "occupancy", "likelihood"):
        raise ValueError(f"unknown form {form!r}; choose 'q_gradient', 'occupancy' or 'likelihood'")
    jac = np.asarray(reward.jacobian(theta), dtype=np.float64)
    policy = soft_policy(soft_q(mdp, reward, theta) if q is None else q)
    if form == "likelihood":
        if not isinstance(expert, Demonstrations):
            raise ValueError("form='likelihood' needs sampled Demonstrations")
        return likelihood_gradient(mdp, jac, policy, expert, discounted)
    if not isinstance(expert, Demonstrations):
        check_policy(_initial_policy(mdp, np.asarray(expert)), mdp.num_states, mdp.num_actions)
    return expert_term(mdp, jac, expert, form) - learner_term(mdp, jac, policy, form)


def likelihood_gradient(
    mdp: TabularMDP,
    jac: np.ndarray,
    policy: np.ndarray,
    demos: Demonstrations,
    discounted: bool = True,
) -> np.ndarray:
    """Gradient of `demo_log_likelihood`: mean_n sum_k w_k s_{T-k}(x_k, a_k) (Definition 1)."""
    return likelihood_contributions(mdp, jac, policy, demos, discounted).mean(axis=0)


def expected_log_likelihood(
    mdp: TabularMDP, log_policy: np.ndarray, expert_policy: np.ndarray
) -> float:
    """E_{tau ~ p*}[sum_k gamma^k log pi_{T-k}(a_k|x_k)] = sum rho*(x, a) log pi(a|x) (infinite) or
    the per-step sum over expert marginals (finite)."""
    if mdp.finite:
        marg = state_marginals(mdp, expert_policy)
        w = mdp.gamma ** np.arange(mdp.horizon + 1)
        t = mdp.horizon - np.arange(mdp.horizon + 1)
        return float(np.einsum("k,ksa,ksa->", w, marg, log_policy[t]))
    return float(np.sum(occupancy(mdp, expert_policy) * log_policy))


def reward_mse_after_shift(
    r_true: np.ndarray, r_est: np.ndarray, states: np.ndarray, actions: np.ndarray
) -> float:
    """The identification metric of Section 5.1: MSE between true and estimated reward on the
    demonstrations' state-actions, after the best additive constant (rewards are identified only up
    to a shift): mean((d - mean d)^2), d = r_true - r_est at every visited (x, a)."""
    diff = r_true[states, actions] - r_est[states, actions]
    return float(np.mean((diff - diff.mean()) ** 2))


def shift_directions(features: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal rows v (k, d) spanning the theta directions that move a linear reward
    features . theta by a constant everywhere (features (S, A, d)): a shift the soft-optimal
    policy ignores, so the data cannot identify it; k = 0 when every direction is identified."""
    flat = np.asarray(features, dtype=np.float64).reshape(-1, features.shape[-1])
    augmented = np.hstack([flat, np.ones((flat.shape[0], 1))])  # [phi, 1] (v, c) = 0
    eigvals, eigvecs = np.linalg.eigh(augmented.T @ augmented)
    null = eigvecs[:, eigvals <= rtol * max(eigvals.max(), 1.0)]
    if null.shape[1] == 0:
        return np.zeros((0, flat.shape[1]))
    basis, _ = np.linalg.qr(null[:-1])  # the theta parts, orthonormalised
    return basis.T[: null.shape[1]]


def theta_error_after_shift(
    theta: np.ndarray, theta_true: np.ndarray, features: np.ndarray
) -> float:
    """|| theta - theta_true || after removing the best constant reward shift: the norm of the
    error's part orthogonal to `shift_directions` (the parameter error the data can see)."""
    error = np.asarray(theta, dtype=np.float64) - np.asarray(theta_true, dtype=np.float64)
    v = shift_directions(features)
    return float(np.linalg.norm(error - v.T @ (v @ error)))


@dataclass
class IRLResult:
    """Outcome of `fit_maxent_irl`: final theta and per-step history (objective, gradient norm)."""

    theta: np.ndarray
    history: list[dict[str, float]] = field(default_factory=list)


class Adam:
    """Adam for gradient *ascent* on a NumPy parameter vector."""

    def __init__(self, lr: float, beta1: float = 0.9, beta2: float = 0.999, eps: float = 1e-8):
        self.lr, self.beta1, self.beta2, self.eps = lr, beta1, beta2, eps
        self.m = self.v = None
        self.t = 0

    def step(self, theta: np.ndarray, grad: np.ndarray) -> np.ndarray:
        if self.m is None:
            self.m, self.v = np.zeros_like(theta), np.zeros_like(theta)
        theta, self.m, self.v, self.t = adam_ascent_step(
            theta, grad, self.m, self.v, self.t, self.lr, self.beta1, self.beta2, self.eps
        )
        return theta

    def state_dict(self) -> dict:
        return {"m": self.m, "v": self.v, "t": self.t}

    def load_state_dict(self, state: dict) -> None:
        self.m, self.v, self.t = state["m"], state["v"], state["t"]


class SGD:
    """Plain gradient ascent."""

    def __init__(self, lr: float):
        self.lr = lr

    def step(self, theta: np.ndarray, grad: np.ndarray) -> np.ndarray:
        return theta + self.lr * grad

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass


def make_optimizer(name: str, lr: float) -> Adam | SGD:
    """ "adam" or "sgd" (gradient ascent)."""
    if name == "adam":
        return Adam(lr)
    if name == "sgd":
        return SGD(lr)
    raise ValueError(f"unknown optimizer {name!r}; choose 'adam' or 'sgd'")


def irl_step(
    mdp: TabularMDP,
    reward: Reward,
    theta: np.ndarray,
    expert: Expert,
    form: str,
    l2: float = 0.0,
    discounted: bool = True,
    free: np.ndarray | None = None,
) -> tuple[np.ndarray, dict[str, float]]:
    """One exact evaluation: the ascent direction (Theorem 2 minus the ridge term; zero on the
    coordinates outside the boolean mask `free`, which stay where they are) and metrics;
    `discounted=False`: form="likelihood" ascends the plain likelihood of the decisions."""
    q = soft_q(mdp, reward, theta)  # one soft VI serves the gradient and the likelihood
    grad = maxent_irl_gradient(mdp, reward, theta, expert, form, q, discounted) - l2 * theta
    if free is not None:
        grad = grad * free
    metrics = {"train/grad_norm": float(np.linalg.norm(grad))}
    if isinstance(expert, Demonstrations):
        log_pi = log_soft_policy(q)
        plain = form == "likelihood" and not discounted
        metrics["train/log_likelihood"] = demo_log_likelihood(mdp, log_pi, expert, not plain)
    return grad, metrics


def fit_maxent_irl(
    mdp: TabularMDP,
    reward: Reward,
    expert: Expert,
    theta0: np.ndarray,
    num_steps: int,
    lr: float = 0.1,
    optimizer: str = "adam",
    form: str = "q_gradient",
    l2: float = 0.0,
    callback: Callable[[int, np.ndarray, dict[str, float]], None] | None = None,
) -> IRLResult:
    """Exact MaxEnt IRL: gradient ascent on Eq. 6 along Theorem 2's gradient (GAC with exact
    Q-gradients in place of learned ones). `callback(step, theta, metrics)` sees every step."""
    opt = make_optimizer(optimizer, lr)
    theta = np.asarray(theta0, dtype=np.float64).copy()
    result = IRLResult(theta)
    for step in range(num_steps):
        grad, metrics = irl_step(mdp, reward, theta, expert, form, l2)
        theta = opt.step(theta, grad)
        result.history.append(metrics)
        if callback is not None:
            callback(step, theta, metrics)
    result.theta = theta
    return result
