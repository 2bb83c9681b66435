"""What the envs keep to draw one world: its episode's fixed camera and short position trails.

Shared by the PettingZoo env and the batched env (which draws world 0), so both render the same
way and keep bounded memory however long an episode runs: the trails are deques of at most
``TRAIL_LENGTH`` positions, and nothing else is kept per step.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from ..core.config import HuntingConfig
from ..core.rollout import snapshot
from ..core.state import WorldState

TRAIL_LENGTH = 100
"""Positions kept per body for the rendered trails (steps)."""


class WorldCamera:
    """World ``b``'s camera (fixed for an episode, so obstacles never appear to move), its
    trails and the renderer drawing it (created on the first frame)."""

    def __init__(self, cfg: HuntingConfig, width: int, height: int, b: int = 0) -> None:
        self.cfg, self.width, self.height, self.b = cfg, width, height, b
        self.bounds: Any = None
        """The camera window of this episode (:func:`~hunting_env.render.camera.camera_bounds`)."""
        self.renderer: Any = None
        self.robot_trail: deque[np.ndarray] = deque(maxlen=TRAIL_LENGTH)
        self.prey_trail: deque[np.ndarray] = deque(maxlen=TRAIL_LENGTH)

    def start(self, state: WorldState) -> None:
        """A new episode: choose its camera, restart the trails at the initial positions."""
        from .camera import camera_bounds  # loaded only when an env renders

        bounds = camera_bounds(self.cfg, state, b=self.b)
        if self.renderer is not None and not np.array_equal(np.asarray(bounds),
                                                            np.asarray(self.bounds)):
            self.close()  # a new scene: a new renderer (the same scene keeps its window)
        self.bounds = bounds
        self.robot_trail.clear()
        self.prey_trail.clear()
        self.record(state)

    def record(self, state: WorldState) -> None:
        """Append the current positions to the trails (the oldest drop out)."""
        self.robot_trail.append(state.robot_pos[self.b].copy())
        self.prey_trail.append(state.prey_pos[self.b].copy())

    def frame(self, state: WorldState, mode: np.ndarray) -> np.ndarray:
        """The current (H, W, 3) uint8 frame, robots coloured by their ``mode`` codes."""
        if self.renderer is None:
            from .renderer import Renderer

            self.renderer = Renderer(width=self.width, height=self.height, bounds=self.bounds,
                                     arena=self.cfg.arena)
        snap = snapshot(state, self.cfg, self.b, mode=mode,
                        robot_trail=np.stack(self.robot_trail),
                        prey_trail=np.stack(self.prey_trail))
        return self.renderer.render(snap)

    def close(self) -> None:
        """Release the renderer (and its window, if it opened one)."""
        if self.renderer is not None:
            close = getattr(self.renderer, "close", None)
            if callable(close):
                close()
        self.renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["renderer"] = None  # windows and surfaces don't pickle; rebuilt on the next frame
        return state
