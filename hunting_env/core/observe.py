"""Each robot's local view (what the paper's controller senses), and its observation vector.

The view is egocentric: x along the robot's own heading, y to its left. The observation is the
view normalised (lengths / obs_length_scale, speeds / robot_speed) and flattened; decoding an
observation gives the view back, so the scripted controller and a policy over observations see
exactly the same thing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import HuntingConfig
from .geometry import TWO_PI, angle_of, angular_gaps, norm, rotate
from .state import WorldState

OBSTACLE_FEATURES = 4  # x, y, radius, present
OTHER_FEATURES = 6  # x, y, vx, vy, in_formation, lower_index


@dataclass
class LocalView:
    """One robot's senses, egocentric, in SI units. Leading axes (...) = (B, N) or rows."""

    speed: np.ndarray
    """(...) m/s: own speed."""
    in_formation: np.ndarray
    """(...) bool: own formation mode."""
    prey_rel: np.ndarray
    """(..., 2) m: prey position relative to the robot."""
    prey_vel: np.ndarray
    """(..., 2) m/s: prey velocity (its heading and speed)."""
    obstacle_rel: np.ndarray
    """(..., K, 2) m: nearest obstacles' centres, nearest first (zeros where absent)."""
    obstacle_radius: np.ndarray
    """(..., K) m: their radii, 0 where absent."""
    other_rel: np.ndarray
    """(..., N−1, 2) m: other robots' positions, in ascending index order."""
    other_vel: np.ndarray
    """(..., N−1, 2) m/s: their velocities."""
    other_in_formation: np.ndarray
    """(..., N−1) bool."""
    other_lower: np.ndarray
    """(..., N−1) bool: the other robot has the lower index (priority tie-break)."""
    gaps: np.ndarray
    """(..., 2) rad: angular gaps (ccw, cw) around the prey from this robot to the nearest robots
    in formation; 2π where there is none."""


def robot_obs_layout(n_robots: int, n_obstacles: int) -> dict[str, slice]:
    """Named slices of a robot observation (no magic offsets)."""
    sizes = [
        ("self_speed", 1),
        ("self_in_formation", 1),
        ("prey_pos", 2),
        ("prey_range", 1),
        ("prey_vel", 2),
        ("formation_gaps", 2),
        ("obstacles", OBSTACLE_FEATURES * n_obstacles),
        ("others", OTHER_FEATURES * (n_robots - 1)),
    ]
    out, start = {}, 0
    for name, size in sizes:
        out[name] = slice(start, start + size)
        start += size
    return out


def prey_obs_layout(n_robots: int, n_obstacles: int) -> dict[str, slice]:
    """Named slices of the prey's observation."""
    sizes = [
        ("self_speed", 1),
        ("robots", 5 * n_robots),  # x, y, vx, vy, in_formation (prey-egocentric)
        ("obstacles", OBSTACLE_FEATURES * n_obstacles),
        ("walls", 4),  # distance to the x_min, x_max, y_min, y_max walls / scale (0: no arena)
    ]
    out, start = {}, 0
    for name, size in sizes:
        out[name] = slice(start, start + size)
        start += size
    return out


def obs_size(layout: dict[str, slice]) -> int:
    return max(s.stop for s in layout.values())


def _others_index(n: int) -> np.ndarray:
    """(N, N−1): for robot i, the other robots' indices in ascending order."""
    idx = np.array([[j for j in range(n) if j != i] for i in range(n)], dtype=np.intp)
    return idx.reshape(n, max(n - 1, 0))


