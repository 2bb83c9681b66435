"""The step's motion: commands → speeds and headings → swept paths → resolved contacts.

Why compiled: a NumPy step of this world costs hundreds of array operations, each a few µs of
interpreter overhead, so one environment (B = 1) ran at ≈ 1,500 steps/s — far below the
PettingZoo target — and B = 4096 was overhead-bound too (measured; see benchmarks/). These
kernels are the single implementation of the world's laws (``core/world.py`` calls
``step_physics`` through ``threads``); they loop over environments and robots inside compiled
code. The swept motion is ``sweep.py``, the contact resolution ``contacts.py``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .contacts import _resolve_world
from .sweep import _sweep_segment
from .util import _wrap, borrowed


@njit(cache=True, inline="always")
def _travel(v0: float, v_des: float, gain: float, h: float) -> tuple[float, float]:
    if math.isinf(gain):
        return v_des, v_des * h
    decay = math.exp(-gain * h)
    return v_des + (v0 - v_des) * decay, v_des * h + (v0 - v_des) * (1.0 - decay) / gain



@njit(cache=True)
def step_physics(rp, rh, rs, pp, ph, ps, op, orad, act, prey_h_cmd, prey_s_cmd,
                 dt, v_max, vp_max, k1, k2, substeps, turn_max, d, prey_r, arena, has_arena,
                 out_rpath, out_ppath, out_rlen, out_plen, out_rtouch, out_ptouch):
    """One control step for B worlds, in place.

    ``act`` (B, N, 2): egocentric velocity commands as fractions of ``v_max`` (already inside
    the unit disc). Robots: speed → |cmd| by eq 12 (k1), heading → its direction by eq 13 (k2;
    inf = direct, exact straight motion; finite = ``substeps`` straight sub-steps with the
    mid-step heading). Prey: turn clipped to ``turn_max`` rad, spread uniformly (exact arc).

    Every body's motion is swept against the obstacles (inflated by its radius) and the arena
    walls (shrunk by it), segment by segment (the S = ``substeps`` sub-steps: the robots'
    straight segments, the chords of the prey's arc): at its first contact a body stops at the
    surface and, for the rest of the segment, moves with its drive's part along the surface
    (it slides along a wall, round an obstacle until its drive leads away: ``_sweep_segment``),
    so no body passes through an obstacle or a wall, however thin it is or large the step. The
    swept paths go to ``out_rpath`` (B, S+1, N, 2) and ``out_ppath`` (B, S+1, 2): the positions
    at the S+1 sub-step boundaries (index 0 = the step's start) of the motion that happened,
    before robots are pushed apart; ``update_events`` finds the events on them. ``out_rlen``
    (B, N), ``out_plen`` (B,): the lengths travelled (m). ``out_rtouch`` (B, N, M+4) and
    ``out_ptouch`` (B, M+4): when each robot and the prey touched each obstacle and wall
    (x_min, x_max, y_min, y_max) this step (s after the step's start, exact; inf: it did not).
    Then contacts are resolved (``_resolve_world``): robots apart, every body into free space.
    Headings and speeds stay the drive's.
    """
    # The caller holds the arguments for the whole call: refcount-free views for the
    # per-world functions and row slices (no atomic increment per call; see ``borrowed``).
    rp, rh, rs, pp = borrowed(rp), borrowed(rh), borrowed(rs), borrowed(pp)
    op, orad, act, arena = borrowed(op), borrowed(orad), borrowed(act), borrowed(arena)
    out_rpath, out_ppath = borrowed(out_rpath), borrowed(out_ppath)
    out_rlen, out_plen = borrowed(out_rlen), borrowed(out_plen)
    out_rtouch, out_ptouch = borrowed(out_rtouch), borrowed(out_ptouch)
    nb, n = rp.shape[0], rp.shape[1]
    h = dt / substeps
    for b in range(nb):
        # -- robots
        rtouch = out_rtouch[b]
        for i in range(n):
            for q in range(rtouch.shape[1]):
                rtouch[i, q] = np.inf
            x0, y0 = rp[b, i, 0], rp[b, i, 1]
            out_rpath[b, 0, i, 0], out_rpath[b, 0, i, 1] = x0, y0
            c, s = math.cos(rh[b, i]), math.sin(rh[b, i])
            ux = v_max * (c * act[b, i, 0] - s * act[b, i, 1])
            uy = v_max * (s * act[b, i, 0] + c * act[b, i, 1])
            speed_cmd = min(math.sqrt(ux * ux + uy * uy), v_max)
            head_cmd = math.atan2(uy, ux) if speed_cmd > 1e-9 else rh[b, i]
            x, y, total, moved_off = x0, y0, 0.0, False  # moved_off: a contact changed it
            if math.isinf(k2):
                rh[b, i] = _wrap(head_cmd)
                cx, cy = math.cos(rh[b, i]), math.sin(rh[b, i])
                v1, dist = _travel(rs[b, i], speed_cmd, k1, dt)
                ax, ay, dk = x0, y0, 0.0  # the nominal path (exact in time): its points
                for k in range(substeps):
                    if k == substeps - 1:
                        bx, by = x0 + dist * cx, y0 + dist * cy
                    else:
                        _, dk = _travel(rs[b, i], speed_cmd, k1, (k + 1) * h)
                        bx, by = x0 + dk * cx, y0 + dk * cy
                    x, y, moved_off, total = _sweep_segment(
                        x, y, ax, ay, bx, by, moved_off, total, k * h, h, op, orad, b, d,
                        arena, has_arena, rtouch, i)
                    if not moved_off:  # the nominal length so far
                        total = dist if k == substeps - 1 else dk
                    out_rpath[b, k + 1, i, 0], out_rpath[b, k + 1, i, 1] = x, y
                    ax, ay = bx, by
                rs[b, i] = v1
                out_rlen[b, i] = dist if not moved_off else total
            else:
                decay, half = math.exp(-k2 * h), math.exp(-k2 * h / 2)
                for k in range(substeps):
                    err = _wrap(rh[b, i] - head_cmd)
                    mid = head_cmd + err * half
                    v1, dist = _travel(rs[b, i], speed_cmd, k1, h)
                    bx, by = x + dist * math.cos(mid), y + dist * math.sin(mid)
                    x, y, moved_off, total = _sweep_segment(
                        x, y, x, y, bx, by, moved_off, total, k * h, h, op, orad, b, d, arena,
                        has_arena, rtouch, i)
                    if not moved_off:
                        total += dist
                    rh[b, i] = _wrap(head_cmd + err * decay)
                    rs[b, i] = v1
                    out_rpath[b, k + 1, i, 0] = x
                    out_rpath[b, k + 1, i, 1] = y
                out_rlen[b, i] = total
            rp[b, i, 0], rp[b, i, 1] = x, y
        # -- prey: an exact arc, swept chord by chord; its sub-step points are on it
        speed = min(max(prey_s_cmd[b], 0.0), vp_max)
        turn = min(max(_wrap(prey_h_cmd[b] - ph[b]), -turn_max), turn_max)
        x0, y0, h0 = pp[b, 0], pp[b, 1], ph[b]
        out_ppath[b, 0, 0], out_ppath[b, 0, 1] = x0, y0
        for q in range(out_ptouch.shape[1]):
            out_ptouch[b, q] = np.inf
        half_turn = 0.5 * turn
        x, y, total, moved_off = x0, y0, 0.0, False
        ax, ay = x0, y0
        for k in range(substeps):
            if k == substeps - 1:
                sinc = math.sin(half_turn) / half_turn if half_turn != 0.0 else 1.0
                chord = speed * dt * sinc
                bx = x0 + chord * math.cos(h0 + half_turn)
                by = y0 + chord * math.sin(h0 + half_turn)
            else:
                frac = (k + 1) / substeps
                hk = 0.5 * turn * frac
                chord_k = speed * dt * frac * (math.sin(hk) / hk if hk != 0.0 else 1.0)
                bx, by = x0 + chord_k * math.cos(h0 + hk), y0 + chord_k * math.sin(h0 + hk)
            x, y, moved_off, total = _sweep_segment(
                x, y, ax, ay, bx, by, moved_off, total, k * h, h, op, orad, b, prey_r, arena,
                has_arena, out_ptouch, b)
            if not moved_off:  # the nominal length so far (of the arc)
                total = speed * dt * ((k + 1) / substeps)
            out_ppath[b, k + 1, 0], out_ppath[b, k + 1, 1] = x, y
            ax, ay = bx, by
        pp[b, 0], pp[b, 1] = x, y
        ph[b] = _wrap(ph[b] + turn)
        ps[b] = speed
        out_plen[b] = speed * dt if not moved_off else total
        _resolve_world(b, rp, pp, op, orad, d, prey_r, arena, has_arena, out_rpath, out_ppath)
