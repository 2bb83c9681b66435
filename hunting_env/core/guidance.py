"""The paper's controller, batched and decentralized: a function of each robot's local view.

``guidance_step(view, memory, alpha, cfg)`` returns every robot's commanded velocity in its own
egocentric frame and the updated controller memory. The four navigation modes (sec 4):

- tracking: deviated pursuit θ = β + α (eq 5), pure pursuit (α = 0) or the collision-course
  deviation α_cc = asin(vp sin ψ / vi) (spec §2);
- obstacle avoidance by collision cone (spec §3), for robots in formation too (the formation
  law ignores obstacles, and the prey may pass closer to one than l0);
- cooperative robot–robot avoidance with the priority rule (spec §4): the paper's rule as written
  (orientation command toward the tangent point A, velocity command of eq 12) or the robust
  variant (smallest rotation clearing every relevant robot's and nearby obstacle's cone, with
  hand-back hysteresis, plus a last separation filter that makes a contact impossible within one
  step — it holds even when a neighbour turns sharply, e.g. on entering formation);
- circle formation at l0 with uniform spacing (spec §5), with the prey's turn fed forward:
  each robot estimates the prey's turn rate from its own last two views (``GuidanceMemory``,
  ``estimate_prey_turn_rate``) and moves with the prey's *mean* velocity over the coming step,
  so the ring holds on a prey turning at its limit (``formation_velocity``);
- with ``capture='contact'``, a final phase: once the ring holds the prey (every robot in
  formation, every gap < π − 30°, judged from each robot's own view), the formation target
  shrinks from l0 to the prey's centre and the robots close onto it (``closing_robots``).

Nothing here reads global state: the same function drives the built-in scripted robots and the
``baselines`` policies over observations.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from .config import HuntingConfig
from .geometry import (
    TWO_PI,
    angle_of,
    closest_approach,
    norm,
    on_collision_course,
    rotate,
    unit,
    wrap_angle,
)
from .observe import LocalView
from .state import (
    MODE_AVOIDANCE,
    MODE_FORMATION,
    MODE_OBSTACLE,
    MODE_TRACKING,
    GuidanceMemory,
)

_EPS_ANGLE = 1e-3  # rad kept inside ±π/2 when an obstacle leaves no admissible tangent
_TIE_TOL = 1e-5  # relative: ranges closer than this count as equal in the priority rule
_SEPARATION_EPS = 0.02  # m kept free beyond contact by the separation filter (float32 views)
_PROJECTION_SWEEPS = 4  # cyclic projections of the separation filter before its grid fallback
_PROJECTION_TOL = 1e-9  # m/s: a projected velocity this close to its constraints is feasible
_MOVING_SPEED = 1e-6  # m/s: a slower prey has no heading to estimate a turn from
_TURN_ITERATIONS = 3  # fixed-point iterations of the turn-rate estimate (contraction ≈ vp·dt/2r)
_CLOSING_GAP_MARGIN = math.pi / 6  # rad: contact closing starts once every gap < π − this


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
    lean = np.where(rho < r_inf, (math.pi / 4)
                    * np.clip(4 * (r_inf - rho) / np.maximum(r_inf, 1e-9), 0, 1), 0.0)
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
    # Ranges come from float32 observations (≈ 1e-6 m resolution at these scales): a tighter
    # tie test lets two robots at equal range each see itself nearer, and then neither acts.
    tie = np.abs(r_self - r_other) <= _TIE_TOL * np.maximum(r_self, 1.0)
    farther = (r_self > r_other) & ~tie
    acts = view.other_in_formation | farther | (tie & ~view.other_lower)
    return acts & ~view.in_formation[:, None]


def _time_to_contact(rel: np.ndarray, rel_vel: np.ndarray, radius: np.ndarray | float
                     ) -> np.ndarray:
    """Time (s) until a target at ``rel`` (target − own, m) moving at −``rel_vel`` (own − target,
    m/s) relative to us comes within ``radius`` (m); 0 if already inside while closing, inf if
    never."""
    pw = np.sum(rel * rel_vel, axis=-1)
    w2 = np.sum(rel_vel * rel_vel, axis=-1)
    p2 = np.sum(rel * rel, axis=-1)
    disc = pw * pw - w2 * (p2 - np.asarray(radius) ** 2)
    hit = (pw > 0) & (disc >= 0)
    t = (pw - np.sqrt(np.maximum(disc, 0.0))) / np.maximum(w2, 1e-12)
    return np.where(hit, np.maximum(t, 0.0), np.inf)


def _blocked_headings(cand: np.ndarray, speed: np.ndarray, rel: np.ndarray, ovel: np.ndarray,
                      relevant: np.ndarray, radius: np.ndarray, orel: np.ndarray,
                      infl: np.ndarray, near: np.ndarray) -> np.ndarray:
    """(A, C) bool: candidate headings ``cand`` (A, C) rad at ``speed`` (A,) m/s that put the
    relative velocity to a relevant robot (A, K) inside its cone (``radius`` (A, K) m), or the
    own velocity inside a near obstacle's cone (A, M)."""
    blocked = np.zeros(cand.shape, dtype=bool)
    if relevant.any():
        vel = speed[:, None, None, None] * unit(cand)[:, :, None, :]  # (A, C, 1, 2)
        rv = vel - ovel[:, None, :, :]
        hit = on_collision_course(rel[:, None, :, :], rv, radius[:, None, :],
                                  inside_counts=False)
        blocked |= (relevant[:, None, :] & hit).any(axis=2)
    if orel.shape[1] and near.any():
        ohit = on_collision_course(orel[:, None, :, :], unit(cand)[:, :, None, :],
                                   infl[:, None, :], inside_counts=False)
        blocked |= (near[:, None, :] & ohit).any(axis=2)
    return blocked


