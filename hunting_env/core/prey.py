"""Scripted prey models (spec §6), batched, deterministic given the state.

Non-accelerating ('straight'), accelerating ('sinusoid', 'turn'), smart ('apollonius',
'repulsive', 'gap') and hard ('jink', 'breakout': beyond the paper, to make an evaluation that
separates controllers). Every model returns a desired heading; the world limits the turn rate.
Models other than Apollonius (which accounts for obstacles and walls in its run lengths) are
deflected around obstacles by the same collision-cone rule the robots use. No model draws
random numbers: each is a function of the world state (positions, velocities, formation flags,
time), so a prey rebuilt from its observation (``baselines.controllers.ScriptedPrey``) follows
it too.
"""

from __future__ import annotations

import math

import numpy as np

from .config import HuntingConfig
from .geometry import TWO_PI, angle_of, angular_gaps, norm, unit, wrap_angle
from .guidance import obstacle_deflection
from .state import WorldState

PREY_MARGIN = 0.2  # m added to obstacle radius + prey radius when the prey steers around them
JINK_AMPLITUDE = math.pi / 6
"""rad: the jink prey swings its heading this far either side of the gap bisector."""
BREAKOUT_LEAD = 0.5
"""The breakout prey extrapolates each approaching robot over this fraction of its time to
arrive (|p_j − p_p| / vi): the gap as it will be when the prey slips through it. (Measured at
vp/vi = 0.9: 0.25 and 1.0 both make a weaker prey.)"""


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
    return _widest_gap_bisector(bearing, np.ones_like(bearing, dtype=bool))


def _widest_gap_bisector(bearing: np.ndarray, member: np.ndarray) -> np.ndarray:
    """(B,) rad: the bisector of the widest angular gap between consecutive ``member`` bearings
    (B, N); with one member, straight away from it (its gap is the full turn)."""
    g_plus, _ = angular_gaps(bearing, member)
    g_plus = np.where(member, g_plus, -1.0)
    i = np.argmax(g_plus, axis=1)
    rows = np.arange(bearing.shape[0])
    return bearing[rows, i] + 0.5 * g_plus[rows, i]


def jink_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """The gap prey jinking at its turn limit: θ_cmd = θ_gap + s(t)·A, where θ_gap is the gap
    prey's heading, A = JINK_AMPLITUDE and s(t) = +1 for (t mod T) < T/2, else −1, with
    T = 4A/ω_max (ω_max = prey_turn_rate). Half a period is exactly the time to swing from
    θ_gap − A to θ_gap + A at ω_max, so the heading sweeps a triangle wave about the gap
    bisector at the turn limit (T = 4/3 s at 90°/s) — inside a ring, the manoeuvre that left
    the v0 formation law a step behind. t is the end of the step (see
    ``prey_heading_command``)."""
    period = 4 * JINK_AMPLITUDE / cfg.prey_turn_rate
    t = state.time + cfg.dt
    swing = np.where(np.mod(t, period) < 0.5 * period, 1.0, -1.0)
    return gap_heading(state, cfg) + swing * JINK_AMPLITUDE


def breakout_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Break through the ring before it closes: flee the robots that are still on their way.

    Robots already in formation move with the prey whatever it does (the formation law feeds
    its velocity forward), so the prey ignores them and heads for the bisector of the widest
    angular gap between the robots not yet in formation, each seen where it will be: its
    relative position extrapolated by its relative velocity over BREAKOUT_LEAD of its time to
    arrive, w_j = (p_j − p_p) + k·(|p_j − p_p|/vi)·(v_j − v_p). With one such robot it runs
    straight away from it, so the last robot must win a tail chase through the ring at
    vi − vp. Once every robot is in formation it is the gap prey (widest gap between all).
    """
    rel = state.robot_pos - state.prey_pos[:, None, :]
    arrive = norm(rel) / cfg.robot_speed  # s, (B, N)
    ahead = rel + (BREAKOUT_LEAD * arrive)[..., None] * (state.robot_vel
                                                           - state.prey_vel[:, None, :])
    late = ~state.in_formation
    member = np.where(late.any(axis=1)[:, None], late, True)
    return _widest_gap_bisector(angle_of(ahead), member)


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
    elif model == "jink":
        heading = jink_heading(state, cfg)
    elif model == "breakout":
        heading = breakout_heading(state, cfg)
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
