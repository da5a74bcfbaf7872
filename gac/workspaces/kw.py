"""Workspace for `family: kw`: Keane-Wolpin reward identification (Table 1 of the paper).

`gac-train env=kw_edu algo=<gac|gcl|msm|mle> [score=exact] seed=K` simulates the seeded
demonstrations from the env's true theta, runs the estimator from theta_init for `num_steps`
steps (gradient steps, L-BFGS iterations, or MSM steps of `evals_per_step` evaluations) and writes
`eval/reward_mse`, `eval/param_mse`, `eval/log_likelihood` to metrics.json and the estimate to
theta.json. `algo=gac score=learned_kw` learns the Q-gradients by score-learning
(gac.algos.kw.learned; settings from `cfg.score` and `algo.kw.learned`). A run that finds
checkpoints/latest.pt resumes from its theta, Adam state and the estimator's own state (GCL's
samples and RNG, the learned Q-gradient networks), so it continues as an uninterrupted run would;
L-BFGS and MSM (scipy's optimizers, paused at each iterate) restart from the checkpointed theta.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from hydra.utils import get_method
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from gac.algos.kw.build import EstimatorContext
from gac.algos.kw.estimators import AdamState, KWProblem
from gac.envs.kw.inference import std_errors
from gac.envs.kw.metrics import evaluate_estimate
from gac.envs.kw.params import edit_theta, parameter_scale
from gac.envs.kw.paths import PathRewards
from gac.envs.kw.simulate import Demos, save_demos, simulate
from gac.envs.kw.solve import KWModel, make_model, solve
from gac.errors import UserError
from gac.run.checkpoint import atomic_write_json, atomic_write_text
from gac.run.logging import show_progress
from gac.run.run_dir import KW_DEMOS_FILE, RESOLVED_CONFIG, THETA_FILE
from gac.run.threads import set_num_threads
from gac.workspace import NotAvailableError, Workspace, algo_section


def mark_last(items: Iterable[Any], last_step: int | None) -> Iterator[tuple[Any, bool]]:
    """Pairs (item, is_last) of (step, ...) items. With `last_step` (Adam: its budget, known in
    advance) the last is the item of that step, so nothing runs ahead of a checkpoint; without
    (L-BFGS, MSM: they may stop early) by looking one item ahead."""
    if last_step is not None:
        for item in items:
            yield item, int(item[0]) >= last_step
        return
    iterator = iter(items)
    previous = next(iterator, _END)
    while previous is not _END:
        current = next(iterator, _END)
        yield previous, current is _END
        previous = current


_END = object()
ERRORS = ("eval/reward_mse", "eval/param_mse")  # an estimate's distance from the truth


def model_from_cfg(env: DictConfig) -> KWModel:
    """Build the KW model from an env config (table, horizon, sigma, exp_caps)."""
    caps = env.get("exp_caps")
    caps = OmegaConf.to_object(caps) if isinstance(caps, DictConfig | list) else caps
    if hasattr(caps, "__len__"):
        caps = tuple(caps)
    return make_model(str(env.table), int(env.horizon), float(env.sigma), caps)


def true_theta(model: KWModel, env: DictConfig) -> np.ndarray:
    """theta* from the table plus the env's additive `theta_edits` (model units)."""
    edits = env.get("theta_edits") or {}
    if isinstance(edits, DictConfig):
        edits = OmegaConf.to_container(edits, resolve=True)
    return edit_theta(model.params.theta, model.params.names, edits)


def counterfactual_theta(model: KWModel, cfg: DictConfig) -> np.ndarray:
    """The theta `gac-counterfactual` predicts from: the truth (`theta=true`) or a KW run's
    estimate (`theta=<run dir>`: its theta.json)."""
    if cfg.theta is True or str(cfg.theta).lower() == "true":
        return true_theta(model, cfg.env)
    path = Path(str(cfg.theta)) / THETA_FILE
    if not path.is_file():
        raise UserError(f"theta={cfg.theta}: no {THETA_FILE} there (use theta=true)")
    theta = np.array(json.loads(path.read_text())["theta_hat"])
    if len(theta) != model.num_params:
        raise UserError(f"{path}: {len(theta)} parameters, the model has {model.num_params}")
    return theta