def _min_time_to_contact(cand: np.ndarray, speed: np.ndarray, rel: np.ndarray,
                         ovel: np.ndarray, relevant: np.ndarray, orel: np.ndarray,
                         obstacle_radius: np.ndarray, near: np.ndarray,
                         cfg: HuntingConfig) -> np.ndarray:
    """(A, C) s: for candidate headings ``cand`` at ``speed`` (A,), the soonest actual contact
    (robots 2d apart, obstacles R_o + d) with a relevant robot or a near obstacle."""
    d = cfg.robot_radius
    vel = speed[:, None, None, None] * unit(cand)[:, :, None, :]
    rv = vel - ovel[:, None, :, :]
    t = np.where(relevant[:, None, :], _time_to_contact(rel[:, None, :, :], rv, 2 * d), np.inf)
    t = t.min(axis=2, initial=np.inf)  # initial: N = 1 has no other robot
    if orel.shape[1]:
        to = _time_to_contact(orel[:, None, :, :], vel, (obstacle_radius + d)[:, None, :])
        t = np.minimum(t, np.where(near[:, None, :], to, np.inf).min(axis=2))
    return t


def _clear_heading(view: LocalView, heading: np.ndarray, speed: np.ndarray,
                   relevant: np.ndarray, side: np.ndarray, radius: np.ndarray | float,
                   cfg: HuntingConfig) -> tuple[np.ndarray, ...]:
    """Smallest rotation of ``heading`` (R,) rad at ``speed`` (R,) m/s whose velocity is outside
    every relevant robot's cone (``radius`` m: (R, K) per pair, or one for all) and every nearby
    obstacle's cone (R_o + d + δ), preferring the remembered ``side`` or else the side of the
    most imminent threat (pass behind it). Rows with no threat keep their heading and speed.

    Where every direction is blocked at ``speed``, the search is repeated at the top speed vi;
    where that is blocked too, the robot takes the direction (at vi) whose first actual contact
    is latest: a boxed-in robot flees rather than stops (a stopped robot is simply run into).

    Returns (heading, active, side, speed) — speed in m/s.
    """
    p = cfg.controller
    d, vi = cfg.robot_radius, cfg.robot_speed
    rows = heading.shape[0]
    out_h, out_side = heading.copy(), np.zeros(rows, np.int8)
    out_speed = np.asarray(speed, dtype=float).copy()
    rad = np.broadcast_to(np.asarray(radius, dtype=float), relevant.shape)
    k_obs = view.obstacle_radius.shape[1]
    infl = np.where(view.obstacle_radius > 0, view.obstacle_radius + d + p.margin, 0.0)
    near = (view.obstacle_radius > 0) & (norm(view.obstacle_rel) - infl < p.obstacle_range)
    threat_now = _blocked_headings(heading[:, None], out_speed, view.other_rel, view.other_vel,
                                   relevant, rad, view.obstacle_rel, infl, near)
    active = threat_now[:, 0]
    if not active.any():
        return out_h, active, out_side, out_speed
    a = np.flatnonzero(active)
    h0, rel, ovel, rlv = heading[a], view.other_rel[a], view.other_vel[a], relevant[a]
    orel, orad, near_a = view.obstacle_rel[a], view.obstacle_radius[a], near[a]
    sp = out_speed[a]
    own = sp[:, None] * unit(h0)
    # The paper's side: turn toward the most imminent robot threat (pass behind it); for an
    # obstacle alone, away from its centre (toward the nearer tangent).
    rv = own[:, None, :] - ovel
    ra = rad[a]
    toward, robot_first = np.zeros((a.size, 2)), np.zeros(a.size, dtype=bool)
    if rel.shape[1]:  # N = 1 has no other robot to threaten it
        robot_threat = rlv & on_collision_course(rel, rv, ra, inside_counts=False)
        t_hit = np.where(robot_threat, _time_to_contact(rel, rv, ra), np.inf)
        toward = _take(rel, np.argmin(t_hit, axis=1))
        robot_first = np.isfinite(t_hit).any(axis=1)
    if k_obs:
        o_rel = _take(orel, np.argmin(np.where(near_a, norm(orel) - infl[a], np.inf), axis=1))
        toward = np.where(robot_first[:, None], toward, -o_rel)
    cross = np.cos(h0) * toward[:, 1] - np.sin(h0) * toward[:, 0]
    pref = np.where(side[a] != 0, side[a], np.where(cross >= 0, 1, -1)).astype(float)
    k = int(math.ceil(math.pi / p.robust_step))
    steps = np.arange(1, k + 1, dtype=float) * p.robust_step
    offsets = np.concatenate(([0.0], np.stack((steps, -steps), axis=1).ravel()))  # (C,)
    cand = h0[:, None] + pref[:, None] * offsets[None, :]  # (A, C)
    free = ~_blocked_headings(cand, sp, rel, ovel, rlv, ra, orel, infl[a], near_a)
    boxed = ~free.any(axis=1)
    if boxed.any():
        sp = np.where(boxed, vi, sp)
        bx = np.flatnonzero(boxed)
        free[bx] = ~_blocked_headings(cand[bx], sp[bx], rel[bx], ovel[bx], rlv[bx], ra[bx],
                                      orel[bx], infl[a][bx], near_a[bx])
        still = bx[~free[bx].any(axis=1)]
        if still.size:
            ttc = _min_time_to_contact(cand[still], sp[still], rel[still], ovel[still],
                                       rlv[still], orel[still], orad[still], near_a[still], cfg)
            free[still] = False
            free[still, np.argmax(ttc, axis=1)] = True
    first = np.argmax(free, axis=1)
    out_h[a] = wrap_angle(_take(cand, first))
    chosen_off = offsets[first] * pref
    out_side[a] = np.where(chosen_off > 0, 1, np.where(chosen_off < 0, -1, 0)).astype(np.int8)
    out_speed[a] = sp
    return out_h, active, out_side, out_speed


