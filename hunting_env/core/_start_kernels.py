"""Compiled random start placement (core/scenarios.py's 'random' and 'chase' scenarios).

Why compiled: a NumPy reset of one world was dozens of tiny array operations (≈ 170 µs, nearly
all interpreter overhead), and SB3 training with same-step autoreset resets one or two worlds
about every other step. Here each world runs the same scalar formulas, in the same arithmetic
order as the NumPy expressions they replaced (no fastmath), so every start is bit for bit what
it was — v0's seeds keep v0's starts, and the shipped policies replay exactly.

The one operation that stays in NumPy is atan2: NumPy evaluates ``np.arctan2`` with SVML on
AVX-512 machines, which differs from the C library's ``atan2`` (what compiled code calls) by an
ulp in a few per cent of calls, while ``sin``, ``cos`` and ``sqrt`` agree. Every angle a start
needs comes from the robots' positions alone, so a reset is two kernels around one vectorised
``geometry.angle_of`` call:

1. ``place_robots``: the prey's start and heading, the robots' starts (the first of their
   random candidates clear of the fixed obstacles), and ``start_vectors``: prey − robot (the
   robots' initial headings, the line of sight) and robot − prey (the side an obstacle between
   them is shifted to);
2. NumPy: the exact window search (``scenarios._search_windows``) for robots none of whose
   candidates was clear (rare; fixed obstacles only), then ``angle_of`` of all the vectors;
3. ``place_obstacles``: the random obstacles slot by slot (the first of each slot's candidates
   clear of the robots, the prey, the obstacles placed so far, the fixed ones and the walls),
   then the fixed obstacles.

Parameters travel as one float64 array (``SP_*`` indices; ``scenarios._start_params`` builds
it from a config).
"""

from __future__ import annotations

import math

from numba import njit

from . import _kernel_cache  # noqa: F401  (before any @njit(cache=True): see its docstring)

PI = math.pi
TWO_PI = 2.0 * math.pi
HALF_PI = math.pi / 2

# Indices into the parameter array.
(SP_CX, SP_CY, SP_R_MIN, SP_R_SPAN, SP_SLOT, SP_JITTER2, SP_CHASE_FIRST, SP_ROBOT_R, SP_CLEARANCE,
 SP_OBS_R0, SP_OBS_R_SPAN, SP_PREY_CLEAR, SP_FAR) = range(13)
N_SP = 13


@njit(cache=True)
def start_vectors(robot_pos, prey_pos, vec):
    """``vec[0]`` (B, N, 2) = prey − robot; ``vec[1]``, where present, = robot − prey (m)."""
    for b in range(robot_pos.shape[0]):
        px, py = prey_pos[b, 0], prey_pos[b, 1]
        for i in range(robot_pos.shape[1]):
            rx, ry = robot_pos[b, i, 0], robot_pos[b, i, 1]
            vec[0, b, i, 0], vec[0, b, i, 1] = px - rx, py - ry
            if vec.shape[0] > 1:
                vec[1, b, i, 0], vec[1, b, i, 1] = rx - px, ry - py


@njit(cache=True, inline="always")
def _clear_of_fixed(x, y, fixed, radius, clearance):
    """Whether the disc of ``radius`` at (x, y) is ``clearance`` clear of every fixed obstacle
    (``fixed`` (F, 3): x, y, radius m): sqrt(dx² + dy²) − R − radius ≥ clearance."""
    for f in range(fixed.shape[0]):
        dx, dy = x - fixed[f, 0], y - fixed[f, 1]
        if not math.sqrt(dx * dx + dy * dy) - fixed[f, 2] - radius >= clearance:
            return False
    return True


@njit(cache=True)
def clear_of_fixed(pos, fixed, radius, clearance, out):
    """``out[p]`` (P,) bool: ``_clear_of_fixed`` at ``pos[p]`` (P, 2) m (the one clearance rule
    of the starts, for ``scenarios.check_start`` and the exact search's result too)."""
    for p in range(pos.shape[0]):
        out[p] = _clear_of_fixed(pos[p, 0], pos[p, 1], fixed, radius, clearance)


