"""The controller's avoidance laws: obstacles, robots, and the last safety layer (spec §3–§4).

Collision-cone deflection around obstacles (``obstacle_deflection_row``, also the scripted
prey's), the robust rule's search for the smallest clearing rotation (``_robust_avoidance``),
the paper's rule as written (``_paper_avoidance``), the formation robots' obstacle safety and
the separation filter that makes a contact impossible within one step (``_separation_filter``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .guidance_params import (
    EPS_ANGLE,
    PREY_RELAX_STEPS,
    PRM_AVOID_RANGE,
    PRM_D,
    PRM_DT,
    PRM_KEEP_OFF_PREY,
    PRM_MARGIN,
    PRM_OBSTACLE_RANGE,
    PRM_PREY_R,
    PRM_VELOCITY_RANGE,
    PRM_VI,
    PROJECTION_SWEEPS,
    PROJECTION_TOL,
    SEPARATION_EPS,
)
from .util import INF, PI, _clip, _norm, _wrap


@njit(cache=True, inline="always")
def _on_course(px: float, py: float, vx: float, vy: float, radius: float,
               inside_counts: bool) -> bool:
    """geometry.on_collision_course for one target: ``p`` target − own (m), ``v`` own − target
    velocity (m/s), combined ``radius`` (m)."""
    closing = px * vx + py * vy
    cross = px * vy - py * vx
    v2 = vx * vx + vy * vy
    r2 = px * px + py * py
    rr = radius * radius
    inside = r2 < rr
    cone = closing > 0 and (cross * cross < rr * v2 or inside)
    return (inside or cone) if inside_counts else cone


@njit(cache=True, inline="always")
def _time_to_contact(px: float, py: float, vx: float, vy: float, radius: float) -> float:
    """Time (s) until a target at ``p`` (m), closing at ``v`` (own − target, m/s), comes within
    ``radius`` (m); 0 if already inside while closing, inf if never."""
    pw = px * vx + py * vy
    w2 = vx * vx + vy * vy
    p2 = px * px + py * py
    disc = pw * pw - w2 * (p2 - radius * radius)
    if pw > 0 and disc >= 0:
        t = (pw - math.sqrt(max(disc, 0.0))) / max(w2, 1e-12)
        return max(t, 0.0)
    return INF


# -- obstacles (spec §3) --------------------------------------------------------------------------
@njit(cache=True, inline="always")
def obstacle_deflection_row(heading, rel, inflated, considered, detect_range, side, has_center,
                            center, halfwidth):
    """Collision-cone obstacle avoidance of one mover (spec §3).

    ``heading`` desired rad; ``rel`` (M, 2) obstacle centres relative to the mover (m);
    ``inflated`` (M,) radii R' (0 = absent); ``considered`` (M,) bool; ``side`` remembered
    side (+1/−1/0). With ``has_center`` the new heading stays within ``halfwidth`` of
    ``center``. Returns (heading, active, side, clipped)."""
    m = rel.shape[0]
    if m == 0:
        return heading, False, 0, False
    ux, uy = math.cos(heading), math.sin(heading)
    best, best_s = -1, INF
    for k in range(m):
        r_k = inflated[k]
        surface = _norm(rel[k, 0], rel[k, 1]) - r_k
        if (r_k > 0 and considered[k] and surface < detect_range
                and _on_course(rel[k, 0], rel[k, 1], ux, uy, r_k, True) and surface < best_s):
            best, best_s = k, surface
    if best < 0:
        return heading, False, 0, False
    r_inf = inflated[best]
    rho = _norm(rel[best, 0], rel[best, 1])
    phi = math.atan2(rel[best, 1], rel[best, 0])
    ratio = _clip(r_inf / max(rho, 1e-9), 0.0, 1.0)
    # Inside the inflated disc the tangent is not enough: lean outward, up to 45° more.
    lean = ((PI / 4) * _clip(4 * (r_inf - rho) / max(r_inf, 1e-9), 0.0, 1.0) if rho < r_inf
            else 0.0)
    gamma = math.asin(ratio) + lean
    c_plus, c_minus = phi + gamma, phi - gamma
    adm_plus = adm_minus = True
    if has_center:
        adm_plus = abs(_wrap(c_plus - center)) < halfwidth
        adm_minus = abs(_wrap(c_minus - center)) < halfwidth
    e_plus = abs(_wrap(c_plus - heading)) if adm_plus else INF
    e_minus = abs(_wrap(c_minus - heading)) if adm_minus else INF
    pick = 0 if e_plus <= e_minus else 1
    if side == 1 and adm_plus:
        pick = 0
    elif side == -1 and adm_minus:
        pick = 1
    new = c_plus if pick == 0 else c_minus
    clipped = not (adm_plus or adm_minus)
    if has_center and clipped:
        w = _wrap(new - center)
        sgn = 1.0 if w > 0 else (-1.0 if w < 0 else 0.0)
        new = center + sgn * (halfwidth - EPS_ANGLE)
    return _wrap(new), True, 1 if pick == 0 else -1, clipped


# -- the robust search (spec §4 variant) ----------------------------------------------------------
@njit(cache=True, inline="always")
def _blocked(c, sp, rel, vel, relevant, rad, orel, infl, near):
    """Heading ``c`` rad at ``sp`` m/s puts the relative velocity to a relevant robot inside its
    cone (``rad`` m), or the own velocity inside a near obstacle's cone (``infl`` m)."""
    cc, sc = math.cos(c), math.sin(c)
    vx, vy = sp * cc, sp * sc
    for j in range(rel.shape[0]):
        if relevant[j] and _on_course(rel[j, 0], rel[j, 1], vx - vel[j, 0], vy - vel[j, 1],
                                      rad[j], False):
            return True
    for k in range(orel.shape[0]):
        if near[k] and _on_course(orel[k, 0], orel[k, 1], cc, sc, infl[k], False):
            return True
    return False