def _robust_avoidance(view: LocalView, heading: np.ndarray, relevant: np.ndarray,
                      side: np.ndarray, cfg: HuntingConfig) -> tuple[np.ndarray, ...]:
    """Smallest rotation of ``heading`` whose velocity (at vi) is outside every relevant robot's
    cone (radius 2d + δ) and every nearby obstacle's cone, preferring the remembered or the
    paper's side. A robot already avoiding (``side`` ≠ 0) hands back only once its nominal
    velocity clears the wider cone 2d + 2δ of a moving robot (hysteresis, as in the paper's
    rule: no chattering); robots in formation keep 2d + δ, so that a late robot can still slip
    between two of them onto the circle. Rows (R,); returns (heading, active, side,
    speed_scale)."""
    p = cfg.controller
    wide = (side != 0)[:, None] & ~view.other_in_formation
    radius = 2 * cfg.robot_radius + np.where(wide, 2 * p.margin, p.margin)
    speed = np.full(heading.shape[0], cfg.robot_speed)
    # Only a robot threat activates avoidance mode; obstacles are then kept clear as well.
    own = cfg.robot_speed * unit(heading)
    threat = relevant & on_collision_course(view.other_rel, own[:, None, :] - view.other_vel,
                                            radius, inside_counts=False)
    active = threat.any(axis=1)
    if not active.any():
        return heading, active, np.zeros(heading.shape[0], np.int8), np.ones(heading.shape[0])
    out_h, out_side = heading.copy(), np.zeros(heading.shape[0], np.int8)
    a = np.flatnonzero(active)  # search only where needed (rows are independent)
    out_h[a], _, out_side[a], _ = _clear_heading(_subset(view, a), heading[a], speed[a],
                                                 relevant[a], side[a], radius[a], cfg)
    return out_h, active, out_side, np.ones(heading.shape[0])