@njit(cache=True, inline="always")
def _inside_arena(x, y, radius, arena):
    """Whether the disc of ``radius`` at (x, y) lies inside ``arena`` (x0, y0, x1, y1) m,
    touching allowed."""
    return (x - radius >= arena[0] and x + radius <= arena[2]
            and y - radius >= arena[1] and y + radius <= arena[3])


@njit(cache=True)
def inside_arena(pos, radius, arena, out):
    """``out[p]`` (P,) bool: ``_inside_arena`` of the disc ``radius[p]`` at ``pos[p]`` (P, 2) m
    (the one arena rule of the starts, for ``scenarios.check_start`` too)."""
    for p in range(pos.shape[0]):
        out[p] = _inside_arena(pos[p, 0], pos[p, 1], radius[p], arena)


@njit(cache=True)
def place_robots(u, prm, fixed, chase, tries, k_further, robot_pos, prey_pos, prey_heading,
                 missed, search, vec):
    """The prey's start and the robots' starts of B worlds from uniforms ``u`` (B, K).

    Uniforms (v0's layout): [0] prey heading, [1 + i] robot i's range, [1 + N] the first slot's
    bearing ('random'; ``chase`` takes it from the heading), [2 + N + i] robot i's bearing
    jitter, and from ``k_further`` robot i's further (bearing, range) candidates, ``tries`` in
    all. Writes ``robot_pos`` (B, N, 2), ``prey_pos`` (B, 2), ``prey_heading`` (B,) rad in
    (−π, π], and for each robot none of whose candidates is clear of ``fixed``: ``missed``
    (B, N) True and ``search`` (B, N, 3) = its window's centre bearing (rad), preferred range
    (m) and bearing fraction for the exact search (``robot_pos`` then holds the first
    candidate). Returns the number of such robots; when none, also the ``start_vectors``.
    """
    nb, n = robot_pos.shape[0], robot_pos.shape[1]
    cx, cy = prm[SP_CX], prm[SP_CY]
    r_min, r_span, slot, jitter2 = prm[SP_R_MIN], prm[SP_R_SPAN], prm[SP_SLOT], prm[SP_JITTER2]
    robot_r, clearance = prm[SP_ROBOT_R], prm[SP_CLEARANCE]
    n_missed = 0
    for b in range(nb):
        prey_pos[b, 0], prey_pos[b, 1] = cx, cy
        heading = TWO_PI * u[b, 0] - PI
        if heading <= -PI:
            heading = PI
        prey_heading[b] = heading
        # chase: slots across the sector behind the prey; random: evenly spread slots from a
        # drawn bearing (all sides)
        first = heading + PI - prm[SP_CHASE_FIRST] + slot / 2 if chase else TWO_PI * u[b, 1 + n]
        for i in range(n):
            # Written as v0 wrote it (jitter 0.35 of a slot: 0.7·(u − ½)).
            for t in range(tries):
                if t == 0:
                    ub, ur = u[b, 2 + n + i], u[b, 1 + i]
                else:
                    k = k_further + (i * (tries - 1) + t - 1) * 2
                    ub, ur = u[b, k], u[b, k + 1]
                bearing = first + (i + jitter2 * (ub - 0.5)) * slot
                rng = r_min + r_span * ur
                x, y = cx + rng * math.cos(bearing), cy + rng * math.sin(bearing)
                if t == 0:
                    robot_pos[b, i, 0], robot_pos[b, i, 1] = x, y
                if _clear_of_fixed(x, y, fixed, robot_r, clearance):
                    robot_pos[b, i, 0], robot_pos[b, i, 1] = x, y
                    break
                if t == tries - 1:  # no candidate is clear: the exact search places it
                    missed[b, i] = True
                    search[b, i, 0] = first + slot * i
                    search[b, i, 1] = r_min + r_span * u[b, 1 + i]
                    search[b, i, 2] = u[b, 2 + n + i]
                    n_missed += 1
    if n_missed == 0:
        start_vectors(robot_pos, prey_pos, vec)
    return n_missed


