"""The paper's controller, batched and decentralized: a function of each robot's local view.

``guidance_step(view, memory, alpha, cfg)`` returns every robot's commanded velocity in its own
egocentric frame and the updated controller memory. The four navigation modes (sec 4):

- tracking: deviated pursuit θ = β + α (eq 5), pure pursuit (α = 0) or the collision-course
  deviation α_cc = asin(vp sin ψ / vi) (spec §2);
- obstacle avoidance by collision cone (spec §3);
- cooperative robot–robot avoidance with the priority rule (spec §4): the paper's rule as written
  (orientation command toward the tangent point A, velocity command of eq 12) or the robust
  variant (smallest rotation clearing every robot's and obstacle's cone);
- circle formation at l0 with uniform spacing (spec §5).

Nothing here reads global state: the same function drives the built-in scripted robots and the
``baselines`` policies over observations.
"""

from __future__ import annotations

import math
import numpy as np

from .config import HuntingConfig
from .geometry import angle_of, closest_approach, norm, on_collision_course, unit, wrap_angle
from .observe import LocalView
from .state import (
    MODE_AVOIDANCE,
    MODE_FORMATION,
    MODE_OBSTACLE,
    MODE_TRACKING,
    GuidanceMemory,
)

_EPS_ANGLE = 1e-3  # rad kept inside ±π/2 when an obstacle leaves no admissible tangent


