"""Recorded runs as pictures: frames of a :class:`~hunting_env.core.rollout.Trajectory`, and
frames written as a GIF or MP4.

Typical use::

    from hunting_env.core.rollout import run_scripted
    from hunting_env.render import render_trajectory, save_video
    traj = run_scripted(HuntingConfig())
    save_video(render_trajectory(traj, every=2, title="paper scenario"), "hunt.gif", fps=10)

imageio (the ``[render]`` extra) is imported only when a video is written.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..core.rollout import Trajectory
from ..extras import install_command
from .camera import _camera
from .renderer import Renderer


def render_trajectory(traj: Trajectory, width: int = 700, height: int = 700, every: int = 1,
                      trail: int | None = 100, instants: Sequence[int] | None = None,
                      **renderer_kwargs) -> list[np.ndarray]:
    """Frames of a recorded trajectory: instants 0, every, 2·every, … and always the last (or
    exactly ``instants``, indices into the trajectory).

    One fixed camera for the whole run: the square around everything the robots and the prey
    did (with :func:`~hunting_env.render.camera.camera_bounds`'s margin and obstacles), or the
    arena. ``trail``: instants of trail behind each robot and the prey (None = since the
    start). Extra keyword arguments go to :class:`~hunting_env.render.renderer.Renderer` (e.g.
    ``title``).
    """
    if not isinstance(traj, Trajectory):
        raise TypeError(f"traj must be a Trajectory, got {type(traj).__name__}")
    if not (isinstance(every, (int, np.integer)) and every >= 1):
        raise ValueError(f"every={every!r} is invalid: allowed an integer >= 1")
    if not (trail is None or (isinstance(trail, (int, np.integer)) and trail >= 1)):
        raise ValueError(f"trail={trail!r} is invalid: allowed None or an integer >= 1")
    if len(traj) == 0:
        raise ValueError("traj is empty: allowed a trajectory with at least one instant")
    if instants is not None:
        instants = list(instants)
        bad = [t for t in instants if not (isinstance(t, (int, np.integer))
                                           and -len(traj) <= t < len(traj))]
        if bad:
            raise ValueError(f"instants {bad} are invalid: allowed indices in "
                             f"[-{len(traj)}, {len(traj)}) of the trajectory")
    cfg = traj.cfg
    points = np.concatenate((traj.robot_pos.reshape(-1, 2), traj.prey_pos))
    bounds = _camera(cfg, points, traj.obstacle_pos, traj.obstacle_radius)
    renderer_kwargs.setdefault("arena", cfg.arena)
    renderer = Renderer(width, height, bounds=bounds, **renderer_kwargs)
    steps = list(range(0, len(traj), every))
    if steps[-1] != len(traj) - 1:
        steps.append(len(traj) - 1)
    if instants is not None:
        steps = [int(t) % len(traj) for t in instants]
    return [renderer.render(traj.snapshot(t, trail)) for t in steps]


VIDEO_SUFFIXES = (".gif", ".mp4")


def save_video(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: float = 10) -> Path:
    """Write ``frames`` ((H, W, 3) uint8, all one size) as a GIF or MP4 chosen by suffix.

    GIF uses imageio's Pillow writer (loops forever); MP4 (H.264) needs imageio-ffmpeg
    (``pip install imageio-ffmpeg``). Returns the path written.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"path={str(path)!r} has suffix {suffix!r}: allowed {VIDEO_SUFFIXES}")
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 1000):
        raise ValueError(f"fps={fps!r} is invalid: allowed a number in (0, 1000] frames/s")
    frames = list(frames)
    if not frames:
        raise ValueError("frames is empty: allowed a non-empty sequence of (H, W, 3) uint8")
    shape = np.shape(frames[0])
    for k, f in enumerate(frames):
        f = np.asarray(f)
        if f.shape != shape or f.dtype != np.uint8 or len(shape) != 3 or shape[2] != 3:
            raise ValueError(f"frames[{k}] has shape {f.shape} dtype {f.dtype}: allowed "
                             f"(H, W, 3) uint8, all the shape of frames[0] {shape}")
    try:
        import imageio.v3 as iio
    except ImportError:
        raise RuntimeError("save_video needs imageio (the [render] extra): "
                           f"{install_command('render')}") from None
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise RuntimeError(
                "writing .mp4 needs imageio-ffmpeg: pip install imageio-ffmpeg, or save a "
                ".gif instead") from None
        import imageio

        # macro_block_size=2: even sizes suffice for yuv420p, so 700×700 is not resized.
        imageio.mimsave(path, frames, fps=fps, macro_block_size=2)
    else:
        iio.imwrite(path, np.stack(frames), duration=1000.0 / fps, loop=0)
    return path
