"""The event pass of a step: contacts, formation, enclosure, capture and the reward terms.

``update_events`` sweeps every robot pair and robot–obstacle pair over the step's swept paths
(the first contact, exactly: ``_entry``/``_sweep``), times the formation ring (``ring.py``) and
the capture rule (``trap.py``) within it, and writes the per-world metrics and the robot and
prey reward terms (summed in a fixed order: ``sum_rows``, ``_terms_sum``). ``core/events.py``
calls it through ``threads``; ``core/rewards.py`` names and weighs the terms.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .ring import _angles_table, _fold, _ring, _ring_step
from .trap import EL_COLS, _heads_table, _hold_step
from .util import RESOLVE_TOL, TWO_PI, borrowed


@njit(cache=True, inline="always")
def _entry(ax, ay, dx, dy, rad2):
    """For a(s) = A + s D on [0, 1]: the first s with |a(s)|² ≤ rad2 (−1 if none) and the
    minimum of |a(s)|² (squares: no square root on the hot path)."""
    a2 = ax * ax + ay * ay
    bq = ax * dx + ay * dy
    c = a2 - rad2
    if bq >= 0.0:  # not closing in: the start is the nearest point
        return (0.0 if c <= 0.0 else -1.0), a2
    dd = dx * dx + dy * dy
    s_min = min(-bq / dd, 1.0)
    mx, my = ax + s_min * dx, ay + s_min * dy
    dmin2 = mx * mx + my * my
    if c <= 0.0:
        return 0.0, dmin2
    if dmin2 > rad2:  # misses the disc
        return -1.0, dmin2
    disc = max(bq * bq - dd * c, 0.0)
    s = c / (-bq + math.sqrt(disc))  # the smaller root, in its stable form
    return (s if s <= 1.0 else -1.0), dmin2


@njit(cache=True, inline="always")
def _rel(rpath, ppath, b, k, i, j, ox, oy):
    """Robot i at sub-step boundary k relative to robot j (j ≥ 0), the prey (j = −1) or the
    fixed point (ox, oy) (j = −2)."""
    x, y = rpath[b, k, i, 0], rpath[b, k, i, 1]
    if j >= 0:
        return x - rpath[b, k, j, 0], y - rpath[b, k, j, 1]
    if j == -1:
        return x - ppath[b, k, 0], y - ppath[b, k, 1]
    return x - ox, y - oy


@njit(cache=True, inline="always")
def _sweep(rpath, ppath, b, i, j, ox, oy, rad2, t0, h):
    """Over the step's segments (see ``_rel``): the first time (s) the distance is ≤ √rad2
    (inf if never) and the smallest squared distance."""
    t_first, min2 = np.inf, np.inf
    for k in range(rpath.shape[1] - 1):
        qx, qy = _rel(rpath, ppath, b, k, i, j, ox, oy)
        ex, ey = _rel(rpath, ppath, b, k + 1, i, j, ox, oy)
        s, d2 = _entry(qx, qy, ex - qx, ey - qy, rad2)
        if s >= 0.0 and t_first == np.inf:
            t_first = t0 + (k + s) * h
        min2 = min(min2, d2)
    return t_first, min2


@njit(cache=True, inline="always")
def _terms_sum(t):
    """``t[0] + t[1] + …`` added in that order, for reward terms ``t`` (K ≥ 1): a row's reward
    whatever the batch size (NumPy's ``sum(axis=-1)`` picks its order by the array's shape, so
    a world's reward could move by an ulp with B)."""
    total = t[0]
    for k in range(1, t.shape[0]):
        total += t[k]
    return total


@njit(cache=True)
def sum_rows(terms, out):
    """``out[r]`` = ``_terms_sum(terms[r])`` for (R, K) ``terms``."""
    for r in range(terms.shape[0]):
        out[r] = _terms_sum(terms[r])


@njit(cache=True)
def update_events(rpath, ppath, rp, pp, op, orad, in_form, time, rlen, plen, dt,
                  l0, exit_factor, d, prey_r, band_r, gap_lim, eps_r, eps_g, hold,
                  hold_cap, lam, n_heads, arena, has_arena,
                  min_sep, min_clear, robot_coll, obst_coll, path, prey_path, t_l0,
                  contained_now, contained_since, longest_contained, t_enclose, founders,
                  formed_now, formed_since, t_formation, form_radius_err, form_gap_err,
                  t_contact, t_rcoll, t_ocoll, robot_contact, obst_contact, range_before,
                  w_robot, w_prey,
                  out_range, out_ronset, out_oonset, out_enclosed, out_contact_time, out_first,
                  out_rterms, out_pterms, out_rreward, out_preward):
    """Fold one step into the metrics (in place), write its events, reward terms and rewards.

    Events are found on the swept paths of ``step_physics`` (``rpath`` (B, S+1, N, 2),
    ``ppath`` (B, S+1, 2); every body at constant velocity within each of the S segments: exact
    for the robots with the default infinite gains, the prey's exact arc replaced by its chords),
    then at the resolved end positions ``rp``, ``pp`` (resolution acts at the step's end), and
    carry their exact times: first time r ≤ l0 (``t_l0``), robot–prey contact (≤ d + prey_r,
    ``out_contact_time``, ``t_contact``), robot–robot (≤ 2d) and robot–obstacle (≤ d from the
    surface) contact onsets (a pass touched and left within the step counts; a pair resting in
    contact is not a new onset; the first of each kind timed in ``t_rcoll``, ``t_ocoll``),
    minimum separation and clearance on the paths; the capture hold (``_hold_step``: trapped,
    ``_trap``, with the barriers ``op``, ``orad`` and the walls ``arena`` (x_min, y_min, x_max,
    y_max) if ``has_arena``, ``lam`` = vi / vp, ``n_heads`` escape headings; its founders
    bitmask ``founders`` (B,); switches timed by bisection; ``t_enclose`` = start of the first
    hold that lasted ``hold_cap`` s) and the formation test's exact switching times
    (``_ring_step``; ``t_formation`` = start of its first run that lasted ``hold`` s). Reward terms:
    rewards.ROBOT_TERMS order in ``out_rterms`` (B, N, 7) with weights ``w_robot``,
    PREY_TERMS in ``out_pterms`` (B, 3) with ``w_prey``; the rewards ``out_rreward`` (B, N) and
    ``out_preward`` (B,) are each row's terms added in that order (``_terms_sum``).
    """
    n, k = rpath.shape[2], rpath.shape[2] + op.shape[1] + 4
    _events_loop(rpath, ppath, rp, pp, op, orad, in_form, time, rlen, plen, dt, l0, exit_factor, d,
                 prey_r, band_r, gap_lim, eps_r, eps_g, hold, hold_cap, lam, arena, has_arena,
                 min_sep, min_clear, robot_coll,
                 obst_coll, path, prey_path, t_l0, contained_now, contained_since,
                 longest_contained, t_enclose, founders, formed_now, formed_since, t_formation,
                 form_radius_err, form_gap_err, t_contact, t_rcoll, t_ocoll, robot_contact,
                 obst_contact, range_before, w_robot, w_prey, out_range, out_ronset, out_oonset,
                 out_enclosed, out_contact_time, out_first, out_rterms, out_pterms, out_rreward,
                 out_preward, np.empty(n),
                 np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                 np.empty(n), np.empty(4 * n * n + 8), np.empty((2, 4)), _heads_table(n_heads),
                 np.empty((k, EL_COLS)), np.empty(n), np.empty(n), np.empty(n), np.empty(n))


@njit(cache=True)
def _events_loop(rpath, ppath, rp, pp, op, orad, in_form, time, rlen, plen, dt, l0, exit_factor, d,
                prey_r, band_r, gap_lim, eps_r, eps_g, hold, hold_cap, lam, arena, has_arena,
                min_sep, min_clear, robot_coll,
                obst_coll, path, prey_path, t_l0, contained_now, contained_since,
                longest_contained, t_enclose, founders, formed_now, formed_since, t_formation,
                form_radius_err, form_gap_err, t_contact, t_rcoll, t_ocoll, robot_contact,
                obst_contact, range_before, w_robot, w_prey, out_range, out_ronset, out_oonset,
                out_enclosed, out_contact_time, out_first, out_rterms, out_pterms, out_rreward,
                out_preward, ax, ay, dx, dy, beta0, dbeta, bear, low, roots, st, heads, el, gx,
                gy, qx, qy):
    """``update_events``'s loop, its scratch given (``ax`` … ``roots``; ``st``: the two tests'
    streaks of the current world, see ``_fold``; ``heads`` the escape headings; ``el`` … ``qy``
    the trap test's scratch), borrowed with the arguments."""
    # The caller holds the arguments for the whole call: refcount-free views for the
    # per-world functions and row slices (no atomic increment per call; see ``borrowed``).
    rpath, ppath, rp, pp = borrowed(rpath), borrowed(ppath), borrowed(rp), borrowed(pp)
    op, orad = borrowed(op), borrowed(orad)
    in_form, form_radius_err = borrowed(in_form), borrowed(form_radius_err)
    form_gap_err, robot_contact = borrowed(form_gap_err), borrowed(robot_contact)
    obst_contact, w_robot = borrowed(obst_contact), borrowed(w_robot)
    w_prey, out_rterms, out_pterms = borrowed(w_prey), borrowed(out_rterms), borrowed(out_pterms)
    nb, s_n, n = rpath.shape[0], rpath.shape[1] - 1, rpath.shape[2]
    m = op.shape[1]
    h = dt / s_n
    ax, ay, dx, dy = borrowed(ax), borrowed(ay), borrowed(dx), borrowed(dy)
    beta0, dbeta, bear, low = borrowed(beta0), borrowed(dbeta), borrowed(bear), borrowed(low)
    roots, st = borrowed(roots), borrowed(st)
    founders, arena, heads, el = borrowed(founders), borrowed(arena), borrowed(heads), borrowed(el)
    gx, gy, qx, qy = borrowed(gx), borrowed(gy), borrowed(qx), borrowed(qy)
    rc, two_d = d + prey_r, 2.0 * d
    reach = l0 + eps_r  # of the formation test
    reach2, band2 = reach * reach, band_r * band_r
    l0_2, rc2, two_d2 = l0 * l0, rc * rc, two_d * two_d
    two_d_in2, two_d_out2 = (two_d - RESOLVE_TOL) ** 2, (two_d + RESOLVE_TOL) ** 2
    # The tests' thresholds, once per call (``_ring_step`` runs for every world near the ring)
    radii_f = np.array([l0 - eps_r, l0 + eps_r])
    phis_f = _angles_table((TWO_PI / n - eps_g, TWO_PI / n + eps_g))
    for b in range(nb):
        t1 = time[b]
        t0 = t1 - dt
        # -- robot–prey: l0 and contact on the path, then at the resolved end
        first_touch = np.inf
        far = False  # some robot stays beyond the formation's reach all step: it fails
        near = 0  # robots that come within the band during the step (possible guards)
        for i in range(n):
            f_l0, r2_min = _sweep(rpath, ppath, b, i, -1, 0.0, 0.0, l0_2, t0, h)
            f_touch = np.inf
            if r2_min <= rc2:
                f_touch, _ = _sweep(rpath, ppath, b, i, -1, 0.0, 0.0, rc2, t0, h)
            ex, ey = pp[b, 0] - rp[b, i, 0], pp[b, 1] - rp[b, i, 1]
            r = math.sqrt(ex * ex + ey * ey)
            out_range[b, i] = r
            far = far or min(r2_min, r * r) > reach2
            near += min(r2_min, r * r) <= band2
            if f_l0 == np.inf and r <= l0:
                f_l0 = t1
            if f_touch == np.inf and r <= rc:
                f_touch = t1
            if math.isnan(t_l0[b, i]) and f_l0 < np.inf:
                t_l0[b, i] = f_l0
            in_form[b, i] = (in_form[b, i] or f_l0 < np.inf) and r <= exit_factor * l0
            out_contact_time[b, i] = f_touch if f_touch < np.inf else np.nan
            if f_touch < first_touch:
                first_touch = f_touch
            path[b, i] += rlen[b, i]
        prey_path[b] += plen[b]
        # -- robot–robot and robot–obstacle contacts (a pair resting in contact after the
        # resolution, at 2d, is in contact: its next touch is not a new onset)
        coll = 0
        sep2 = np.inf
        first_rc, first_oc = np.inf, np.inf  # earliest contact onsets this step (s)
        clear = min_clear[b]
        for i in range(n):
            out_ronset[b, i] = 0
        for i in range(n):
            for j in range(i + 1, n):
                t_touch, dmin2 = _sweep(rpath, ppath, b, i, j, 0.0, 0.0, two_d2, t0, h)
                sep2 = min(sep2, dmin2)
                ex, ey = rp[b, j, 0] - rp[b, i, 0], rp[b, j, 1] - rp[b, i, 1]
                de2 = ex * ex + ey * ey
                sep2 = min(sep2, de2)
                if t_touch == np.inf and de2 < two_d_in2:
                    t_touch = t1
                if t_touch < np.inf and not robot_contact[b, i, j]:
                    out_ronset[b, i] += 1
                    out_ronset[b, j] += 1
                    coll += 1
                    first_rc = min(first_rc, t_touch)
                state = de2 <= two_d_out2
                robot_contact[b, i, j] = state
                robot_contact[b, j, i] = state
            oons = 0
            for q in range(m):
                lim = orad[b, q] + d
                t_touch, g2 = _sweep(rpath, ppath, b, i, -2, op[b, q, 0], op[b, q, 1], lim * lim,
                                     t0, h)
                ex, ey = rp[b, i, 0] - op[b, q, 0], rp[b, i, 1] - op[b, q, 1]
                ge2 = ex * ex + ey * ey
                g2 = min(g2, ge2)
                reach_q = clear + orad[b, q]  # only a nearer surface needs its square root
                if reach_q > 0.0 and g2 < reach_q * reach_q:
                    clear = math.sqrt(g2) - orad[b, q]
                elif reach_q <= 0.0:
                    clear = min(clear, math.sqrt(g2) - orad[b, q])
                if t_touch == np.inf and ge2 < (lim - RESOLVE_TOL) ** 2:
                    t_touch = t1
                if t_touch < np.inf and not obst_contact[b, i, q]:
                    oons += 1
                    first_oc = min(first_oc, t_touch)
                obst_contact[b, i, q] = ge2 <= (lim + RESOLVE_TOL) ** 2
            out_oonset[b, i] = oons
            obst_coll[b] += oons
        robot_coll[b] += coll
        min_sep[b] = min(min_sep[b], math.sqrt(sep2))
        min_clear[b] = clear
        if first_rc < np.inf and math.isnan(t_rcoll[b]):
            t_rcoll[b] = first_rc
        if first_oc < np.inf and math.isnan(t_ocoll[b]):
            t_ocoll[b] = first_oc
        # -- contact capture: the first touch of the episode, at its exact time
        out_first[b] = first_touch < np.inf and math.isnan(t_contact[b])
        if out_first[b]:
            t_contact[b] = first_touch
        # -- the capture hold (trapped and held, timed by bisection) and the formation test
        # (exact switching times on the path), then the end
        st[0, 0], st[0, 1] = contained_now[b], contained_since[b]
        st[0, 2], st[0, 3] = longest_contained[b], t_enclose[b]
        st[1, 0], st[1, 1], st[1, 2], st[1, 3] = formed_now[b], formed_since[b], 0.0, t_formation[b]
        # A trap needs ≥ 3 guards, or ≥ 1 and a barrier within reach of the prey this step (the
        # prey moved ≤ plen: its distance at the end bounds it).
        barrier = False
        if near >= 1 and near < 3:
            px, py = pp[b, 0], pp[b, 1]
            lim = band_r + prey_r + plen[b] + RESOLVE_TOL
            if has_arena:
                barrier = min(px - arena[0], arena[2] - px, py - arena[1], arena[3] - py) <= lim
            for q in range(m):
                if barrier:
                    break
                ex, ey = op[b, q, 0] - px, op[b, q, 1] - py
                barrier = ex * ex + ey * ey <= (lim + orad[b, q]) ** 2
        if near >= 3 or barrier:
            held_now = _hold_step(b, rpath, ppath, rp, pp, t0, t1, h, op, orad, arena, has_arena,
                                  prey_r, band_r, gap_lim, lam, rc, hold_cap, st, founders, heads,
                                  ax, ay, dx, dy, el, gx, gy, qx, qy)
        else:  # no trap anywhere on the step
            _fold(st, 0, False, t0, t1, hold_cap)
            founders[b] = 0
            held_now = False
        if held_now:  # the ring's shape while it holds the prey
            for i in range(n):
                ax[i], ay[i] = rp[b, i, 0] - pp[b, 0], rp[b, i, 1] - pp[b, 1]
                dx[i] = dy[i] = 0.0
            _, dr_max, g_max, g_min = _ring(ax, ay, dx, dy, 0.0, n, l0, bear)
            form_radius_err[b] = dr_max
            form_gap_err[b] = max(g_max - TWO_PI / n, TWO_PI / n - g_min)
        if far:  # a robot beyond the formation's reach all step (and at its end)
            _fold(st, 1, False, t0, t1, hold)
        else:
            _ring_step(b, rpath, ppath, rp, pp, t0, t1, h, l0, eps_r, eps_g, hold, st, ax, ay, dx,
                       dy, beta0, dbeta, bear, low, roots, radii_f, phis_f)
        held = math.isnan(t_enclose[b]) and not math.isnan(st[0, 3])
        contained_now[b], contained_since[b] = st[0, 0] != 0.0, st[0, 1]
        longest_contained[b], t_enclose[b] = st[0, 2], st[0, 3]
        formed_now[b], formed_since[b], t_formation[b] = st[1, 0] != 0.0, st[1, 1], st[1, 3]
        out_enclosed[b] = held
        # -- reward terms
        for i in range(n):
            rt = out_rterms[b, i]
            rt[0] = w_robot[0] * (max(range_before[b, i] - l0, 0.0)
                                  - max(out_range[b, i] - l0, 0.0))
            rt[1] = w_robot[1] if in_form[b, i] else 0.0
            rt[2] = w_robot[2] if held else 0.0
            rt[3] = w_robot[3] if (out_first[b] and out_contact_time[b, i] == first_touch) else 0.0
            rt[4] = -w_robot[4] * out_ronset[b, i]
            rt[5] = -w_robot[5] * out_oonset[b, i]
            rt[6] = -w_robot[6]
            out_rreward[b, i] = _terms_sum(rt)
        pt = out_pterms[b]
        pt[0] = w_prey[0]
        pt[1] = -w_prey[1] if held else 0.0
        pt[2] = -w_prey[2] if out_first[b] else 0.0
        out_preward[b] = _terms_sum(pt)