@njit(cache=True)
def place_obstacles(u, prm, fixed, arena, has_arena, tries, k0, robot_pos, prey_pos, side_angle,
                    obstacle_pos, obstacle_radius):
    """The random obstacles, then the fixed ones, of B worlds: ``obstacle_pos`` (B, M + F, 2)
    m and ``obstacle_radius`` (B, M + F) m.

    Slot s takes the first of its ``tries`` candidates (uniforms from ``k0 + 4·tries·s``:
    radius, robot, fraction of the way from the prey to it, sideways shift) that keeps clear of
    the prey, the robots, the obstacles placed so far and the fixed ones, inside the arena;
    with none it is absent (at SP_FAR, radius 0). ``side_angle`` (B, N) rad: the bearing of
    each robot from the prey (NumPy's atan2 of ``start_vectors``' robot − prey).
    """
    nb, n = robot_pos.shape[0], robot_pos.shape[1]
    m, nf = obstacle_pos.shape[1] - fixed.shape[0], fixed.shape[0]
    r0, r_span, prey_clear = prm[SP_OBS_R0], prm[SP_OBS_R_SPAN], prm[SP_PREY_CLEAR]
    d, far = prm[SP_ROBOT_R], prm[SP_FAR]
    for b in range(nb):
        px, py = prey_pos[b, 0], prey_pos[b, 1]
        for s in range(m):
            found = False
            for t in range(tries):
                k = k0 + (s * tries + t) * 4
                radius = r0 + r_span * u[b, k]
                # Between the prey and one of the robots, where the robots will have to avoid it.
                who = min(int(u[b, k + 1] * n), n - 1)
                sx, sy = robot_pos[b, who, 0], robot_pos[b, who, 1]
                frac = 0.3 + 0.5 * u[b, k + 2]
                shift = 3.0 * (u[b, k + 3] - 0.5)
                side = side_angle[b, who] + HALF_PI
                x = (px + frac * (sx - px)) + shift * math.cos(side)
                y = (py + frac * (sy - py)) + shift * math.sin(side)
                dx, dy = x - px, y - py
                ok = math.sqrt(dx * dx + dy * dy) > radius + prey_clear
                for j in range(n):
                    if not ok:
                        break
                    dx, dy = x - robot_pos[b, j, 0], y - robot_pos[b, j, 1]
                    ok = math.sqrt(dx * dx + dy * dy) > radius + d + 1.0
                for j in range(s + nf):  # the random obstacles placed so far, the fixed ones
                    if not ok:
                        break
                    if j < s:
                        ox, oy, orad = obstacle_pos[b, j, 0], obstacle_pos[b, j, 1], \
                            obstacle_radius[b, j]
                    else:
                        ox, oy, orad = fixed[j - s, 0], fixed[j - s, 1], fixed[j - s, 2]
                    dx, dy = x - ox, y - oy
                    ok = math.sqrt(dx * dx + dy * dy) > radius + orad + 2 * d + 1.0
                if ok and has_arena:
                    ok = _inside_arena(x, y, radius, arena)
                if ok:
                    obstacle_pos[b, s, 0], obstacle_pos[b, s, 1] = x, y
                    obstacle_radius[b, s] = radius
                    found = True
                    break
            if not found:  # absent from this episode
                obstacle_pos[b, s, 0], obstacle_pos[b, s, 1] = far, far
                obstacle_radius[b, s] = 0.0
        for f in range(nf):
            obstacle_pos[b, m + f, 0], obstacle_pos[b, m + f, 1] = fixed[f, 0], fixed[f, 1]
            obstacle_radius[b, m + f] = fixed[f, 2]
