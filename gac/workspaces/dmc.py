"""The DeepMind Control Workspace: the RL loop shared by SAC and every algorithm built on it.

The agent comes from the algo config's `dmc:` section, instantiated with `obs_shape` and
`action_dim` filled at runtime (they are `???` in the YAML). An agent whose section has a
`demonstrations: ???` key also receives the loaded `Demonstrations` (from the top-level
`demos=<file>` and `num_demos=<k>` overrides). Agents need only `act(obs, eval_mode)`,
`update(batch, step) -> dict`, `state_dict()` and `load_state_dict()`.

Loop (per agent step): uniform random actions for `rl.seed_steps` steps, then policy samples
and one `agent.update(replay batch, step)` per env step; `eval/*` every `rl.eval_every_steps`
(deterministic actions, a fresh seed per evaluation), `train/*` every `rl.log_every_steps`,
`checkpoints/latest.pt` at the first episode end after every `rl.checkpoint_every_steps`, and
`checkpoints/final.pt` at the end; with `rl.reward_snapshot_every_steps: k` an agent with a
learned reward also writes it every k steps as `rewards/reward_<step>.pt`, so the reward's
quality can be measured along the run (`gac-transfer reward=<step>`). An agent whose
`restart_point(step)` says it restarted its learner there gets an empty replay and
`rl.seed_steps` random steps again (GAC's `algo.dmc.sac_reset_clears_replay`). A run that finds `latest.pt` resumes from it: step counters,
agent (networks, optimizers, its generator), the NumPy generator, the env's RandomState and,
when `rl.save_replay` (default), the replay buffer itself, stored inside `latest.pt`.

Preemption (SIGTERM / SIGUSR1 / SIGUSR2, gac.run.preemption) stops the loop at the next agent step
boundary, at an episode end or in the middle of one. Mid-episode, `latest.pt` also holds the
episode in progress (`episode_in_progress`, gac.workspaces.episode_snapshot: the env chain's
`get_state()`, the current time step, the episode's return and length so far), and the resumed
loop continues that episode, so the run's records and final checkpoint are those of an
uninterrupted run, bit for bit (states and pixels alike: a pixel env's snapshot holds its stacked
frames). Only a preemption checkpoints mid-episode; a checkpoint without the key (the regular
cadence, earlier runs) resumes at an episode start.

The learned reward's correlations logged at each evaluation are gac.workspaces.reward_diagnostics';
`gac-demos` files are built by gac.workspaces.demonstration_files.
"""

from __future__ import annotations

import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from hydra.errors import InstantiationException
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from gac.data.demos import Demonstrations, save_demonstrations
from gac.data.frame_replay import FrameStackReplay
from gac.data.replay import ReplayBuffer
from gac.envs.dmc import action_dim, make_env, obs_shape, random_state
from gac.envs.rollout import Episode, run_episode
from gac.errors import UserError
from gac.experts import (
    describe_source,
    run_demonstrations,
    shipped_demonstrations,
    shipped_demos_name,
)
from gac.run.checkpoint import CheckpointError, atomic_write_json, load_checkpoint
from gac.run.guard import check_metrics
from gac.run.logging import show_progress
from gac.run.run_dir import REWARD_FILE, SOURCE_FILE, checkpoint_path, reward_snapshot_path
from gac.settings.resolvers import steps_of
from gac.workspace import NotAvailableError, Workspace, algo_section
from gac.workspaces.demonstration_files import DEMO_SEED_OFFSET, demonstrations_of
from gac.workspaces.episode_snapshot import EpisodeProgress, restore_episode, snapshot_episode
from gac.workspaces.reward_diagnostics import demos_reward_correlation, reward_correlation

# Seed offsets keep training, evaluation and demonstration episodes apart (DEMO_SEED_OFFSET:
# gac.workspaces.demonstration_files).
EVAL_SEED_OFFSET = 100_000


