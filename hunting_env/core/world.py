"""Kinematics of eqs (1)–(4) with the first-order responses of eqs (12)–(13), and contacts.

One control step holds the commands constant. Straight motion under a held heading and the
exponential speed response are integrated in closed form; the prey's turn-rate-limited heading
change is integrated exactly as a circular arc; only a finite heading gain needs sub-steps.
Every body's motion is swept against the obstacles and the arena walls: it stops at the
first surface it meets and slides along it, so no body passes through an obstacle or a wall,
whatever the step or the obstacle's size. The step also returns the swept paths (the bodies at
the sub-step boundaries), on which ``events.update_metrics`` finds every event at its exact
time within the step, and when the prey touched each obstacle and wall. Contacts are
resolved at the step's end: no body ends inside an obstacle or outside the arena, and no robot
inside another (a jam that does not settle sends robots back to their step-start positions;
robots do not stop at the prey: touching it is the capture contact). The loops
themselves are compiled (``kernels.physics.step_physics``, through ``threads``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import threads
from .config import HuntingConfig
from .geometry import norm, rotate
from .state import WorldState


@dataclass
class StepPaths:
    """What one step swept: the positions at the S + 1 sub-step boundaries (S = ``substeps``;
    index 0 = the step's start), before contacts were resolved. Within each of the S segments
    every body is taken to move at constant velocity: exact for robots with the default infinite
    gains (with a finite ``speed_gain`` the path is exact and its timing linearised); the prey's
    arc is replaced by its chords (at most v_p·h·Δθ/8 away from the arc: ≤ 4 mm at the
    defaults; measured on 200 crossings with a prey turning at its 90°/s limit, contact times
    within 3.7 ms of the exact arc's, median 0.4 ms; more ``substeps`` shrink it as 1/S²)."""

    robot_path: np.ndarray
    """(B, S+1, N, 2) m."""
    prey_path: np.ndarray
    """(B, S+1, 2) m."""
    robot_step_length: np.ndarray
    """(B, N) m moved this step."""
    prey_step_length: np.ndarray
    """(B,) m moved this step."""
    robot_touch: np.ndarray
    """(B, N, M+4) s after the step's start: when each robot first touched each obstacle and
    each wall (x_min, x_max, y_min, y_max) this step, exact (from the sweep); inf where it did
    not."""
    prey_touch: np.ndarray
    """(B, M+4) s: the same for the prey."""

    @classmethod
    def empty(cls, b: int, n: int, substeps: int, m: int = 0) -> StepPaths:
        """Uninitialised paths of B worlds with N robots, ``substeps`` sub-steps and M
        obstacles (``step_world_actions`` resizes ``prey_touch`` to the world's M)."""
        return cls(np.empty((b, substeps + 1, n, 2)), np.empty((b, substeps + 1, 2)),
                   np.empty((b, n)), np.empty(b), np.empty((b, n, m + 4)), np.empty((b, m + 4)))


def step_world_actions(state: WorldState, robot_actions: np.ndarray, prey_heading_cmd: np.ndarray,
                       prey_speed_cmd: np.ndarray, cfg: HuntingConfig,
                       paths: StepPaths | None = None) -> StepPaths:
    """Advance B worlds by one control step (in place) and return the paths it swept.

    ``robot_actions`` (B, N, 2): each robot's desired velocity in its egocentric frame as a
    fraction of robot_speed, inside the unit disc. Its direction is θ_des and its length
    v_des / vi: the speed follows eq 12 with ``speed_gain``, the heading eq 13 with
    ``heading_gain`` (inf = set directly; straight motion is then exact; a finite heading gain
    takes ``substeps`` sub-steps at the mid-step heading, the speed response stays exact).
    The prey turns toward ``prey_heading_cmd`` (B,) rad at most prey_turn_rate, spread over
    the step (an exact arc), at ``prey_speed_cmd`` (B,) m/s capped at prey_speed. Every body's
    motion is swept against the obstacles and walls: at its first contact it stops at the
    surface and slides along it (no body passes through an obstacle, however thin, or a wall;
    see ``kernels.physics.step_physics``). Then contacts are resolved: overlapping robots are pushed
    apart equally, and every body is moved to the nearest point of free space (outside every
    obstacle, inside the arena) — exactly, also where obstacles overlap or touch a wall; see
    ``kernels.contacts._resolve_world``.

    ``paths``: a ``StepPaths.empty(B, N, substeps)`` to write the paths into (every entry is
    overwritten; the simulator reuses one, it keeps no step's paths); None = new arrays.
    """
    b, n = state.robot_pos.shape[:2]
    m = state.obstacle_pos.shape[1]
    sub = cfg.substeps
    if paths is None:
        paths = StepPaths.empty(b, n, sub, m)
    elif paths.prey_touch.shape != (b, m + 4):
        paths.robot_touch, paths.prey_touch = np.empty((b, n, m + 4)), np.empty((b, m + 4))
    arena = np.zeros(4) if cfg.arena is None else np.asarray(cfg.arena, dtype=float)
    threads.run_step_physics(
        state.robot_pos, state.robot_heading, state.robot_speed, state.prey_pos,
        state.prey_heading, state.prey_speed, state.obstacle_pos, state.obstacle_radius,
        np.ascontiguousarray(robot_actions, dtype=np.float64),
        np.ascontiguousarray(prey_heading_cmd, dtype=np.float64),
        np.ascontiguousarray(prey_speed_cmd, dtype=np.float64),
        cfg.dt, cfg.robot_speed, cfg.prey_speed, cfg.speed_gain, cfg.heading_gain,
        sub, cfg.prey_turn_rate * cfg.dt, cfg.robot_radius, cfg.prey_radius,
        arena, cfg.arena is not None, paths.robot_path, paths.prey_path,
        paths.robot_step_length, paths.prey_step_length, paths.robot_touch, paths.prey_touch)
    state.time = state.time + cfg.dt
    state.steps = state.steps + 1
    return paths


def step_world(state: WorldState, robot_cmd_vel: np.ndarray, prey_heading_cmd: np.ndarray,
               prey_speed_cmd: np.ndarray, cfg: HuntingConfig) -> StepPaths:
    """``step_world_actions`` with world-frame robot velocity commands (B, N, 2) m/s (their
    length is capped at robot_speed)."""
    ego = rotate(np.asarray(robot_cmd_vel, dtype=float) / cfg.robot_speed, -state.robot_heading)
    size = norm(ego)
    ego = ego * np.minimum(1.0, 1.0 / np.maximum(size, 1e-12))[..., None]
    return step_world_actions(state, ego, prey_heading_cmd, prey_speed_cmd, cfg)