def _take(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """a[r, idx[r]] for rows r: a (R, M, ...) , idx (R,)."""
    return a[np.arange(a.shape[0]), idx]


def tracking_heading(view: LocalView, alpha: np.ndarray, law: str, robot_speed: float
                     ) -> np.ndarray:
    """Nominal heading θ = β + α of the tracking law (egocentric rad)."""
    beta = angle_of(view.prey_rel)
    if law == "pure":
        return beta
    if law == "collision_course":
        vp = norm(view.prey_vel)
        psi = angle_of(view.prey_vel) - beta
        a = np.arcsin(np.clip(vp * np.sin(psi) / robot_speed, -1.0, 1.0))
        return beta + np.where(vp > 1e-9, a, 0.0)
    return beta + alpha


def obstacle_deflection(heading: np.ndarray, rel: np.ndarray, inflated: np.ndarray,
                        considered: np.ndarray, detect_range: float, side: np.ndarray,
                        center: np.ndarray | None = None,
                        halfwidth: float = math.pi / 2) -> tuple[np.ndarray, ...]:
    """Collision-cone obstacle avoidance for rows (R,): the paper's change of α (spec §3).

    ``heading`` (R,) desired rad; ``rel`` (R, M, 2) obstacle centres relative to the mover;
    ``inflated`` (R, M) radii R' = R_o + own radius + δ (0 = absent); ``considered`` (R, M) bool;
    ``side`` (R,) int8 remembered side. With ``center`` the new heading must stay within
    ``halfwidth`` of it (|α| < π/2 about the LOS). Returns (heading, active, side, clipped).
    """
    rows = heading.shape[0]
    if rel.shape[1] == 0:
        z = np.zeros(rows, dtype=bool)
        return heading, z, np.zeros(rows, np.int8), z
    dist = norm(rel)
    surface = dist - inflated
    course = on_collision_course(rel, unit(heading)[:, None, :], inflated)
    cand = (inflated > 0) & considered & (surface < detect_range) & course
    active = cand.any(axis=1)
    if not active.any():
        return heading, active, np.zeros(rows, np.int8), np.zeros(rows, dtype=bool)
    idx = np.argmin(np.where(cand, surface, np.inf), axis=1)
    r_inf, rho = _take(inflated, idx), _take(dist, idx)
    phi = angle_of(_take(rel, idx))
    ratio = np.clip(r_inf / np.maximum(rho, 1e-9), 0.0, 1.0)
    # Inside the inflated disc the tangent is not enough: lean outward, up to 45° more.
    lean = np.where(rho < r_inf, (math.pi / 4) * np.clip(4 * (r_inf - rho) / r_inf, 0, 1), 0.0)
    gamma = np.arcsin(ratio) + lean
    cands = np.stack((phi + gamma, phi - gamma), axis=1)  # (R, 2): +1 side, −1 side
    if center is None:
        adm = np.ones((rows, 2), dtype=bool)
    else:
        adm = np.abs(wrap_angle(cands - center[:, None])) < halfwidth
    err = np.abs(wrap_angle(cands - heading[:, None]))
    err = np.where(adm, err, np.inf)
    pick = np.argmin(err, axis=1)
    keep_plus = (side == 1) & adm[:, 0]
    keep_minus = (side == -1) & adm[:, 1]
    pick = np.where(keep_plus, 0, np.where(keep_minus, 1, pick))
    new = _take(cands, pick)
    clipped = ~adm.any(axis=1)
    if center is not None and clipped.any():
        sgn = np.sign(wrap_angle(new - center))
        new = np.where(clipped, center + sgn * (halfwidth - _EPS_ANGLE), new)
    new_side = np.where(pick == 0, 1, -1).astype(np.int8)
    return (np.where(active, wrap_angle(new), heading), active,
            np.where(active, new_side, 0).astype(np.int8), clipped & active)


def _yields_to(view: LocalView) -> np.ndarray:
    """(R, N−1) bool: this robot must act for that pair (spec §4 priority rule).

    A robot in formation never yields; otherwise the one farther from the prey acts, ties to
    the lower index.
    """
    r_self = norm(view.prey_rel)[:, None]
    r_other = norm(view.prey_rel[:, None, :] - view.other_rel)
    tie = np.abs(r_self - r_other) <= 1e-9 * np.maximum(r_self, 1.0)
    farther = (r_self > r_other) & ~tie
    acts = view.other_in_formation | farther | (tie & ~view.other_lower)
    return acts & ~view.in_formation[:, None]


def _robust_avoidance(view: LocalView, heading: np.ndarray, relevant: np.ndarray,
                      side: np.ndarray, cfg: HuntingConfig) -> tuple[np.ndarray, ...]:
    """Smallest rotation of ``heading`` whose velocity is outside every relevant robot's cone
    (radius 2d + δ) and every nearby obstacle's cone, preferring the remembered or the paper's
    side. Rows (R,); returns (heading, active, side, speed_scale)."""
    p = cfg.controller
    vi, d = cfg.robot_speed, cfg.robot_radius
    radius = 2 * d + p.margin
    own = vi * unit(heading)
    rel_vel = own[:, None, :] - view.other_vel
    threat = relevant & on_collision_course(view.other_rel, rel_vel, radius, inside_counts=False)
    active = threat.any(axis=1)
    rows = heading.shape[0]
    out_h, out_side = heading.copy(), np.zeros(rows, np.int8)
    out_speed = np.ones(rows)
    if not active.any():
        return out_h, active, out_side, out_speed
    a = np.flatnonzero(active)
    h0, rel, ovel, rlv = heading[a], view.other_rel[a], view.other_vel[a], relevant[a]
    # The paper's side: turn toward the most imminent threat (pass behind it).
    t_cpa, _ = closest_approach(rel, ovel - own[a][:, None, :])
    t_cpa = np.where(threat[a], t_cpa, np.inf)
    j = np.argmin(t_cpa, axis=1)
    toward = _take(rel, j)
    cross = np.cos(h0) * toward[:, 1] - np.sin(h0) * toward[:, 0]
    pref = np.where(side[a] != 0, side[a], np.where(cross >= 0, 1, -1)).astype(float)
    k = int(math.ceil(math.pi / p.robust_step))
    steps = np.arange(1, k + 1, dtype=float) * p.robust_step
    offsets = np.concatenate(([0.0], np.stack((steps, -steps), axis=1).ravel()))  # (C,)
    cand = h0[:, None] + pref[:, None] * offsets[None, :]  # (A, C)
    vel = vi * unit(cand)  # (A, C, 2)
    rv = vel[:, :, None, :] - ovel[:, None, :, :]
    blocked = (rlv[:, None, :] & on_collision_course(rel[:, None, :, :], rv, radius,
                                                     inside_counts=False)).any(axis=2)
    k_obs = view.obstacle_radius.shape[1]
    if k_obs:
        orel, orad = view.obstacle_rel[a], view.obstacle_radius[a]
        infl = np.where(orad > 0, orad + d + p.margin, 0.0)
        near = (orad > 0) & (norm(orel) - infl < p.obstacle_range)
        hit = on_collision_course(orel[:, None, :, :], unit(cand)[:, :, None, :],
                                  infl[:, None, :], inside_counts=False)
        blocked |= (near[:, None, :] & hit).any(axis=2)
    free = ~blocked
    first = np.argmax(free, axis=1)
    none = ~free.any(axis=1)
    chosen = _take(cand, first)
    out_h[a] = wrap_angle(chosen)
    chosen_off = offsets[first] * pref
    out_side[a] = np.where(chosen_off > 0, 1, np.where(chosen_off < 0, -1, 0)).astype(np.int8)
    out_speed[a] = np.where(none, 0.0, 1.0)  # boxed in on every side: stop
    return out_h, active, out_side, out_speed


def _paper_avoidance(view: LocalView, heading: np.ndarray, relevant: np.ndarray,
                     side: np.ndarray, partner: np.ndarray, cfg: HuntingConfig
                     ) -> tuple[np.ndarray, ...]:
    """The paper's rule as written: one partner, collision circle (C, 2d), tangent toward the
    point A nearer the other robot, velocity command (eq 12) within D_v. Rows (R,); returns
    (heading, active, side, partner, speed)."""
    p = cfg.controller
    vi, d, vp = cfg.robot_speed, cfg.robot_radius, norm(view.prey_vel)
    rows = heading.shape[0]
    own = vi * unit(heading)
    rel, ovel = view.other_rel, view.other_vel
    t, dcpa = closest_approach(rel, ovel - own[:, None, :])
    dist = norm(rel)
    near = relevant & (dist < p.avoid_range) & (t > 0)
    threat = near & (dcpa < 2 * d + p.margin)
    hold = near & (dcpa < 2 * d + 2 * p.margin)
    has_mem = partner >= 0
    mem_idx = np.where(has_mem, partner, 0).astype(np.intp)
    keep = has_mem & _take(hold, mem_idx)
    best = np.argmin(np.where(threat, t, np.inf), axis=1)
    active = keep | threat.any(axis=1)
    j = np.where(keep, mem_idx, best)
    out_h, out_speed = heading.copy(), np.full(rows, vi)
    out_side = np.zeros(rows, np.int8)
    out_partner = np.full(rows, -1, np.int8)
    if not active.any():
        return out_h, active, out_side, out_partner, out_speed
    a = np.flatnonzero(active)
    ja = j[a]
    tj = _take(t[a], ja)
    pj, vj = _take(rel[a], ja), _take(ovel[a], ja)
    c = 0.5 * (own[a] * tj[:, None] + pj + vj * tj[:, None])  # estimated collision point C
    radius = 2 * d
    rho = norm(c)
    gamma = np.where(rho > radius, np.arcsin(np.clip(radius / np.maximum(rho, 1e-9), 0, 1)),
                     math.pi / 2)
    phi = angle_of(c)
    hs = np.stack((phi + gamma, phi - gamma), axis=1)  # (A, 2)
    reach = np.sqrt(np.maximum(rho**2 - radius**2, 0.0))
    tangent_pts = reach[:, None, None] * unit(hs)
    to_other = norm(tangent_pts - pj[:, None, :])
    pick = np.argmin(to_other, axis=1)  # point A: the tangent point nearer the other robot
    mem_side = side[a]
    pick = np.where(mem_side == 1, 0, np.where(mem_side == -1, 1, pick))
    out_h[a] = wrap_angle(_take(hs, pick))
    out_side[a] = np.where(pick == 0, 1, -1).astype(np.int8)
    out_partner[a] = ja.astype(np.int8)
    # Velocity command (eq 12's target) when the pair is within D_v.
    speed = np.full(a.size, vi)
    close = _take(dist[a], ja) < p.velocity_range
    vj_n = norm(vj)
    dj = norm(c - pj)
    moving = vj_n > 1e-6
    t_in = np.where(moving, (dj - radius) / np.maximum(vj_n, 1e-6), np.inf)
    t_out = np.where(moving, (dj + radius) / np.maximum(vj_n, 1e-6), np.inf)
    v_lo = np.minimum(vp[a] + 0.1 * (vi - vp[a]), vi)
    slow_max = np.where(t_out > 0, (rho - radius) / np.maximum(t_out, 1e-6), -np.inf)
    slow_ok = (slow_max >= v_lo) & ~_take(view.other_in_formation[a], ja)
    fast_min = np.where(t_in > 0, (rho + radius) / np.maximum(t_in, 1e-6), np.inf)
    fast_ok = fast_min <= vi
    cur = view.speed[a]
    slow_v = np.clip(cur, v_lo, np.minimum(slow_max, vi))
    fast_v = np.clip(cur, np.maximum(fast_min, v_lo), vi)
    choose = np.where(slow_ok & fast_ok,
                      np.where(np.abs(slow_v - cur) <= np.abs(fast_v - cur), slow_v, fast_v),
                      np.where(slow_ok, slow_v, np.where(fast_ok, fast_v, vi)))
    speed = np.where(close, choose, speed)
    out_speed[a] = speed
    return out_h, active, out_side, out_partner, out_speed


def formation_velocity(view: LocalView, cfg: HuntingConfig) -> np.ndarray:
    """Circle-formation law (spec §5): u = vp ê(θp) + sat_{vi−vp}[k_r(l0−ρ)ê_r + ρ ω ê_φ],
    ω = (k_φ/2)(g⁺ − g⁻). Egocentric (R, 2) m/s."""
    p = cfg.controller
    offset = -view.prey_rel  # robot relative to prey
    rho = norm(offset)
    e_r = offset / np.maximum(rho, 1e-9)[:, None]
    e_phi = np.stack((-e_r[:, 1], e_r[:, 0]), axis=1)
    omega = 0.5 * p.formation_gain_angular * (view.gaps[:, 0] - view.gaps[:, 1])
    corr = (p.formation_gain_radial * (cfg.formation_radius - rho))[:, None] * e_r
    corr += (rho * omega)[:, None] * e_phi
    limit = np.maximum(cfg.robot_speed - norm(view.prey_vel), 0.0)
    size = norm(corr)
    corr *= np.minimum(1.0, limit / np.maximum(size, 1e-12))[:, None]
    return view.prey_vel + corr


def guidance_step(view: LocalView, memory: GuidanceMemory, alpha: np.ndarray,
                  cfg: HuntingConfig) -> tuple[np.ndarray, GuidanceMemory]:
    """One control step of the paper's controller for every robot in ``view``.

    ``alpha`` has the view's leading shape (deviation angle per robot, rad). Returns the
    commanded velocity (..., 2) m/s in each robot's egocentric frame and the new memory.
    """
    lead = view.speed.shape
    rows = int(np.prod(lead)) if lead else 1
    v = _flatten(view, rows)
    mem = GuidanceMemory(*(np.asarray(x).reshape(rows) for x in
                           (memory.mode, memory.obstacle_side, memory.avoid_side,
                            memory.avoid_partner)))
    alpha = np.broadcast_to(np.asarray(alpha, dtype=float), lead).reshape(rows)
    p = cfg.controller
    vi, d = cfg.robot_speed, cfg.robot_radius
    beta = angle_of(v.prey_rel)
    heading = tracking_heading(v, alpha, p.tracking, vi)

    # Obstacles nearer than the prey, inflated by d + δ; |α| kept below π/2 about the LOS.
    infl = np.where(v.obstacle_radius > 0, v.obstacle_radius + d + p.margin, 0.0)
    nearer = norm(v.obstacle_rel) - v.obstacle_radius < norm(v.prey_rel)[:, None]
    heading, obs_active, obs_side, _ = obstacle_deflection(
        heading, v.obstacle_rel, infl, nearer, p.obstacle_range, mem.obstacle_side, center=beta)

    speed = np.full(rows, vi)
    relevant = _yields_to(v) & (norm(v.other_rel) < p.avoid_range)
    avoid_side = np.zeros(rows, np.int8)
    partner = np.full(rows, -1, np.int8)
    if p.avoidance == "robust":
        heading, avoid_active, avoid_side, scale = _robust_avoidance(
            v, heading, relevant, mem.avoid_side, cfg)
        speed = speed * scale
    elif p.avoidance == "paper":
        heading, avoid_active, avoid_side, partner, speed = _paper_avoidance(
            v, heading, relevant, mem.avoid_side, mem.avoid_partner, cfg)
    else:
        avoid_active = np.zeros(rows, dtype=bool)

    cmd = speed[:, None] * unit(heading)
    form = v.in_formation
    if form.any():
        cmd[form] = formation_velocity(_subset(v, form), cfg)
    mode = np.where(form, MODE_FORMATION,
                    np.where(avoid_active, MODE_AVOIDANCE,
                             np.where(obs_active, MODE_OBSTACLE, MODE_TRACKING))).astype(np.int8)
    tracking_like = ~form
    new = GuidanceMemory(
        mode=mode.reshape(lead),
        obstacle_side=np.where(tracking_like, obs_side, 0).astype(np.int8).reshape(lead),
        avoid_side=np.where(tracking_like & avoid_active, avoid_side, 0).astype(np.int8)
        .reshape(lead),
        avoid_partner=np.where(tracking_like, partner, -1).astype(np.int8).reshape(lead),
    )
    return cmd.reshape(lead + (2,)), new


def _flatten(view: LocalView, rows: int) -> LocalView:
    def f(x: np.ndarray, tail: int) -> np.ndarray:
        x = np.asarray(x)
        return x.reshape((rows,) + x.shape[x.ndim - tail:]) if tail else x.reshape(rows)

    return LocalView(
        speed=f(view.speed, 0), in_formation=f(view.in_formation, 0),
        prey_rel=f(view.prey_rel, 1), prey_vel=f(view.prey_vel, 1),
        obstacle_rel=f(view.obstacle_rel, 2), obstacle_radius=f(view.obstacle_radius, 1),
        other_rel=f(view.other_rel, 2), other_vel=f(view.other_vel, 2),
        other_in_formation=f(view.other_in_formation, 1), other_lower=f(view.other_lower, 1),
        gaps=f(view.gaps, 1),
    )


def _subset(view: LocalView, mask: np.ndarray) -> LocalView:
    return LocalView(**{k: getattr(view, k)[mask] for k in view.__dataclass_fields__})
