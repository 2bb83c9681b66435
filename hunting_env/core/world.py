"""Kinematics of eqs (1)–(4) with the first-order responses of eqs (12)–(13), and contacts.

One control step holds the commands constant. Straight motion under a held heading and the
exponential speed response are integrated in closed form; the prey's turn-rate-limited heading
change is integrated exactly as a circular arc; only a finite heading gain needs sub-steps.
The loops themselves are compiled (``_kernels.step_physics``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._kernels import step_physics
from .config import HuntingConfig
from .geometry import norm, rotate
from .state import WorldState


@dataclass
class Contacts:
    """Distances measured after the motion and before contacts are resolved."""

    pair_distance: np.ndarray
    """(B, N, N) m: robot centre distances (inf on the diagonal)."""
    obstacle_gap: np.ndarray
    """(B, N, M) m: robot centre to obstacle surface."""
    prey_distance: np.ndarray
    """(B, N) m: robot centre to prey centre."""
    robot_step_length: np.ndarray
    """(B, N) m moved this step."""
    prey_step_length: np.ndarray
    """(B,) m moved this step."""


def step_world_actions(state: WorldState, robot_actions: np.ndarray, prey_heading_cmd: np.ndarray,
                       prey_speed_cmd: np.ndarray, cfg: HuntingConfig) -> Contacts:
    """Advance B worlds by one control step (in place) and return the contacts measured.

    ``robot_actions`` (B, N, 2): each robot's desired velocity in its egocentric frame as a
    fraction of robot_speed, inside the unit disc. Its direction is θ_des and its length
    v_des / vi: the speed follows eq 12 with ``speed_gain``, the heading eq 13 with
    ``heading_gain`` (inf = set directly; straight motion is then exact; a finite heading gain
    takes ``substeps`` sub-steps at the mid-step heading, the speed response stays exact).
    The prey turns toward ``prey_heading_cmd`` (B,) rad at most prey_turn_rate, spread over
    the step (an exact arc), at ``prey_speed_cmd`` (B,) m/s capped at prey_speed. Then
    contacts are measured and resolved: overlapping robots are pushed apart equally, robots
    and prey out of obstacles, everything into the arena.
    """
    b, n = state.robot_pos.shape[:2]
    m = state.obstacle_pos.shape[1]
    contacts = Contacts(np.empty((b, n, n)), np.empty((b, n, m)), np.empty((b, n)),
                        np.empty((b, n)), np.empty(b))
    arena = np.zeros(4) if cfg.arena is None else np.asarray(cfg.arena, dtype=float)
    step_physics(
        state.robot_pos, state.robot_heading, state.robot_speed, state.prey_pos,
        state.prey_heading, state.prey_speed, state.obstacle_pos, state.obstacle_radius,
        np.ascontiguousarray(robot_actions, dtype=np.float64),
        np.ascontiguousarray(prey_heading_cmd, dtype=np.float64),
        np.ascontiguousarray(prey_speed_cmd, dtype=np.float64),
        cfg.dt, cfg.robot_speed, cfg.prey_speed, cfg.speed_gain, cfg.heading_gain,
        cfg.substeps, cfg.prey_turn_rate * cfg.dt, cfg.robot_radius, cfg.prey_radius,
        arena, cfg.arena is not None, contacts.pair_distance, contacts.obstacle_gap,
        contacts.prey_distance, contacts.robot_step_length, contacts.prey_step_length)
    state.time = state.time + cfg.dt
    state.steps = state.steps + 1
    return contacts


def step_world(state: WorldState, robot_cmd_vel: np.ndarray, prey_heading_cmd: np.ndarray,
               prey_speed_cmd: np.ndarray, cfg: HuntingConfig) -> Contacts:
    """``step_world_actions`` with world-frame robot velocity commands (B, N, 2) m/s (their
    length is capped at robot_speed)."""
    ego = rotate(np.asarray(robot_cmd_vel, dtype=float) / cfg.robot_speed, -state.robot_heading)
    size = norm(ego)
    ego = ego * np.minimum(1.0, 1.0 / np.maximum(size, 1e-12))[..., None]
    return step_world_actions(state, ego, prey_heading_cmd, prey_speed_cmd, cfg)