def _nearest_obstacles(rel: np.ndarray, radius: np.ndarray, k: int
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The k obstacles with the nearest surface: rel (..., M, 2), radius (..., M) → padded."""
    m = radius.shape[-1]
    lead = rel.shape[:-2]
    out_rel = np.zeros(lead + (k, 2))
    out_r = np.zeros(lead + (k,))
    if m == 0 or k == 0:
        return out_rel, out_r
    surface = norm(rel) - radius
    take = min(k, m)
    order = np.argsort(surface, axis=-1)[..., :take] if m > 1 else np.zeros(lead + (1,), int)
    out_rel[..., :take, :] = np.take_along_axis(rel, order[..., None], axis=-2)
    out_r[..., :take] = np.take_along_axis(radius, order, axis=-1)
    return out_rel, out_r


def local_view(state: WorldState, cfg: HuntingConfig) -> LocalView:
    """Every robot's view (B, N, ...) from the world state."""
    n = state.n_robots
    heading = state.robot_heading  # (B, N)
    back = -heading
    prey_rel_w = state.prey_pos[:, None, :] - state.robot_pos  # (B, N, 2)
    prey_vel_w = np.broadcast_to(state.prey_vel[:, None, :], prey_rel_w.shape)
    vel_w = state.robot_vel
    idx = _others_index(n)
    other_rel_w = state.robot_pos[:, idx, :] - state.robot_pos[:, :, None, :]  # (B, N, N−1, 2)
    other_vel_w = vel_w[:, idx, :]
    obs_rel_w = state.obstacle_pos[:, None, :, :] - state.robot_pos[:, :, None, :]
    obs_r = np.broadcast_to(state.obstacle_radius[:, None, :], obs_rel_w.shape[:-1])
    obs_rel_w, obs_r = _nearest_obstacles(obs_rel_w, obs_r, cfg.obs_obstacles)
    bearing = angle_of(state.robot_pos - state.prey_pos[:, None, :])
    g_plus, g_minus = angular_gaps(bearing, state.in_formation)
    b1 = back[..., None]
    return LocalView(
        speed=state.robot_speed.copy(),
        in_formation=state.in_formation.copy(),
        prey_rel=rotate(prey_rel_w, back),
        prey_vel=rotate(prey_vel_w, back),
        obstacle_rel=rotate(obs_rel_w, b1),
        obstacle_radius=obs_r,
        other_rel=rotate(other_rel_w, b1),
        other_vel=rotate(other_vel_w, b1),
        other_in_formation=state.in_formation[:, idx],
        other_lower=np.broadcast_to((idx < np.arange(n)[:, None])[None],
                                    (state.batch_size,) + idx.shape),
        gaps=np.stack((g_plus, g_minus), axis=-1),
    )


def encode_view(view: LocalView, cfg: HuntingConfig) -> np.ndarray:
    """Observation vectors (..., D) float64 from views."""
    L, V = cfg.obs_length_scale, cfg.robot_speed
    lead = view.speed.shape
    k = view.obstacle_radius.shape[-1]
    present = (view.obstacle_radius > 0).astype(float)
    obstacles = np.concatenate(
        (view.obstacle_rel / L, view.obstacle_radius[..., None] / L, present[..., None]), axis=-1
    ).reshape(lead + (OBSTACLE_FEATURES * k,))
    m = view.other_rel.shape[-2]
    others = np.concatenate(
        (view.other_rel / L, view.other_vel / V, view.other_in_formation[..., None].astype(float),
         view.other_lower[..., None].astype(float)), axis=-1
    ).reshape(lead + (OTHER_FEATURES * m,))
    parts = (
        (view.speed / V)[..., None],
        view.in_formation[..., None].astype(float),
        view.prey_rel / L,
        (norm(view.prey_rel) / L)[..., None],
        view.prey_vel / V,
        view.gaps / TWO_PI,
        obstacles,
        others,
    )
    return np.concatenate(parts, axis=-1)


def decode_obs(obs: np.ndarray, cfg: HuntingConfig) -> LocalView:
    """The view (SI units) encoded in observations ``obs`` (..., D)."""
    obs = np.asarray(obs, dtype=np.float64)
    n, k = cfg.n_robots, cfg.obs_obstacles
    lay = robot_obs_layout(n, k)
    if obs.shape[-1] != obs_size(lay):
        raise ValueError(
            f"observation has {obs.shape[-1]} features; this configuration (n_robots={n}, "
            f"obs_obstacles={k}) has {obs_size(lay)}"
        )
    L, V = cfg.obs_length_scale, cfg.robot_speed
    lead = obs.shape[:-1]
    ob = obs[..., lay["obstacles"]].reshape(lead + (k, OBSTACLE_FEATURES))
    ot = obs[..., lay["others"]].reshape(lead + (n - 1, OTHER_FEATURES))
    return LocalView(
        speed=obs[..., lay["self_speed"]][..., 0] * V,
        in_formation=obs[..., lay["self_in_formation"]][..., 0] > 0.5,
        prey_rel=obs[..., lay["prey_pos"]] * L,
        prey_vel=obs[..., lay["prey_vel"]] * V,
        obstacle_rel=ob[..., 0:2] * L,
        obstacle_radius=np.where(ob[..., 3] > 0.5, ob[..., 2] * L, 0.0),
        other_rel=ot[..., 0:2] * L,
        other_vel=ot[..., 2:4] * V,
        other_in_formation=ot[..., 4] > 0.5,
        other_lower=ot[..., 5] > 0.5,
        gaps=obs[..., lay["formation_gaps"]] * TWO_PI,
    )


def observe_robots(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Robot observations (B, N, D) float64."""
    return encode_view(local_view(state, cfg), cfg)


def observe_prey(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Prey observations (B, Dp) float64, egocentric in the prey's frame."""
    L, V = cfg.obs_length_scale, cfg.robot_speed
    b = state.batch_size
    back = -state.prey_heading
    rel = rotate(state.robot_pos - state.prey_pos[:, None, :], back[:, None])
    vel = rotate(state.robot_vel, back[:, None])
    robots = np.concatenate((rel / L, vel / V, state.in_formation[..., None].astype(float)),
                            axis=-1).reshape(b, -1)
    o_rel = state.obstacle_pos - state.prey_pos[:, None, :]
    o_rel, o_r = _nearest_obstacles(o_rel, state.obstacle_radius, cfg.obs_obstacles)
    o_rel = rotate(o_rel, back[:, None])
    present = (o_r > 0).astype(float)
    obstacles = np.concatenate((o_rel / L, o_r[..., None] / L, present[..., None]),
                               axis=-1).reshape(b, -1)
    if cfg.arena is None:
        walls = np.zeros((b, 4))
    else:
        x0, y0, x1, y1 = cfg.arena
        p = state.prey_pos
        walls = np.stack((p[:, 0] - x0, x1 - p[:, 0], p[:, 1] - y0, y1 - p[:, 1]), axis=-1) / L
    speed = (state.prey_speed / cfg.prey_speed)[:, None]
    return np.concatenate((speed, robots, obstacles, walls), axis=-1)