@njit(cache=True, inline="always")
def _min_time_to_contact(c, sp, rel, vel, relevant, orel, orad, near, d):
    """The soonest actual contact (robots 2d apart, obstacles R_o + d), s, at heading ``c``."""
    vx, vy = sp * math.cos(c), sp * math.sin(c)
    t = INF
    for j in range(rel.shape[0]):
        if relevant[j]:
            t = min(t, _time_to_contact(rel[j, 0], rel[j, 1], vx - vel[j, 0], vy - vel[j, 1],
                                        2 * d))
    for k in range(orel.shape[0]):
        if near[k]:
            t = min(t, _time_to_contact(orel[k, 0], orel[k, 1], vx, vy, orad[k] + d))
    return t


@njit(cache=True)
def _clear_heading(h0, sp, rel, vel, relevant, side, rad, orel, orad, prm, offsets, infl, near):
    """Smallest rotation of ``h0`` rad at ``sp`` m/s whose velocity is outside every relevant
    robot's cone (``rad`` (J,) m) and every nearby obstacle's cone (R_o + d + δ), on the
    remembered ``side`` or else the side of the most imminent threat (pass behind it). Where
    every direction is blocked at ``sp``: the search at vi; where that is blocked too: the
    direction whose first actual contact is latest. ``infl``, ``near`` (K,) are scratch.
    Returns (heading, active, side, speed)."""
    d, vi = prm[PRM_D], prm[PRM_VI]
    margin, orange = prm[PRM_MARGIN], prm[PRM_OBSTACLE_RANGE]
    kk = orel.shape[0]
    for k in range(kk):
        infl[k] = orad[k] + d + margin if orad[k] > 0 else 0.0
        near[k] = orad[k] > 0 and _norm(orel[k, 0], orel[k, 1]) - infl[k] < orange
    if not _blocked(h0, sp, rel, vel, relevant, rad, orel, infl, near):
        return h0, False, 0, sp
    # The paper's side: toward the most imminent robot threat; for an obstacle alone, away
    # from its centre (toward the nearer tangent).
    ox, oy = sp * math.cos(h0), sp * math.sin(h0)
    best_t, bj, any_finite = INF, 0, False
    for j in range(rel.shape[0]):
        rvx, rvy = ox - vel[j, 0], oy - vel[j, 1]
        t = INF
        if relevant[j] and _on_course(rel[j, 0], rel[j, 1], rvx, rvy, rad[j], False):
            t = _time_to_contact(rel[j, 0], rel[j, 1], rvx, rvy, rad[j])
        if t < best_t:
            best_t, bj = t, j
        any_finite = any_finite or t < INF
    tx, ty = (rel[bj, 0], rel[bj, 1]) if rel.shape[0] else (0.0, 0.0)
    if kk:
        bo, bs = 0, INF
        for k in range(kk):
            s = _norm(orel[k, 0], orel[k, 1]) - infl[k] if near[k] else INF
            if s < bs:
                bo, bs = k, s
        if not any_finite:
            tx, ty = -orel[bo, 0], -orel[bo, 1]
    cross = math.cos(h0) * ty - math.sin(h0) * tx
    pref = float(side) if side != 0 else (1.0 if cross >= 0 else -1.0)
    first = -1
    for c in range(offsets.shape[0]):
        if not _blocked(h0 + pref * offsets[c], sp, rel, vel, relevant, rad, orel, infl, near):
            first = c
            break
    if first < 0:
        sp = vi
        for c in range(offsets.shape[0]):
            if not _blocked(h0 + pref * offsets[c], sp, rel, vel, relevant, rad, orel, infl,
                            near):
                first = c
                break
        if first < 0:  # boxed in: flee where the first contact is latest
            first, best = 0, -INF
            for c in range(offsets.shape[0]):
                t = _min_time_to_contact(h0 + pref * offsets[c], sp, rel, vel, relevant, orel,
                                         orad, near, d)
                if t > best:
                    first, best = c, t
    chosen = offsets[first] * pref
    return _wrap(h0 + pref * offsets[first]), True, (1 if chosen > 0 else (-1 if chosen < 0
                                                                          else 0)), sp


