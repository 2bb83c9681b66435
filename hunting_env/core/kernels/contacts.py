"""Contact resolution after the motion of a step, and the prey's surface contacts.

Robots that ended a step overlapping each other are pushed apart and every robot is projected
onto free space (``_resolve_world``: rounds of both, ``RESOLVE_ROUNDS``, more for a jam, robots
sent back to their starts if it stays); free space is exact (``_project_free``, see the section
comment). Also the event pass's surface contacts from the sweep's log (``surface_contacts``):
the prey's obstacles and walls (``prey_surface_contacts``) and the robots' walls
(``robot_wall_contacts``), both by one onset rule (``_surface_onsets``), and the exact onset of
a robot–obstacle contact (``exact_obstacle_onset``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .sweep import _wall_line
from .util import RESOLVE_TOL

RESOLVE_ROUNDS = 32
"""Rounds of (robot pairs apart, then every robot into free space) at most per step."""
RESOLVE_JAM_ROUNDS = 96
"""More rounds at most where the RESOLVE_ROUNDS left a violation (a jam), before robots go back
to their starts (the jams of the recorded trajectories, tests/data, settle within 115 rounds in
all: none goes back)."""
# -- contact resolution ---------------------------------------------------------------------
# Free space for a disc of radius r: outside every obstacle inflated by r, inside the arena
# shrunk by r. Its boundary is made of circle arcs and wall segments, so the nearest free point
# to a body that ended a step outside it is either the foot of the perpendicular on one circle
# or wall, or a corner where two of them meet (circle–circle, circle–wall, wall–wall): trying
# all of them and keeping the nearest free one is an exact projection, also where obstacles
# overlap or touch a wall (a robot pushed out of an obstacle into a wall slides along the wall
# to where the obstacle ends, instead of being clamped back inside it).


@njit(cache=True, inline="always")
def _free(x, y, op, orad, r, arena, has_arena):
    """(x, y) is free for a disc of radius r, within RESOLVE_TOL."""
    if has_arena and not (arena[0] + r - RESOLVE_TOL <= x <= arena[2] - r + RESOLVE_TOL
                          and arena[1] + r - RESOLVE_TOL <= y <= arena[3] - r + RESOLVE_TOL):
        return False
    for k in range(op.shape[0]):
        if orad[k] > 0.0:
            dx, dy = x - op[k, 0], y - op[k, 1]
            lim = orad[k] + r - RESOLVE_TOL
            if dx * dx + dy * dy < lim * lim:
                return False
    return True


@njit(cache=True)  # the rare path: a call, not inlined at its 20 sites (compile time)
def _better(cx, cy, px, py, best, bx, by, op, orad, r, arena, has_arena):
    """Keep candidate (cx, cy) if it is free and nearer to (px, py) than the best so far."""
    dd = (cx - px) ** 2 + (cy - py) ** 2
    if dd < best and _free(cx, cy, op, orad, r, arena, has_arena):
        return dd, cx, cy
    return best, bx, by


@njit(cache=True)
def _project_free(p, op, orad, r, arena, has_arena, fallback):
    """Move the disc at ``p`` (2,) to the nearest free point (see above); True if it moved.

    Where no candidate is free — only possible when free space is empty around the body, i.e.
    it started the step somewhere infeasible — the body goes back to ``fallback`` (its position
    at the step's start) instead of being left deep inside an obstacle or thrown far away.
    """
    px, py = p[0], p[1]
    if _free(px, py, op, orad, r, arena, has_arena):
        return False
    best, bx, by = np.inf, px, py
    m = op.shape[0]
    lx, ly, hx, hy = arena[0] + r, arena[1] + r, arena[2] - r, arena[3] - r
    for k in range(m):
        if not orad[k] > 0.0:
            continue
        rk = orad[k] + r
        dx, dy = px - op[k, 0], py - op[k, 1]
        dd = math.sqrt(dx * dx + dy * dy)
        if dd > 1e-12:
            ux, uy = dx / dd, dy / dd
        else:
            ux, uy = 1.0, 0.0
        best, bx, by = _better(op[k, 0] + rk * ux, op[k, 1] + rk * uy, px, py, best, bx, by,
                               op, orad, r, arena, has_arena)
        for q in range(k + 1, m):  # circle–circle corners
            if not orad[q] > 0.0:
                continue
            rq = orad[q] + r
            ex, ey = op[q, 0] - op[k, 0], op[q, 1] - op[k, 1]
            dist = math.sqrt(ex * ex + ey * ey)
            if dist < 1e-12 or dist > rk + rq or dist < abs(rk - rq):
                continue
            a = (rk * rk - rq * rq + dist * dist) / (2.0 * dist)
            hh = math.sqrt(max(rk * rk - a * a, 0.0))
            mx, my = op[k, 0] + a * ex / dist, op[k, 1] + a * ey / dist
            for sgn in (-1.0, 1.0):
                best, bx, by = _better(mx - sgn * hh * ey / dist, my + sgn * hh * ex / dist,
                                       px, py, best, bx, by, op, orad, r, arena, has_arena)
        if has_arena:  # circle–wall corners
            for wall in range(4):
                c = (lx, hx, ly, hy)[wall]
                off = c - (op[k, 0] if wall < 2 else op[k, 1])
                if abs(off) > rk:
                    continue
                hw = math.sqrt(rk * rk - off * off)
                for sgn in (-1.0, 1.0):
                    if wall < 2:
                        cx, cy = c, op[k, 1] + sgn * hw
                    else:
                        cx, cy = op[k, 0] + sgn * hw, c
                    best, bx, by = _better(cx, cy, px, py, best, bx, by, op, orad, r, arena,
                                           has_arena)
    if has_arena:  # the walls' feet and the arena's corners
        qx, qy = min(max(px, lx), hx), min(max(py, ly), hy)  # p clamped into the box
        for cx, cy in ((qx, qy), (lx, qy), (hx, qy), (qx, ly), (qx, hy), (lx, ly), (lx, hy),
                       (hx, ly), (hx, hy)):
            best, bx, by = _better(cx, cy, px, py, best, bx, by, op, orad, r, arena, has_arena)
    if best == np.inf:
        p[0], p[1] = fallback[0], fallback[1]
    else:
        p[0], p[1] = bx, by
    return True


@njit(cache=True, inline="always")
def _clear_of_obstacles(x, y, op, orad, b, r):
    """(x, y) is outside every obstacle of world b inflated by r (within RESOLVE_TOL)."""
    for k in range(op.shape[1]):
        if orad[b, k] > 0.0:
            dx, dy = x - op[b, k, 0], y - op[b, k, 1]
            lim = orad[b, k] + r - RESOLVE_TOL
            if dx * dx + dy * dy < lim * lim:
                return False
    return True


@njit(cache=True, inline="always")
def _free_b(x, y, op, orad, b, r, arena, has_arena):
    """``_free`` for world b of batched obstacle arrays (no array views on the hot path)."""
    if has_arena and not (arena[0] + r - RESOLVE_TOL <= x <= arena[2] - r + RESOLVE_TOL
                          and arena[1] + r - RESOLVE_TOL <= y <= arena[3] - r + RESOLVE_TOL):
        return False
    return _clear_of_obstacles(x, y, op, orad, b, r)


@njit(cache=True)
def _to_send_back(b, rp, op, orad, d, arena, has_arena, back, send):
    """Mark in ``send`` the robots of world b that a violation sends back to their starts:
    a robot not free of obstacles and walls, and of a pair closer than 2d the one with the
    higher index (the paper's priority order: the lower index keeps its place), or the lower
    one if the higher is back already (``back``; both within RESOLVE_TOL). True if any."""
    n = rp.shape[1]
    sep_in2 = (2.0 * d - RESOLVE_TOL) ** 2
    for i in range(n):
        send[i] = not back[i] and not _free_b(rp[b, i, 0], rp[b, i, 1], op, orad, b, d,
                                              arena, has_arena)
    for i in range(n):
        for j in range(i + 1, n):
            dx, dy = rp[b, j, 0] - rp[b, i, 0], rp[b, j, 1] - rp[b, i, 1]
            if dx * dx + dy * dy < sep_in2:
                if not back[j]:
                    send[j] = True
                elif not back[i]:
                    send[i] = True
    return send.any()


@njit(cache=True)  # the rare path: a call, not inlined into step_physics
def _violated(b, rp, op, orad, d, arena, has_arena):
    """Whether world b has a violation: a robot inside an obstacle or a wall, or a pair closer
    than 2d (beyond RESOLVE_TOL)."""
    n = rp.shape[1]
    return _to_send_back(b, rp, op, orad, d, arena, has_arena, np.zeros(n, dtype=np.bool_),
                         np.zeros(n, dtype=np.bool_))


@njit(cache=True)  # the rare path: a call, not inlined into step_physics
def _send_back(b, rp, op, orad, d, arena, has_arena, rpath):
    """Robots of world b go back to their positions at the step's start (``rpath[b, 0]``), as
    ``_to_send_back`` marks them, until no violation is left. Each pass sends at least one more
    robot back or ends, so it ends within N passes; when it ends every violation left has all
    its robots at their starts — none, if the step started valid (the previous step's end, or a
    reset: placement keeps every body clear)."""
    n = rp.shape[1]
    back = np.zeros(n, dtype=np.bool_)
    send = np.zeros(n, dtype=np.bool_)
    _to_send_back(b, rp, op, orad, d, arena, has_arena, back, send)
    while send.any():
        for i in range(n):
            if send[i]:
                rp[b, i, 0], rp[b, i, 1] = rpath[b, 0, i, 0], rpath[b, 0, i, 1]
                back[i] = True
        _to_send_back(b, rp, op, orad, d, arena, has_arena, back, send)


@njit(cache=True, inline="always")
def _resolve_world(b, rp, pp, op, orad, d, prey_r, arena, has_arena, rpath, ppath):
    """Contacts of world b after its motion, in place. Rounds of (overlapping robots pushed
    apart equally, pair by pair, Gauss–Seidel; then every robot projected into free space)
    until one moves nothing — the usual case, within RESOLVE_ROUNDS rounds; its result has no
    violation. A jam (robots pressed together against obstacles or walls) may not settle in
    RESOLVE_ROUNDS: its result is kept if it has no violation (``_violated``), else up to
    RESOLVE_JAM_ROUNDS more rounds follow, and if they do not settle either (e.g. two robots
    driven into a pocket that holds one) robots go back to their starts, the higher index of a
    pair first, until no violation is left. So after every step that started valid no robot
    is inside an obstacle or a wall and no pair is closer than 2d (both within RESOLVE_TOL).

    The motion reaching here is already swept (``step_physics``): bodies stopped at the
    obstacles and walls they met, so what is left to resolve is robots pressed into each other
    (and pushed by that into a surface), and rounding. Only positions change: headings and
    speeds stay the drive's (as for a robot held by a wall), and the swept paths ``rpath``
    stay the motion before resolution, on which ``update_events`` finds the step's contacts;
    its end-of-step tests use the resolved positions. The prey is projected into free space too
    (a body with no free point at all goes back to its start, ``rpath[b, 0]``,
    ``ppath[b, 0]``). Robots neither push nor stop at the prey: touching the prey is the
    capture event of the paper's model (found on the swept paths at its exact time;
    ``capture='contact'`` ends the episode there), not a collision to resolve, so a robot may
    end a step inside the prey's disc — never unrecorded (``t_contact``)."""
    n = rp.shape[1]
    two_d = 2.0 * d
    sep_in2 = (two_d - RESOLVE_TOL) ** 2
    done = False
    for k in range(RESOLVE_ROUNDS + RESOLVE_JAM_ROUNDS):
        if k == RESOLVE_ROUNDS and not _violated(b, rp, op, orad, d, arena, has_arena):
            done = True  # unsettled but without violation: kept as it is
            break
        moved = False
        for i in range(n):
            for j in range(i + 1, n):
                dx, dy = rp[b, j, 0] - rp[b, i, 0], rp[b, j, 1] - rp[b, i, 1]
                dd2 = dx * dx + dy * dy
                if dd2 < sep_in2:
                    dd = math.sqrt(dd2)
                    moved = True
                    if dd > 1e-12:
                        ux, uy = dx / dd, dy / dd
                    else:  # coincident: a fixed direction keeps it deterministic
                        ux, uy = 1.0, 0.0
                    f = 0.5 * (two_d - dd)
                    rp[b, i, 0] -= f * ux
                    rp[b, i, 1] -= f * uy
                    rp[b, j, 0] += f * ux
                    rp[b, j, 1] += f * uy
        for i in range(n):
            if not _free_b(rp[b, i, 0], rp[b, i, 1], op, orad, b, d, arena, has_arena):
                _project_free(rp[b, i], op[b], orad[b], d, arena, has_arena, rpath[b, 0, i])
                moved = True
        if not moved:
            done = True
            break
    if not done:
        _send_back(b, rp, op, orad, d, arena, has_arena, rpath)
    if not _free_b(pp[b, 0], pp[b, 1], op, orad, b, prey_r, arena, has_arena):
        _project_free(pp[b], op[b], orad[b], prey_r, arena, has_arena, ppath[b, 0])


@njit(cache=True, inline="always")
def _surface_onsets(x, y, r, op, orad, b, arena, has_arena, dt, touch, contact, q_first):
    """Surface contact onsets of one body of world b, a disc of radius r ending the step at
    (x, y): the one onset rule of the sweep's contact log, for the prey's obstacles and walls
    and the robots' walls alike. Surfaces q = ``q_first`` … M+3 (obstacle q < M, wall M + w:
    x_min, x_max, y_min, y_max): an onset is a touch this step (``touch`` (M+4,): the body's
    row of ``step_physics``'s log, s after the step's start, exact; inf: none), or an end
    RESOLVE_TOL inside the surface without one (put out of it at the end: a bad start), of a
    surface the body was not resting on at the end of the last step (``contact`` (M+4 −
    ``q_first``,) bool, index q − ``q_first``; then set to the end of this step: within
    RESOLVE_TOL of it). Returns (obstacle onsets, the first one's time, wall onsets, the first
    one's time), times s after the step's start (inf: none)."""
    m = op.shape[1]
    n_o, first_o, n_w, first_w = 0, np.inf, 0, np.inf
    for q in range(q_first, m + 4):
        c = q - q_first
        if q < m:
            if not orad[b, q] > 0.0:
                contact[c] = False
                continue
            ex, ey = x - op[b, q, 0], y - op[b, q, 1]
            gap = math.sqrt(ex * ex + ey * ey) - orad[b, q] - r
        elif has_arena:
            axis, pos, out = _wall_line(q - m, r, arena)
            gap = out * (pos - (x if axis == 0 else y))
        else:
            contact[c] = False
            continue
        t = touch[q]
        if t == np.inf and gap < -RESOLVE_TOL:  # put out of it at the end (a bad start)
            t = dt
        if t < np.inf and not contact[c]:
            if q < m:
                n_o += 1
                first_o = min(first_o, t)
            else:
                n_w += 1
                first_w = min(first_w, t)
        contact[c] = gap <= RESOLVE_TOL
    return n_o, first_o, n_w, first_w


@njit(cache=True, inline="always")
def _fold_first(t_first, b, t0, first):
    """``t_first[b]`` = t0 + first if it is still NaN and ``first`` < inf (an episode's first
    onset, s since reset)."""
    if first < np.inf and math.isnan(t_first[b]):
        t_first[b] = t0 + first


@njit(cache=True)
def prey_surface_contacts(pp, op, orad, prey_r, arena, has_arena, time, dt, touch, contact,
                          obst_coll, t_ocoll, wall_coll, t_wcoll):
    """Fold one step's prey–obstacle and prey–wall contacts into the metrics of B worlds (in
    place), as ``update_events`` does for robots and obstacles (``_surface_onsets``: an onset
    is a touch of a surface this step, ``touch`` (B, M+4): ``step_physics``'s ``out_ptouch``,
    that the prey was not resting on at the end of the last step, ``contact`` (B, M+4) bool).
    Counts in ``obst_coll`` / ``wall_coll`` (B,), the first onset's time (s since reset) in
    ``t_ocoll`` / ``t_wcoll`` (B,) if still NaN. ``time`` (B,): the step's end (s)."""
    for b in range(pp.shape[0]):
        t0 = time[b] - dt
        n_o, first_o, n_w, first_w = _surface_onsets(pp[b, 0], pp[b, 1], prey_r, op, orad, b,
                                                     arena, has_arena, dt, touch[b],
                                                     contact[b], 0)
        obst_coll[b] += n_o
        wall_coll[b] += n_w
        _fold_first(t_ocoll, b, t0, first_o)
        _fold_first(t_wcoll, b, t0, first_w)


@njit(cache=True)
def robot_wall_contacts(rp, op, orad, d, arena, has_arena, time, dt, rtouch, wcontact,
                        wall_coll, t_wcoll):
    """Fold one step's robot–wall contacts into the metrics of B worlds (in place), by the
    prey's rule (``_surface_onsets``): an onset is robot i touching wall w this step
    (``rtouch[b, i, M + w]``, ``step_physics``'s ``out_rtouch`` (B, N, M+4), exact) while it
    was not resting on it at the end of the last step (``wcontact`` (B, N, 4) bool, then set
    to the end of this one), each robot × wall on its own; ``rp`` (B, N, 2): the resolved end
    positions, ``d`` the robot radius (m). Counts in ``wall_coll`` (B,), the episode's first
    onset (s since reset) in ``t_wcoll`` (B,) if still NaN. ``time`` (B,): the step's end
    (s). Nothing without an arena (``has_arena`` False: no wall, every state False)."""
    m = op.shape[1]
    for b in range(rp.shape[0]):
        t0 = time[b] - dt
        first = np.inf
        for i in range(rp.shape[1]):
            _, _, n_w, first_w = _surface_onsets(rp[b, i, 0], rp[b, i, 1], d, op, orad, b,
                                                 arena, has_arena, dt, rtouch[b, i],
                                                 wcontact[b, i], m)
            wall_coll[b] += n_w
            first = min(first, first_w)
        _fold_first(t_wcoll, b, t0, first)


@njit(cache=True)
def surface_contacts(pp, op, orad, prey_r, arena, has_arena, time, dt, ptouch, pcontact,
                     obst_coll, t_ocoll, wall_coll, t_wcoll, rp, d, rtouch, rcontact, t_rcoll,
                     rwcontact, rwall_coll, t_rwcoll, out_first, out_before):
    """The sweep's contact log folded into the metrics of B worlds, before the event pass of
    the step: the prey's contacts (``prey_surface_contacts``, all arguments up to
    ``t_wcoll``); the robots' wall contacts (``robot_wall_contacts``: robots at ``rp`` of
    radius ``d``, ``rwcontact`` (B, N, 4), counts ``rwall_coll``, first time ``t_rwcoll``);
    and for the robots' obstacles ``out_first`` (B,): the earliest exact time (s after the
    step's start; inf: none) at which a robot touched an obstacle it was not resting on at the
    end of the last step (``rcontact`` (B, N, M), the metrics' ``obstacle_contact`` before the
    event pass updates it), from ``rtouch`` (``step_physics``'s ``out_rtouch`` (B, N, M+4)),
    with ``out_before`` (B,) = ``t_rcoll`` (the first robot–obstacle onset's time so far) for
    ``exact_obstacle_onset``. The event pass finds robot–obstacle onsets on the sub-step points,
    where a body stopped or sliding within a sub-step is not at constant velocity: it counts
    the onset, its time comes from here."""
    prey_surface_contacts(pp, op, orad, prey_r, arena, has_arena, time, dt, ptouch, pcontact,
                          obst_coll, t_ocoll, wall_coll, t_wcoll)
    robot_wall_contacts(rp, op, orad, d, arena, has_arena, time, dt, rtouch, rwcontact,
                        rwall_coll, t_rwcoll)
    for b in range(rtouch.shape[0]):
        first = np.inf
        for i in range(rtouch.shape[1]):
            for q in range(rcontact.shape[2]):
                if rtouch[b, i, q] < first and not rcontact[b, i, q]:
                    first = rtouch[b, i, q]
        out_first[b] = first
        out_before[b] = t_rcoll[b]


@njit(cache=True)
def exact_obstacle_onset(t_before, t_ocoll, first, time, dt):
    """Where the event pass timed the episode's first robot–obstacle onset this step
    (``t_ocoll`` (B,) s, NaN in ``t_before``) and the sweep has its exact time (``first``, from
    ``surface_contacts``), keep the exact one. ``time`` (B,): the step's end (s)."""
    for b in range(t_ocoll.shape[0]):
        if math.isnan(t_before[b]) and not math.isnan(t_ocoll[b]) and first[b] < np.inf:
            t_ocoll[b] = time[b] - dt + first[b]
