"""The observations: every robot's egocentric view and the prey's, flattened and normalised.

``observe`` writes robot observations (B, N, D) and prey observations (B, Dp) in the layouts of
``core/observe.py`` (``robot_obs_layout``), which calls it through ``threads`` and decodes them
back (``decode_obs``): the nearest ``k_obs`` surfaces (obstacles and walls), the other robots,
the formation gaps, and (``observe_walls``) the arena's walls. ``wall_vector`` is the one
formula of a robot's vector to a wall: the observation's ``walls`` field and the simulator's
state-sensed walls (``guidance.wall_vectors``, through ``wall_vector_rows``) both use it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .ring import _gap_pair
from .util import TWO_PI, borrowed

N_WALLS = 4
"""The arena's walls, in the order x_min, x_max, y_min, y_max."""


@njit(cache=True, inline="always")
def wall_vector(px, py, c, s, arena, w):
    """(x, y) m: the vector from a robot at (``px``, ``py``) m, heading cos ``c``, sin ``s``, to
    the nearest point of wall ``w`` (0–3: x_min, x_max, y_min, y_max) of ``arena`` (x_min,
    y_min, x_max, y_max) m, in the robot's egocentric frame (x ahead, y left). A world vector
    (dx, 0) is (c·dx, −s·dx) there; (0, dy) is (s·dy, c·dy)."""
    if w < 2:
        dx = (arena[0] if w == 0 else arena[2]) - px
        return c * dx, -s * dx
    dy = (arena[1] if w == 2 else arena[3]) - py
    return s * dy, c * dy


@njit(cache=True)
def wall_vector_rows(rp, rh, arena, out):
    """``wall_vector`` of every robot (R rows: positions ``rp`` (R, 2) m, headings ``rh`` (R,)
    rad) to each of the ``N_WALLS`` walls into ``out`` (R, 4, 2) m."""
    for r in range(rh.shape[0]):
        c, s = math.cos(rh[r]), math.sin(rh[r])
        for w in range(N_WALLS):
            out[r, w, 0], out[r, w, 1] = wall_vector(rp[r, 0], rp[r, 1], c, s, arena, w)


@njit(cache=True)
def observe(rp, rh, rs, pp, ph, ps, op, orad, in_form, L, V, vp_max, k_obs, arena, has_arena,
            obs_walls, robot_out, prey_out):
    """Robot observations (B, N, D) and prey observations (B, Dp), layouts as in observe.py.

    Robot (egocentric, x along its heading): speed/V, in_formation, prey xy/L, prey range/L,
    prey velocity/V, formation gaps (ccw, cw)/2π, k_obs nearest obstacles (xy/L, radius/L,
    present), the others in index order (xy/L, velocity/V, in_formation, lower index), and
    with ``obs_walls`` (``observe_walls`` in an arena) the 4 walls (``wall_vector``/L, last).
    Prey (its own frame): speed/vp_max, robots (xy/L, velocity/V, in_formation), k_obs nearest
    obstacles, wall distances/L (zeros without an arena).
    """
    n, m = rp.shape[1], op.shape[1]
    _observe_loop(rp, rh, rs, pp, ph, ps, op, orad, in_form, L, V, vp_max, k_obs, arena,
                  has_arena, obs_walls, robot_out, prey_out, np.empty(n), np.empty(n),
                  np.empty(n), np.empty(n), np.empty(n), np.empty(m),
                  np.zeros(m, dtype=np.bool_), np.empty(k_obs, dtype=np.int64))


