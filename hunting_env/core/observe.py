"""Each robot's local view (what the paper's controller senses), and its observation vector.

The view is egocentric: x along the robot's own heading, y to its left. The observation is the
view normalised (lengths / obs_length_scale, speeds / robot_speed) and flattened (built by the
compiled ``kernels.observe.observe``, through ``threads``); ``decode_obs`` gives the view back,
so the scripted controller and a policy over observations see exactly the same thing.

With ``observe_walls`` in an arena the robot observation ends with the walls (``walls``: each
wall's nearest point, egocentric); the layout without them is its exact prefix, so a model
trained on the open plane's layout reads the same features from the first D values
(``robot_layout``, ``observes_walls``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import threads
from .config import HuntingConfig
from .geometry import TWO_PI
from .kernels.observe import N_WALLS
from .state import WorldState

OBSTACLE_FEATURES = 4  # x, y, radius, present
OTHER_FEATURES = 6  # x, y, vx, vy, in_formation, lower_index
WALL_FEATURES = 2  # x, y: the vector to the wall's nearest point (N_WALLS walls)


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
    walls: np.ndarray
    """(..., W, 2) m: the vector to the nearest point of each arena wall (x_min, x_max, y_min,
    y_max: W = 4) with ``observe_walls`` in an arena; (..., 0, 2) otherwise (none sensed)."""


def observes_walls(cfg: HuntingConfig) -> bool:
    """Whether ``cfg``'s robot observations carry the ``walls`` field: ``observe_walls`` and an
    arena (without one there are no walls to see, and no dead inputs)."""
    return bool(cfg.observe_walls) and cfg.arena is not None


def robot_obs_layout(n_robots: int, n_obstacles: int, walls: bool = False
                     ) -> dict[str, slice]:
    """Named slices of a robot observation (no magic offsets); ``walls`` appends the ``walls``
    field (``N_WALLS`` × (x, y) / obs_length_scale) last, so the layout without it is an exact
    prefix. A configuration's own layout: ``robot_layout(cfg)``."""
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
    if walls:
        sizes.append(("walls", WALL_FEATURES * N_WALLS))
    out, start = {}, 0
    for name, size in sizes:
        out[name] = slice(start, start + size)
        start += size
    return out


def robot_layout(cfg: HuntingConfig) -> dict[str, slice]:
    """The robot observation layout of ``cfg`` (with ``walls`` when ``observes_walls(cfg)``)."""
    return robot_obs_layout(cfg.n_robots, cfg.obs_obstacles, observes_walls(cfg))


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


def local_view(state: WorldState, cfg: HuntingConfig) -> LocalView:
    """Every robot's view (B, N, ...) from the world state (float64, no rounding)."""
    return decode_obs(observe_robots(state, cfg), cfg)


def decode_obs(obs: np.ndarray, cfg: HuntingConfig) -> LocalView:
    """The view (SI units) encoded in observations ``obs`` (..., D)."""
    obs = np.asarray(obs, dtype=np.float64)
    n, k, walls = cfg.n_robots, cfg.obs_obstacles, observes_walls(cfg)
    lay = robot_obs_layout(n, k, walls)
    if obs.shape[-1] != obs_size(lay):
        raise ValueError(
            f"observation has {obs.shape[-1]} features; this configuration (n_robots={n}, "
            f"obs_obstacles={k}, walls observed: {walls}) has {obs_size(lay)}"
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
        walls=(obs[..., lay["walls"]].reshape(lead + (N_WALLS, WALL_FEATURES)) * L if walls
               else np.zeros(lead + (0, WALL_FEATURES))),
    )


@lru_cache(maxsize=256)
def _sizes(n: int, k: int, walls: bool) -> tuple[int, int]:
    """(robot, prey) observation sizes for N robots, K observed obstacles, ``walls`` observed."""
    return obs_size(robot_obs_layout(n, k, walls)), obs_size(prey_obs_layout(n, k))


def _observe(state: WorldState, cfg: HuntingConfig, dtype: type = np.float64
             ) -> tuple[np.ndarray, np.ndarray]:
    b, n, k = state.batch_size, state.n_robots, cfg.obs_obstacles
    walls = observes_walls(cfg)
    d_robot, d_prey = _sizes(n, k, walls)
    # The kernel computes in float64 and rounds once when it stores into a float32 array:
    # exactly float64 observations .astype(float32), without the float64 copies.
    robot = np.empty((b, n, d_robot), dtype)
    prey = np.empty((b, d_prey), dtype)
    arena = np.zeros(4) if cfg.arena is None else np.asarray(cfg.arena, dtype=float)
    threads.run_observe(state.robot_pos, state.robot_heading, state.robot_speed, state.prey_pos,
            state.prey_heading, state.prey_speed, state.obstacle_pos, state.obstacle_radius,
            state.in_formation, cfg.obs_length_scale, cfg.robot_speed, cfg.prey_speed, k, arena,
            cfg.arena is not None, walls, robot, prey)
    return robot, prey


def observe_all(state: WorldState, cfg: HuntingConfig, dtype: type = np.float64
                ) -> tuple[np.ndarray, np.ndarray]:
    """(robot observations (B, N, D), prey observations (B, Dp)) in one pass, float64 or
    ``dtype`` (np.float32: each value rounded once from the float64 one)."""
    return _observe(state, cfg, dtype)


def observe_robots(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Robot observations (B, N, D) float64 (layout: ``robot_layout(cfg)``)."""
    return _observe(state, cfg)[0]


def observe_prey(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Prey observations (B, Dp) float64, egocentric in the prey's frame
    (layout: ``prey_obs_layout``)."""
    return _observe(state, cfg)[1]
