"""Compiled scripted prey models (core/prey.py's laws, spec §6): one world per iteration.

Why compiled: the Apollonius search evaluates 48 headings × N discs × (walls, obstacles) per
world; as NumPy that was (B, 48, N) temporaries and a dozen passes over them each step — it
alone held a B = 4096 ``Predators`` batch below VMAS's speed (benchmarks/). Here each world runs
the same scalar formulas, in the same arithmetic order, in one loop. ``prey_params`` packs a
configuration's parameters (``PP_*`` indices, the model's ``PREY_CODES`` code);
``core/prey.py`` (``PreyHeadings``) runs ``prey_heading_batch`` through ``threads``.

With ``prey_avoid_surfaces`` every model's heading then passes one safety layer
(``_keep_off_surfaces``): a heading whose path would bring the prey's disc onto an obstacle or a
wall within the look-ahead (``avoid_lookahead``) becomes the nearest reachable one that does
not (see there); with ``prey_avoid_robots`` the same layer keeps it off the robots, each moving
on at its velocity, over the step and ``robot_lookahead``.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .guidance_avoid import obstacle_deflection_row
from .observe import _nearest
from .ring import _gap_pair
from .util import INF, TWO_PI, _norm, _wrap, borrowed

PREY_MARGIN = 0.2  # m added to obstacle radius + prey radius when the prey steers around them
JINK_AMPLITUDE = math.pi / 6
"""rad: the jink prey swings its heading this far either side of the gap bisector."""
BREAKOUT_LEAD = 0.5
"""The breakout prey extrapolates each approaching robot over this fraction of its time to
arrive (|p_j − p_p| / vi): the gap as it will be when the prey slips through it. (Measured at
vp/vi = 0.9: 0.25 and 1.0 both make a weaker prey.)"""

(PREY_STRAIGHT, PREY_SINUSOID, PREY_TURN, PREY_APOLLONIUS, PREY_REPULSIVE, PREY_GAP, PREY_JINK,
 PREY_BREAKOUT) = range(8)
PREY_CODES = {"straight": PREY_STRAIGHT, "sinusoid": PREY_SINUSOID, "turn": PREY_TURN,
              "apollonius": PREY_APOLLONIUS, "repulsive": PREY_REPULSIVE, "gap": PREY_GAP,
              "jink": PREY_JINK, "breakout": PREY_BREAKOUT}

# Indices into the parameter array.
(PP_VP, PP_VI, PP_PREY_R, PP_DT, PP_AMP, PP_FREQ, PP_TURN, PP_OBSTACLE_RANGE,
 PP_JINK_PERIOD, PP_AVOID, PP_TURN_STEP, PP_LOOKAHEAD, PP_K_OBS, PP_SAGITTA, PP_AVOID_ROBOTS,
 PP_ROBOT_R, PP_ROBOT_LOOKAHEAD) = range(17)
N_PP = 17

AVOID_CLEARANCE = 1e-3
"""m added to the prey's radius by the surface-avoidance layer: a path that only grazes a
surface (to rounding) counts as blocked."""
AVOID_CANDIDATES = 33
"""Turns the surface-avoidance layer tries when the desired heading is blocked: evenly spaced
over the reachable ±prey_turn_rate·dt (odd: "no turn" is one)."""
AVOID_MAX_TURN = math.pi - 1e-6
"""rad: the largest turn the layer tries in one step (a turn rate·dt of π or more reaches every
heading; exactly ±π would be the same heading, turned either way)."""
AVOID_ROBOT_MARGIN = 0.05
"""m added to the prey's and a robot's radii by the layer's robot check (``_robot_contact``): a
robot's velocity over the coming step is guessed from its last one, and the controller may
change it (measured: 4 mm in a step along a wall, enough to turn a grazing miss into a touch)."""
ESCAPE_HEADINGS = 48
"""Headings (evenly over the full turn, from the current one: 7.5° apart) the
surface-avoidance layer measures when no reachable turn is free: the prey turns at its limit
toward the free one nearest its own heading (the longest run, with none free)."""


def avoid_lookahead(prey_speed: float, prey_turn_rate: float, dt: float) -> float:
    """L (m): how far past this step's path the surface-avoidance layer needs a heading free,
    (1 + √2)·vp/ω_max + vp·dt.

    Why: the prey turns on exact arcs of radius R = vp/ω_max at its limit (the world spreads
    the turn over the step). A flat wall alone needs L ≥ R: heading at it α off its normal, a
    free ray of length R puts it R cos α ≥ R (1 − sin α) away, what the turning circle advances
    toward it before the prey runs parallel. The arena's corners need more: run into one along
    its bisector, the prey must turn 3π/4 to get out, and that circle reaches (1 + 1/√2)·R
    toward the far wall, which the ray along the bisector meets √2 times farther away — so
    it must see the wall at (√2 + 1)·R. One step more (vp·dt) because the layer decides once
    per step. (Measured, 4 robots, the v2 grid: with L = R + vp·dt the prey still met the
    walls in a third of the arena cells, nearly all in corners.)"""
    return (1.0 + math.sqrt(2.0)) * prey_speed / prey_turn_rate + prey_speed * dt


def robot_lookahead(prey_speed: float, prey_turn_rate: float, dt: float, contact: float
                    ) -> float:
    """L_r (m): how far past this step's chord the surface-avoidance layer looks for robots,
    √(2Rρ + ρ²) + vp·dt with R = vp/ω_max and ρ = ``contact`` + AVOID_ROBOT_MARGIN (the
    prey's and a robot's radii).

    Why: a robot held still dead ahead must be seen where turning away at the limit still
    clears it — the turning circle of radius R clears a disc of radius ρ at distance D ahead
    iff (R + ρ)² ≤ R² + D², i.e. D ≥ √(2Rρ + ρ²) — plus one step because the layer decides
    once per step. Checked with the one-chord test alone, a prey at vp/vi = 0.95 (R = 1.8 m)
    still ran into the robots an obstacle or a wall held (the v2 grid's remaining touches).
    Shorter than the surfaces' look-ahead: a robot's course over it is a guess (its velocity
    kept), so farther robots would only bend the prey's path for nothing."""
    rho = contact + AVOID_ROBOT_MARGIN
    turn_radius = prey_speed / prey_turn_rate
    return math.sqrt(2.0 * turn_radius * rho + rho * rho) + prey_speed * dt


@lru_cache(maxsize=64)  # configs are frozen and hashable; the arrays are only read
def prey_params(cfg) -> tuple[np.ndarray, int, np.ndarray, bool, int]:
    """(parameters, model code, arena (4,), has_arena, Apollonius headings) of ``cfg``."""
    prm = np.empty(N_PP)
    prm[PP_VP] = cfg.prey_speed
    prm[PP_VI] = cfg.robot_speed
    prm[PP_PREY_R] = cfg.prey_radius
    prm[PP_DT] = cfg.dt
    prm[PP_AMP] = cfg.sinusoid_amplitude
    prm[PP_FREQ] = cfg.sinusoid_frequency
    prm[PP_TURN] = cfg.turn_rate
    prm[PP_OBSTACLE_RANGE] = cfg.controller.obstacle_range
    # T = 4A/ω_max: half a period swings the heading from −A to +A at the turn limit.
    prm[PP_JINK_PERIOD] = 4 * JINK_AMPLITUDE / cfg.prey_turn_rate
    prm[PP_AVOID] = 1.0 if cfg.prey_avoid_surfaces else 0.0
    # Under contact capture a touch is the robots' goal, not a contact to avoid (as the
    # controller's keep_off_prey): the prey keeps off the robots only under enclosure capture.
    prm[PP_AVOID_ROBOTS] = 1.0 if cfg.prey_avoid_robots and cfg.capture == "enclosure" else 0.0
    prm[PP_ROBOT_R] = cfg.robot_radius
    prm[PP_ROBOT_LOOKAHEAD] = robot_lookahead(cfg.prey_speed, cfg.prey_turn_rate, cfg.dt,
                                              cfg.prey_radius + cfg.robot_radius)
    turn = min(cfg.prey_turn_rate * cfg.dt, AVOID_MAX_TURN)  # rad: what the layer tries
    prm[PP_TURN_STEP] = turn
    prm[PP_LOOKAHEAD] = avoid_lookahead(cfg.prey_speed, cfg.prey_turn_rate, cfg.dt)
    prm[PP_K_OBS] = cfg.obs_obstacles
    # m: the bulge of the step's arc at that turn over its chord, R (1 − cos(T/2)) with
    # R = vp dt / T, as 2 vp dt sin²(T/4) / T (0 without a turn: a chord is the path).
    step = cfg.prey_speed * cfg.dt
    prm[PP_SAGITTA] = 2.0 * step * math.sin(0.25 * turn) ** 2 / turn if turn > 0.0 else 0.0
    arena = np.zeros(4) if cfg.arena is None else np.asarray(cfg.arena, dtype=float)
    return prm, PREY_CODES[cfg.prey], arena, cfg.arena is not None, cfg.apollonius_headings


@njit(cache=True, inline="always")
def _ray_exit(px, py, ux, uy, arena, has_arena, r):
    """Distance (m) from (px, py) along (ux, uy) before the prey's disc meets the arena wall."""
    if not has_arena:
        return INF
    x0, y0, x1, y1 = arena[0], arena[1], arena[2], arena[3]
    tx = (x1 - r - px) / ux if ux > 0 else ((x0 + r - px) / ux if ux < 0 else INF)
    ty = (y1 - r - py) / uy if uy > 0 else ((y0 + r - py) / uy if uy < 0 else INF)
    return max(min(tx, ty), 0.0)


@njit(cache=True, inline="always")
def _ray_obstacles(ux, uy, ow):
    """Distance (m) along (ux, uy) before the prey's disc (radius + margin) meets an obstacle;
    ``ow`` (M, 4): each obstacle's offset w from the prey, |w|² and (R_o + r + margin)²."""
    t = INF
    for m in range(ow.shape[0]):
        proj = ux * ow[m, 0] + uy * ow[m, 1]
        disc = proj * proj - ow[m, 2] + ow[m, 3]
        if disc > 0 and proj > 0:
            t = min(t, max(proj - math.sqrt(max(disc, 0.0)), 0.0))
    return t


@njit(cache=True, inline="always")
def _robot_contact(px, py, dx, dy, t0, span, pr, rv, prm):
    """The fraction s ∈ [0, 1] of a straight leg of the prey's path — from (``px``, ``py``) m
    at time ``t0`` s after this step's start, by (``dx``, ``dy``) m over ``span`` s — at which
    its disc first comes within touching distance of a robot's (radii + AVOID_ROBOT_MARGIN +
    the arc's sagitta), each robot keeping its velocity ``rv`` (N, 2) m/s from ``pr`` (N, 2)
    m; 2.0 if it never does. Swept exactly (the relative segment against the disc); a pair
    already that close counts (s = 0) only while it still closes: a prey touching a robot may
    always move away."""
    reach = prm[PP_PREY_R] + prm[PP_ROBOT_R] + AVOID_ROBOT_MARGIN + prm[PP_SAGITTA]
    first = 2.0
    for j in range(pr.shape[0]):
        wx, wy = px - (pr[j, 0] + rv[j, 0] * t0), py - (pr[j, 1] + rv[j, 1] * t0)
        ex, ey = dx - rv[j, 0] * span, dy - rv[j, 1] * span
        closing = wx * ex + wy * ey  # < 0: the relative path heads toward the robot
        if closing >= 0.0:
            continue
        ee = ex * ex + ey * ey
        c = wx * wx + wy * wy - reach * reach
        if c <= 0.0:
            return 0.0
        disc = closing * closing - ee * c  # |w + s e|² = reach²: ee s² + 2 closing s + c = 0
        if disc > 0.0:
            s = (-closing - math.sqrt(disc)) / ee
            if s <= 1.0:
                first = min(first, s)
    return first


@njit(cache=True, inline="always")
def _path_run(px, py, ph, delta, prm, arena, has_arena, ow, oq, cnt, pr, rv):
    """(free length m, free, robot run m) of the prey's path if it turns by ``delta`` rad this
    step: the step's chord (the exact arc's, the disc widened by the largest arc's sagitta, as
    the world moves it), then the ray along the new heading ph + delta from the chord's end, for the
    look-ahead. ``ow`` (cnt, 4): the observed obstacles (``_ray_obstacles``, radii widened by
    the sagitta too), ``oq`` (cnt, 4) scratch with column 3 the unwidened radii². Free = no
    contact over the chord and the look-ahead; the length is capped there. With robots
    ``pr``/``rv`` (N, 2) m, m/s (N = 0: none), each keeping its velocity: the third value is
    the length m along the same path (chord, then ray) before the first robot contact
    (``_robot_contact``), INF if none within the chord and ``PP_ROBOT_LOOKAHEAD`` beyond it
    (``robot_lookahead``, shorter than the surfaces': a robot's course is a guess, a wall's
    is not); INF, unchecked, where the path is not free of the surfaces (the caller reads it
    only where it is)."""
    r = prm[PP_PREY_R] + AVOID_CLEARANCE
    step = prm[PP_VP] * prm[PP_DT]
    sag = prm[PP_SAGITTA]  # the largest reachable arc's bulge
    half = 0.5 * delta
    chord = step * (math.sin(half) / half if half != 0.0 else 1.0)
    ucx, ucy = math.cos(ph + half), math.sin(ph + half)
    t = min(_ray_exit(px, py, ucx, ucy, arena, has_arena, r + sag), _ray_obstacles(ucx, ucy,
                                                                                   ow[:cnt]))
    if t < chord:
        return t, False, INF
    cx, cy = chord * ucx, chord * ucy
    for k in range(cnt):
        wx, wy = ow[k, 0] - cx, ow[k, 1] - cy
        oq[k, 0], oq[k, 1], oq[k, 2] = wx, wy, wx * wx + wy * wy
    ux, uy = math.cos(ph + delta), math.sin(ph + delta)
    t = min(_ray_exit(px + cx, py + cy, ux, uy, arena, has_arena, r),
            _ray_obstacles(ux, uy, oq[:cnt]))
    look = prm[PP_LOOKAHEAD]
    free = t >= look
    rob = INF  # m along the path before a robot: read only where the surfaces are free
    if free and pr.shape[0] > 0:
        dt = prm[PP_DT]
        s = _robot_contact(px, py, cx, cy, 0.0, dt, pr, rv, prm)
        if s <= 1.0:
            rob = s * chord
        else:
            ahead = prm[PP_ROBOT_LOOKAHEAD]
            s = _robot_contact(px + cx, py + cy, ahead * ux, ahead * uy, dt,
                               ahead / prm[PP_VP], pr, rv, prm)
            if s <= 1.0:
                rob = chord + s * ahead
    return chord + min(t, look), free, rob


@njit(cache=True)
def _keep_off_surfaces(pp, ph, h, op, orad, prm, arena, has_arena, surf, used, nearest, ow,
                       oq, pr, rv):
    """The prey safety layer: desired heading ``h`` (rad) kept off the surfaces the prey sees
    (with ``PP_AVOID``: its ``obs_obstacles`` nearest obstacles, as its observation holds them,
    and the walls) and, with ``PP_AVOID_ROBOTS``, off the robots ``pr``/``rv`` (N, 2) m, m/s
    (this step's chord and ``robot_lookahead`` beyond it, each robot keeping its velocity:
    ``_robot_contact``; the surfaces first — with no turn free of both, the one free of the
    surfaces that meets a robot last; the escape below ranks the surfaces alone).

    The world turns the prey toward ``h`` by at most T = prey_turn_rate·dt this step. If that
    path is free (``_path_run``: no contact over the step and the look-ahead beyond it),
    ``h`` is returned unchanged — a prey in open space moves exactly as without the layer.
    Else the prey turns by the free candidate turn (AVOID_CANDIDATES evenly over [−T, T])
    nearest the desired one. With none free it heads for the straight path (of ESCAPE_HEADINGS
    over the full turn) with the longest free run — free ones all equal, so the free one
    nearest its own heading (then nearest the desired one) — which the world turns it toward
    at its limit: searched over the full turn, not the reachable arc, so a prey wedged into a
    corner (every reachable heading at zero run) still turns out of it; the nearest way out
    by its own heading, so it keeps turning the way it began (ranked by the desired heading
    instead, it flipped sides from step to step in front of a wall and hit it). T is
    ``PP_TURN_STEP`` (below π: ``AVOID_MAX_TURN``). Not wrapped."""
    turn = prm[PP_TURN_STEP]
    # The turn the world will make of the wrapped command, exactly as step_physics does: a
    # difference of about ±π must not be checked on one side and turned on the other.
    want = min(max(_wrap(_wrap(h) - ph), -turn), turn)
    px, py = pp[0], pp[1]
    cnt = 0
    k_obs = int(prm[PP_K_OBS]) if prm[PP_AVOID] != 0.0 else 0
    has_arena = has_arena and prm[PP_AVOID] != 0.0
    if prm[PP_AVOID_ROBOTS] == 0.0:
        pr = pr[:0]
    if k_obs > 0 and op.shape[0] > 0:
        _nearest(pp, op, orad, k_obs, surf, used, nearest)
        sag = prm[PP_SAGITTA]
        r = prm[PP_PREY_R] + AVOID_CLEARANCE
        for q in range(k_obs):
            k = nearest[q]
            if k < 0:
                break
            wx, wy = op[k, 0] - px, op[k, 1] - py
            ow[cnt, 0], ow[cnt, 1], ow[cnt, 2] = wx, wy, wx * wx + wy * wy
            ow[cnt, 3] = (orad[k] + r + sag) * (orad[k] + r + sag)
            oq[cnt, 3] = (orad[k] + r) * (orad[k] + r)
            cnt += 1
    _, free, rob = _path_run(px, py, ph, want, prm, arena, has_arena, ow, oq, cnt, pr, rv)
    if free and rob == INF:
        return h
    best_free, free_gap = want, INF
    best_off, off_rob, off_gap = want, -INF, INF  # free of surfaces, the farthest from robots
    for c in range(AVOID_CANDIDATES):
        delta = turn * (2.0 * c / (AVOID_CANDIDATES - 1) - 1.0)
        _, free, rob = _path_run(px, py, ph, delta, prm, arena, has_arena, ow, oq, cnt, pr,
                                 rv)
        gap = abs(delta - want)
        if free and rob == INF and gap < free_gap:
            best_free, free_gap = delta, gap
        if free and (rob > off_rob or (rob == off_rob and gap < off_gap)):
            best_off, off_rob, off_gap = delta, rob, gap
    if free_gap < INF:
        return ph + best_free
    if off_rob > -INF:  # the surfaces first: a robot may still give way, a wall will not
        return ph + best_off
    aim = _wrap(h - ph)
    best, best_gap, longest = 0.0, INF, -INF
    for c in range(ESCAPE_HEADINGS):  # straight paths, ranked (free run, −|turn|, −gap)
        delta = _wrap(TWO_PI * c / ESCAPE_HEADINGS)
        run, _, _ = _path_run(px, py, ph + delta, 0.0, prm, arena, has_arena, ow, oq, cnt,
                              pr[:0], rv)  # the run is the surfaces' alone: no robot sweep
        gap = abs(_wrap(delta - aim))
        if run > longest or (run == longest and (abs(delta) < abs(best) or (
                abs(delta) == abs(best) and gap < best_gap))):
            best, best_gap, longest = delta, gap, run
    return ph + best


@njit(cache=True)
def _apollonius(pp, ph, pr, op, orad, prm, arena, has_arena, n_cand, cw, crho, ow, rot):
    """Head where the prey gets farthest before any robot can reach it (spec §6). Scratch: ``cw``
    (N, 3) (w, |w|²), ``crho`` (N,) (ρ²), ``ow`` (M, 4) (``_ray_obstacles``): what does not
    depend on the heading, computed once. ``rot`` (n_cand, 2): cos and sin of the candidates'
    offsets 2πc/n_cand, the same for every world — candidate c's direction is the prey's
    heading rotated by them (angle addition: one cos and one sin per world, not n_cand)."""
    gamma = prm[PP_VP] / prm[PP_VI]
    g2 = gamma * gamma
    n = pr.shape[0]
    px, py = pp[0], pp[1]
    for j in range(n):
        centre_x = (px - g2 * pr[j, 0]) / (1 - g2)
        centre_y = (py - g2 * pr[j, 1]) / (1 - g2)
        rho = gamma * _norm(px - pr[j, 0], py - pr[j, 1]) / (1 - g2)
        wx, wy = px - centre_x, py - centre_y
        cw[j, 0], cw[j, 1] = wx, wy
        cw[j, 2] = wx * wx + wy * wy  # |w|² and ρ² do not depend on the heading
        crho[j] = rho * rho
    for m in range(op.shape[0]):
        wx, wy = op[m, 0] - px, op[m, 1] - py
        big_r = orad[m] + prm[PP_PREY_R] + PREY_MARGIN
        ow[m, 0], ow[m, 1], ow[m, 2], ow[m, 3] = wx, wy, wx * wx + wy * wy, big_r * big_r
    best_run, best_c = -INF, 0
    ch, sh = math.cos(ph), math.sin(ph)
    for c in range(n_cand):  # c = 0: "keep going"
        ux, uy = ch * rot[c, 0] - sh * rot[c, 1], sh * rot[c, 0] + ch * rot[c, 1]
        run = INF
        for j in range(n):
            wu = ux * cw[j, 0] + uy * cw[j, 1]
            run = min(run, -wu + math.sqrt(max(wu * wu - cw[j, 2] + crho[j], 0.0)))
        run = min(run, _ray_exit(px, py, ux, uy, arena, has_arena, prm[PP_PREY_R]))
        run = min(run, _ray_obstacles(ux, uy, ow))
        if run > best_run or c == 0:
            best_run, best_c = run, c
    return ph + TWO_PI * best_c / n_cand


@njit(cache=True, inline="always")
def _repulsive(pp, pr):
    """θp = direction of Σ_j (p_p − p_j)/|p_p − p_j|³."""
    fx, fy = 0.0, 0.0
    for j in range(pr.shape[0]):
        rx, ry = pp[0] - pr[j, 0], pp[1] - pr[j, 1]
        r = max(_norm(rx, ry), 1e-6)
        r3 = math.pow(r, 3.0)
        if j == 0:
            fx, fy = rx / r3, ry / r3
        else:
            fx, fy = fx + rx / r3, fy + ry / r3
    return math.atan2(fy, fx)


@njit(cache=True, inline="always")
def _widest_gap_bisector(bearing, member):
    """The bisector (rad) of the widest angular gap between consecutive ``member`` bearings
    (N,); with one member, straight away from it (its gap is the full turn)."""
    best, best_g = 0, -INF
    for j in range(bearing.shape[0]):
        if not member[j]:
            continue
        gp, _ = _gap_pair(bearing, member, j)
        if gp > best_g:
            best, best_g = j, gp
    return bearing[best] + 0.5 * best_g


@njit(cache=True, inline="always")
def _gap(pp, pr, bearing, ones):
    """The bisector of the largest angular gap between the robots' bearings from the prey."""
    for j in range(pr.shape[0]):
        bearing[j] = math.atan2(pr[j, 1] - pp[1], pr[j, 0] - pp[0])
    return _widest_gap_bisector(bearing, ones)


@njit(cache=True, inline="always")
def _breakout(pp, pvx, pvy, pr, rh, rs, in_form, vi, bearing, member):
    """Flee the robots not yet in formation, each seen BREAKOUT_LEAD of its time to arrive
    ahead along its velocity relative to the prey: the bisector of the widest gap between
    them (between all robots once every one is in formation)."""
    n = pr.shape[0]
    any_late = False
    for j in range(n):
        any_late = any_late or not in_form[j]
    for j in range(n):
        rx, ry = pr[j, 0] - pp[0], pr[j, 1] - pp[1]
        lead = BREAKOUT_LEAD * (_norm(rx, ry) / vi)
        ax = rx + lead * (rs[j] * math.cos(rh[j]) - pvx)
        ay = ry + lead * (rs[j] * math.sin(rh[j]) - pvy)
        bearing[j] = math.atan2(ay, ax)
        member[j] = (not in_form[j]) if any_late else True
    return _widest_gap_bisector(bearing, member)


@njit(cache=True)
def prey_heading_batch(pp, ph, ps, th0, time, pr, rh, rs, in_form, op, orad, prm, model, arena,
                       has_arena, n_cand, raw, out):
    """Desired prey heading (rad, wrapped) of B worlds into ``out`` (B,): the scripted
    ``model`` (PREY_CODES); the time-varying laws at the step's end t + dt; models other than
    Apollonius deflected around obstacles by the robots' collision-cone rule (no side memory,
    no admissibility limit); then, with ``prm[PP_AVOID]`` or ``prm[PP_AVOID_ROBOTS]``, every
    model through the safety layer ``_keep_off_surfaces``. ``raw``: the model's heading alone
    (no deflection, no safety layer, not wrapped)."""
    n, m = pr.shape[1], op.shape[1]
    k_obs = int(prm[PP_K_OBS])
    rot = np.zeros((n_cand, 2))
    if model == PREY_APOLLONIUS:
        for c in range(n_cand):
            rot[c, 0], rot[c, 1] = math.cos(TWO_PI * c / n_cand), math.sin(TWO_PI * c / n_cand)
    _prey_loop(pp, ph, ps, th0, time, pr, rh, rs, in_form, op, orad, prm, model, arena,
               has_arena, n_cand, raw, out, np.zeros((n, 3)), np.zeros(n), np.zeros((m, 4)),
               np.zeros(n), np.ones(n, np.bool_), np.zeros(n, np.bool_), np.zeros((m, 2)),
               np.zeros(m), np.ones(m, np.bool_), rot, np.zeros(m), np.zeros(m, np.bool_),
               np.zeros(k_obs, np.int64), np.zeros((k_obs, 4)), np.zeros((k_obs, 4)),
               np.zeros((n, 2)))


@njit(cache=True)
def _prey_loop(pp, ph, ps, th0, time, pr, rh, rs, in_form, op, orad, prm, model, arena,
               has_arena, n_cand, raw, out, cw, crho, ow, bearing, ones, member, rel, infl,
               considered, rot, surf, used, nearest, sow, soq, rvel):
    """``prey_heading_batch``'s loop, its scratch given: the arguments (alive for the call)
    are ``borrowed`` for the per-world functions (no atomic reference counting per world)."""
    m, n = op.shape[1], pr.shape[1]
    avoid = (prm[PP_AVOID] != 0.0 or prm[PP_AVOID_ROBOTS] != 0.0) and not raw
    pp, pr, op, orad, rh, rs = (borrowed(pp), borrowed(pr), borrowed(op), borrowed(orad),
                                borrowed(rh), borrowed(rs))
    in_form, prm, arena, rot = borrowed(in_form), borrowed(prm), borrowed(arena), borrowed(rot)
    cw, crho, ow, bearing = borrowed(cw), borrowed(crho), borrowed(ow), borrowed(bearing)
    ones, member, rel = borrowed(ones), borrowed(member), borrowed(rel)
    infl, considered = borrowed(infl), borrowed(considered)
    surf, used, nearest = borrowed(surf), borrowed(used), borrowed(nearest)
    sow, soq, rvel = borrowed(sow), borrowed(soq), borrowed(rvel)
    for b in range(pp.shape[0]):
        if avoid and prm[PP_AVOID_ROBOTS] != 0.0:
            for j in range(n):
                rvel[j, 0] = rs[b, j] * math.cos(rh[b, j])
                rvel[j, 1] = rs[b, j] * math.sin(rh[b, j])
        if model == PREY_APOLLONIUS:  # accounts for obstacles and walls in its run lengths
            if prm[PP_VP] / prm[PP_VI] < 1.0:
                h = _apollonius(pp[b], ph[b], pr[b], op[b], orad[b], prm, arena, has_arena,
                                n_cand, cw, crho, ow, rot)
            else:  # no Apollonius discs for a prey at least as fast: run from them instead
                h = _repulsive(pp[b], pr[b])
            if avoid:
                h = _keep_off_surfaces(pp[b], ph[b], h, op[b], orad[b], prm, arena, has_arena,
                                       surf, used, nearest, sow, soq, pr[b], rvel)
            out[b] = h if raw else _wrap(h)
            continue
        t = time[b] + prm[PP_DT]
        if model == PREY_SINUSOID:
            h = th0[b] + prm[PP_AMP] * math.sin(prm[PP_FREQ] * t)
        elif model == PREY_TURN:
            h = th0[b] + prm[PP_TURN] * t
        elif model == PREY_REPULSIVE:
            h = _repulsive(pp[b], pr[b])
        elif model == PREY_GAP:
            h = _gap(pp[b], pr[b], bearing, ones)
        elif model == PREY_JINK:  # the gap heading ± A, a square wave of period T
            period = prm[PP_JINK_PERIOD]
            swing = 1.0 if np.mod(t, period) < 0.5 * period else -1.0
            h = _gap(pp[b], pr[b], bearing, ones) + swing * JINK_AMPLITUDE
        elif model == PREY_BREAKOUT:
            h = _breakout(pp[b], ps[b] * math.cos(ph[b]), ps[b] * math.sin(ph[b]), pr[b], rh[b],
                          rs[b], in_form[b], prm[PP_VI], bearing, member)
        else:
            h = th0[b]
        if raw:
            out[b] = h
            continue
        if m:
            for k in range(m):
                rel[k, 0], rel[k, 1] = op[b, k, 0] - pp[b, 0], op[b, k, 1] - pp[b, 1]
                infl[k] = orad[b, k] + prm[PP_PREY_R] + PREY_MARGIN
            h, _, _, _ = obstacle_deflection_row(h, rel, infl, considered,
                                                 prm[PP_OBSTACLE_RANGE], 0, False, 0.0, 0.0)
        if avoid:
            h = _keep_off_surfaces(pp[b], ph[b], h, op[b], orad[b], prm, arena, has_arena,
                                   surf, used, nearest, sow, soq, pr[b], rvel)
        out[b] = _wrap(h)