@njit(cache=True, inline="always")
def _robust_avoidance(h, rel, vel, oinf, relevant, side, orel, orad, prm, offsets, rad, infl,
                      near):
    """Smallest rotation of ``h`` whose velocity (at vi) clears every relevant robot's cone
    (2d + δ; 2d + 2δ hand-back hysteresis for a moving robot already being avoided) and every
    nearby obstacle's cone. Returns (heading, active, side)."""
    vi, d, margin = prm[PRM_VI], prm[PRM_D], prm[PRM_MARGIN]
    ox, oy = vi * math.cos(h), vi * math.sin(h)
    active = False
    for j in range(rel.shape[0]):
        rad[j] = 2 * d + (2 * margin if (side != 0 and not oinf[j]) else margin)
        if relevant[j] and _on_course(rel[j, 0], rel[j, 1], ox - vel[j, 0], oy - vel[j, 1],
                                      rad[j], False):
            active = True
    if not active:
        return h, False, 0
    h2, _, side2, _ = _clear_heading(h, vi, rel, vel, relevant, side, rad, orel, orad, prm,
                                     offsets, infl, near)
    return h2, True, side2


# -- the paper's avoidance rule as written (spec §4) ----------------------------------------------
@njit(cache=True)
def _paper_avoidance(h, speed_now, pvx, pvy, rel, vel, oinf, relevant, side, partner, prm, tcpa,
                     dist, threat, hold):
    """One partner, collision circle (C, 2d), tangent toward the point A nearer the other
    robot, velocity command (eq 12) within D_v. ``tcpa``, ``dist``, ``threat``, ``hold`` (J,)
    are scratch. Returns (heading, active, side, partner, speed m/s)."""
    vi, d, margin = prm[PRM_VI], prm[PRM_D], prm[PRM_MARGIN]
    vp = _norm(pvx, pvy)
    ox, oy = vi * math.cos(h), vi * math.sin(h)
    nj = rel.shape[0]
    any_threat = False
    best, best_t = 0, INF
    for j in range(nj):
        rvx, rvy = vel[j, 0] - ox, vel[j, 1] - oy
        v2 = rvx * rvx + rvy * rvy
        t = -(rel[j, 0] * rvx + rel[j, 1] * rvy) / v2 if v2 > 1e-12 else 0.0
        dcpa = _norm(rel[j, 0] + rvx * t, rel[j, 1] + rvy * t)
        dist[j] = _norm(rel[j, 0], rel[j, 1])
        tcpa[j] = t
        near = relevant[j] and dist[j] < prm[PRM_AVOID_RANGE] and t > 0
        threat[j] = near and dcpa < 2 * d + margin
        hold[j] = near and dcpa < 2 * d + 2 * margin
        any_threat = any_threat or threat[j]
        if threat[j] and t < best_t:
            best, best_t = j, t
    keep = 0 <= partner < nj and hold[partner]
    if not (keep or any_threat):
        return h, False, 0, -1, vi
    j = partner if keep else best
    tj = tcpa[j]
    pjx, pjy, vjx, vjy = rel[j, 0], rel[j, 1], vel[j, 0], vel[j, 1]
    cx = 0.5 * (ox * tj + pjx + vjx * tj)  # estimated collision point C
    cy = 0.5 * (oy * tj + pjy + vjy * tj)
    radius = 2 * d
    rho = _norm(cx, cy)
    gamma = math.asin(_clip(radius / max(rho, 1e-9), 0.0, 1.0)) if rho > radius else PI / 2
    phi = math.atan2(cy, cx)
    h_plus, h_minus = phi + gamma, phi - gamma
    reach = math.sqrt(max(rho * rho - radius * radius, 0.0))
    to_plus = _norm(reach * math.cos(h_plus) - pjx, reach * math.sin(h_plus) - pjy)
    to_minus = _norm(reach * math.cos(h_minus) - pjx, reach * math.sin(h_minus) - pjy)
    pick = 0 if to_plus <= to_minus else 1  # point A: the tangent point nearer the other robot
    if side == 1:
        pick = 0
    elif side == -1:
        pick = 1
    out_h = _wrap(h_plus if pick == 0 else h_minus)
    out_side = 1 if pick == 0 else -1
    # Velocity command (eq 12's target) when the pair is within D_v.
    speed = vi
    if dist[j] < prm[PRM_VELOCITY_RANGE]:
        vj_n = _norm(vjx, vjy)
        dj = _norm(cx - pjx, cy - pjy)
        moving = vj_n > 1e-6
        t_in = (dj - radius) / max(vj_n, 1e-6) if moving else INF
        t_out = (dj + radius) / max(vj_n, 1e-6) if moving else INF
        v_lo = min(vp + 0.1 * (vi - vp), vi)
        slow_max = (rho - radius) / max(t_out, 1e-6) if t_out > 0 else -INF
        slow_ok = slow_max >= v_lo and not oinf[j]
        fast_min = (rho + radius) / max(t_in, 1e-6) if t_in > 0 else INF
        fast_ok = fast_min <= vi
        cur = speed_now
        slow_v = _clip(cur, v_lo, min(slow_max, vi))
        fast_v = _clip(cur, max(fast_min, v_lo), vi)
        if slow_ok and fast_ok:
            speed = slow_v if abs(slow_v - cur) <= abs(fast_v - cur) else fast_v
        elif slow_ok:
            speed = slow_v
        elif fast_ok:
            speed = fast_v
    return out_h, True, out_side, j, speed


