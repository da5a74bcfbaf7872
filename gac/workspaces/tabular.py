"""Workspace for tabular MDPs (family `tabular`): exact MaxEnt IRL (GAC with exact Q-gradients).

Builds the problem (`env.problem`, a `_target_` returning a `TabularProblem`: the gridworld, or a
user's model from a file), takes demonstrations from `env.demos` or samples them from the soft-optimal
policy of the true reward, runs gradient ascent on Eq. 6 along Theorem 2's gradient, and reports the
log-likelihood, the identification metric (Section 5.1) where the truth is known, the first-order
counterfactual error (Eq. 9), and theta.json: the estimate with sandwich (and, for the plain
likelihood, BHHH) standard errors.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from gac import tabular as gt
from gac.run.checkpoint import atomic_write_json
from gac.run.guard import check_metrics
from gac.run.logging import show_progress
from gac.run.run_dir import REWARD_ARRAYS, THETA_FILE
from gac.tabular.inference import fixed_mask, std_errors
from gac.tabular.irl import irl_step, make_optimizer, theta_error_after_shift
from gac.tabular.problem import TabularProblem
from gac.workspace import NotAvailableError, Workspace, algo_section


class TabularWorkspace(Workspace):
    """`gac-train env=gridworld algo=gac score=exact` (or `env=tabular_file env.path=<file>`)."""

    def __init__(self, cfg: DictConfig, run_dir: str | Path) -> None:
        super().__init__(cfg, run_dir)
        env = cfg.env
        # The algorithm's `tabular:` section names the gradient it ascends (`form`): gac's Eq. 7,
        # mle's exact gradient of the demonstrations' (discounted) log-likelihood.
        self.algo_cfg = algo_section(cfg, "tabular")
        if cfg.score.name != "exact":
            raise NotAvailableError(
                "tabular envs use score=exact (score=learned runs on DMC and KW environments)"
            )
        missing = [f"env.{key}" for key in env if OmegaConf.is_missing(env, key)]
        if missing:
            raise ValueError(f"env={env.name} needs {', '.join(k + '=<value>' for k in missing)}")
        self.problem: TabularProblem = instantiate(env.problem)
        self.form = str(self.algo_cfg.form)
        self.discounted = bool(self.algo_cfg.get("discounted", True))
        self.fixed = list(env.get("fixed_params") or [])
        self.free = ~fixed_mask(self.problem.feature_names, self.fixed)
        mdp, reward, theta_true = self.problem.mdp, self.problem.reward, self.problem.theta_true
        if env.get("demos"):
            self.demos = gt.Demonstrations.load(env.demos)
            try:
                self.demos.validate(mdp)
            except ValueError as exc:  # name the file: the indices are the user's
                raise ValueError(f"demonstrations {env.demos} do not fit the model: {exc}") from exc
        elif theta_true is None:
            raise ValueError(
                f"env={env.name}: no demonstrations: give env.demos=<file> (.npz or .csv), or a "
                "problem with theta_true to sample them from"
            )
        else:
            true_policy = gt.soft_policy(gt.soft_q(mdp, reward, theta_true))
            self.demos = gt.sample_demonstrations(
                mdp, true_policy, env.num_demos, self.rng, length=env.demo_length
            )
        delta = env.get("counterfactual_delta")
        if delta is not None and len(delta) != reward.dim:  # checked before any training
            raise ValueError(
                f"env.counterfactual_delta must have {reward.dim} entries "
                f"({list(self.problem.feature_names)}), got {len(delta)}"
            )
        self.theta = np.zeros(reward.dim)
        self.opt = make_optimizer(self.algo_cfg.optimizer, float(self.algo_cfg.lr))

    def _metrics(self, theta: np.ndarray) -> dict[str, float]:
        mdp, reward, demos = self.problem.mdp, self.problem.reward, self.demos
        log_pi = gt.log_soft_policy(gt.soft_q(mdp, reward, theta))
        metrics = {"eval/log_likelihood": gt.demo_log_likelihood(mdp, log_pi, demos)}
        if self.problem.theta_true is not None:
            metrics["eval/reward_mse"] = gt.reward_mse_after_shift(
                reward.values(self.problem.theta_true),
                reward.values(theta),
                demos.states,
                demos.actions,
            )
        return dict(sorted(metrics.items(), key=lambda kv: kv[0] != "eval/reward_mse"))

    def _counterfactual_metrics(self, theta: np.ndarray) -> dict[str, float]:
        if self.cfg.env.get("counterfactual_delta") is None:
            return {}
        delta = np.asarray(self.cfg.env.counterfactual_delta, dtype=np.float64)
        mdp, reward = self.problem.mdp, self.problem.reward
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

    def _write_theta(self, theta: np.ndarray) -> None:
        """theta.json: the estimate by parameter name, the truth where known, the fixed
        coordinates, and (with `algo.tabular.std_errors`) its standard errors."""
        truth = self.problem.theta_true
        record: dict[str, Any] = {
            "names": list(self.problem.feature_names),
            "theta_hat": theta.tolist(),
            "theta_true": None if truth is None else truth.tolist(),
            "fixed": [str(name) for name in self.fixed],
            "form": self.form,
        }
        if bool(self.algo_cfg.get("std_errors", True)):
            contrasts = self.cfg.env.get("contrasts")
            contrasts = OmegaConf.to_container(contrasts) if contrasts is not None else {}
            try:
                se = std_errors(
                    self.problem,
                    theta,
                    self.demos,
                    self.form,
                    float(self.algo_cfg.l2),
                    self.discounted,
                    self.fixed,
                    contrasts,
                )
            except ValueError as exc:  # a free direction is not identified: say so, keep theta
                record["std_errors"] = f"not computed: {exc}"
            else:
                record.update(se)
        atomic_write_json(self.run_dir / THETA_FILE, record)  # NaN (a fixed parameter): null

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
        mdp, reward, theta_true = self.problem.mdp, self.problem.reward, self.problem.theta_true
        cfg, env = self.cfg, self.cfg.env
        num_steps = int(cfg.num_steps)
        bar = tqdm(
            range(self.step, num_steps),
            desc="exact MaxEnt IRL",
            disable=not show_progress(cfg.progress),
        )
        for step in bar:
            grad, metrics = irl_step(
                mdp,
                reward,
                self.theta,
                self.demos,
                self.form,
                self.algo_cfg.l2,
                self.discounted,
                self.free,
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
        arrays = (
            {"theta": theta} if theta_true is None else {"theta": theta, "theta_true": theta_true}
        )
        np.savez(self.run_dir / REWARD_ARRAYS, **arrays)
        self._write_theta(theta)

        final = {"step": num_steps, **self._metrics(theta), **self._counterfactual_metrics(theta)}
        if theta_true is not None:
            true_log_pi = gt.log_soft_policy(gt.soft_q(mdp, reward, theta_true))
            final["eval/log_likelihood_true_reward"] = gt.demo_log_likelihood(
                mdp, true_log_pi, self.demos
            )
            final["eval/theta_error"] = theta_error_after_shift(theta, theta_true, reward.features)
        check_metrics(final, num_steps)
        return final