def run_counterfactual(cfg: DictConfig, out_dir: Path, command: str) -> None:
    """`gac-counterfactual`: Eq. 9 predictions from `cfg.theta` (true, or a KW run's theta.json)
    against re-solves (`gac.envs.kw.counterfactual.run`), written to `out_dir` with its resolved
    config; `command` is recorded in the protocol. Prints a line per scenario and amount."""
    from gac.envs.kw.counterfactual import run

    if cfg.get("num_threads"):
        set_num_threads(int(cfg.num_threads))
    model = model_from_cfg(cfg.env)
    theta = counterfactual_theta(model, cfg)
    atomic_write_text(out_dir / RESOLVED_CONFIG, OmegaConf.to_yaml(cfg, resolve=True))
    # Predict from theta (true or estimated); the re-solved truth is always the env's theta.
    truth = true_theta(model, cfg.env)
    protocol = {
        "command": command,
        "env": OmegaConf.to_container(cfg.env, resolve=True),
        "theta": str(cfg.theta),
        "scenarios": list(cfg.scenarios),
        "amounts": list(cfg.amounts),
        "sweep": list(cfg.sweep),
    }
    out = run(
        model, theta, list(cfg.scenarios), list(cfg.amounts), list(cfg.sweep), out_dir, truth,
        protocol=protocol, progress=show_progress(cfg.get("progress")),
    )  # fmt: skip
    for res in out["results"]:
        for r in res["subsidies"]:
            print(
                f"{res['scenario']:>8} {r['amount']:>7.0f}: schooling "
                f"{r['predicted']['schooling']:.3f} pred vs {r['resolved']['schooling']:.3f} "
                f"true; military {r['predicted']['military']:.3f} vs "
                f"{r['resolved']['military']:.3f}; max share err {r['share_max_abs_error']:.4f}"
            )
    print(f"wrote {out_dir}")


def free_scale(model: KWModel, free: str) -> np.ndarray:
    """Per-parameter step scale; 0 freezes a parameter. free: all | nonpec."""
    scale = parameter_scale(model.params.names)
    if free == "nonpec":
        return scale * np.array([not n.startswith("wage_") for n in model.params.names])
    if free != "all":
        raise ValueError(f"env.free must be 'all' or 'nonpec', got {free!r}")
    return scale