@njit(cache=True)
def _observe_loop(rp, rh, rs, pp, ph, ps, op, orad, in_form, L, V, vp_max, k_obs, arena,
                  has_arena, obs_walls, robot_out, prey_out, bearing, cos_h, sin_h, vel_x,
                  vel_y, surf, used, nearest):
    """``observe``'s loop, its scratch given (``bearing`` … ``nearest``)."""
    # The caller holds the arguments for the whole call: refcount-free views for the
    # per-world functions and row slices (no atomic increment per call; see ``borrowed``).
    rp, rh, rs, pp = borrowed(rp), borrowed(rh), borrowed(rs), borrowed(pp)
    op, orad, in_form, arena = borrowed(op), borrowed(orad), borrowed(in_form), borrowed(arena)
    robot_out, prey_out = borrowed(robot_out), borrowed(prey_out)
    bearing, cos_h, sin_h, vel_x = (borrowed(bearing), borrowed(cos_h), borrowed(sin_h),
                                    borrowed(vel_x))
    vel_y, surf, used, nearest = borrowed(vel_y), borrowed(surf), borrowed(used), borrowed(nearest)
    nb, n = rp.shape[0], rp.shape[1]
    o_obs = 9
    o_oth = o_obs + 4 * k_obs
    o_wall = o_oth + 6 * (n - 1)
    for b in range(nb):
        pvx, pvy = ps[b] * math.cos(ph[b]), ps[b] * math.sin(ph[b])
        for i in range(n):
            bearing[i] = math.atan2(rp[b, i, 1] - pp[b, 1], rp[b, i, 0] - pp[b, 0])
            cos_h[i], sin_h[i] = math.cos(rh[b, i]), math.sin(rh[b, i])
            vel_x[i], vel_y[i] = rs[b, i] * cos_h[i], rs[b, i] * sin_h[i]
        for i in range(n):
            c, s = cos_h[i], sin_h[i]
            o = robot_out[b, i]
            o[0] = rs[b, i] / V
            o[1] = 1.0 if in_form[b, i] else 0.0
            dx, dy = pp[b, 0] - rp[b, i, 0], pp[b, 1] - rp[b, i, 1]
            o[2] = (c * dx + s * dy) / L
            o[3] = (-s * dx + c * dy) / L
            o[4] = math.sqrt(dx * dx + dy * dy) / L
            o[5] = (c * pvx + s * pvy) / V
            o[6] = (-s * pvx + c * pvy) / V
            gp, gm = _gap_pair(bearing, in_form[b], i)
            o[7] = gp / TWO_PI
            o[8] = gm / TWO_PI
            _write_obstacles(o, o_obs, rp[b, i], c, s, op[b], orad[b], k_obs, L, surf, used,
                             nearest)
            q = 0
            for j in range(n):
                if j == i:
                    continue
                base = o_oth + 6 * q
                dx, dy = rp[b, j, 0] - rp[b, i, 0], rp[b, j, 1] - rp[b, i, 1]
                vx, vy = vel_x[j], vel_y[j]
                o[base] = (c * dx + s * dy) / L
                o[base + 1] = (-s * dx + c * dy) / L
                o[base + 2] = (c * vx + s * vy) / V
                o[base + 3] = (-s * vx + c * vy) / V
                o[base + 4] = 1.0 if in_form[b, j] else 0.0
                o[base + 5] = 1.0 if j < i else 0.0
                q += 1
            if obs_walls:
                for w in range(N_WALLS):
                    wx, wy = wall_vector(rp[b, i, 0], rp[b, i, 1], c, s, arena, w)
                    o[o_wall + 2 * w] = wx / L
                    o[o_wall + 2 * w + 1] = wy / L
        # -- prey
        c, s = math.cos(ph[b]), math.sin(ph[b])
        o = prey_out[b]
        o[0] = ps[b] / vp_max
        for j in range(n):
            base = 1 + 5 * j
            dx, dy = rp[b, j, 0] - pp[b, 0], rp[b, j, 1] - pp[b, 1]
            vx, vy = vel_x[j], vel_y[j]
            o[base] = (c * dx + s * dy) / L
            o[base + 1] = (-s * dx + c * dy) / L
            o[base + 2] = (c * vx + s * vy) / V
            o[base + 3] = (-s * vx + c * vy) / V
            o[base + 4] = 1.0 if in_form[b, j] else 0.0
        po = 1 + 5 * n
        _write_obstacles(o, po, pp[b], c, s, op[b], orad[b], k_obs, L, surf, used, nearest)
        w = po + 4 * k_obs
        if has_arena:
            o[w] = (pp[b, 0] - arena[0]) / L
            o[w + 1] = (arena[2] - pp[b, 0]) / L
            o[w + 2] = (pp[b, 1] - arena[1]) / L
            o[w + 3] = (arena[3] - pp[b, 1]) / L
        else:
            o[w] = o[w + 1] = o[w + 2] = o[w + 3] = 0.0


@njit(cache=True, inline="always")
def _write_obstacles(o, start, p, c, s, op, orad, k_obs, L, surf, used, nearest):
    """Write the k_obs nearest obstacles seen from ``p`` (heading cos c, sin s) into
    ``o[start:]``: x, y (egocentric, / L), radius / L, present; zeros for an empty record."""
    _nearest(p, op, orad, k_obs, surf, used, nearest)
    for q in range(k_obs):
        base = start + 4 * q
        k = nearest[q]
        if k < 0:
            o[base] = o[base + 1] = o[base + 2] = o[base + 3] = 0.0
        else:
            dx, dy = op[k, 0] - p[0], op[k, 1] - p[1]
            o[base] = (c * dx + s * dy) / L
            o[base + 1] = (-s * dx + c * dy) / L
            o[base + 2] = orad[k] / L
            o[base + 3] = 1.0


@njit(cache=True, inline="always")
def _nearest(p, op, orad, k_obs, surf, used, nearest):
    """Indices of the k_obs obstacles with the nearest surface to ``p`` (−1 = none; an obstacle
    of radius 0 is an empty slot)."""
    m = op.shape[0]
    for k in range(m):
        dx, dy = op[k, 0] - p[0], op[k, 1] - p[1]
        surf[k] = math.sqrt(dx * dx + dy * dy) - orad[k]
        used[k] = not orad[k] > 0.0
    for q in range(k_obs):
        best, best_s = -1, np.inf
        for k in range(m):
            if not used[k] and surf[k] < best_s:
                best, best_s = k, surf[k]
        nearest[q] = best
        if best >= 0:
            used[best] = True