def _formation_obstacle_safety(view: LocalView, cmd: np.ndarray, side: np.ndarray,
                               cfg: HuntingConfig) -> tuple[np.ndarray, np.ndarray]:
    """Keep a formation robot's velocity ``cmd`` (R, 2) m/s out of the cone of every obstacle
    within D_obs (radius R_o + d + δ): the smallest rotation, on the remembered ``side``
    first. The circle-formation law itself ignores obstacles, and the prey may pass closer
    to one than l0. Returns (cmd, side)."""
    d, p = cfg.robot_radius, cfg.controller
    near = (view.obstacle_radius > 0) & (norm(view.obstacle_rel) - view.obstacle_radius - d
                                         - p.margin < p.obstacle_range)
    out, out_side = cmd.copy(), np.zeros(cmd.shape[0], np.int8)
    rows = np.flatnonzero(near.any(axis=1))
    if rows.size == 0:
        return out, out_side
    sub = _subset(view, rows)
    no_robots = np.zeros(sub.other_rel.shape[:2], dtype=bool)
    h, active, new_side, new_speed = _clear_heading(sub, angle_of(cmd[rows]), norm(cmd[rows]),
                                                    no_robots, side[rows], 2 * d, cfg)
    out[rows] = np.where(active[:, None], new_speed[:, None] * unit(h), cmd[rows])
    out_side[rows] = new_side
    return out, out_side


def _paper_avoidance(view: LocalView, heading: np.ndarray, relevant: np.ndarray,
                     side: np.ndarray, partner: np.ndarray, cfg: HuntingConfig
                     ) -> tuple[np.ndarray, ...]:
    """The paper's rule as written: one partner, collision circle (C, 2d), tangent toward the
    point A nearer the other robot, velocity command (eq 12) within D_v. Rows (R,); returns
    (heading, active, side, partner, speed)."""
    p = cfg.controller
    vi, d, vp = cfg.robot_speed, cfg.robot_radius, norm(view.prey_vel)
    rows = heading.shape[0]
    if view.other_rel.shape[1] == 0:  # N = 1: no partner to avoid
        return (heading, np.zeros(rows, dtype=bool), np.zeros(rows, np.int8),
                np.full(rows, -1, np.int8), np.full(rows, vi))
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


