"""The ring around the prey: the formation latch, angular gaps and the exact formation test.

``latch_formation`` (a robot enters formation mode at r ≤ l0 and leaves it beyond
exit_factor·l0), ``gaps_batch`` / ``_gap_pair`` (the angular gaps to the nearest ring members,
also read by the observations and the gap prey), ``ring_batch`` (the paper's l0-ring test) and
its exact switching times within a step segment (``_ring_step``, closed-form quadratic roots;
see the section comment). The event pass (``events.py``) folds them into the metrics.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .util import PI, TIME_TOL, TWO_PI, _mod_two_pi, _wrap

# -- formation latch and angular gaps -------------------------------------------------------


@njit(cache=True, inline="always")
def _gap_pair(bearing, member, i):
    """(g⁺, g⁻): angles from point i to the nearest member ccw and cw; 2π where none."""
    gp, gm = TWO_PI, TWO_PI
    for j in range(bearing.shape[0]):
        if j == i or not member[j]:
            continue
        diff = _mod_two_pi(bearing[j] - bearing[i])
        if diff > 0.0:
            if diff < gp:
                gp = diff
            if TWO_PI - diff < gm:
                gm = TWO_PI - diff
    return gp, gm


@njit(cache=True, inline="always")
def _latch(in_form, r, l0, exit_factor):
    """Formation mode: latched at r ≤ l0, released beyond exit_factor·l0."""
    return (in_form or r <= l0) and r <= exit_factor * l0


@njit(cache=True)
def latch_formation(rp, pp, in_form, l0, exit_factor, out_range):
    """Update the formation latch of B worlds in place; write the ranges (B, N) m."""
    for b in range(rp.shape[0]):
        for i in range(rp.shape[1]):
            dx, dy = pp[b, 0] - rp[b, i, 0], pp[b, 1] - rp[b, i, 1]
            r = math.sqrt(dx * dx + dy * dy)
            out_range[b, i] = r
            in_form[b, i] = _latch(in_form[b, i], r, l0, exit_factor)


@njit(cache=True)
def gaps_batch(bearing, member, out_plus, out_minus):
    """Angular gaps (ccw, cw) from each of N points to the nearest other member, rows (R, N)."""
    for r in range(bearing.shape[0]):
        for i in range(bearing.shape[1]):
            out_plus[r, i], out_minus[r, i] = _gap_pair(bearing[r], member[r], i)


# -- the ring around the prey: the formation test (exact) ------------------------------------
# The formation test (the paper's l0 ring, a metric) is a function of the robots' positions
# relative to the prey, a_i. Within a segment of a step every body moves at constant velocity,
# so a_i(s) = A_i + s D_i (s ∈ [0, 1]) and the test can only change value where a range crosses
# a threshold (|a_i(s)|² = R²: a quadratic) or where the directed angle from a_i to a_j crosses
# a threshold φ (a_j parallel to R(φ) a_i: cross(R(φ) a_i(s), a_j(s)) = 0, a quadratic, with a
# positive dot product). Between those closed-form roots the test is constant, so evaluating it
# once per interval gives its exact value on the whole segment, and the roots are the exact
# switching times. (v1's containment test was timed the same way; v2's capture test, with its
# dominance part, is not piecewise-quadratic and is timed by bisection: ``_hold_step`` below.)


@njit(cache=True)
def _ring(ax, ay, dx, dy, s, n, l0, bear):
    """At a_i = A_i + s D_i: (max ρ, max |ρ − l0|, largest and smallest angular gap between
    consecutive robots around the prey). A robot exactly on the prey has no bearing and is left
    out of the gaps (it cannot close one)."""
    m = 0
    rho_max, dr_max = 0.0, 0.0
    for i in range(n):
        x, y = ax[i] + s * dx[i], ay[i] + s * dy[i]
        r = math.sqrt(x * x + y * y)
        rho_max = max(rho_max, r)
        dr_max = max(dr_max, abs(r - l0))
        if r > 1e-12:
            v = math.atan2(y, x)
            q = m
            while q > 0 and bear[q - 1] > v:  # insertion sort (N ≤ 16)
                bear[q] = bear[q - 1]
                q -= 1
            bear[q] = v
            m += 1
    if m == 0:
        return rho_max, dr_max, TWO_PI, TWO_PI
    g = bear[0] + TWO_PI - bear[m - 1]
    g_max, g_min = g, g
    for q in range(1, m):
        g = bear[q] - bear[q - 1]
        g_max = max(g_max, g)
        g_min = min(g_min, g)
    return rho_max, dr_max, g_max, g_min


@njit(cache=True, inline="always")
def _tests(dr_max, g_max, g_min, n, eps_r, eps_g):
    """The formation test (the paper's geometric goal, spec §5): N ≥ 3, every |ρ_i − l0| ≤ ε_r
    and every gap within ε_g of 2π/N. (The capture test is ``_trap``.)"""
    target = TWO_PI / n
    return n >= 3 and dr_max <= eps_r and g_max <= target + eps_g and g_min >= target - eps_g


@njit(cache=True)
def _tests_at(ax, ay, dx, dy, s, n, l0, bear, eps_r, eps_g):
    """The formation test at a_i = A_i + s D_i."""
    _, dr_max, g_max, g_min = _ring(ax, ay, dx, dy, s, n, l0, bear)
    return _tests(dr_max, g_max, g_min, n, eps_r, eps_g)


@njit(cache=True)
def ring_batch(rp, pp, l0, eps_r, eps_g, out_formed, out_radius_err, out_gap_err):
    """The formation test of B worlds now, with the formation errors (max |ρ_i − l0| m,
    max |gap − 2π/N| rad)."""
    nb, n = rp.shape[0], rp.shape[1]
    ax, ay, zero, bear = np.empty(n), np.empty(n), np.zeros(n), np.empty(n)
    for b in range(nb):
        for i in range(n):
            ax[i], ay[i] = rp[b, i, 0] - pp[b, 0], rp[b, i, 1] - pp[b, 1]
        _, dr_max, g_max, g_min = _ring(ax, ay, zero, zero, 0.0, n, l0, bear)
        out_formed[b] = _tests(dr_max, g_max, g_min, n, eps_r, eps_g)
        out_radius_err[b] = dr_max
        out_gap_err[b] = max(g_max - TWO_PI / n, TWO_PI / n - g_min)


@njit(cache=True, inline="always")
def _add_roots(a, b, c, out, cnt):
    """Append the roots of a s² + b s + c in the open interval (0, 1) to out[cnt:]."""
    if a == 0.0:
        if b != 0.0:
            s = -c / b
            if 0.0 < s < 1.0:
                out[cnt] = s
                cnt += 1
        return cnt
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return cnt
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))  # the stable form of both roots
    if q != 0.0:
        for s in (q / a, c / q):
            if 0.0 < s < 1.0:
                out[cnt] = s
                cnt += 1
    else:
        s = -b / (2.0 * a)
        if 0.0 < s < 1.0:
            out[cnt] = s
            cnt += 1
    return cnt


@njit(cache=True, inline="always")
def _angles_table(angles):
    """(P, 3) rows (φ, cos φ, sin φ) of the angles ``angles`` (rad): ``_switch_roots``' thresholds,
    their cosines and sines taken once per call, not once per world."""
    out = np.empty((len(angles), 3))
    for p, phi in enumerate(angles):
        out[p, 0], out[p, 1], out[p, 2] = phi, math.cos(phi), math.sin(phi)
    return out


@njit(cache=True)
def _switch_roots(ax, ay, dx, dy, n, radii, phis, beta0, dbeta, out):
    """All s in (0, 1) where some |a_i(s)| equals one of ``radii`` or the directed angle from
    some a_i to some a_j equals one of the angles of ``phis`` (rows (φ, cos φ, sin φ), φ rad in
    (0, 2π): ``_angles_table``); returns the count written to ``out``. A straight segment that
    misses the origin sweeps its bearing monotonically, by ``dbeta[i]`` (< π in magnitude), so
    a directed angle moves by at most |Δβ_i| + |Δβ_j|: pairs that cannot reach φ are skipped
    without solving."""
    cnt = 0
    for i in range(n):
        a2 = ax[i] * ax[i] + ay[i] * ay[i]
        dd = dx[i] * dx[i] + dy[i] * dy[i]
        bq = ax[i] * dx[i] + ay[i] * dy[i]
        for rad in radii:
            cnt = _add_roots(dd, 2.0 * bq, a2 - rad * rad, out, cnt)
    for p in range(phis.shape[0]):
        phi, cp, sp = phis[p, 0], phis[p, 1], phis[p, 2]
        for i in range(n):
            ux, uy = cp * ax[i] - sp * ay[i], sp * ax[i] + cp * ay[i]  # R(φ) A_i
            wx, wy = cp * dx[i] - sp * dy[i], sp * dx[i] + cp * dy[i]  # R(φ) D_i
            for j in range(n):
                if j == i:
                    continue
                delta = _mod_two_pi(beta0[j] - beta0[i])
                if abs(_wrap(delta - phi)) > abs(dbeta[i]) + abs(dbeta[j]) + 1e-9:
                    continue
                c0 = ux * ay[j] - uy * ax[j]
                c1 = ux * dy[j] - uy * dx[j] + wx * ay[j] - wy * ax[j]
                c2 = wx * dy[j] - wy * dx[j]
                first = cnt
                cnt = _add_roots(c2, c1, c0, out, cnt)
                q = first
                while q < cnt:  # keep only parallel (not anti-parallel) roots
                    s = out[q]
                    dot = ((ux + s * wx) * (ax[j] + s * dx[j])
                           + (uy + s * wy) * (ay[j] + s * dy[j]))
                    if dot > 0.0:
                        q += 1
                    else:
                        cnt -= 1
                        out[q] = out[cnt]
    return cnt


@njit(cache=True, inline="always")
def _fold(st, w, v, ta, tb, hold):
    """Fold an interval [ta, tb] s on which test ``w`` has value ``v`` into its streak, row
    ``st[w]`` = (value so far, ``since``: start of the current run, NaN when false, the
    ``longest`` run s, ``held``: start of the first run that lasted ``hold`` s, NaN until
    then)."""
    prev = st[w, 0] != 0.0
    if v and not prev:
        st[w, 1] = ta
    elif prev and not v:
        st[w, 2] = max(st[w, 2], ta - st[w, 1])
        st[w, 1] = np.nan
    if v:
        run = tb - st[w, 1]
        st[w, 2] = max(st[w, 2], run)
        if math.isnan(st[w, 3]) and run >= hold - TIME_TOL:
            st[w, 3] = st[w, 1]
    st[w, 0] = 1.0 if v else 0.0


@njit(cache=True)
def _ring_step(b, rpath, ppath, rp, pp, t0, t1, h, l0, eps_r, eps_g, hold, st, ax, ay, dx, dy,
               beta0, dbeta, bear, low, roots, radii_f, phis_f):
    """The formation streak (``st[1]``, the paper's l0 ring: a metric, not the capture test) of
    world b through one step whose robots all come within its reach: exact switching times on
    each segment (see ``_switch_roots``), then the resolved end. ``ax`` … ``roots`` are scratch
    arrays; ``radii_f``, ``phis_f`` the formation test's thresholds [l0 ∓ eps_r], [2π/N ∓ eps_g],
    the angles as ``_angles_table`` rows (made once per call by ``_events_loop``). Unchanged
    since v1 (v1 also folded its containment test here: ``_hold_step`` replaces that)."""
    s_n, n = rpath.shape[1] - 1, rpath.shape[2]
    form_lo2, form_hi2 = max(l0 - eps_r, 0.0) ** 2, (l0 + eps_r) ** 2
    for k in range(s_n):
        ta = t0 + k * h
        tb = t1 if k == s_n - 1 else t0 + (k + 1) * h
        can_f = n >= 3  # the formation test can hold on the segment
        for i in range(n):
            ax[i] = rpath[b, k, i, 0] - ppath[b, k, 0]
            ay[i] = rpath[b, k, i, 1] - ppath[b, k, 1]
            dx[i] = rpath[b, k + 1, i, 0] - ppath[b, k + 1, 0] - ax[i]
            dy[i] = rpath[b, k + 1, i, 1] - ppath[b, k + 1, 1] - ay[i]
            # The range on the segment spans [r_lo, r_hi] (closest approach, farther end): a
            # test that needs every range in a band is false throughout if one misses it.
            dd = dx[i] * dx[i] + dy[i] * dy[i]
            s_min = min(max(-(ax[i] * dx[i] + ay[i] * dy[i]) / dd, 0.0), 1.0) if dd > 0 else 0.0
            lo2 = (ax[i] + s_min * dx[i]) ** 2 + (ay[i] + s_min * dy[i]) ** 2
            hi2 = max(ax[i] ** 2 + ay[i] ** 2, (ax[i] + dx[i]) ** 2 + (ay[i] + dy[i]) ** 2)
            low[i] = lo2
            can_f = can_f and lo2 <= form_hi2 and hi2 >= form_lo2
        if can_f:
            for i in range(n):
                if low[i] > 1e-24:
                    beta0[i] = math.atan2(ay[i], ax[i])
                    dbeta[i] = _wrap(math.atan2(ay[i] + dy[i], ax[i] + dx[i]) - beta0[i])
                else:  # passes through the prey: no bound on its bearing
                    beta0[i], dbeta[i] = 0.0, 4.0 * PI
        if k == 0:  # the step's start (equal to the last step's end)
            v = _tests_at(ax, ay, dx, dy, 0.0, n, l0, bear, eps_r, eps_g)
            _fold(st, 1, can_f and v, t0, t0, hold)
        cnt = -1
        if can_f:
            cnt = _switch_roots(ax, ay, dx, dy, n, radii_f, phis_f, beta0, dbeta, roots)
        for q in range(1, cnt):  # insertion sort: a handful of roots (cheaper to compile)
            x, j = roots[q], q
            while j > 0 and roots[j - 1] > x:
                roots[j] = roots[j - 1]
                j -= 1
            roots[j] = x
        lo = 0.0
        for q in range(max(cnt, 0) + 1):
            hi = roots[q] if q < cnt else 1.0
            if q < cnt and (hi - lo < 1e-12 or hi > 1.0 - 1e-12):
                continue  # a double root or one at the ends: no interval of its own
            v = False
            if cnt >= 0:
                v = _tests_at(ax, ay, dx, dy, 0.5 * (lo + hi), n, l0, bear, eps_r, eps_g)
            _fold(st, 1, v, ta + lo * h, tb if q == max(cnt, 0) else ta + hi * h, hold)
            lo = hi
    for i in range(n):  # the resolved end
        ax[i], ay[i] = rp[b, i, 0] - pp[b, 0], rp[b, i, 1] - pp[b, 1]
        dx[i] = dy[i] = 0.0
    _fold(st, 1, _tests_at(ax, ay, dx, dy, 0.0, n, l0, bear, eps_r, eps_g), t1, t1, hold)
