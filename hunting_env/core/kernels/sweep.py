"""Swept motion: a body moving along a straight segment stops at its first contact and slides.

The robots and the prey move in straight segments per sub-step; a segment that would enter an
obstacle or cross an arena wall is cut at the first surface it touches (``_first_hit``, exact:
line–circle and line–wall roots), and the rest of the motion slides along that surface (an arc
of the inflated obstacle: ``_arc_hit``; a wall: the line itself), swept again, up to
``SWEEP_BOUNCES`` times (``_sweep_segment``, called by ``physics.step_physics``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .util import PI, RESOLVE_TOL, _mod_two_pi

SWEEP_BOUNCES = 4
"""Contacts at most per body and sub-step segment (each stops the body at a surface and slides
it along; the slide is swept again); motion left after the last is dropped (a body wedged in a
corner)."""
PUSH_EPS = 1e-12
"""A body touching a surface (within RESOLVE_TOL) is pushed into it when its motion's inward
component exceeds this fraction of its length (below it: tangential, rounding)."""
# -- swept motion: stop at the first contact, slide along the surface ------------------------
# Surfaces of world b for a disc of radius r: obstacle q (0 ≤ q < M) is the circle of radius
# orad + r around its centre, wall M + w (w = 0…3: x_min, x_max, y_min, y_max) the line the
# arena shrunk by r ends at. A body in contact lies on a surface within RESOLVE_TOL: on a wall
# exactly, on an obstacle RESOLVE_TOL / 2 inside its circle (so that the events' sweep, which
# counts a contact at distance ≤ orad + r, sees it; ``_free`` allows RESOLVE_TOL).


@njit(cache=True, inline="always")
def _wall_line(w, r, arena):
    """(coordinate axis 0 = x / 1 = y, position m, outward sign) of wall w shrunk by r."""
    if w == 0:
        return 0, arena[0] + r, -1.0
    if w == 1:
        return 0, arena[2] - r, 1.0
    if w == 2:
        return 1, arena[1] + r, -1.0
    return 1, arena[3] - r, 1.0


@njit(cache=True, inline="always")
def _first_hit(px, py, dx, dy, op, orad, b, r, arena, has_arena):
    """The first contact of the straight motion p + σ D, σ ∈ [0, 1]: (σ, surface), surface −1
    (σ = 2) if none. A body already touching a surface hits it at σ = 0 when pushed into it
    (beyond PUSH_EPS); one deeper inside (an infeasible start) ignores it (the end projection
    deals with it); a path that only grazes a circle (touching it without entering) enters
    it nowhere and is not stopped."""
    best, surf = 2.0, -1
    dd = dx * dx + dy * dy
    if dd == 0.0:
        return best, surf
    ln = math.sqrt(dd)
    m = op.shape[1]
    for q in range(m):
        if not orad[b, q] > 0.0:
            continue
        ex, ey = px - op[b, q, 0], py - op[b, q, 1]
        bq = ex * dx + ey * dy
        if bq >= 0.0:  # not closing in: a convex obstacle is not entered
            continue
        rho = orad[b, q] + r
        e2 = ex * ex + ey * ey
        c = e2 - rho * rho
        if c <= 0.0:  # on the surface or inside
            dist = math.sqrt(e2)
            if dist < rho - RESOLVE_TOL or bq > -PUSH_EPS * ln * dist:
                continue
            sig = 0.0
        else:
            disc = bq * bq - dd * c
            if disc <= 0.0:  # misses or grazes
                continue
            sig = c / (-bq + math.sqrt(disc))  # the smaller root, in its stable form
            if sig > 1.0:
                continue
        if sig < best:
            best, surf = sig, q
    if has_arena:
        for w in range(4):
            axis, pos, out = _wall_line(w, r, arena)
            p0, dp = (px, dx) if axis == 0 else (py, dy)
            gap = out * (pos - p0)  # ≥ 0 inside
            step = out * dp  # > 0 toward the wall
            if step <= 0.0 or gap < -RESOLVE_TOL or step < gap:
                continue
            sig = max(gap, 0.0) / step
            if sig < best:
                best, surf = sig, m + w
    return best, surf


@njit(cache=True)
def _arc_hit(ox, oy, rad, phi0, sgn, span, q, op, orad, b, r, arena, has_arena):
    """Sliding along circle (ox, oy, rad) from angle phi0 by up to ``span`` rad (sgn = +1 ccw,
    −1 cw), leaving out obstacle q (the one slid on): the first angle (≤ span) where the body
    enters another surface, and that surface (span, −1 if none). A surface the body touches at
    the start counts at 0 if the slide enters it."""
    best, surf = span, -1
    sx, sy = ox + rad * math.cos(phi0), oy + rad * math.sin(phi0)
    tx, ty = -sgn * math.sin(phi0), sgn * math.cos(phi0)  # the slide's direction at the start
    m = op.shape[1]
    for p in range(m):
        if p == q or not orad[b, p] > 0.0:
            continue
        rp_ = orad[b, p] + r
        ex, ey = op[b, p, 0] - ox, op[b, p, 1] - oy
        dist = math.sqrt(ex * ex + ey * ey)
        if dist > rad + rp_ or dist < abs(rad - rp_) or dist < 1e-12:
            continue
        gx, gy = sx - op[b, p, 0], sy - op[b, p, 1]
        g = math.sqrt(gx * gx + gy * gy)
        if g < rp_ - RESOLVE_TOL:
            continue  # inside it already (an infeasible start)
        if g <= rp_ + RESOLVE_TOL:  # touching it at the start
            if tx * gx + ty * gy < -PUSH_EPS * g:
                return 0.0, p
            lo = 1e-9  # the touching intersection itself is not an entry
        else:
            lo = 0.0
        base = math.atan2(ey, ex)
        cosa = (rad * rad + dist * dist - rp_ * rp_) / (2.0 * rad * dist)
        a = math.acos(min(max(cosa, -1.0), 1.0))
        for ang in (base + a, base - a):
            delta = _mod_two_pi(sgn * (ang - phi0))
            if lo < delta < best:
                # entering p there: the slide's direction points toward p's centre
                vx, vy = -sgn * math.sin(ang), sgn * math.cos(ang)
                wx = ox + rad * math.cos(ang) - op[b, p, 0]
                wy = oy + rad * math.sin(ang) - op[b, p, 1]
                if vx * wx + vy * wy < 0.0:
                    best, surf = delta, p
    if has_arena:
        for w in range(4):
            axis, pos, out = _wall_line(w, r, arena)
            o_c, s_c = (ox, sx) if axis == 0 else (oy, sy)
            t_c = tx if axis == 0 else ty
            gap = out * (pos - s_c)
            if gap < -RESOLVE_TOL:
                continue
            if gap <= RESOLVE_TOL:
                if out * t_c > PUSH_EPS:
                    return 0.0, m + w
                lo = 1e-9
            else:
                lo = 0.0
            u = (pos - o_c) / rad
            if abs(u) > 1.0:
                continue
            if axis == 0:
                a = math.acos(u)
                angs = (a, -a)
            else:
                a = math.asin(u)
                angs = (a, PI - a)
            for ang in angs:
                delta = _mod_two_pi(sgn * (ang - phi0))
                if lo < delta < best:
                    v_c = -sgn * math.sin(ang) if axis == 0 else sgn * math.cos(ang)
                    if out * v_c > 0.0:
                        best, surf = delta, m + w
    return best, surf


@njit(cache=True)
def _pushes_into(x, y, vx, vy, s, op, orad, b, r, arena):
    """The body at (x, y) touches surface s (within RESOLVE_TOL) and motion (vx, vy) goes into
    it (beyond PUSH_EPS)."""
    m = op.shape[1]
    lv = math.sqrt(vx * vx + vy * vy)
    if s >= m:
        axis, pos, out = _wall_line(s - m, r, arena)
        p0, v = (x, vx) if axis == 0 else (y, vy)
        return abs(pos - p0) <= RESOLVE_TOL and out * v > PUSH_EPS * lv
    ex, ey = x - op[b, s, 0], y - op[b, s, 1]
    g = math.sqrt(ex * ex + ey * ey)
    return abs(g - orad[b, s] - r) <= RESOLVE_TOL and ex * vx + ey * vy < -PUSH_EPS * lv * g


@njit(cache=True, inline="always")
def _log_touch(touch, row, surf, t):
    """``touch[row, surf]`` = min(itself, t): a body's first contact with a surface (s)."""
    if t < touch[row, surf]:
        touch[row, surf] = t