# -- formation robots and obstacles (spec §5) -----------------------------------------------------
@njit(cache=True, inline="always")
def _formation_obstacle_safety(cx, cy, side, rel, vel, orel, orad, prm, offsets, relevant, rad,
                               infl, near):
    """Keep a formation robot's velocity out of the cone of every obstacle within D_obs
    (R_o + d + δ): the smallest rotation, on the remembered ``side`` first. Returns
    (cx, cy, side)."""
    d, margin, orange = prm[PRM_D], prm[PRM_MARGIN], prm[PRM_OBSTACLE_RANGE]
    any_near = False
    for k in range(orel.shape[0]):
        if orad[k] > 0 and _norm(orel[k, 0], orel[k, 1]) - orad[k] - d - margin < orange:
            any_near = True
    if not any_near:
        return cx, cy, 0
    for j in range(rel.shape[0]):
        relevant[j] = False
        rad[j] = 2 * d
    h, active, new_side, sp = _clear_heading(math.atan2(cy, cx), _norm(cx, cy), rel, vel,
                                             relevant, side, rad, orel, orad, prm, offsets,
                                             infl, near)
    if active:
        return sp * math.cos(h), sp * math.sin(h), new_side
    return cx, cy, new_side


# -- the separation filter (last layer of the robust rule) ----------------------------------------
@njit(cache=True, inline="always")
def _separation_filter(cx, cy, rel, orel, orad, prm, grid, e, lim, prx, pry, prey_speed):
    """Keep every contact impossible within one step: each robot closes at most half of the
    remaining gap to a robot, (|Δp| − 2d − ε)/(2 dt), at most (gap − d − ε)/dt toward an
    obstacle, and — with ``PRM_KEEP_OFF_PREY`` (``controller.keep_off_prey`` under enclosure
    capture) — at most (gap − |v_p|·dt − ε)/dt toward the prey at (``prx``, ``pry``) m
    moving at ``prey_speed`` m/s (the prey may close its whole reach). A command that obeys
    passes unchanged; otherwise cyclic projections onto the violated half-planes (capped at
    vi), then the exact candidates (projections onto one constraint line or the vertex of two,
    ``_vertex_candidate``), then the feasible ``grid`` candidate nearest the command, or the
    least violating one. ``e`` (J + K + 1, 2), ``lim`` (J + K + 1,) scratch (the last row:
    the prey; lim = inf when it is not a constraint). Where no command obeys them all, the prey
    row is relaxed just enough for the others to hold (bisection on its limit): robots and
    obstacles come first, and the robot closes on the prey as little as they let it.

    The budget is absolute on purpose: one taken relative to a shared reference velocity (the
    prey's) cancels in a pair's closing speed only if both robots move as commanded, and a
    robot held by a wall or an obstacle does not — measured (9 robots, 8 obstacles, arena):
    731 robot–robot contact onsets in 4 episodes."""
    d, vi, dt = prm[PRM_D], prm[PRM_VI], prm[PRM_DT]
    reach = vi * dt + SEPARATION_EPS  # farther than this, no one step can close the gap
    nj, nk = rel.shape[0], orel.shape[0]
    any_near = False
    for j in range(nj):
        dist = _norm(rel[j, 0], rel[j, 1])
        near = dist - 2 * d < 2 * reach
        any_near = any_near or near
        inv = max(dist, 1e-9)
        e[j, 0], e[j, 1] = rel[j, 0] / inv, rel[j, 1] / inv
        lim[j] = (dist - 2 * d - SEPARATION_EPS) / (2 * dt) if near else INF
    for k in range(nk):
        odist = _norm(orel[k, 0], orel[k, 1])
        ogap = odist - orad[k] - d
        near = orad[k] > 0 and ogap < reach
        any_near = any_near or near
        inv = max(odist, 1e-9)
        e[nj + k, 0], e[nj + k, 1] = orel[k, 0] / inv, orel[k, 1] / inv
        lim[nj + k] = (ogap - SEPARATION_EPS) / dt if near else INF
    q = nj + nk
    pdist = _norm(prx, pry)
    pgap = pdist - prm[PRM_PREY_R] - d - prey_speed * dt
    near = prm[PRM_KEEP_OFF_PREY] > 0 and pgap < reach
    any_near = any_near or near
    inv = max(pdist, 1e-9)
    e[q, 0], e[q, 1] = prx / inv, pry / inv
    lim[q] = (pgap - SEPARATION_EPS) / dt if near else INF
    if not any_near or _worst_slack(cx, cy, e, lim) >= 0:
        return cx, cy
    vx, vy, feasible = _filtered(cx, cy, e, lim, grid, vi)
    if feasible or not lim[q] < INF:
        return vx, vy
    # No command keeps off the robots, the obstacles and the prey at once (a prey running at a
    # robot held by an obstacle): the prey's row gives way only as far as the others force —
    # the least closing they allow, bisected (not the command's own: it may run at the prey).
    lo, lim[q] = lim[q], INF
    vx, vy, feasible = _filtered(cx, cy, e, lim, grid, vi)
    if not feasible:
        return vx, vy
    hi = vi  # |v| ≤ vi: a row allowing vi closing binds nothing
    for _ in range(PREY_RELAX_STEPS):
        mid = 0.5 * (lo + hi)
        lim[q] = mid
        wx, wy, ok = _filtered(cx, cy, e, lim, grid, vi)
        if ok:
            hi, vx, vy = mid, wx, wy
        else:
            lo = mid
    return vx, vy


