"""Scripted prey models (spec §6), batched, deterministic given the state.

Non-accelerating ('straight'), accelerating ('sinusoid', 'turn') and smart ('apollonius',
'repulsive', 'gap'). Every model returns a desired heading; the world limits the turn rate.
Models other than Apollonius (which accounts for obstacles and walls in its run lengths) are
deflected around obstacles by the same collision-cone rule the robots use.
"""

from __future__ import annotations

import numpy as np

from .config import HuntingConfig
from .geometry import TWO_PI, angle_of, angular_gaps, norm, unit, wrap_angle
from .guidance import obstacle_deflection
from .state import WorldState

PREY_MARGIN = 0.2  # m added to obstacle radius + prey radius when the prey steers around them


def _ray_exit(pos: np.ndarray, u: np.ndarray, cfg: HuntingConfig) -> np.ndarray:
    """Distance (B, C) from ``pos`` (B, 2) along headings ``u`` (B, C, 2) to the arena wall."""
    if cfg.arena is None:
        return np.full(u.shape[:2], np.inf)
    x0, y0, x1, y1 = cfg.arena
    r = cfg.prey_radius
    px, py = pos[:, 0:1], pos[:, 1:2]
    ux, uy = u[..., 0], u[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(ux > 0, (x1 - r - px) / ux, np.where(ux < 0, (x0 + r - px) / ux, np.inf))
        ty = np.where(uy > 0, (y1 - r - py) / uy, np.where(uy < 0, (y0 + r - py) / uy, np.inf))
    return np.maximum(np.minimum(tx, ty), 0.0)


def _ray_obstacles(pos: np.ndarray, u: np.ndarray, state: WorldState,
                   cfg: HuntingConfig) -> np.ndarray:
    """Distance (B, C) along ``u`` (B, C, 2) before the prey's disc meets an obstacle."""
    if state.obstacle_pos.shape[1] == 0:
        return np.full(u.shape[:2], np.inf)
    w = state.obstacle_pos - pos[:, None, :]  # (B, M, 2)
    big_r = state.obstacle_radius + cfg.prey_radius + PREY_MARGIN
    proj = np.einsum("bcx,bmx->bcm", u, w)
    disc = proj**2 - np.sum(w * w, axis=-1)[:, None, :] + big_r[:, None, :] ** 2
    hit = (disc > 0) & (proj > 0)
    t = np.where(hit, np.maximum(proj - np.sqrt(np.maximum(disc, 0.0)), 0.0), np.inf)
    return t.min(axis=-1)


def apollonius_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Head where the prey gets farthest before any robot can reach it (spec §6).

    With γ = vp/vi, robot j's Apollonius disc has centre c_j = (p_p − γ² p_j)/(1 − γ²) and
    radius ρ_j = γ|p_p − p_j|/(1 − γ²); along heading u the prey leaves it after
    s_j = −w·u + sqrt((w·u)² − |w|² + ρ_j²), w = p_p − c_j. The prey takes the candidate
    heading maximising min_j s_j (also capped by walls and obstacles).
    """
    gamma = cfg.prey_speed / cfg.robot_speed
    if gamma >= 1.0:  # no Apollonius discs for a prey at least as fast: run from them instead
        return repulsive_heading(state, cfg)
    pp, pr = state.prey_pos, state.robot_pos
    g2 = gamma * gamma
    centre = (pp[:, None, :] - g2 * pr) / (1 - g2)  # (B, N, 2)
    rho = gamma * norm(pp[:, None, :] - pr) / (1 - g2)
    w = pp[:, None, :] - centre
    c = cfg.apollonius_headings
    cand = state.prey_heading[:, None] + TWO_PI * np.arange(c) / c  # includes "keep going"
    u = unit(cand)  # (B, C, 2)
    wu = np.einsum("bcx,bnx->bcn", u, w)
    s = -wu + np.sqrt(np.maximum(wu**2 - np.sum(w * w, -1)[:, None, :] + rho[:, None, :] ** 2,
                                 0.0))
    run = s.min(axis=-1)
    run = np.minimum(run, _ray_exit(pp, u, cfg))
    run = np.minimum(run, _ray_obstacles(pp, u, state, cfg))
    best = np.argmax(run, axis=1)
    return cand[np.arange(cand.shape[0]), best]


def repulsive_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """θp = direction of Σ_j (p_p − p_j)/|p_p − p_j|³."""
    rel = state.prey_pos[:, None, :] - state.robot_pos
    r = np.maximum(norm(rel), 1e-6)
    force = (rel / (r**3)[..., None]).sum(axis=1)
    return angle_of(force)


def gap_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """The bisector of the largest angular gap between the robots' bearings from the prey."""
    bearing = angle_of(state.robot_pos - state.prey_pos[:, None, :])
    g_plus, _ = angular_gaps(bearing, np.ones_like(bearing, dtype=bool))
    i = np.argmax(g_plus, axis=1)
    rows = np.arange(bearing.shape[0])
    return bearing[rows, i] + 0.5 * g_plus[rows, i]


def prey_heading_command(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Desired prey heading (B,) rad for the configured scripted model.

    The world turns the prey to this heading by the end of the step (within the turn-rate
    limit), so the time-varying laws are evaluated at the step's end, t + dt: then θp(t) follows
    θ0 + A sin(Ωt) or θ0 + ωt at every step instead of lagging one step behind.
    """
    model = cfg.prey
    t, th0 = state.time + cfg.dt, state.prey_heading0
    if model == "straight":
        heading = th0.copy()
    elif model == "sinusoid":
        heading = th0 + cfg.sinusoid_amplitude * np.sin(cfg.sinusoid_frequency * t)
    elif model == "turn":
        heading = th0 + cfg.turn_rate * t
    elif model == "apollonius":
        return wrap_angle(apollonius_heading(state, cfg))
    elif model == "repulsive":
        heading = repulsive_heading(state, cfg)
    elif model == "gap":
        heading = gap_heading(state, cfg)
    else:  # pragma: no cover - HuntingConfig validates the name
        raise ValueError(f"unknown prey model {model!r}")
    return wrap_angle(avoid_obstacles(state, heading, cfg))


def avoid_obstacles(state: WorldState, heading: np.ndarray, cfg: HuntingConfig) -> np.ndarray:
    """Deflect the prey's desired ``heading`` around obstacles (the robots' cone rule)."""
    if state.obstacle_pos.shape[1] == 0:
        return heading
    rel = state.obstacle_pos - state.prey_pos[:, None, :]
    infl = state.obstacle_radius + cfg.prey_radius + PREY_MARGIN
    b = heading.shape[0]
    new, _, _, _ = obstacle_deflection(
        heading, rel, infl, np.ones(rel.shape[:2], dtype=bool), cfg.controller.obstacle_range,
        np.zeros(b, np.int8))
    return new
