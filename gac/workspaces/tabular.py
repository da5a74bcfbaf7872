"""Workspace for tabular MDPs (family `tabular`): exact MaxEnt IRL (GAC with exact Q-gradients).

Builds the environment, samples demonstrations from the soft-optimal policy of the true reward,
runs gradient ascent on Eq. 6 along Theorem 2's gradient, and reports the identification metric
(Section 5.1), log-likelihoods and the first-order counterfactual error (Eq. 9).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig
from tqdm import tqdm

from gac import tabular as gt
from gac.envs.gridworld import make_gridworld
from gac.guard import check_metrics
from gac.tabular.irl import irl_step, make_optimizer
from gac.workspace import NotAvailableError, Workspace

# Which form of Theorem 2 each algorithm ascends (override with algo.tabular.form):
# gac: Eq. 7 (exact learner Q-gradients, Monte Carlo expert Q-gradients from the demonstrations);
# mle: the exact gradient of the sampled demonstrations' discounted log-likelihood.
FORMS = {"gac": "q_gradient", "mle": "likelihood"}


class TabularWorkspace(Workspace):
    """`gac-train env=gridworld algo=gac score=exact`."""

    def __init__(self, cfg: DictConfig, run_dir: str | Path) -> None:
        super().__init__(cfg, run_dir)
        env = cfg.env
        self.world = make_gridworld(
            size=env.size,
            slip=env.slip,
            num_colors=env.num_colors,
            gamma=env.gamma,
            horizon=env.horizon,
            theta_true=None if env.theta_true is None else list(env.theta_true),
            seed=env.layout_seed,
        )
        if cfg.algo.name not in FORMS:
            raise NotAvailableError(
                f"algo={cfg.algo.name} is not available for tabular envs; choose from {sorted(FORMS)}"
            )
        if cfg.score.name != "exact":
            raise NotAvailableError(
                "tabular envs use score=exact (score=learned runs on DMC and KW environments)"
            )
        self.algo_cfg = cfg.algo.tabular
        self.form = self.algo_cfg.get("form", FORMS[cfg.algo.name])
        mdp, reward = self.world.mdp, self.world.reward
        self.true_policy = gt.soft_policy(gt.soft_q(mdp, reward, self.world.theta_true))
        if env.get("demos"):
            self.demos = gt.Demonstrations.load(env.demos)
            self.demos.validate(mdp)
        else:
            self.demos = gt.sample_demonstrations(
                mdp, self.true_policy, env.num_demos, self.rng, length=env.demo_length
            )
        self.theta = np.zeros(reward.dim)
        self.opt = make_optimizer(self.algo_cfg.optimizer, float(self.algo_cfg.lr))

    def _metrics(self, theta: np.ndarray) -> dict[str, float]:
        mdp, reward, demos = self.world.mdp, self.world.reward, self.demos
        r_true = reward.values(self.world.theta_true)
        log_pi = gt.log_soft_policy(gt.soft_q(mdp, reward, theta))
        return {
            "eval/reward_mse": gt.reward_mse_after_shift(
                r_true, reward.values(theta), demos.states, demos.actions
            ),
            "eval/log_likelihood": gt.demo_log_likelihood(mdp, log_pi, demos),
        }

    def _counterfactual_metrics(self, theta: np.ndarray) -> dict[str, float]:
        delta = np.asarray(self.cfg.env.counterfactual_delta, dtype=np.float64)
        mdp, reward = self.world.mdp, self.world.reward
        cmp = gt.compare_counterfactual(mdp, reward, theta, theta + delta)
        unchanged = gt.log_soft_policy(gt.soft_q(mdp, reward, theta))
        return {
            "eval/counterfactual_max_abs_log_error": cmp.max_abs_log_error,
            "eval/counterfactual_max_abs_prob_error": cmp.max_abs_prob_error,
            # what ignoring the change would cost: Eq. 9 should be far below this
            "eval/counterfactual_no_update_log_error": float(
                np.max(np.abs(unchanged - cmp.exact_log_policy))
            ),
        }

    # ----- checkpoints ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "theta": self.theta,
            "optimizer": self.opt.state_dict(),
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.theta = np.asarray(state["theta"], dtype=np.float64)
        self.opt.load_state_dict(state["optimizer"])
        self.rng.bit_generator.state = state["rng"]

    # ----- the loop -------------------------------------------------------------------------
    def train_loop(self) -> dict[str, Any]:
        mdp, reward = self.world.mdp, self.world.reward
        cfg, env = self.cfg, self.cfg.env
        num_steps = int(cfg.num_steps)
        bar = tqdm(range(self.step, num_steps), desc="exact MaxEnt IRL", disable=not cfg.progress)
        for step in bar:
            grad, metrics = irl_step(
                mdp, reward, self.theta, self.demos, self.form, self.algo_cfg.l2
            )
            self.theta = self.opt.step(self.theta, grad)
            self.step = step + 1
            if self.step % env.log_every_steps == 0 or self.step == num_steps:
                self.log({**metrics, **self._metrics(self.theta)}, step=self.step)
            if self.step % env.checkpoint_every_steps == 0 or self.step == num_steps:
                self.save()
            self.preemption_point()
            bar.set_postfix(
                loglik=f"{metrics.get('train/log_likelihood', float('nan')):.4f}", refresh=False
            )
        self.save_final()
        theta = self.theta
        np.savez(self.run_dir / "reward.npz", theta=theta, theta_true=self.world.theta_true)

        final = {"step": num_steps, **self._metrics(theta), **self._counterfactual_metrics(theta)}
        true_log_pi = gt.log_soft_policy(gt.soft_q(mdp, reward, self.world.theta_true))
        final["eval/log_likelihood_true_reward"] = gt.demo_log_likelihood(
            mdp, true_log_pi, self.demos
        )
        final["eval/theta_error"] = float(
            np.linalg.norm(_centered(theta) - _centered(self.world.theta_true))
        )
        check_metrics(final, num_steps)
        return final


def _centered(theta: np.ndarray) -> np.ndarray:
    """Theta with the colour coefficients' mean removed (a constant reward shift is unidentified)."""
    out = np.array(theta, dtype=np.float64)
    out[:-1] -= out[:-1].mean()
    return out