class KWWorkspace(Workspace):
    """Builds the model, the demonstrations and the estimator named by `cfg.algo.name`."""

    def __init__(self, cfg: DictConfig, run_dir: str | Path) -> None:
        super().__init__(cfg, run_dir)
        env = cfg.env
        self.algo_name = str(cfg.algo.name)
        self.algo_cfg = algo_section(cfg, "kw")
        self.model = model_from_cfg(env)
        self.theta_true = true_theta(self.model, env)
        seed = int(cfg.seed)
        # Separate, explicit streams: demonstrations, initial point, estimator sampling.
        demo_rng, init_rng, self.algo_rng = (np.random.default_rng([seed, i]) for i in range(3))
        self.demos = simulate(
            self.model, solve(self.model, self.theta_true), int(env.num_demos), demo_rng
        )
        scale = free_scale(self.model, str(env.get("free", "all")))
        noise = float(env.get("init_noise", 0.0)) * scale * init_rng.standard_normal(scale.shape)
        theta_init = self.model.params.theta + noise
        self.problem = KWProblem(
            self.model, self.demos, PathRewards(self.model, self.demos), theta_init, scale
        )
        self.theta, self.adam = theta_init, None
        # num_steps of the attempt whose optimizer ran to its end (budget or convergence): a
        # rerun within that budget runs nothing (L-BFGS / MSM would otherwise restart)
        self.finished_budget: int | None = None
        self.estimator = self.make_estimator()

    def _evaluate(self, theta: np.ndarray) -> dict[str, float]:
        """The estimate's reward / parameter error and likelihood, and the estimator's own
        criterion (e.g. MSM's `eval/msm_criterion`) at theta."""
        p = self.problem
        metrics = evaluate_estimate(self.model, self.demos, p.paths, self.theta_true, theta)
        return {**metrics, **self.estimator.evaluate(theta)}

    def make_estimator(self) -> Any:
        """The estimator named by `algo.kw._target_` (a builder in gac.algos.kw.build)."""
        settings = OmegaConf.to_container(self.algo_cfg, resolve=True)
        target = settings.pop("_target_", None)
        if not target:
            raise ValueError(f"conf/algo/{self.algo_name}.yaml's `kw:` section names no _target_")
        context = EstimatorContext(
            rng=self.algo_rng,
            score=OmegaConf.to_container(self.cfg.score, resolve=True),
            seed=int(self.cfg.seed),
            device=str(self.cfg.device),
        )
        return get_method(target)(self.problem, settings, context)

    # ----- checkpoints ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "theta": np.asarray(self.theta),
            "adam": self.adam._asdict() if self.adam is not None else None,
            "objective": self.estimator.state_dict(),
            "finished_budget": self.finished_budget,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.theta = np.asarray(state["theta"])
        self.adam = AdamState(**state["adam"]) if state.get("adam") else None
        self.estimator.load_state_dict(state.get("objective"))
        self.finished_budget = state.get("finished_budget")

    # ----- the loop -------------------------------------------------------------------------
    def train_loop(self) -> dict[str, Any]:
        num_steps = int(self.cfg.num_steps)
        eval_every = int(self.cfg.env.eval_every_steps)
        start = self.step
        save_demos(self.run_dir / KW_DEMOS_FILE, self.demos)
        init_metrics = {
            k.replace("eval/", "eval/init_"): v
            for k, v in self._evaluate(self.problem.theta_init).items()
        }
        # What a perfect fit scores: the demonstrations' log-likelihood and the estimator's own
        # criterion under the true theta (eval/true_*; the errors, 0 there, are left out).
        truth = self._evaluate(self.theta_true)
        init_metrics.update(
            {k.replace("eval/", "eval/true_"): v for k, v in truth.items() if k not in ERRORS}
        )
        if self.resumed_from is None:
            self.log(init_metrics, step=0)
        # Adam resumes its own step counter; L-BFGS and MSM restart from theta with what is left.
        resumed_adam = self.adam is not None
        if self.finished_budget is not None and num_steps <= self.finished_budget:
            remaining = 0  # a finished run rerun: its optimizer already stopped in this budget
        elif resumed_adam or start == 0:
            remaining = num_steps
        else:
            remaining = num_steps - start
        iterator = iter(())  # nothing left to run
        if remaining > 0:
            iterator = self.estimator.iterate(remaining, self.theta if start else None, self.adam)
        final_eval: dict[str, float] | None = None
        last_adam_step = num_steps if self.estimator.uses_adam else None
        bar = tqdm(
            total=num_steps,
            initial=min(start, num_steps),
            desc=f"{self.cfg.algo.name} on {self.cfg.env.name}",
            disable=not show_progress(self.cfg.get("progress")),
        )
        for (local_step, theta_k, metrics, adam_k), is_last in mark_last(iterator, last_adam_step):
            step = local_step if adam_k is not None else start + local_step
            bar.update(max(0, step - bar.n))
            self.theta, self.adam, self.step = theta_k, adam_k, step
            if step % eval_every == 0 or is_last:
                final_eval = self._evaluate(self.theta)
                metrics = {**metrics, **final_eval}
            self.log(metrics, step=step)  # the final step once, with its evaluation
            if step % eval_every == 0:
                self.save()
            self.preemption_point()  # L-BFGS and MSM wait between steps (gac.estimation.optim.stepwise)
        bar.close()
        if final_eval is None:  # no step was run (a finished run resumed)
            final_eval = self._evaluate(self.theta)
        self.finished_budget = num_steps
        self.save_final()  # latest.pt too: the end is where a rerun resumes, with no step to run
        self._write_theta(self.theta)
        return {**init_metrics, **final_eval, "step": self.step}

    def _write_theta(self, theta: np.ndarray) -> None:
        """theta.json: the estimate beside the truth and the start; with `algo.kw.std_errors`
        also its standard errors (`_std_errors`)."""
        names = self.model.params.names
        record = {
            "names": list(names),
            "theta_hat": np.asarray(theta).tolist(),
            "theta_true": self.theta_true.tolist(),
            "theta_init": self.problem.theta_init.tolist(),
        }
        if bool(self.algo_cfg.get("std_errors", False)):
            record.update(self._std_errors(np.asarray(theta)))
        atomic_write_json(self.run_dir / THETA_FILE, record)  # NaN (a frozen parameter): null

    def _std_errors(self, theta: np.ndarray) -> dict[str, Any]:
        """Standard errors (gac.envs.kw.inference) per parameter and for the reported reward
        contrasts, for the estimators whose objective the exact engine differentiates: `mle`
        (the likelihood: BHHH and sandwich) and exact `gac` (the discounted likelihood: the
        sandwich); {} for the others, a `std_errors` reason where they cannot be computed."""
        if self.algo_name == "mle":
            discounted = False
        elif self.algo_name == "gac" and str(self.cfg.score.name) == "exact":
            discounted = True
        else:
            return {}
        if float(self.algo_cfg.get("l2", 0.0)) != 0.0:
            return {"std_errors": "not computed: l2 > 0 puts a prior on theta; these standard "
                    "errors are those of the unpenalised objective"}  # fmt: skip
        try:
            se = std_errors(
                self.model, theta, self.demos, scale=self.problem.scale, discounted=discounted
            )
        except ValueError as exc:  # unidentified parameters: say so, keep the estimate
            return {"std_errors": f"not computed: {exc}"}
        keys = ("std_err_bhhh", "std_err_sandwich", "contrasts", "num_agents")
        return {k: se[k] for k in keys + (("std_err_bhhh_note",) if discounted else ())}

    def add_std_errors(self) -> dict[str, Any]:
        """Standard errors of the run's estimate (`_std_errors`), written into its theta.json:
        for a run trained with `algo.kw.std_errors=false` (at T = 50 they cost ~35 min)."""
        path = self.run_dir / THETA_FILE
        if not path.is_file():
            raise NotAvailableError(f"{path} not found: train the run first")
        record = json.loads(path.read_text())
        errors = self._std_errors(np.asarray(record["theta_hat"], dtype=np.float64))
        if not errors:
            raise NotAvailableError(
                "standard errors are for the estimators the exact engine differentiates, mle and "
                f"gac with score=exact; this run is {self.algo_name} (score={self.cfg.score.name})"
            )
        atomic_write_json(path, {**record, **errors})
        return errors

    def evaluate(self, num_episodes: int) -> dict[str, Any]:
        """Metrics of the run's estimate (theta.json) on its demonstrations, plus the mean
        log-likelihood of `num_episodes` fresh agents simulated from the true theta."""
        path = self.run_dir / THETA_FILE
        if not path.is_file():
            raise NotAvailableError(f"{path} not found: train the run first")
        theta = np.array(json.loads(path.read_text())["theta_hat"])
        from gac.envs.kw.metrics import log_likelihood

        fresh = simulate(
            self.model,
            solve(self.model, self.theta_true),
            num_episodes,
            np.random.default_rng([int(self.cfg.seed), 99]),
        )
        return {
            **self._evaluate(theta),
            "eval/heldout_log_likelihood": log_likelihood(solve(self.model, theta), fresh),
        }

    def make_demonstrations(self, num_episodes: int, path: Path) -> Path:
        """Simulate `num_episodes` agents from the true theta into an .npz file."""
        demos: Demos = simulate(
            self.model,
            solve(self.model, self.theta_true),
            num_episodes,
            np.random.default_rng([int(self.cfg.seed), 0]),
        )
        save_demos(path, demos)
        return Path(path)