class DMCWorkspace(Workspace):
    """Train / evaluate / roll out an agent on a DMC task (`cfg.env.family == "dmc"`)."""

    def __init__(self, cfg: DictConfig, run_dir: str | Path) -> None:
        super().__init__(cfg, run_dir)
        self.env = self.make_env(int(cfg.seed))
        self.obs_shape = obs_shape(self.env)
        self.action_dim = action_dim(self.env)
        self.agent = self.make_agent()
        capacity = int(cfg.rl.replay_capacity)
        if cfg.env.get("replay_capacity"):
            capacity = min(capacity, int(cfg.env.replay_capacity))
        self.replay: ReplayBuffer | FrameStackReplay
        if cfg.env.get("from_pixels", False):  # uint8 frames, each stored once (~21 KB / step)
            frame_stack = int(cfg.env.get("frame_stack", 3))
            self.replay = FrameStackReplay(self.obs_shape, self.action_dim, capacity, frame_stack)
        else:
            self.replay = ReplayBuffer(self.obs_shape, self.action_dim, capacity)
        self.episode = 0
        self.last_eval: dict[str, float] = {}  # the latest eval/* metrics (kept in checkpoints)
        # the episode a preemption interrupted (`snapshot_episode`), until the loop resumes it
        self.episode_in_progress: dict[str, Any] | None = None
        self.update_start_step = int(cfg.rl.seed_steps)

    # ----- construction -------------------------------------------------------------------
    def make_env(self, seed: int):
        """The configured task, seeded with `seed`."""
        e = self.cfg.env
        return make_env(
            e.domain,
            e.task,
            seed=seed,
            from_pixels=bool(e.get("from_pixels", False)),
            action_repeat=int(e.get("action_repeat", 1)),
            frame_stack=int(e.get("frame_stack", 3)),
            image_size=int(e.get("image_size", 84)),
            perturb=OmegaConf.to_container(e.perturb, resolve=True) if e.get("perturb") else None,
        )

    def prepare(self) -> None:
        """The base's `prepare`, then a transfer or DIRECT run writes what it is built from to
        `source.json`, once (kept when the source run is later moved or deleted; gac-report
        reads it)."""
        super().prepare()
        source = self.cfg.algo.get("source")
        path = self.run_dir / SOURCE_FILE
        if source is not None and not path.exists():
            reward_file = self.cfg.algo.get("reward_file")
            atomic_write_json(path, describe_source(str(source), reward_file))

    def make_agent(self) -> Any:
        """Instantiate `cfg.algo.dmc` with runtime shapes (and demonstrations if it asks)."""
        agent_cfg = algo_section(self.cfg, "dmc")
        agent_kwargs = OmegaConf.to_container(agent_cfg, resolve=True)  # `???` stay as strings
        agent_kwargs["obs_shape"] = list(self.obs_shape)
        agent_kwargs["action_dim"] = self.action_dim
        if "reward_update_until" in agent_kwargs:  # a step, or a fraction of the budget
            spec = agent_kwargs.pop("reward_update_until")
            agent_kwargs["reward_update_until_step"] = steps_of(int(self.cfg.num_steps), spec)
        objects: dict[str, Any] = {}  # passed as they are (instantiate would convert them)
        if "demonstrations" in agent_kwargs:
            del agent_kwargs["demonstrations"]
            objects["demonstrations"] = self.load_demonstrations()
        try:
            return instantiate(agent_kwargs, **objects)
        except InstantiationException as exc:  # the algorithm's own message, not Hydra's wrapper
            if isinstance(exc.__cause__, UserError | ValueError):
                raise exc.__cause__ from None
            raise

    def load_demonstrations(self) -> Demonstrations:
        """The `demos=<file>` demonstrations, checked against this env; `num_demos=<k>` keeps k
        (`demo_selection`: the first k, or k drawn by the seed). Without `demos=` the env's
        shipped ones, recorded as `demos: expert:<env>` (a name, not this machine's path)."""
        path = self.cfg.get("demos")
        if not path:
            if shipped_demonstrations(str(self.cfg.env.name)) is None:
                raise UserError(
                    f"algo {self.cfg.algo.name!r} needs demonstrations and env "
                    f"{self.cfg.env.name!r} ships none: pass demos=<file> (make one with "
                    "`gac-demos run=<expert run dir>`)"
                )
            path = shipped_demos_name(str(self.cfg.env.name))
            print(f"demos: using the shipped demonstrations ({path})")
            self.cfg.demos = path  # recorded in config.yaml (and read by gac-report)
        return run_demonstrations(
            self.cfg,
            env_name=self.cfg.env.name,
            obs_shape=self.obs_shape,
            action_dim=self.action_dim,
        )

    # ----- checkpoints ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Everything a resumed run needs; the replay only when `rl.save_replay`, the episode in
        progress only when a preemption stopped the loop mid-episode."""
        state = {
            "episode": self.episode,
            "last_eval": dict(self.last_eval),
            "agent": self.agent.state_dict(),
            "rng": self.rng.bit_generator.state,
            "env_random": random_state(self.env).get_state(),
            "update_start_step": self.update_start_step,
        }
        if self.cfg.rl.get("save_replay", True):
            state["replay"] = self.replay.state_dict()
        if self.episode_in_progress is not None:
            state["episode_in_progress"] = self.episode_in_progress
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.episode = int(state["episode"])
        self.last_eval = dict(state.get("last_eval", {}))
        self.agent.load_state_dict(state["agent"])
        self.rng.bit_generator.state = state["rng"]
        random_state(self.env).set_state(state["env_random"])
        self.episode_in_progress = state.get("episode_in_progress")  # absent: an episode start
        self.update_start_step = int(state.get("update_start_step", self.cfg.rl.seed_steps))
        if "replay" in state:
            self.replay.load_state_dict(state["replay"])
        else:  # replay not saved: refill it with fresh random steps before updating again
            self.update_start_step = self.step + int(self.cfg.rl.seed_steps)

    def load_policy(self) -> int:
        """Load the agent from `final.pt`, else `latest.pt`; returns the checkpoint's step."""
        path = checkpoint_path(self.run_dir)
        if path is None:
            raise CheckpointError(f"no checkpoint in {self.checkpoint_dir} (train the run first)")
        state = load_checkpoint(path, map_location=self.device)
        self.agent.load_state_dict(state["agent"])
        return int(state["step"])

    # ----- the loop -------------------------------------------------------------------------
    def train_loop(self) -> dict[str, Any]:
        """Run to `cfg.num_steps` agent steps (from `self.step`); returns final metrics."""
        rl, num_steps = self.cfg.rl, int(self.cfg.num_steps)
        snapshot_every = int(rl.get("reward_snapshot_every_steps") or 0)
        next_checkpoint = self.step + int(rl.checkpoint_every_steps)
        update_metrics: dict[str, float] = {}
        bar = tqdm(
            total=num_steps, initial=self.step, disable=not show_progress(self.cfg.get("progress"))
        )
        time_step = None  # episodes start at the top of the loop, so a run that stops at an
        episode_reward, episode_length = 0.0, 0  # episode end and one extended from there agree
        if self.episode_in_progress is not None:  # resumed from a mid-episode preemption
            restored = restore_episode(self.env, self.episode_in_progress)
            time_step, episode_reward, episode_length, next_checkpoint, update_metrics = restored
            self.episode_in_progress = None
        if self.step == 0 and self.agent.learns and len(self.replay) == 0:
            self.prefill_replay()
        start_time, start_step = time.perf_counter(), self.step
        told_eta = False
        while self.step < num_steps:
            if time_step is None or time_step.last():
                time_step = self.env.reset()
                self.agent.observe_reset(time_step.observation)
                episode_reward, episode_length = 0.0, 0
            obs = time_step.observation
            if self.agent.learns and self.agent.restart_point(self.step):
                self.replay.clear()  # the fresh learner's data are its own, as in a new run
                self.update_start_step = self.step + int(rl.seed_steps)
            if self.agent.learns and self.step < self.update_start_step:
                action = self.rng.uniform(-1.0, 1.0, size=self.action_dim).astype(np.float32)
            else:
                action = self.agent.act(obs, eval_mode=False)
                check_metrics({"action": action}, self.step)  # NaN weights show here first
                if self.agent.learns:
                    batch = self.replay.sample(int(rl.batch_size), self.rng, self.device)
                    update_metrics = self.agent.update(batch, self.step)
            time_step = self.env.step(action)
            self.replay.add(
                obs, action, time_step.reward, time_step.observation, time_step.discount
            )
            episode_reward += time_step.reward
            episode_length += 1
            self.step += 1
            bar.update(1)

            if self.step % int(rl.log_every_steps) == 0:
                elapsed = time.perf_counter() - start_time
                if not told_eta and self.step >= self.update_start_step + int(rl.log_every_steps):
                    told_eta = self.tell_time_left(start_step, elapsed, num_steps)
                self.log(
                    {
                        **update_metrics,
                        "train/steps_per_second": (self.step - start_step) / max(elapsed, 1e-9),
                    },
                    self.step,
                )
            if self.step % int(rl.eval_every_steps) == 0:
                self.last_eval = self.run_eval(self.num_eval_episodes(self.step), self.step)
                self.log(self.last_eval, self.step)
            if snapshot_every and self.step % snapshot_every == 0:
                self.agent.save_reward(reward_snapshot_path(self.run_dir, self.step))
            if time_step.last():
                self.episode += 1
                self.log(
                    {
                        "train/episode_reward": episode_reward,
                        "train/episode_length": episode_length,
                        "train/episode": self.episode,
                    },
                    self.step,
                )
                bar.set_postfix(ret=f"{episode_reward:.1f}")
                if self.step >= next_checkpoint:
                    self.save()
                    next_checkpoint = self.step + int(rl.checkpoint_every_steps)
                self.preemption_point()
            elif self.guard.requested is not None:  # mid-episode: stop now, keep the episode
                progress = EpisodeProgress(
                    time_step, episode_reward, episode_length, next_checkpoint, update_metrics
                )
                self.episode_in_progress = snapshot_episode(self.env, progress)
                self.preemption_point()
        bar.close()

        if self.step % int(rl.eval_every_steps) != 0 or not self.last_eval:
            self.last_eval = self.run_eval(self.num_eval_episodes(self.step), self.step)
            self.log(self.last_eval, self.step)
        self.save_final()
        self.agent.save_reward(self.run_dir / REWARD_FILE)  # learned rewards, for gac-transfer
        return {"step": self.step, "episode": self.episode, **self.last_eval}

    def tell_time_left(self, start_step: int, elapsed: float, num_steps: int) -> bool:
        """Print, once updates run, how long the rest of the run will take at the speed so far
        (random seed steps excluded, so the estimate is of learning steps); True when told."""
        seed_steps = max(0, min(self.update_start_step, self.step) - start_step)
        learning = self.step - start_step - seed_steps
        if learning <= 0 or elapsed <= 0:
            return False
        speed = learning / elapsed  # (seed steps cost little: an upper bound on the time)
        left = (num_steps - self.step) / speed
        print(
            f"speed: {speed:.0f} agent steps/s; {num_steps - self.step} steps left, about "
            f"{left / 3600:.1f} h ({left / 60:.0f} min) at this rate"
        )
        return True

    def prefill_replay(self) -> None:
        """Put the agent's `replay_prefill` transitions (if any) in the empty replay."""
        prefill = self.agent.replay_prefill()
        if prefill is None:
            return
        for i in range(prefill.num_transitions):
            self.replay.add(
                prefill.obs[i].numpy(),
                prefill.action[i].numpy(),
                float(prefill.reward[i]),
                prefill.next_obs[i].numpy(),
                float(prefill.discount[i]),
            )
        print(f"replay: starts with {prefill.num_transitions} demonstration transitions")

    def num_eval_episodes(self, step: int) -> int:
        """Episodes of the evaluation at `step`: `rl.num_final_eval_episodes` at the last step
        (the number the final return is reported over), else `rl.num_eval_episodes`."""
        rl = self.cfg.rl
        if step >= int(self.cfg.num_steps) and rl.get("num_final_eval_episodes"):
            return int(rl.num_final_eval_episodes)
        return int(rl.num_eval_episodes)

    def rollout(self, env, num_episodes: int, sample: bool = False) -> list[Episode]:
        """Episodes of the agent in `env` (deterministic actions, or sampled from pi when
        `sample`), each a `gac.envs.rollout.Episode`."""
        act = partial(self.agent.act, eval_mode=not sample)
        return [run_episode(env, act) for _ in range(num_episodes)]

    def run_eval(self, num_episodes: int, step: int) -> dict[str, float]:
        """`eval/episode_reward` (mean) and its std over fresh episodes seeded by `step`; for
        learned-reward agents also `eval/reward_corr_replay` and `eval/reward_corr_demos`
        (gac.workspaces.reward_diagnostics: on 10k replay transitions drawn by `step`, and on
        the demonstrations the reward was learned from), and for
        GAC with `rl.q_gradient_check_rollouts: k > 0` the Monte Carlo check of its Eq. 7
        direction on k sampled episodes (`eval/q_gradient_direction_cosine`, ...; their actions
        draw on torch's RNG, so a run with the check is not bit-identical to one without)."""
        env = self.make_env(int(self.cfg.seed) + EVAL_SEED_OFFSET + step)
        returns = [ep.total_reward for ep in self.rollout(env, num_episodes)]
        metrics = {
            "eval/episode_reward": float(np.mean(returns)),
            "eval/episode_reward_std": float(np.std(returns)),
        }
        if (reward := self.agent.learned_reward()) is not None:
            if len(self.replay) > 1:
                metrics["eval/reward_corr_replay"] = reward_correlation(
                    reward, self.replay, self.device, seed=step
                )
            if (demos := self.agent.reference_demonstrations()) is not None:
                metrics["eval/reward_corr_demos"] = demos_reward_correlation(
                    reward, demos, self.device
                )
        num_check = int(self.cfg.rl.get("q_gradient_check_rollouts") or 0)
        if num_check > 0 and self.agent.has_q_gradients:
            check = self.agent.check_q_gradients(self.sampled_rollouts(env, num_check))
            metrics.update({f"eval/q_gradient_{k}": v for k, v in check.items()})
        return metrics

    # ----- commands on a trained run --------------------------------------------------------
    def evaluate(self, num_episodes: int) -> dict[str, Any]:
        """Mean and std of the true return of the trained policy (deterministic actions)."""
        step = self.load_policy()
        env = self.make_env(int(self.cfg.seed) + EVAL_SEED_OFFSET)
        returns = [ep.total_reward for ep in self.rollout(env, num_episodes)]
        return {
            "env": self.cfg.env.name,
            "algo": self.cfg.algo.name,
            "checkpoint_step": step,
            "num_episodes": num_episodes,
            "eval/episode_reward": float(np.mean(returns)),
            "eval/episode_reward_std": float(np.std(returns)),
            "returns": returns,
        }

    def record_video(self, num_episodes: int = 1, max_frames: int | None = None) -> dict[str, Any]:
        """MP4 + GIF of deterministic evaluation episodes of the trained policy, named by their
        mean return (`video_return<R>.mp4`); see gac.envs.video."""
        from gac.envs.video import record_episodes, write_video

        step = self.load_policy()
        env = self.make_env(int(self.cfg.seed) + EVAL_SEED_OFFSET)
        frames, returns = record_episodes(
            env, lambda obs: self.agent.act(obs, eval_mode=True), num_episodes, max_frames
        )
        mean = float(np.mean(returns))
        mp4, gif = write_video(frames, self.run_dir / f"video_return{mean:.0f}.mp4")
        return {"checkpoint_step": step, "returns": returns, "frames": len(frames),
                "mp4": str(mp4), "gif": str(gif)}  # fmt: skip

    def check_q_gradients(self, num_rollouts: int) -> dict[str, Any]:
        """A trained GAC run's learned Eq. 7 direction against Monte Carlo (see
        `gac.algos.gac.GAC.check_q_gradients`) on `num_rollouts` sampled learner episodes."""
        if not self.agent.has_q_gradients:
            raise NotAvailableError(
                f"algo={self.cfg.algo.name} learns no Q-gradients (q_gradient_rollouts: algo=gac only)"
            )
        step = self.load_policy()
        env = self.make_env(int(self.cfg.seed) + EVAL_SEED_OFFSET)
        return {
            "checkpoint_step": step,
            "num_rollouts": num_rollouts,
            **self.agent.check_q_gradients(self.sampled_rollouts(env, num_rollouts)),
        }

    def sampled_rollouts(self, env, num_episodes: int) -> list[tuple[Any, Any]]:
        """(obs `[T, D]`, action `[T, A]`) float32 tensors of episodes with actions ~ pi."""
        return [
            (
                torch.as_tensor(np.asarray(ep.obs[:-1]), dtype=torch.float32),
                torch.as_tensor(np.asarray(ep.action), dtype=torch.float32),
            )
            for ep in self.rollout(env, num_episodes, sample=True)
        ]

    def make_demonstrations(self, num_episodes: int, path: Path) -> Path:
        """Roll the trained policy out (deterministic actions) into a demonstrations file."""
        if num_episodes < 1:
            raise ValueError(f"num_episodes must be >= 1, got {num_episodes}")
        step = self.load_policy()
        env = self.make_env(int(self.cfg.seed) + DEMO_SEED_OFFSET)
        episodes = self.rollout(env, num_episodes)
        metadata = {
            "source_run": str(self.run_dir),
            "checkpoint_step": step,
            "algo": str(self.cfg.algo.name),
            "seed": int(self.cfg.seed) + DEMO_SEED_OFFSET,
            "from_pixels": bool(self.cfg.env.get("from_pixels", False)),
            "action_repeat": int(self.cfg.env.get("action_repeat", 1)),
        }
        act = partial(self.agent.act, eval_mode=True)
        demos = demonstrations_of(episodes, act, str(self.cfg.env.name), metadata)
        return save_demonstrations(path, demos)