def _separation_filter(view: LocalView, cmd: np.ndarray, cfg: HuntingConfig) -> np.ndarray:
    """Last safety layer of the robust rule: keep every contact impossible within one step.

    Each robot takes half of the remaining gap to each nearby robot as its own budget: its
    velocity toward robot j may close at most (|Δp_j| − 2d − ε)/(2·dt), and toward an obstacle at
    most (gap − d − ε)/dt (static: all of it). When both robots of a pair obey, the pair's
    separation after the step is at least 2d whatever each one chose (the projection of the new
    separation on the old direction shrinks by at most the two budgets), so the guarantee holds
    even when a neighbour turns sharply, which velocity-based prediction cannot foresee.
    Velocities that satisfy every constraint pass unchanged. Others are projected onto the
    violated constraints (cyclic projections onto half-planes: the nearest admissible velocity
    for one active constraint), capped at vi; rows still infeasible after that take the
    feasible candidate (headings every robust_step, speeds up to vi) nearest the command, or,
    where none is feasible (already touching), the least violating one.
    ``cmd`` (R, 2) m/s egocentric; returns the filtered (R, 2).
    """
    d, vi, dt = cfg.robot_radius, cfg.robot_speed, cfg.dt
    reach = vi * dt + _SEPARATION_EPS  # farther than this, no one step can close the gap
    dist = norm(view.other_rel)
    near_rob = dist - 2 * d < 2 * reach
    odist = norm(view.obstacle_rel)
    ogap = odist - view.obstacle_radius - d
    near_obs = (view.obstacle_radius > 0) & (ogap < reach)
    rows = np.flatnonzero(near_rob.any(axis=1) | near_obs.any(axis=1))
    if rows.size == 0:
        return cmd
    # Unit vectors toward each neighbour / obstacle (Rn, K, 2) and allowed closing (Rn, K) m/s.
    e = np.concatenate((view.other_rel[rows] / np.maximum(dist[rows], 1e-9)[..., None],
                        view.obstacle_rel[rows] / np.maximum(odist[rows], 1e-9)[..., None]),
                       axis=1)
    lim = np.concatenate((
        np.where(near_rob[rows], (dist[rows] - 2 * d - _SEPARATION_EPS) / (2 * dt), np.inf),
        np.where(near_obs[rows], (ogap[rows] - _SEPARATION_EPS) / dt, np.inf)), axis=1)

    def worst_slack(v: np.ndarray) -> np.ndarray:  # (Rn,) min over constraints, ≥ 0 = fine
        return (lim - (v[:, None, 0] * e[..., 0] + v[:, None, 1] * e[..., 1])).min(axis=1)

    # Only the rows whose command violates a constraint change (no row depends on another).
    bad = worst_slack(cmd[rows]) < 0
    if not bad.any():
        return cmd
    rows, e, lim = rows[bad], e[bad], lim[bad]
    c = cmd[rows]
    v = c.copy()
    for _ in range(_PROJECTION_SWEEPS):
        for k in range(e.shape[1]):
            excess = v[:, 0] * e[:, k, 0] + v[:, 1] * e[:, k, 1] - lim[:, k]
            v -= np.where(excess > 0, excess, 0.0)[:, None] * e[:, k]
    v *= np.minimum(1.0, vi / np.maximum(norm(v), 1e-12))[:, None]
    # A projection lands on its constraint's line, where rounding alone decides the sign of the
    # slack: without the tolerance an ulp would send the row to the coarse grid below.
    stuck = np.flatnonzero(worst_slack(v) < -_PROJECTION_TOL)
    if stuck.size:
        k = int(math.ceil(math.pi / cfg.controller.robust_step))
        angles = np.arange(2 * k) * (math.pi / k)
        speeds = vi * np.linspace(0.0, 1.0, 7)
        grid = (speeds[:, None, None] * unit(angles)[None, :, :]).reshape(-1, 2)  # (S·H, 2)
        cs = c[stuck]
        cand = np.concatenate((cs[:, None, :], np.broadcast_to(grid, (stuck.size,) + grid.shape)),
                              axis=1)  # (Rs, C, 2); slot 0 = the command itself
        es = e[stuck][:, None, :, :]
        cl = cand[:, :, None, 0] * es[..., 0] + cand[:, :, None, 1] * es[..., 1]
        worst = (lim[stuck][:, None, :] - cl).min(axis=2)  # (Rs, C) m/s: ≥ 0 = feasible
        feasible = worst >= 0
        cost = np.where(feasible, norm(cand - cs[:, None, :]), np.inf)
        pick = np.where(feasible.any(axis=1), np.argmin(cost, axis=1), np.argmax(worst, axis=1))
        v[stuck] = _take(cand, pick)
    out = cmd.copy()
    out[rows] = v
    return out


