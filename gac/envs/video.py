"""Videos of evaluation episodes: people judge a policy by watching it.

`record_episodes(env, act, num_episodes, max_frames, size)` renders each step of a DMC env's
physics (the EGL renderer pixels use), and `write_video(frames, path)` writes an MP4 (H.264
through imageio-ffmpeg's bundled ffmpeg) and a small GIF (every 4th frame, half size, Pillow).
`gac-evaluate run=<dir> video=true` writes `video_return<R>.mp4` / `.gif` into the run dir.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from gac.envs.rollout import run_episode


def physics_of(env):
    """The dm_control physics at the bottom of a wrapper chain (ValueError if there is none)."""
    from gac.envs.dmc import unwrapped

    physics = getattr(unwrapped(env), "physics", None)
    if physics is None:
        raise ValueError("this env has no MuJoCo physics to render (the mock env cannot)")
    return physics


def record_episodes(
    env,
    act: Callable[[np.ndarray], np.ndarray],
    num_episodes: int = 1,
    max_frames: int | None = None,
    size: int = 240,
    camera_id: int = 0,
) -> tuple[list[np.ndarray], list[float]]:
    """Frames `[H, W, 3]` uint8 (the first `max_frames`) and the episodes' returns."""
    physics = physics_of(env)
    frames: list[np.ndarray] = []

    def render(_: object) -> None:
        if max_frames is None or len(frames) < max_frames:
            frames.append(physics.render(height=size, width=size, camera_id=camera_id))

    returns = [run_episode(env, act, observe=render).total_reward for _ in range(num_episodes)]
    return frames, returns


def write_video(frames: list[np.ndarray], path: str | Path, fps: int = 30) -> tuple[Path, Path]:
    """Write `path` (.mp4) and a GIF beside it; returns both paths."""
    import imageio.v2 as imageio
    from PIL import Image

    if not frames:
        raise ValueError("no frames to write")
    path = Path(path).with_suffix(".mp4")
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimwrite(path, frames, fps=fps, codec="libx264", quality=6, macro_block_size=8)
    gif = path.with_suffix(".gif")
    small = [Image.fromarray(f).reduce(2) for f in frames[::4]]
    small[0].save(gif, save_all=True, append_images=small[1:], duration=int(4000 / fps), loop=0)
    return path, gif