@njit(cache=True, inline="always")
def _sweep_segment(x, y, ax, ay, bx, by, moved_off, total, t_start, dur, op, orad, b, r,
                   arena, has_arena, touch, row):
    """Move a disc of radius r from (x, y) by the segment (ax, ay) → (bx, by) of its drive
    (``dur`` s from ``t_start`` s into the step), swept against world b's surfaces; returns
    (x, y, moved_off, total). Where nothing is hit (the usual case, inlined) the body goes by
    the segment — to (bx, by) itself if no contact moved it off its drive yet (``moved_off``
    False: the same bits as an unswept step); a contact is left to ``_sweep_contact``."""
    dx, dy = bx - ax, by - ay
    sig, surf = _first_hit(x, y, dx, dy, op, orad, b, r, arena, has_arena)
    if surf < 0:
        if moved_off:
            return x + dx, y + dy, moved_off, total + math.sqrt(dx * dx + dy * dy)
        return bx, by, moved_off, total
    return _sweep_contact(x, y, dx, dy, sig, surf, total, t_start, dur, op, orad, b, r, arena,
                          has_arena, touch, row)


@njit(cache=True)  # the rare path: a call, not inlined
def _sweep_contact(x, y, dx, dy, sig, surf, total, t_start, dur, op, orad, b, r, arena,
                   has_arena, touch, row):
    """``_sweep_segment`` from the first contact on: the disc of radius r at (x, y), driven by
    (dx, dy) over ``dur`` s from ``t_start`` s into the step (its velocity (dx, dy) / dur),
    meets surface ``surf`` at the fraction ``sig`` of it (``_first_hit``); returns (x, y,
    True, total).

    At a contact the body stops at the surface; for the rest of the time it moves as a body
    held by a surface does: with the part of its drive velocity along the surface (a
    quasi-static contact). On a wall that is a straight slide. On an obstacle (a circle of
    radius ρ) the angle θ between the normal and the drive grows as dθ/dt = (V/ρ) sin θ (V
    the drive's speed), so
    tan(θ/2) = tan(θ₀/2) e^{Vt/ρ}, in closed form: the body slides round, faster as it goes,
    and where θ reaches 90° (the surface's tangent parallel to the drive) it leaves, straight
    on along its drive. A body driven head on (θ₀ = 0) stays. Every part is swept again
    (SWEEP_BOUNCES contacts at most); a body that meets a second surface while sliding on a
    first, where sliding on the second would push it back into the first or against its
    drive, is wedged between them and stops. ``total``: the length travelled so far (m),
    summed part by part once a contact moved the body off; ``touch[row, surface]``: the first
    contact time with each surface (s after the step's start)."""
    moved_off = True  # from here on the length is summed part by part
    m = op.shape[1]
    ln = math.sqrt(dx * dx + dy * dy)
    speed = ln / dur
    ux, uy = dx / ln, dy / ln  # the drive's direction
    tt, rem = t_start, dur  # the current time, the time left
    prev = -1  # the surface slid on before this contact
    pending = -1  # a surface an arc ran into: the next contact, at once
    for bounce in range(SWEEP_BOUNCES + 1):
        if pending >= 0:
            sig, surf, pending = 0.0, pending, -1
        elif bounce > 0:
            sig, surf = _first_hit(x, y, dx, dy, op, orad, b, r, arena, has_arena)
        if surf < 0:
            return x + dx, y + dy, moved_off, total + math.sqrt(dx * dx + dy * dy)
        x, y = x + sig * dx, y + sig * dy
        total += sig * math.sqrt(dx * dx + dy * dy)
        tt += sig * rem
        rem *= 1.0 - sig
        _log_touch(touch, row, surf, tt)
        if bounce == SWEEP_BOUNCES:
            break
        # the motion on from this contact: the drive's part along the surface
        if surf >= m:  # a wall: on its line, slide straight along it
            axis, pos, out = _wall_line(surf - m, r, arena)
            vx, vy = speed * ux, speed * uy
            if axis == 0:
                x = pos
                if out * vx > 0.0:
                    vx = 0.0
            else:
                y = pos
                if out * vy > 0.0:
                    vy = 0.0
            if vx * ux + vy * uy <= 0.0 or (prev >= 0 and prev != surf and _pushes_into(
                    x, y, vx, vy, prev, op, orad, b, r, arena)):
                break  # head on, or wedged
            prev = surf
            dx, dy = vx * rem, vy * rem
            continue
        ox, oy = op[b, surf, 0], op[b, surf, 1]
        rad = orad[b, surf] + r - 0.5 * RESOLVE_TOL
        phi0 = math.atan2(y - oy, x - ox)
        nx, ny = math.cos(phi0), math.sin(phi0)
        x, y = ox + rad * nx, oy + rad * ny
        cn = ux * nx + uy * ny  # < 0: the drive presses into the obstacle
        if cn >= 0.0:  # (after an arc's hit elsewhere) the drive leaves it: straight on
            dx, dy = speed * rem * ux, speed * rem * uy
            continue
        tx, ty = ux - cn * nx, uy - cn * ny
        st = math.sqrt(tx * tx + ty * ty)  # sin θ₀
        if st <= 1e-15 or (prev >= 0 and prev != surf and _pushes_into(
                x, y, tx, ty, prev, op, orad, b, r, arena)):
            break  # head on, or wedged
        prev = surf
        sgn = 1.0 if nx * ty - ny * tx > 0.0 else -1.0
        th0 = math.atan2(st, -cn)
        q0 = math.tan(0.5 * th0)
        t_leave = rad / speed * math.log(1.0 / q0) if speed > 0.0 else np.inf
        if rem >= t_leave:
            span = 0.5 * PI - th0
        else:
            span = 2.0 * math.atan(q0 * math.exp(speed * rem / rad)) - th0
        ang, hit = _arc_hit(ox, oy, rad, phi0, sgn, span, surf, op, orad, b, r, arena,
                            has_arena)
        phi = phi0 + sgn * ang
        x, y = ox + rad * math.cos(phi), oy + rad * math.sin(phi)
        total += rad * ang
        if hit < 0 and rem < t_leave:
            return x, y, moved_off, total  # the slide ends on the circle
        # left it at θ = 90°, or ran into another surface: the time that took
        t_used = t_leave if hit < 0 else rad / speed * math.log(math.tan(0.5 * (th0 + ang)) / q0)
        t_used = min(max(t_used, 0.0), rem)
        tt += t_used
        rem -= t_used
        pending = hit
        dx, dy = speed * rem * ux, speed * rem * uy  # the drive on from here, swept again
    return x, y, moved_off, total
