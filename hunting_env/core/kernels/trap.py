"""Capture v2: the prey *trapped* (ring closed ∧ every escape guarded) and *held*.

``_trap`` is the test at one instant (the ring's elements: guards in the band and barriers;
the uncovered gaps; each escape heading intercepted by a guard: ``_gap_guarded``,
``_intercepted``); ``_hold_step`` times its switches within a step segment by bisection
(``BISECT_STEPS``); ``trap_batch`` is the test alone over a batch. See the section comment for
the rule. One cohesive test, kept in one file (≈ 350 lines).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .ring import _fold
from .util import PI, TWO_PI, _mod_two_pi

# -- capture v2: trapped (closed ∧ guarded) and held -------------------------------------------
# The prey is *trapped* when (closed) the bearings of the guards (robots within the band R_b)
# and the bearings blocked by barriers (walls, obstacles) leave no uncovered angular gap
# ≥ π − margin, and (guarded) every escape heading that no barrier blocks is intercepted: some
# guard reaches a point of the prey's straight run at vp no later than the prey, before the run
# leaves the ring through the fence between the two elements that bracket it (the dominance /
# Apollonius-circle test of the faster-evader encirclement literature, made local to the ring).
# The hold starts when trapped becomes true; its founders (the guards then) must stay in the band
# and the prey trapped for H = max(enclose_hold_time, 2 R_b / vp) (``HuntingConfig.
# hold_time_required``). Switches are timed by bisection on each sub-step segment (every body
# moves linearly there), after the test at the segment's ends.

EL_COLS = 6
"""Columns of an element row: start bearing (rad, [0, 2π)), width (rad; 0 = a guard), fence
point at its start edge (x, y) and at its end edge (x, y), relative to the prey (m)."""


@njit(cache=True)
def _trap_elements(qx, qy, n, px, py, op_b, orad_b, arena, has_arena, prey_r, band_r, gap_lim,
                   lam, rc, heads, el, gx, gy, barriers):
    """(trapped, guard bitmask, barriers used) of one world with robots at ``qx``, ``qy``
    relative to the prey at (``px``, ``py``) (m), the barriers left out unless ``barriers``;
    ``op_b``, ``orad_b`` its obstacles; ``lam`` = vi / vp; ``rc`` the contact distance
    robot_radius + prey_radius; ``heads`` (M, 2) the unit escape headings;
    ``el``, ``gx``, ``gy`` scratch (rows ≥ N + M_obstacles + 4, and N).

    Barriers: an obstacle (c, R) at D = |c − p| blocks the bearings whose ray from the prey meets
    the obstacle inflated by prey_radius (ρ = R + prey_r) within R_b: the whole tangent cone
    ±asin(ρ/D) when the tangent length √(D² − ρ²) ≤ R_b, else the bearings within acos((D² + R_b²
    − ρ²) / (2 D R_b)) (where the inflated disc crosses the R_b circle). A wall at clearance w
    (centre distance − prey_r, ≥ 0) blocks the bearings within acos(w / R_b) of its outward
    normal. Fence points: a guard's position; a blocked interval's edge point where its edge
    ray meets the barrier."""
    band2 = band_r * band_r
    mask = 0
    ng = 0
    k = 0
    for i in range(n):
        x, y = qx[i], qy[i]
        r2 = x * x + y * y
        if r2 <= band2:
            mask |= 1 << i
            if r2 > 1e-24:  # a robot on the prey's centre has no bearing (it cannot be there)
                gx[ng], gy[ng] = x, y
                ng += 1
                el[k, 0], el[k, 1] = _mod_two_pi(math.atan2(y, x)), 0.0
                el[k, 2], el[k, 3], el[k, 4], el[k, 5] = x, y, x, y
                k += 1
    if ng == 0:
        return False, mask, 0
    nbar = 0
    for q in range(op_b.shape[0] if barriers else 0):
        cx, cy = op_b[q, 0] - px, op_b[q, 1] - py
        rho = orad_b[q] + prey_r
        dist = math.sqrt(cx * cx + cy * cy)
        if dist - rho > band_r or dist <= 0.0:
            continue
        dist = max(dist, rho)  # touching (resolved to the surface, up to rounding)
        t2 = dist * dist - rho * rho
        if t2 <= band2:  # the whole tangent cone hits within R_b
            th = math.asin(min(1.0, rho / dist))
            se = math.sqrt(max(t2, 0.0))
        else:
            ct = (dist * dist + band2 - rho * rho) / (2.0 * dist * band_r)
            th = math.acos(min(1.0, max(-1.0, ct)))
            se = band_r
        c = math.atan2(cy, cx)
        el[k, 0], el[k, 1] = _mod_two_pi(c - th), 2.0 * th
        el[k, 2], el[k, 3] = se * math.cos(c - th), se * math.sin(c - th)
        el[k, 4], el[k, 5] = se * math.cos(c + th), se * math.sin(c + th)
        k += 1
        nbar += 1
    if has_arena and barriers:
        for wall in range(4):
            if wall == 0:
                w, c = px - arena[0], PI
            elif wall == 1:
                w, c = arena[2] - px, 0.0
            elif wall == 2:
                w, c = py - arena[1], -0.5 * PI
            else:
                w, c = arena[3] - py, 0.5 * PI
            w = max(w - prey_r, 0.0)
            if w > band_r:
                continue
            th = math.acos(min(1.0, w / band_r))
            el[k, 0], el[k, 1] = _mod_two_pi(c - th), 2.0 * th
            el[k, 2], el[k, 3] = band_r * math.cos(c - th), band_r * math.sin(c - th)
            el[k, 4], el[k, 5] = band_r * math.cos(c + th), band_r * math.sin(c + th)
            k += 1
            nbar += 1
    if ng < 3 and nbar == 0:  # two points leave a gap ≥ π
        return False, mask, 0
    # Start the sweep at an element whose start no other element covers (a run's start).
    i0 = -1
    for i in range(k):
        inside = False
        for j in range(k):
            if j != i and el[j, 1] > 0.0:
                dd = _mod_two_pi(el[i, 0] - el[j, 0])
                if 0.0 < dd < el[j, 1]:
                    inside = True
                    break
        if not inside:
            i0 = i
            break
    if i0 < 0:  # the barriers cover every bearing
        return True, mask, nbar
    s0 = el[i0, 0]
    # Sort the elements by their start relative to s0 (insertion sort, ≤ N + M + 4 rows).
    for i in range(k):
        el[i, 0] = _mod_two_pi(el[i, 0] - s0)
    el[i0, 0] = 0.0
    for i in range(1, k):
        j = i
        while j > 0 and el[j - 1, 0] > el[j, 0]:
            for col in range(EL_COLS):
                el[j - 1, col], el[j, col] = el[j, col], el[j - 1, col]
            j -= 1
    # Closed: every uncovered gap < gap_lim. Guarded: every heading in every gap intercepted.
    dphi = TWO_PI / heads.shape[0]
    kk = lam / math.sqrt(1.0 - lam * lam) if lam < 1.0 else 0.0
    for phase in range(2):  # 0: closed, 1: guarded (only when closed)
        cur_e, end_el = el[0, 1], 0
        for j in range(1, k + 1):
            last = j == k
            r_j = TWO_PI if last else el[j, 0]
            if not last and r_j <= cur_e:
                if r_j + el[j, 1] > cur_e:
                    cur_e, end_el = r_j + el[j, 1], j
                continue
            gap = r_j - cur_e
            if gap > 0.0:
                if phase == 0:
                    if gap >= gap_lim:
                        return False, mask, nbar
                else:
                    jj = 0 if last else j
                    if not _gap_guarded(s0 + cur_e, gap, el[end_el, 4], el[end_el, 5],
                                        el[jj, 2], el[jj, 3], gx, gy, ng, lam, kk, rc, heads,
                                        dphi):
                        return False, mask, nbar
            if not last:
                cur_e, end_el = r_j + el[j, 1], j
    return True, mask, nbar


@njit(cache=True)
def _trap(qx, qy, n, px, py, op_b, orad_b, arena, has_arena, prey_r, band_r, gap_lim, lam, rc,
          heads, el, gx, gy):
    """(trapped, guard bitmask) of one world (``_trap_elements``): trapped with the barriers, or
    by the guards alone. A barrier only blocks escapes, so guards that trap the prey on the open
    plane trap it whatever the barriers; but a barrier inside the ring (an obstacle between the
    prey and its guards) becomes an element of the fence, whose edge point near the prey leaves
    the gaps beside it unguarded although the prey crossing there is still inside the guards'
    ring (measured: 14 robots holding a uniform 5 m ring about a prey at vp/vi = 0.5 among 4
    obstacles, trapped in 81 % of the steps and never for the 10 s hold). Only a test that
    fails with the barriers is repeated without them."""
    tr, mask, nbar = _trap_elements(qx, qy, n, px, py, op_b, orad_b, arena, has_arena, prey_r,
                                    band_r, gap_lim, lam, rc, heads, el, gx, gy, True)
    if tr or nbar == 0:
        return tr, mask
    tr, _, _ = _trap_elements(qx, qy, n, px, py, op_b, orad_b, arena, has_arena, prey_r, band_r,
                              gap_lim, lam, rc, heads, el, gx, gy, False)
    return tr, mask


@njit(cache=True, inline="always")
def _intercepted(ux, uy, s_exit, gx, gy, ng, lam, kk, rc):
    """Some guard reaches a point of the prey's run s·u (s ∈ [0, s_exit]) no later than the prey:
    min_s |s u − g_k| − rc − λ s ≤ 0 (non-increasing in s for λ ≥ 1; for λ < 1 convex, least at
    s* = a + λ b / √(1 − λ²), a = g_k·u, b = |g_k × u|, clamped)."""
    for q in range(ng):
        a = gx[q] * ux + gy[q] * uy
        bb = abs(gx[q] * uy - gy[q] * ux)
        s = s_exit if lam >= 1.0 else min(max(a + kk * bb, 0.0), s_exit)
        if math.sqrt((s - a) * (s - a) + bb * bb) - rc - lam * s <= 0.0:
            return True
    return False


@njit(cache=True)
def _gap_guarded(start, length, p1x, p1y, p2x, p2y, gx, gy, ng, lam, kk, rc, heads, dphi):
    """Every escape heading strictly inside the uncovered gap [start, start + length] (rad) —
    the evenly spaced ``heads`` there and the gap's bisector — is intercepted before the run
    crosses the fence p1 → p2 (the gap's bracketing fence points, m, relative to the prey)."""
    ex, ey = p2x - p1x, p2y - p1y
    num = p1x * ey - p1y * ex
    far = max(math.sqrt(p1x * p1x + p1y * p1y), math.sqrt(p2x * p2x + p2y * p2y))
    m_n = heads.shape[0]
    m = int(math.floor(start / dphi)) + 1
    t = m * dphi - start
    first = True
    while True:
        if first:  # the bisector
            ux, uy = math.cos(start + 0.5 * length), math.sin(start + 0.5 * length)
        elif t < length:
            ux, uy = heads[m % m_n, 0], heads[m % m_n, 1]
            m += 1
            t += dphi
        else:
            return True
        first = False
        den = ux * ey - uy * ex
        s_exit = num / den if den != 0.0 else far
        if not (0.0 <= s_exit <= far):  # rounding at a degenerate fence
            s_exit = far
        if not _intercepted(ux, uy, s_exit, gx, gy, ng, lam, kk, rc):
            return False


@njit(cache=True)
def _trap_at(b, s, ax, ay, dx, dy, px, py, dpx, dpy, n, op, orad, arena, has_arena, prey_r,
             band_r, gap_lim, lam, rc, heads, el, gx, gy, qx, qy):
    """``_trap`` at s ∈ [0, 1] of a segment: robots at A + s D relative to the prey, the prey at
    P + s dP (every body moves linearly on a segment)."""
    for i in range(n):
        qx[i], qy[i] = ax[i] + s * dx[i], ay[i] + s * dy[i]
    return _trap(qx, qy, n, px + s * dpx, py + s * dpy, op[b], orad[b], arena, has_arena, prey_r,
                 band_r, gap_lim, lam, rc, heads, el, gx, gy)


BISECT_STEPS = 40
"""Bisection steps timing a switch of the hold within a segment: 2⁻⁴⁰ ≈ 1e-12 of it."""


@njit(cache=True)
def _hold_step(b, rpath, ppath, rp, pp, t0, t1, h, op, orad, arena, has_arena, prey_r, band_r,
               gap_lim, lam, rc, hold, st, founders, heads, ax, ay, dx, dy, el, gx, gy, qx, qy):
    """Fold world b's step into the hold's streak ``st[0]`` (see ``_fold``) and its founders
    (bitmask ``founders[b]``): the trap is tested at every sub-step boundary (the resolved end
    replacing the last) and, where the hold's condition differs at a segment's two ends, its
    switch is timed by bisection. The hold's condition: trapped and every founder still a guard
    (robots joining are welcome); when it breaks while the prey is still trapped, a new hold
    starts at once with the guards then as its founders. Returns whether the prey is held at the
    step's end. A trap that starts and ends within one segment is missed."""
    s_n, n = rpath.shape[1] - 1, rpath.shape[2]
    act = st[0, 0] != 0.0
    fnd = founders[b]
    for k in range(s_n):
        ta = t0 + k * h
        tb = t1 if k == s_n - 1 else t0 + (k + 1) * h
        px, py = ppath[b, k, 0], ppath[b, k, 1]
        if k == s_n - 1:
            ex, ey = pp[b, 0], pp[b, 1]
        else:
            ex, ey = ppath[b, k + 1, 0], ppath[b, k + 1, 1]
        for i in range(n):
            ax[i], ay[i] = rpath[b, k, i, 0] - px, rpath[b, k, i, 1] - py
            if k == s_n - 1:
                dx[i], dy[i] = rp[b, i, 0] - ex - ax[i], rp[b, i, 1] - ey - ay[i]
            else:
                dx[i] = rpath[b, k + 1, i, 0] - ex - ax[i]
                dy[i] = rpath[b, k + 1, i, 1] - ey - ay[i]
        dpx, dpy = ex - px, ey - py
        if k == 0 and not act and t0 < 0.5 * h:  # an episode's first step: trapped at the start?
            tr, g = _trap_at(b, 0.0, ax, ay, dx, dy, px, py, dpx, dpy, n, op, orad, arena,
                             has_arena, prey_r, band_r, gap_lim, lam, rc, heads, el, gx, gy, qx, qy)
            if tr:
                act, fnd = True, g
                _fold(st, 0, True, t0, t0, hold)
        t1r, g1 = _trap_at(b, 1.0, ax, ay, dx, dy, px, py, dpx, dpy, n, op, orad, arena,
                           has_arena, prey_r, band_r, gap_lim, lam, rc, heads, el, gx, gy, qx, qy)
        s_cur, t_cur = 0.0, ta
        done = False
        for _ in range(2 * n + 4):  # switches timed on this segment (bounded)
            if act:
                if t1r and (fnd & ~g1) == 0:
                    _fold(st, 0, True, t_cur, tb, hold)
                    done = True
                    break
                lo, hi = s_cur, 1.0  # the condition holds at lo, fails at hi
                for _b in range(BISECT_STEPS):
                    mid = 0.5 * (lo + hi)
                    tr, g = _trap_at(b, mid, ax, ay, dx, dy, px, py, dpx, dpy, n, op, orad, arena,
                                     has_arena, prey_r, band_r, gap_lim, lam, rc, heads, el, gx,
                                     gy, qx, qy)
                    if tr and (fnd & ~g) == 0:
                        lo = mid
                    else:
                        hi = mid
                t_sw = ta + hi * (tb - ta)
                _fold(st, 0, True, t_cur, t_sw, hold)
                _fold(st, 0, False, t_sw, t_sw, hold)
                act = False
                s_cur, t_cur = hi, t_sw
                tr, g = _trap_at(b, hi, ax, ay, dx, dy, px, py, dpx, dpy, n, op, orad, arena,
                                 has_arena, prey_r, band_r, gap_lim, lam, rc, heads, el, gx, gy,
                                 qx, qy)
                if tr:  # a founder left, the prey still trapped: a new hold, new founders
                    act, fnd = True, g
                    _fold(st, 0, True, t_sw, t_sw, hold)
            else:
                if not t1r:
                    _fold(st, 0, False, t_cur, tb, hold)
                    done = True
                    break
                lo, hi = s_cur, 1.0  # trapped fails at lo, holds at hi
                g = g1
                for _b in range(BISECT_STEPS):
                    mid = 0.5 * (lo + hi)
                    tr, gm = _trap_at(b, mid, ax, ay, dx, dy, px, py, dpx, dpy, n, op, orad,
                                      arena, has_arena, prey_r, band_r, gap_lim, lam, rc, heads,
                                      el, gx, gy, qx, qy)
                    if tr:
                        hi, g = mid, gm
                    else:
                        lo = mid
                t_sw = ta + hi * (tb - ta)
                _fold(st, 0, False, t_cur, t_sw, hold)
                _fold(st, 0, True, t_sw, t_sw, hold)
                act, fnd = True, g
                s_cur, t_cur = hi, t_sw
        if not done:  # more switches than the bound: take the segment's end as it is
            act, fnd = t1r, g1
            _fold(st, 0, act, t_cur, tb, hold)
    founders[b] = fnd if act else 0
    return act


@njit(cache=True, inline="always")
def _heads_table(m):
    """(M, 2) unit vectors of the M evenly spaced escape headings 2π j / M."""
    out = np.empty((m, 2))
    for j in range(m):
        a = TWO_PI * j / m
        out[j, 0], out[j, 1] = math.cos(a), math.sin(a)
    return out


@njit(cache=True)
def trap_batch(rp, pp, op, orad, arena, has_arena, prey_r, band_r, gap_lim, lam, rc, n_heads,
               out_trapped, out_guards):
    """The trap test of B worlds now (``_trap``): trapped (B,) bool and the guard count (B,)."""
    nb, n = rp.shape[0], rp.shape[1]
    k = n + op.shape[1] + 4
    heads, el = _heads_table(n_heads), np.empty((k, EL_COLS))
    gx, gy, qx, qy = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for b in range(nb):
        for i in range(n):
            qx[i], qy[i] = rp[b, i, 0] - pp[b, 0], rp[b, i, 1] - pp[b, 1]
        tr, g = _trap(qx, qy, n, pp[b, 0], pp[b, 1], op[b], orad[b], arena, has_arena, prey_r,
                      band_r, gap_lim, lam, rc, heads, el, gx, gy)
        out_trapped[b] = tr
        cnt = 0
        while g:
            cnt += g & 1
            g >>= 1
        out_guards[b] = cnt
