"""Compiled inner loops of the per-step hot path: motion + contacts, events, observations.

Why compiled: a NumPy step of this world costs hundreds of array operations, each a few µs
of interpreter overhead, so one environment (B = 1) ran at ≈ 1,500 steps/s — far below the
PettingZoo target — and B = 4096 was overhead-bound too (measured; see benchmarks/). These
kernels are the single implementation of those laws (world.py, events.py and observe.py call
them); they loop over environments and robots inside compiled code. Everything else (the
controller, the prey models, rewards) stays NumPy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

PI = math.pi
TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def _wrap(a: float) -> float:
    """Wrap to (−π, π] (the same formula as geometry.wrap_angle)."""
    return PI - np.mod(PI - a, TWO_PI)


@njit(cache=True, inline="always")
def _travel(v0: float, v_des: float, gain: float, h: float) -> tuple[float, float]:
    if math.isinf(gain):
        return v_des, v_des * h
    decay = math.exp(-gain * h)
    return v_des + (v0 - v_des) * decay, v_des * h + (v0 - v_des) * (1.0 - decay) / gain


@njit(cache=True)
def step_physics(rp, rh, rs, pp, ph, ps, op, orad, act, prey_h_cmd, prey_s_cmd,
                 dt, v_max, vp_max, k1, k2, substeps, turn_max, d, prey_r, arena, has_arena,
                 out_pair, out_gap, out_prey, out_rlen, out_plen):
    """One control step for B worlds, in place.

    ``act`` (B, N, 2): egocentric velocity commands as fractions of ``v_max`` (already inside
    the unit disc). Robots: speed → |cmd| by eq 12 (k1), heading → its direction by eq 13 (k2;
    inf = direct, exact straight motion; finite = ``substeps`` sub-steps with the mid-step
    heading). Prey: turn clipped to ``turn_max`` rad, spread uniformly (exact arc). Then
    contacts: overlapping robots pushed apart equally, robots and prey pushed out of
    obstacles, everything clamped into the arena. ``out_pair`` (B, N, N), ``out_gap``
    (B, N, M) are measured after the motion and before the resolution.
    """
    nb, n = rp.shape[0], rp.shape[1]
    m = op.shape[1]
    h = dt / substeps
    for b in range(nb):
        # -- robots
        for i in range(n):
            c, s = math.cos(rh[b, i]), math.sin(rh[b, i])
            ux = v_max * (c * act[b, i, 0] - s * act[b, i, 1])
            uy = v_max * (s * act[b, i, 0] + c * act[b, i, 1])
            speed_cmd = min(math.sqrt(ux * ux + uy * uy), v_max)
            head_cmd = math.atan2(uy, ux) if speed_cmd > 1e-9 else rh[b, i]
            if math.isinf(k2):
                rh[b, i] = _wrap(head_cmd)
                v1, dist = _travel(rs[b, i], speed_cmd, k1, dt)
                rp[b, i, 0] += dist * math.cos(rh[b, i])
                rp[b, i, 1] += dist * math.sin(rh[b, i])
                rs[b, i] = v1
                out_rlen[b, i] = dist
            else:
                decay, half = math.exp(-k2 * h), math.exp(-k2 * h / 2)
                total = 0.0
                for _ in range(substeps):
                    err = _wrap(rh[b, i] - head_cmd)
                    mid = head_cmd + err * half
                    v1, dist = _travel(rs[b, i], speed_cmd, k1, h)
                    rp[b, i, 0] += dist * math.cos(mid)
                    rp[b, i, 1] += dist * math.sin(mid)
                    rh[b, i] = _wrap(head_cmd + err * decay)
                    rs[b, i] = v1
                    total += dist
                out_rlen[b, i] = total
        # -- prey
        speed = min(max(prey_s_cmd[b], 0.0), vp_max)
        turn = min(max(_wrap(prey_h_cmd[b] - ph[b]), -turn_max), turn_max)
        half_turn = 0.5 * turn
        sinc = math.sin(half_turn) / half_turn if half_turn != 0.0 else 1.0
        chord = speed * dt * sinc
        pp[b, 0] += chord * math.cos(ph[b] + half_turn)
        pp[b, 1] += chord * math.sin(ph[b] + half_turn)
        ph[b] = _wrap(ph[b] + turn)
        ps[b] = speed
        out_plen[b] = speed * dt
        # -- measure
        for i in range(n):
            out_pair[b, i, i] = np.inf
            for j in range(i + 1, n):
                dx, dy = rp[b, j, 0] - rp[b, i, 0], rp[b, j, 1] - rp[b, i, 1]
                dd = math.sqrt(dx * dx + dy * dy)
                out_pair[b, i, j] = dd
                out_pair[b, j, i] = dd
            for k in range(m):
                dx, dy = rp[b, i, 0] - op[b, k, 0], rp[b, i, 1] - op[b, k, 1]
                out_gap[b, i, k] = math.sqrt(dx * dx + dy * dy) - orad[b, k]
        # -- resolve: robots apart (from the measured positions), then out of obstacles
        pushx = np.zeros(n)
        pushy = np.zeros(n)
        for i in range(n):
            for j in range(n):
                dd = out_pair[b, i, j]
                if j != i and dd < 2.0 * d and dd > 1e-12:
                    f = 0.5 * (2.0 * d - dd) / dd
                    pushx[i] += f * (rp[b, i, 0] - rp[b, j, 0])
                    pushy[i] += f * (rp[b, i, 1] - rp[b, j, 1])
        for i in range(n):
            rp[b, i, 0] += pushx[i]
            rp[b, i, 1] += pushy[i]
            _push_out(rp[b, i], op[b], orad[b], d)
        _push_out(pp[b], op[b], orad[b], prey_r)
        if has_arena:
            for i in range(n):
                rp[b, i, 0] = min(max(rp[b, i, 0], arena[0] + d), arena[2] - d)
                rp[b, i, 1] = min(max(rp[b, i, 1], arena[1] + d), arena[3] - d)
            pp[b, 0] = min(max(pp[b, 0], arena[0] + prey_r), arena[2] - prey_r)
            pp[b, 1] = min(max(pp[b, 1], arena[1] + prey_r), arena[3] - prey_r)
        for i in range(n):
            dx, dy = pp[b, 0] - rp[b, i, 0], pp[b, 1] - rp[b, i, 1]
            out_prey[b, i] = math.sqrt(dx * dx + dy * dy)


@njit(cache=True, inline="always")
def _push_out(p, op, orad, radius):
    """Project the disc at ``p`` (2,) out of every obstacle it overlaps (pushes summed)."""
    px, py = 0.0, 0.0
    for k in range(op.shape[0]):
        dx, dy = p[0] - op[k, 0], p[1] - op[k, 1]
        dd = math.sqrt(dx * dx + dy * dy)
        limit = orad[k] + radius
        if dd < limit:
            if dd > 1e-12:
                px += (limit - dd) * dx / dd
                py += (limit - dd) * dy / dd
            else:
                px += limit - dd
    p[0] += px
    p[1] += py


@njit(cache=True, inline="always")
def _gap_pair(bearing, member, i):
    """(g⁺, g⁻): angles from point i to the nearest member ccw and cw; 2π where none."""
    gp, gm = TWO_PI, TWO_PI
    for j in range(bearing.shape[0]):
        if j == i or not member[j]:
            continue
        diff = np.mod(bearing[j] - bearing[i], TWO_PI)
        if diff > 0.0:
            if diff < gp:
                gp = diff
            if TWO_PI - diff < gm:
                gm = TWO_PI - diff
    return gp, gm


@njit(cache=True, inline="always")
def _gaps_uniform(bearing, ones, eps_g):
    """Every angular gap within eps_g of 2π/N (and N ≥ 3: else the prey is never enclosed)."""
    n = bearing.shape[0]
    if n < 3:
        return False
    for i in range(n):
        gp, _ = _gap_pair(bearing, ones, i)
        if abs(gp - TWO_PI / n) > eps_g:
            return False
    return True


@njit(cache=True)
def enclosure_batch(rp, pp, in_form, l0, eps_r, eps_g, out):
    """out[b] = the enclosure condition of spec §5 for world b."""
    nb, n = rp.shape[0], rp.shape[1]
    bearing = np.empty(n)
    ones = np.ones(n, dtype=np.bool_)
    for b in range(nb):
        ok = True
        for i in range(n):
            dx, dy = rp[b, i, 0] - pp[b, 0], rp[b, i, 1] - pp[b, 1]
            ok = ok and in_form[b, i] and abs(math.sqrt(dx * dx + dy * dy) - l0) <= eps_r
            bearing[i] = math.atan2(dy, dx)
        out[b] = ok and _gaps_uniform(bearing, ones, eps_g)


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


@njit(cache=True)
def update_events(rp, pp, in_form, time, pair, gap, prey_dist, rlen, plen,
                  l0, exit_factor, d, prey_r, eps_r, eps_g, hold_steps, dt,
                  min_sep, min_clear, robot_coll, obst_coll, path, prey_path, t_l0,
                  enclosed_now, enclosed_steps, t_enclose, t_contact, robot_contact,
                  obst_contact, range_before, w_robot, w_prey,
                  out_range, out_ronset, out_oonset, out_enclosed, out_contact, out_first,
                  out_rterms, out_pterms):
    """Fold one step into the metrics (in place), write the step's events (spec §5) and the
    reward terms (rewards.py: ROBOT_TERMS order in ``out_rterms`` (B, N, 7) with weights
    ``w_robot``, PREY_TERMS in ``out_pterms`` (B, 3) with ``w_prey``)."""
    nb, n = rp.shape[0], rp.shape[1]
    m = gap.shape[2]
    bearing = np.empty(n)
    ones = np.ones(n, dtype=np.bool_)
    for b in range(nb):
        t = time[b]
        all_form = True
        max_dr = 0.0
        for i in range(n):
            dx, dy = pp[b, 0] - rp[b, i, 0], pp[b, 1] - rp[b, i, 1]
            r = math.sqrt(dx * dx + dy * dy)
            out_range[b, i] = r
            in_form[b, i] = _latch(in_form[b, i], r, l0, exit_factor)
            all_form = all_form and in_form[b, i]
            max_dr = max(max_dr, abs(r - l0))
            if r <= l0 and math.isnan(t_l0[b, i]):
                t_l0[b, i] = t
            bearing[i] = math.atan2(-dy, -dx)
            path[b, i] += rlen[b, i]
        prey_path[b] += plen[b]
        coll = 0
        for i in range(n):
            ons = 0
            for j in range(n):
                pd = pair[b, i, j]
                if pd < min_sep[b]:
                    min_sep[b] = pd
                touching = pd < 2.0 * d
                if touching and not robot_contact[b, i, j]:
                    ons += 1
                robot_contact[b, i, j] = touching
            out_ronset[b, i] = ons
            coll += ons
            oons = 0
            for k in range(m):
                g = gap[b, i, k]
                if g < min_clear[b]:
                    min_clear[b] = g
                hit = g < d
                if hit and not obst_contact[b, i, k]:
                    oons += 1
                obst_contact[b, i, k] = hit
            out_oonset[b, i] = oons
            obst_coll[b] += oons
        robot_coll[b] += coll // 2
        any_contact = False
        for i in range(n):
            c = prey_dist[b, i] <= d + prey_r
            out_contact[b, i] = c
            any_contact = any_contact or c
        out_first[b] = any_contact and math.isnan(t_contact[b])
        if out_first[b]:
            t_contact[b] = t
        now = all_form and max_dr <= eps_r and _gaps_uniform(bearing, ones, eps_g)
        enclosed_now[b] = now
        enclosed_steps[b] = enclosed_steps[b] + 1 if now else 0
        held = enclosed_steps[b] >= hold_steps and math.isnan(t_enclose[b])
        out_enclosed[b] = held
        if held:
            t_enclose[b] = t - (hold_steps - 1) * dt
        for i in range(n):
            rt = out_rterms[b, i]
            rt[0] = w_robot[0] * (max(range_before[b, i] - l0, 0.0)
                                  - max(out_range[b, i] - l0, 0.0))
            rt[1] = w_robot[1] if in_form[b, i] else 0.0
            rt[2] = w_robot[2] if held else 0.0
            rt[3] = w_robot[3] if (out_contact[b, i] and out_first[b]) else 0.0
            rt[4] = -w_robot[4] * out_ronset[b, i]
            rt[5] = -w_robot[5] * out_oonset[b, i]
            rt[6] = -w_robot[6]
        out_pterms[b, 0] = w_prey[0]
        out_pterms[b, 1] = -w_prey[1] if held else 0.0
        out_pterms[b, 2] = -w_prey[2] if out_first[b] else 0.0


@njit(cache=True)
def observe(rp, rh, rs, pp, ph, ps, op, orad, in_form, L, V, vp_max, k_obs, arena, has_arena,
            robot_out, prey_out):
    """Robot observations (B, N, D) and prey observations (B, Dp), layouts as in observe.py.

    Robot (egocentric, x along its heading): speed/V, in_formation, prey xy/L, prey range/L,
    prey velocity/V, formation gaps (ccw, cw)/2π, k_obs nearest obstacles (xy/L, radius/L,
    present), the others in index order (xy/L, velocity/V, in_formation, lower index).
    Prey (its own frame): speed/vp_max, robots (xy/L, velocity/V, in_formation), k_obs nearest
    obstacles, wall distances/L (zeros without an arena).
    """
    nb, n = rp.shape[0], rp.shape[1]
    m = op.shape[1]
    bearing = np.empty(n)
    cos_h, sin_h = np.empty(n), np.empty(n)
    vel_x, vel_y = np.empty(n), np.empty(n)
    surf = np.empty(m)
    used = np.zeros(m, dtype=np.bool_)
    nearest = np.empty(k_obs, dtype=np.int64)
    o_obs = 9
    o_oth = o_obs + 4 * k_obs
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
