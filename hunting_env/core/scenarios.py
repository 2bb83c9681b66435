"""Initial states: the paper's Table 1 scenario and seeded random scenarios.

Random scenarios are drawn from each environment's own ``np.random.Generator``: a fixed number
of uniforms per reset, transformed without Python loops over environments, so a batch of B
resets equals B single resets with the same generators.
"""

from __future__ import annotations

import numpy as np

from .config import HuntingConfig
from .geometry import TWO_PI, angle_of, norm, unit
from .state import WorldState

PAPER_PREY = (12.0, 12.0)
PAPER_ROBOTS = ((0.0, 0.0), (0.0, 24.0), (12.0, 0.0), (12.0, 24.0))
"""Table 1 initial positions (m) of the prey and of R1..R4."""

RING = (10.0, 18.0)  # m: random robots start this far from the prey
OBSTACLE_RADIUS = (0.5, 1.5)  # m
OBSTACLE_TRIES = 24
_FAR = 1e6  # m: an obstacle slot no candidate fitted is parked here with radius 0 (absent)


def draws_per_reset(cfg: HuntingConfig) -> int:
    """Uniform numbers one reset consumes from an environment's generator."""
    if cfg.scenario == "paper":
        return 0
    return 1 + 2 * cfg.n_robots + 1 + cfg.n_obstacles * OBSTACLE_TRIES * 4


def _centre(cfg: HuntingConfig) -> np.ndarray:
    if cfg.arena is None:
        return np.zeros(2)
    x0, y0, x1, y1 = cfg.arena
    return np.array([(x0 + x1) / 2, (y0 + y1) / 2])


def initial_state(cfg: HuntingConfig, uniforms: np.ndarray) -> WorldState:
    """B initial worlds from ``uniforms`` (B, draws_per_reset(cfg)) in [0, 1)."""
    b, n = uniforms.shape[0], cfg.n_robots
    if cfg.scenario == "paper":
        robot_pos = np.broadcast_to(np.array(PAPER_ROBOTS), (b, n, 2)).copy()
        prey_pos = np.broadcast_to(np.array(PAPER_PREY), (b, 2)).copy()
        prey_heading = np.full(b, float(cfg.prey_heading))
        rand_obs = np.zeros((b, 0, 3))
    else:
        prey_pos, prey_heading, robot_pos, rand_obs = _random(cfg, uniforms)
    fixed = np.array(cfg.obstacles, dtype=float).reshape(-1, 3)
    obstacles = np.concatenate((rand_obs, np.broadcast_to(fixed, (b,) + fixed.shape)), axis=1)
    los = angle_of(prey_pos[:, None, :] - robot_pos)
    return WorldState(
        robot_pos=robot_pos,
        robot_heading=los,
        robot_speed=np.full((b, n), float(cfg.robot_speed)),
        prey_pos=prey_pos,
        prey_heading=prey_heading.copy(),
        prey_speed=np.full(b, float(cfg.prey_speed)),
        prey_heading0=prey_heading.copy(),
        obstacle_pos=np.ascontiguousarray(obstacles[..., :2]),
        obstacle_radius=np.ascontiguousarray(obstacles[..., 2]),
        in_formation=np.zeros((b, n), dtype=bool),
        time=np.zeros(b),
        steps=np.zeros(b, dtype=np.int64),
    )


def _random(cfg: HuntingConfig, u: np.ndarray) -> tuple[np.ndarray, ...]:
    b, n = u.shape[0], cfg.n_robots
    centre = _centre(cfg)
    prey_pos = np.broadcast_to(centre, (b, 2)).copy()
    k = 0
    prey_heading = TWO_PI * u[:, k] - np.pi
    k += 1
    ring_hi = RING[1]
    if cfg.arena is not None:
        x0, y0, x1, y1 = cfg.arena
        ring_hi = min(RING[1], 0.45 * min(x1 - x0, y1 - y0))
    ring_lo = min(RING[0], 0.6 * ring_hi)
    rad = ring_lo + (ring_hi - ring_lo) * u[:, k:k + n]
    k += n
    # Evenly spread bearings with jitter: robots never overlap and come from all sides.
    base = TWO_PI * u[:, k]
    k += 1
    slots = (np.arange(n)[None, :] + 0.7 * (u[:, k:k + n] - 0.5)) * (TWO_PI / n)
    k += n
    bearing = base[:, None] + slots
    robot_pos = prey_pos[:, None, :] + rad[..., None] * unit(bearing)
    m = cfg.n_obstacles
    obstacles = np.zeros((b, m, 3))
    d = cfg.robot_radius
    rows = np.arange(b)
    for slot in range(m):  # a loop over obstacle slots (few), vectorized over environments
        cu = u[:, k:k + OBSTACLE_TRIES * 4].reshape(b, OBSTACLE_TRIES, 4)
        k += OBSTACLE_TRIES * 4
        radius = OBSTACLE_RADIUS[0] + (OBSTACLE_RADIUS[1] - OBSTACLE_RADIUS[0]) * cu[..., 0]
        # Between the prey and one of the robots, where the robots will have to avoid it.
        who = np.minimum((cu[..., 1] * n).astype(int), n - 1)
        start = robot_pos[rows[:, None], who]  # (B, T, 2)
        frac = 0.3 + 0.5 * cu[..., 2]
        along = prey_pos[:, None, :] + frac[..., None] * (start - prey_pos[:, None, :])
        side = unit(angle_of(start - prey_pos[:, None, :]) + np.pi / 2)
        centre_c = along + (3.0 * (cu[..., 3] - 0.5))[..., None] * side
        ok = norm(centre_c - prey_pos[:, None, :]) > radius + 3.0
        gap_r = norm(centre_c[:, :, None, :] - robot_pos[:, None, :, :])
        ok &= (gap_r > (radius + d + 1.0)[..., None]).all(axis=-1)
        if slot:
            prev = obstacles[:, :slot]
            gap_o = norm(centre_c[:, :, None, :] - prev[:, None, :, :2])
            ok &= (gap_o > radius[..., None] + prev[:, None, :, 2] + 2 * d + 1.0).all(axis=-1)
        if cfg.arena is not None:
            x0, y0, x1, y1 = cfg.arena
            ok &= ((centre_c[..., 0] - radius > x0) & (centre_c[..., 0] + radius < x1)
                   & (centre_c[..., 1] - radius > y0) & (centre_c[..., 1] + radius < y1))
        first = np.argmax(ok, axis=1)
        found = ok[rows, first]
        obstacles[:, slot, :2] = np.where(found[:, None], centre_c[rows, first], _FAR)
        obstacles[:, slot, 2] = np.where(found, radius[rows, first], 0.0)  # 0 = absent
    return prey_pos, prey_heading, robot_pos, obstacles