@njit(cache=True, inline="always")
def _filtered(cx, cy, e, lim, grid, vi):
    """``_separation_filter``'s search for constraints ``e``/``lim``: (vx, vy m/s, feasible
    within PROJECTION_TOL)."""
    vx, vy = cx, cy
    for _ in range(PROJECTION_SWEEPS):
        for q in range(lim.shape[0]):
            excess = vx * e[q, 0] + vy * e[q, 1] - lim[q]
            if excess > 0:
                vx -= excess * e[q, 0]
                vy -= excess * e[q, 1]
    scale = min(1.0, vi / max(_norm(vx, vy), 1e-12))
    vx, vy = vx * scale, vy * scale
    # A projection lands on its constraint's line, where rounding alone decides the sign of the
    # slack: without the tolerance an ulp would send the row to the coarse grid below.
    if _worst_slack(vx, vy, e, lim) >= -PROJECTION_TOL:
        return vx, vy, True
    # Exact candidates next: the command projected onto one constraint line, or onto the
    # vertex of two (both active), capped at vi; the feasible one nearest the command. Cyclic
    # projections converge slowly in a narrow wedge — a joining robot between two ring robots
    # ahead of it — and the grid's 0.5 m/s speed steps then cost it its approach.
    vx, vy = _vertex_candidate(cx, cy, e, lim, vi)
    if not math.isnan(vx):
        return vx, vy, True
    # Grid fallback: the feasible candidate nearest the command, else the least violating one
    # (the command itself first, then speeds × headings).
    best_cost, best_c = INF, -1
    best_w, best_wc = _worst_slack(cx, cy, e, lim), -1
    for g in range(grid.shape[0]):
        w = _worst_slack(grid[g, 0], grid[g, 1], e, lim)
        if w >= 0:
            cost = _norm(grid[g, 0] - cx, grid[g, 1] - cy)
            if cost < best_cost:
                best_cost, best_c = cost, g
        elif w > best_w:
            best_w, best_wc = w, g
    pick = best_c if best_c >= 0 else best_wc
    if pick < 0:
        return cx, cy, False
    return grid[pick, 0], grid[pick, 1], best_c >= 0


