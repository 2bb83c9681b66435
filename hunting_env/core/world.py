"""Kinematics of eqs (1)–(4) with the first-order responses of eqs (12)–(13), and contacts.

One control step holds the commands constant. Straight motion under a held heading and the
exponential speed response are integrated in closed form; the prey's turn-rate-limited heading
change is integrated exactly as a circular arc; only a finite heading gain needs sub-steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import HuntingConfig
from .geometry import angle_of, norm, unit, wrap_angle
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


def _travel(v0: np.ndarray, v_des: np.ndarray, gain: float, h: float) -> tuple[np.ndarray, ...]:
    """Speed after ``h`` s and distance covered under v̇ = −k(v − v_des) (exact)."""
    if math.isinf(gain):
        return v_des, v_des * h
    decay = math.exp(-gain * h)
    v1 = v_des + (v0 - v_des) * decay
    dist = v_des * h + (v0 - v_des) * (1.0 - decay) / gain
    return v1, dist


def move_robots(state: WorldState, cmd_vel: np.ndarray, cfg: HuntingConfig) -> np.ndarray:
    """Move robots one control step toward the commanded velocity ``cmd_vel`` (B, N, 2) m/s.

    The command's direction is θ_des, its length (capped at robot_speed) v_des. Returns the
    distance each robot moved (B, N) m.
    """
    speed_cmd = np.minimum(norm(cmd_vel), cfg.robot_speed)
    moving = speed_cmd > 1e-9
    heading_cmd = np.where(moving, angle_of(cmd_vel), state.robot_heading)
    if math.isinf(cfg.heading_gain):
        state.robot_heading = wrap_angle(heading_cmd)
        v1, dist = _travel(state.robot_speed, speed_cmd, cfg.speed_gain, cfg.dt)
        state.robot_pos += dist[..., None] * unit(state.robot_heading)
        state.robot_speed = v1
        return dist
    h = cfg.dt / cfg.substeps
    decay, half = math.exp(-cfg.heading_gain * h), math.exp(-cfg.heading_gain * h / 2)
    total = np.zeros_like(speed_cmd)
    for _ in range(cfg.substeps):
        err = wrap_angle(state.robot_heading - heading_cmd)
        mid = heading_cmd + err * half  # the heading at mid-sub-step, for the position update
        v1, dist = _travel(state.robot_speed, speed_cmd, cfg.speed_gain, h)
        state.robot_pos += dist[..., None] * unit(mid)
        state.robot_heading = wrap_angle(heading_cmd + err * decay)
        state.robot_speed = v1
        total += dist
    return total


def move_prey(state: WorldState, heading_cmd: np.ndarray, speed_cmd: np.ndarray,
              cfg: HuntingConfig) -> np.ndarray:
    """Turn the prey toward ``heading_cmd`` (B,) rad at most prey_turn_rate, at ``speed_cmd``.

    The turn is spread uniformly over the step, so the path is a circular arc (exact).
    Returns the distance moved (B,) m.
    """
    speed = np.clip(speed_cmd, 0.0, cfg.prey_speed)
    max_turn = cfg.prey_turn_rate * cfg.dt
    turn = np.clip(wrap_angle(heading_cmd - state.prey_heading), -max_turn, max_turn)
    chord = speed * cfg.dt * np.sinc(turn / (2 * np.pi))  # sin(Δ/2)/(Δ/2) of the arc
    state.prey_pos += chord[..., None] * unit(state.prey_heading + turn / 2)
    state.prey_heading = wrap_angle(state.prey_heading + turn)
    state.prey_speed = speed
    return speed * cfg.dt


def _push_out_of_obstacles(pos: np.ndarray, obs_pos: np.ndarray, obs_r: np.ndarray,
                           radius: float) -> None:
    """Project discs of ``radius`` at ``pos`` (B, K, 2) out of obstacles (B, M) in place."""
    if obs_pos.shape[1] == 0:
        return
    rel = pos[:, :, None, :] - obs_pos[:, None, :, :]  # (B, K, M, 2)
    dist = norm(rel)
    limit = obs_r[:, None, :] + radius
    inside = dist < limit
    if not inside.any():
        return
    safe = np.where(dist > 1e-12, dist, 1.0)
    direction = np.where((dist > 1e-12)[..., None], rel / safe[..., None], np.array([1.0, 0.0]))
    push = np.where(inside, limit - dist, 0.0)[..., None] * direction
    pos += push.sum(axis=2)


def _clamp_to_arena(pos: np.ndarray, cfg: HuntingConfig, radius: float) -> None:
    if cfg.arena is None:
        return
    x0, y0, x1, y1 = cfg.arena
    np.clip(pos[..., 0], x0 + radius, x1 - radius, out=pos[..., 0])
    np.clip(pos[..., 1], y0 + radius, y1 - radius, out=pos[..., 1])


def pair_distances(robot_pos: np.ndarray) -> np.ndarray:
    """(B, N, N) centre distances between robots, inf on the diagonal (m)."""
    delta = robot_pos[:, None, :, :] - robot_pos[:, :, None, :]
    dist = norm(delta)
    n = robot_pos.shape[1]
    dist[:, np.arange(n), np.arange(n)] = np.inf
    return dist


def resolve_contacts(state: WorldState, cfg: HuntingConfig) -> tuple[np.ndarray, np.ndarray]:
    """Measure, then resolve, overlaps: robots and prey are pushed out of obstacles and walls,
    overlapping robots are pushed apart equally. Returns the pre-resolution (pair distances
    (B, N, N), obstacle gaps (B, N, M))."""
    d = cfg.robot_radius
    dist = pair_distances(state.robot_pos)
    if state.obstacle_pos.shape[1]:
        rel = state.robot_pos[:, :, None, :] - state.obstacle_pos[:, None, :, :]
        gap = norm(rel) - state.obstacle_radius[:, None, :]
    else:
        gap = np.zeros(state.robot_pos.shape[:2] + (0,))
    overlap = np.where(dist < 2 * d, 2 * d - dist, 0.0)
    if overlap.any():
        delta = state.robot_pos[:, :, None, :] - state.robot_pos[:, None, :, :]  # i − j
        safe = np.where(np.isfinite(dist) & (dist > 1e-12), dist, 1.0)
        state.robot_pos += ((0.5 * overlap / safe)[..., None] * delta).sum(axis=2)
    if gap.size and (gap < d).any():
        _push_out_of_obstacles(state.robot_pos, state.obstacle_pos, state.obstacle_radius, d)
    _push_out_of_obstacles(state.prey_pos[:, None, :], state.obstacle_pos,
                           state.obstacle_radius, cfg.prey_radius)
    _clamp_to_arena(state.robot_pos, cfg, d)
    _clamp_to_arena(state.prey_pos, cfg, cfg.prey_radius)
    return dist, gap


def step_world(state: WorldState, robot_cmd_vel: np.ndarray, prey_heading_cmd: np.ndarray,
               prey_speed_cmd: np.ndarray, cfg: HuntingConfig) -> Contacts:
    """Advance B worlds by one control step (in place) and return the contacts measured."""
    robot_len = move_robots(state, robot_cmd_vel, cfg)
    prey_len = move_prey(state, prey_heading_cmd, prey_speed_cmd, cfg)
    pair, gap = resolve_contacts(state, cfg)
    prey_dist = norm(state.prey_pos[:, None, :] - state.robot_pos)
    state.time = state.time + cfg.dt
    state.steps = state.steps + 1
    return Contacts(pair, gap, prey_dist, robot_len, prey_len)