def estimate_prey_turn_rate(view: LocalView, memory: GuidanceMemory, cfg: HuntingConfig
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The prey's turn rate over the last step (rad/s), from this view and the last one.

    Only the robot's own views are used (the controller stays decentralized). The aspect angle
    ψ = angle(prey_vel) − angle(prey_rel) does not depend on the robot's frame, so the last
    view's ψ (``memory.prey_aspect``) can be compared with this view. In this view's frame the
    robot moved (v·dt, 0) over the step (it moves along its heading at its speed) and the prey,
    turning at a constant rate (the world spreads its turn φ evenly: an exact arc), moved the
    chord vp·dt·sinc(φ/2) along angle(prey_vel) − φ/2. That gives the previous relative
    position rel' = rel − chord(φ) + (v·dt, 0), hence the LOS rotation over the step (the
    integral of eq 4's β̇), and the prey's heading change

        φ = angle(prey_vel) − angle(rel'(φ)) − ψ_prev,

    solved by fixed-point iteration (the chord is short next to the range: it contracts fast).
    Exact for the world's kinematics with directly set speed and heading (the defaults), up to
    float32 rounding of the observations; clipped to ±prey_turn_rate. Returns (turn rate (R,)
    rad/s, 0 where there is no previous view of a moving prey; this view's ψ (R,) rad; seen
    (R,) int8).
    """
    dt = cfg.dt
    vel, rel = view.prey_vel, view.prey_rel
    vp = norm(vel)
    moving = vp > _MOVING_SPEED
    heading = angle_of(vel)
    aspect = wrap_angle(heading - angle_of(rel))
    own = np.stack((view.speed * dt, np.zeros_like(view.speed)), axis=-1)
    phi = memory.prey_turn_rate * dt
    for _ in range(_TURN_ITERATIONS):
        half = 0.5 * phi
        chord = (vp * dt * np.sinc(half / math.pi))[:, None] * unit(heading - half)
        phi = wrap_angle(heading - angle_of(rel - chord + own) - memory.prey_aspect)
    valid = moving & (memory.prey_seen > 0)
    limit = cfg.prey_turn_rate
    rate = np.where(valid, np.clip(phi / dt, -limit, limit), 0.0)
    return rate, np.where(moving, aspect, 0.0), moving.astype(np.int8)


def predicted_prey_velocity(view: LocalView, turn_rate: np.ndarray, dt: float) -> np.ndarray:
    """The prey's mean velocity (R, 2) m/s over the next step if it keeps turning at
    ``turn_rate`` (R,) rad/s: its chord / dt = vp·sinc(ωdt/2)·ê(θp + ωdt/2)."""
    half = 0.5 * turn_rate * dt
    return rotate(view.prey_vel, half) * np.sinc(half / math.pi)[:, None]


def ring_closed(view: LocalView, cfg: HuntingConfig) -> np.ndarray:
    """(R,) bool, from each robot's own view: every robot is in formation and every angular gap
    between the robots' bearings around the prey is below π − _CLOSING_GAP_MARGIN — the prey is
    held inside their ring. With N < 3 no ring can hold a prey: true once in formation."""
    form = view.in_formation & view.other_in_formation.all(axis=1)
    if cfg.n_robots < 3:
        return form
    own = angle_of(-view.prey_rel)[:, None]
    others = angle_of(view.other_rel - view.prey_rel[:, None, :])
    b = np.sort(np.concatenate((own, others), axis=1), axis=1)
    gaps = np.diff(np.concatenate((b, b[:, :1] + TWO_PI), axis=1), axis=1)
    return form & (gaps.max(axis=1) < math.pi - _CLOSING_GAP_MARGIN)


def closing_robots(view: LocalView, cfg: HuntingConfig) -> np.ndarray:
    """(R,) bool: robots in the final phase of ``capture='contact'``, which close onto the prey.

    Once the ring holds the prey (``ring_closed``), every robot closes if N robots fit around
    the prey at contact range (2(d + r_p) sin(π/N) ≥ 2d + δ); otherwise only the robot of
    lowest index closes (it knows it is: no other robot has a lower index) and the others keep
    the ring at l0, so the separation filter never has to stop the closing robots short of
    contact. Under ``capture='enclosure'`` no robot closes.
    """
    rows = view.speed.shape[0]
    if cfg.capture != "contact":
        return np.zeros(rows, dtype=bool)
    contact = cfg.robot_radius + cfg.prey_radius
    fit = (2 * contact * math.sin(math.pi / cfg.n_robots)
           >= 2 * cfg.robot_radius + cfg.controller.margin)
    closer = np.ones(rows, dtype=bool) if fit else ~view.other_lower.any(axis=1)
    return ring_closed(view, cfg) & closer


def formation_velocity(view: LocalView, cfg: HuntingConfig,
                       turn_rate: np.ndarray | None = None,
                       radius: np.ndarray | float | None = None) -> np.ndarray:
    """Circle-formation law (spec §5) with the prey's turn fed forward:

        u = v̂p + sat_{vi−|v̂p|}[k_r(l* − ρ)ê_r + ρ ω ê_φ],  ω = (k_φ/2)(g⁺ − g⁻),

    where v̂p = ``predicted_prey_velocity`` is the prey's mean velocity over the next step if it
    keeps turning at ``turn_rate`` (R,) rad/s (None = 0: v̂p = the current prey velocity, the
    v0 law). Feeding the current velocity forward leaves a robot a chord behind a turning prey
    every step, a steady ring offset of ≈ vp·ω·dt/(2k_r) (0.09 m at 2 m/s and 90°/s); the
    mean velocity removes it. ``radius`` l* (m, (R,) or scalar; None = l0) is the target
    range. Egocentric (R, 2) m/s."""
    p = cfg.controller
    offset = -view.prey_rel  # robot relative to prey
    rho = norm(offset)
    e_r = offset / np.maximum(rho, 1e-9)[:, None]
    e_phi = np.stack((-e_r[:, 1], e_r[:, 0]), axis=1)
    ff = view.prey_vel if turn_rate is None else predicted_prey_velocity(view, turn_rate, cfg.dt)
    target = cfg.formation_radius if radius is None else radius
    omega = 0.5 * p.formation_gain_angular * (view.gaps[:, 0] - view.gaps[:, 1])
    corr = (p.formation_gain_radial * (target - rho))[:, None] * e_r
    corr += (rho * omega)[:, None] * e_phi
    limit = np.maximum(cfg.robot_speed - norm(ff), 0.0)
    size = norm(corr)
    corr *= np.minimum(1.0, limit / np.maximum(size, 1e-12))[:, None]
    return ff + corr


def guidance_step(view: LocalView, memory: GuidanceMemory, alpha: np.ndarray,
                  cfg: HuntingConfig) -> tuple[np.ndarray, GuidanceMemory]:
    """One control step of the paper's controller for every robot in ``view``.

    ``alpha`` has the view's leading shape (deviation angle per robot, rad). Returns the
    commanded velocity (..., 2) m/s in each robot's egocentric frame and the new memory:
    :func:`paper_command` passed through :func:`safety_filter`.
    """
    cmd, new = paper_command(view, memory, alpha, cfg)
    return safety_filter(view, cmd, cfg), new


def safety_filter(view: LocalView, cmd: np.ndarray, cfg: HuntingConfig) -> np.ndarray:
    """The controller's last safety layer on velocity commands ``cmd`` (..., 2) m/s
    (egocentric, the view's leading shape): the robust rule's separation filter, which makes a
    contact impossible within one step (``_separation_filter``); the other rules have none, and
    the command passes unchanged."""
    if cfg.controller.avoidance != "robust":
        return cmd
    lead = view.speed.shape
    rows = int(np.prod(lead)) if lead else 1
    out = _separation_filter(_flatten(view, rows), np.asarray(cmd).reshape(rows, 2), cfg)
    return out.reshape(lead + (2,))


def paper_command(view: LocalView, memory: GuidanceMemory, alpha: np.ndarray,
                  cfg: HuntingConfig) -> tuple[np.ndarray, GuidanceMemory]:
    """The paper controller's velocity command (..., 2) m/s and new memory for every robot in
    ``view``, before its last safety layer (:func:`safety_filter`): what a residual action
    (``HuntingConfig.robot_action='residual'``) is added to."""
    lead = view.speed.shape
    rows = int(np.prod(lead)) if lead else 1
    v = _flatten(view, rows)
    mem = GuidanceMemory(*(np.asarray(getattr(memory, f.name)).reshape(rows)
                           for f in fields(GuidanceMemory)))
    alpha = np.broadcast_to(np.asarray(alpha, dtype=float), lead).reshape(rows)
    p = cfg.controller
    vi, d = cfg.robot_speed, cfg.robot_radius
    beta = angle_of(v.prey_rel)
    heading = tracking_heading(v, alpha, p.tracking, vi)
    turn_rate, aspect, seen = estimate_prey_turn_rate(v, mem, cfg)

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
        fv = _subset(v, form)
        # The final phase of contact capture closes onto the prey's centre (the radial term
        # then runs at its saturation, vi − vp); the gap term keeps the robots spread.
        target = np.where(closing_robots(fv, cfg), 0.0, cfg.formation_radius)
        # Formation robots keep off obstacles too, under every rule (their side is remembered
        # in obstacle_side, as a tracking robot's is).
        cmd[form], obs_side[form] = _formation_obstacle_safety(
            fv, formation_velocity(fv, cfg, turn_rate[form], target), mem.obstacle_side[form],
            cfg)
    mode = np.where(form, MODE_FORMATION,
                    np.where(avoid_active, MODE_AVOIDANCE,
                             np.where(obs_active, MODE_OBSTACLE, MODE_TRACKING))).astype(np.int8)
    tracking_like = ~form
    new = GuidanceMemory(
        mode=mode.reshape(lead),
        obstacle_side=obs_side.astype(np.int8).reshape(lead),
        avoid_side=np.where(tracking_like & avoid_active, avoid_side, 0).astype(np.int8)
        .reshape(lead),
        avoid_partner=np.where(tracking_like, partner, -1).astype(np.int8).reshape(lead),
        prey_aspect=aspect.reshape(lead),
        prey_turn_rate=turn_rate.reshape(lead),
        prey_seen=seen.reshape(lead),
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