@njit(cache=True, inline="always")
def _vertex_candidate(cx, cy, e, lim, vi):
    """The feasible velocity nearest (cx, cy) among: its projection onto each finite
    constraint's line and the vertex of each pair of them, each capped at ``vi`` (m/s);
    (nan, nan) if none is feasible (within PROJECTION_TOL). Every constraint has lim ≥ 0
    where the gaps are open, so the cap keeps a feasible point feasible."""
    q = lim.shape[0]
    best, bx, by = INF, math.nan, math.nan
    for a in range(q):
        if not lim[a] < INF:
            continue
        for b in range(a, q):
            if not lim[b] < INF:
                continue
            if b == a:
                excess = cx * e[a, 0] + cy * e[a, 1] - lim[a]
                if excess <= 0:
                    continue
                vx, vy = cx - excess * e[a, 0], cy - excess * e[a, 1]
            else:
                det = e[a, 0] * e[b, 1] - e[a, 1] * e[b, 0]
                if abs(det) < 1e-9:
                    continue
                vx = (lim[a] * e[b, 1] - lim[b] * e[a, 1]) / det
                vy = (e[a, 0] * lim[b] - e[b, 0] * lim[a]) / det
            f = min(1.0, vi / max(_norm(vx, vy), 1e-12))
            vx, vy = vx * f, vy * f
            cost = _norm(vx - cx, vy - cy)
            if cost < best and _worst_slack(vx, vy, e, lim) >= -PROJECTION_TOL:
                best, bx, by = cost, vx, vy
    return bx, by


@njit(cache=True, inline="always")
def _worst_slack(vx, vy, e, lim):
    """min over constraints of (allowed closing − actual closing), m/s: ≥ 0 = fine."""
    w = INF
    for q in range(lim.shape[0]):
        w = min(w, lim[q] - (vx * e[q, 0] + vy * e[q, 1]))
    return w


@njit(cache=True)
def clear_heading_rows(heading, speed, rel, vel, relevant, rad, side, orel, orad, prm, offsets,
                       out_heading, out_speed, out_side, out_active):
    """``_clear_heading`` over R rows: another strategy's desired headings through the robust
    rule's cone search (``core.steering.robust_clear``). Movers ``rel``/``vel`` (R, J, 2) with
    cone radii ``rad`` (R, J), obstacles ``orel``/``orad``."""
    nk = orel.shape[1]
    infl = np.empty(nk)
    near = np.zeros(nk, np.bool_)
    for r in range(heading.shape[0]):
        h, active, s, sp = _clear_heading(heading[r], speed[r], rel[r], vel[r], relevant[r],
                                          side[r], rad[r], orel[r], orad[r], prm, offsets,
                                          infl, near)
        out_heading[r], out_speed[r], out_side[r], out_active[r] = h, sp, s, active
