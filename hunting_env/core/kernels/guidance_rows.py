"""Compiled paper controller (core/guidance.py's laws): the entry points, one robot's view per row.

Why compiled: the NumPy controller was hundreds of small array operations per step (call
overhead at B = 1) and candidate grids of (rows × headings × robots) at B = 4096 (the robust
search); it held a 4-robot world to ≈ 1,800 steps/s alone and a B = 4096 batch to the speed of
VMAS (benchmarks/). Here every row runs the same scalar code, in the same arithmetic order as
the laws' definitions (spec §2–§5), inside one compiled loop.

One row function (``guidance._paper_row``: everything up to the last safety layer) and the
separation filter (``guidance_avoid._separation_filter``, callable on its own) serve every
entry point:

- ``guidance_view_rows``: rows of a decoded ``LocalView`` (float64, SI units), the public
  ``guidance_step`` / ``paper_command`` (``apply_filter``);
- ``separation_view_rows``: the filter alone (``guidance.safety_filter``);
- ``guidance_obs_rows``: rows of float32 robot observations, decoded in place from
  ``robot_obs_layout`` offsets and written straight to the simulator's actions (fused: no
  ``LocalView``, no temporary arrays) — ``guidance.ObsController``, through ``threads``;
- ``turn_rate_rows``, ``closing_rows``: the turn-rate estimate and the closing test alone;
- ``unit_disc_rows``, ``prey_command_rows``: the simulator's action maths.

Parameters: ``guidance_params.py``. The row layout of views and memories (the Python side):
``core/guidance.py``.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .guidance import _closing, _estimate_turn_rate, _paper_row, _ring_closed
from .guidance_avoid import _separation_filter
from .guidance_params import ACTION_RESIDUAL, ACTION_SHIELDED, AVOID_ROBUST, PRM_VI
from .util import _norm, borrowed

# -- drivers --------------------------------------------------------------------------------------
Scratch = namedtuple("Scratch",
                     "infl considered near relevant rad tcpa dist threat hold e lim bear")


@njit(cache=True)
def _scratch(nj, nk):
    return Scratch(np.zeros(nk), np.zeros(nk, np.bool_), np.zeros(nk, np.bool_),
                   np.zeros(nj, np.bool_), np.zeros(nj), np.zeros(nj), np.zeros(nj),
                   np.zeros(nj, np.bool_), np.zeros(nj, np.bool_), np.zeros((nj + nk + 1, 2)),
                   np.zeros(nj + nk + 1), np.zeros(nj + 1))


@njit(cache=True, inline="always")
def _borrowed_scratch(s):
    """``s`` with every array ``borrowed`` (same validity rule)."""
    return Scratch(borrowed(s.infl), borrowed(s.considered), borrowed(s.near),
                   borrowed(s.relevant), borrowed(s.rad), borrowed(s.tcpa), borrowed(s.dist),
                   borrowed(s.threat), borrowed(s.hold), borrowed(s.e), borrowed(s.lim),
                   borrowed(s.bear))


@njit(cache=True)
def guidance_view_rows(speed, in_form, prey_rel, prey_vel, orel, orad, other_rel, other_vel,
                       other_inf, other_lower, gaps, walls, m_oside, m_aside, m_partner,
                       m_aspect, m_rate, m_seen, alpha, prm, tracking, avoidance, offsets, grid,
                       apply_filter, out_cmd, out_mode, out_oside, out_aside, out_partner,
                       out_aspect, out_rate, out_seen):
    """The controller over R rows of a decoded view (LocalView fields flattened to rows:
    (R,), (R, 2), (R, K, 2), (R, J, 2), ...); memory in ``m_*`` (R,), results in ``out_*``.
    ``apply_filter``: pass the command through the last safety layer (the robust rule's
    separation filter); False gives the paper command alone. ``gaps`` (the view's observed
    formation gaps) is not read: the formation law takes the gaps to the ring's members,
    joining robots included, from ``other_rel`` (``_member_gaps``). ``walls`` (R, W, 2) m: the
    walls the controller reads (W = 0: none), as ``guidance_obs_rows`` reads its own — the
    formation law's, and discs after the obstacles in the filter (``_with_wall_discs``)."""
    nk = orel.shape[1] + walls.shape[1]
    _view_rows_loop(speed, in_form, prey_rel, prey_vel, orel, orad, other_rel, other_vel,
                    other_inf, other_lower, gaps, walls, m_oside, m_aside, m_partner, m_aspect,
                    m_rate, m_seen, alpha, prm, tracking, avoidance, offsets, grid, apply_filter,
                    out_cmd, out_mode, out_oside, out_aside, out_partner, out_aspect, out_rate,
                    out_seen, _scratch(other_rel.shape[1], nk), np.zeros((nk, 2)),
                    np.zeros(nk))


@njit(cache=True)
def _view_rows_loop(speed, in_form, prey_rel, prey_vel, orel, orad, other_rel, other_vel,
                    other_inf, other_lower, gaps, walls, m_oside, m_aside, m_partner, m_aspect,
                    m_rate, m_seen, alpha, prm, tracking, avoidance, offsets, grid, apply_filter,
                    out_cmd, out_mode, out_oside, out_aside, out_partner, out_aspect, out_rate,
                    out_seen, s, sorel, sorad):
    """``guidance_view_rows``'s loop, scratch ``s`` and the filter's obstacles-and-walls rows
    (``sorel``, ``sorad``) given: its arguments (alive for the call) are ``borrowed`` for the
    row functions."""
    s = _borrowed_scratch(s)
    orel, orad, other_rel, other_vel = (borrowed(orel), borrowed(orad), borrowed(other_rel),
                                        borrowed(other_vel))
    other_inf, other_lower, walls = borrowed(other_inf), borrowed(other_lower), borrowed(walls)
    prm, offsets, grid = borrowed(prm), borrowed(offsets), borrowed(grid)
    sorel, sorad = borrowed(sorel), borrowed(sorad)
    for r in range(speed.shape[0]):
        cx, cy, mode, os_, as_, pt, asp, rate, seen = _paper_row(
            speed[r], in_form[r], prey_rel[r, 0], prey_rel[r, 1], prey_vel[r, 0], prey_vel[r, 1],
            orel[r], orad[r], other_rel[r], other_vel[r], other_inf[r], other_lower[r],
            alpha[r], m_oside[r], m_aside[r], m_partner[r],
            m_aspect[r], m_rate[r], m_seen[r], prm, tracking, avoidance, offsets, s, walls[r])
        if apply_filter and avoidance == AVOID_ROBUST:
            sensed_rel, sensed_rad = _with_wall_discs(orel[r], orad[r], walls[r], sorel, sorad)
            cx, cy = _separation_filter(cx, cy, other_rel[r], sensed_rel, sensed_rad, prm, grid,
                                        s.e, s.lim, prey_rel[r, 0], prey_rel[r, 1],
                                        _norm(prey_vel[r, 0], prey_vel[r, 1]))
        out_cmd[r, 0], out_cmd[r, 1] = cx, cy
        out_mode[r], out_oside[r], out_aside[r], out_partner[r] = mode, os_, as_, pt
        out_aspect[r], out_rate[r], out_seen[r] = asp, rate, seen


@njit(cache=True)
def separation_view_rows(other_rel, orel, orad, walls, prey_rel, prey_vel, cmd, prm, grid,
                         out_cmd):
    """The robust rule's separation filter alone over R rows: commands ``cmd`` (R, 2) m/s of
    the views (other robots ``other_rel`` (R, J, 2), obstacles ``orel``/``orad``, the walls
    ``walls`` (R, W, 2) m as discs after them (``_with_wall_discs``; W = 0: none), the prey
    ``prey_rel``/``prey_vel`` (R, 2)) into ``out_cmd`` (R, 2)."""
    nk = orel.shape[1] + walls.shape[1]
    s = _scratch(other_rel.shape[1], nk)
    _separation_rows_loop(other_rel, orel, orad, walls, prey_rel, prey_vel, cmd, prm, grid,
                          out_cmd, s.e, s.lim, np.zeros((nk, 2)), np.zeros(nk))


@njit(cache=True)
def _separation_rows_loop(other_rel, orel, orad, walls, prey_rel, prey_vel, cmd, prm, grid,
                          out_cmd, e, lim, sorel, sorad):
    """``separation_view_rows``'s loop, scratch ``e``, ``lim`` and the obstacles-and-walls rows
    ``sorel``, ``sorad`` given (``borrowed`` inside)."""
    other_rel, orel, orad, walls = (borrowed(other_rel), borrowed(orel), borrowed(orad),
                                    borrowed(walls))
    prm, grid, e, lim = borrowed(prm), borrowed(grid), borrowed(e), borrowed(lim)
    sorel, sorad = borrowed(sorel), borrowed(sorad)
    for r in range(cmd.shape[0]):
        sensed_rel, sensed_rad = _with_wall_discs(orel[r], orad[r], walls[r], sorel, sorad)
        out_cmd[r, 0], out_cmd[r, 1] = _separation_filter(
            cmd[r, 0], cmd[r, 1], other_rel[r], sensed_rel, sensed_rad, prm, grid, e, lim,
            prey_rel[r, 0], prey_rel[r, 1], _norm(prey_vel[r, 0], prey_vel[r, 1]))


@njit(cache=True)
def turn_rate_rows(speed, prey_rel, prey_vel, m_aspect, m_rate, m_seen, prm, out_rate,
                   out_aspect, out_seen):
    """The prey turn-rate estimate alone over R rows (``_estimate_turn_rate``)."""
    for r in range(speed.shape[0]):
        out_rate[r], out_aspect[r], out_seen[r] = _estimate_turn_rate(
            speed[r], prey_rel[r, 0], prey_rel[r, 1], prey_vel[r, 0], prey_vel[r, 1],
            m_aspect[r], m_rate[r], m_seen[r], prm, math.atan2(prey_rel[r, 1], prey_rel[r, 0]))


@njit(cache=True)
def closing_rows(in_form, prey_rel, other_rel, other_inf, other_lower, prm, ring_only,
                 out):
    """Over R rows: the ring holds the prey (``ring_only``) or this robot is in contact
    capture's closing phase (``_closing``), into ``out`` (R,) bool."""
    bear = np.zeros(other_rel.shape[1] + 1)
    for r in range(in_form.shape[0]):
        if ring_only:
            out[r] = _ring_closed(in_form[r], prey_rel[r, 0], prey_rel[r, 1], other_rel[r],
                                  other_inf[r], bear)
        else:
            out[r] = _closing(in_form[r], prey_rel[r, 0], prey_rel[r, 1], other_rel[r],
                              other_inf[r], other_lower[r], prm, bear)


@njit(cache=True)
def guidance_obs_rows(obs, layout, k_obs, n_others, length_scale, m_oside, m_aside, m_partner,
                      m_aspect, m_rate, m_seen, alpha, prm, tracking, avoidance, offsets, grid,
                      learner, action_mode, walls, out_act, out_act64, out_mode, out_oside,
                      out_aside, out_partner, out_aspect, out_rate, out_seen):
    """The controller over R rows of robot observations ``obs`` (R, D) (float32 or float64),
    decoded as ``observe.decode_obs`` does (``layout``: the start offsets of self_speed,
    self_in_formation, prey_pos, prey_vel, formation_gaps, obstacles, others), written as
    actions: ``out_act`` (R, 2) float32 = ``sim.velocity_to_action`` of the command, and
    ``out_act64`` (R, 2) = that action in float64 after ``sim.clip_unit_disc`` (what the
    simulator steps with). ``action_mode`` (``guidance_params.ACTION_*``) says what
    ``learner`` (R, 2) is — a learner's action, fractions of vi, scaled back onto the unit
    disc — and ``ACTION_SCRIPTED`` that there is none (``learner`` is then not read):

    - ``ACTION_RESIDUAL``: added to the paper command before the safety filter, the sum capped
      at vi (``robot_action='residual'``); a zero residual changes nothing;
    - ``ACTION_SHIELDED``: the command itself, in place of the paper's (the paper row is not
      run), through the robust rule's separation filter whatever ``avoidance`` is
      (``robot_action='shielded'``). An action the filter passes unchanged comes out as it
      went in: ``out_act64`` is its ``sim.clip_unit_disc`` (the bits a 'direct' action steps
      with), ``out_act`` that as float32; one the filter changed is written as the
      controller's command is. The memory is not advanced: ``out_*`` are the memory ``m_*``
      as given, with ``out_mode`` −1 (not driven by the controller).

    The filter reads only the decoded other robots and obstacles (and d, vi, dt, the grid):
    nothing the paper row computes. ``walls`` (R, W, 2) m: each row's vector from the robot's
    centre to the nearest point of each of W arena walls, in its egocentric frame (W = 0:
    none). The filter takes each wall as one more obstacle (``_wall_disc``): without it a
    learner pressing a robot into a wall slides along it, a motion the filter did not check,
    into the robot beside it (measured: 9 robots, 8 obstacles, a 30 m arena, random actions).
    The controller (when walls are given: ``controller.sense_walls``) takes them the same way
    in its last safety layer — as discs after the K obstacles, in the separation filter only
    (as tracking obstacles their collision cones turned robots along a wall beside a prey
    pinned to it, never letting them close in) — and its formation law closes the arcs of the
    ring they cut off (``guidance._wall_gaps``) and cuts the prey's velocity fed forward at a
    wall (``guidance._wall_stopped_velocity``)."""
    nk = k_obs + walls.shape[1]
    _obs_rows_loop(obs, layout, k_obs, n_others, length_scale, m_oside, m_aside, m_partner,
                   m_aspect, m_rate, m_seen, alpha, prm, tracking, avoidance, offsets, grid,
                   learner, action_mode, walls, out_act, out_act64, out_mode, out_oside,
                   out_aside, out_partner, out_aspect, out_rate, out_seen,
                   _scratch(n_others, nk), np.zeros((k_obs, 2)), np.zeros(k_obs),
                   np.zeros((n_others, 2)), np.zeros((n_others, 2)),
                   np.zeros(n_others, np.bool_), np.zeros(n_others, np.bool_),
                   np.zeros((nk, 2)), np.zeros(nk), np.zeros((n_others + nk + 1, 2)),
                   np.zeros(n_others + nk + 1))


@njit(cache=True)
def _obs_rows_loop(obs, layout, k_obs, n_others, length_scale, m_oside, m_aside, m_partner,
                   m_aspect, m_rate, m_seen, alpha, prm, tracking, avoidance, offsets, grid,
                   learner, action_mode, walls, out_act, out_act64, out_mode, out_oside,
                   out_aside, out_partner, out_aspect, out_rate, out_seen, s, orel, orad, rel,
                   vel, oinf, olow, sorel, sorad, se, slim):
    """``guidance_obs_rows``'s loop, scratch ``s`` and the decoded row's arrays (``orel`` …
    ``olow``) given, and the shielded filter's: the obstacles then the walls as discs
    (``sorel``, ``sorad``), its scratch (``se``, ``slim``). Its arguments (alive for the call)
    are ``borrowed`` for the row functions."""
    big_l, vi = length_scale, prm[PRM_VI]
    # layout[4] (formation_gaps) is not read: the law takes the members' gaps (_member_gaps).
    o_sp, o_form, o_prey, o_pvel, o_obs, o_oth = (layout[0], layout[1], layout[2], layout[3],
                                                  layout[5], layout[6])
    s, obs = _borrowed_scratch(s), borrowed(obs)
    orel, orad, rel, vel = borrowed(orel), borrowed(orad), borrowed(rel), borrowed(vel)
    oinf, olow = borrowed(oinf), borrowed(olow)
    prm, offsets, grid = borrowed(prm), borrowed(offsets), borrowed(grid)
    sorel, sorad, se, slim = borrowed(sorel), borrowed(sorad), borrowed(se), borrowed(slim)
    walls = borrowed(walls)
    for r in range(obs.shape[0]):
        o = obs[r]
        for k in range(k_obs):
            b = o_obs + 4 * k
            orel[k, 0], orel[k, 1] = np.float64(o[b]) * big_l, np.float64(o[b + 1]) * big_l
            orad[k] = np.float64(o[b + 2]) * big_l if o[b + 3] > 0.5 else 0.0
        for j in range(n_others):
            b = o_oth + 6 * j
            rel[j, 0], rel[j, 1] = np.float64(o[b]) * big_l, np.float64(o[b + 1]) * big_l
            vel[j, 0], vel[j, 1] = np.float64(o[b + 2]) * vi, np.float64(o[b + 3]) * vi
            oinf[j], olow[j] = o[b + 4] > 0.5, o[b + 5] > 0.5
        # the obstacles, then the walls as discs (the filter's)
        sensed_rel, sensed_rad = _with_wall_discs(orel, orad, walls[r], sorel, sorad)
        prx, pry = np.float64(o[o_prey]) * big_l, np.float64(o[o_prey + 1]) * big_l
        pvx, pvy = np.float64(o[o_pvel]) * vi, np.float64(o[o_pvel + 1]) * vi
        prey_speed = _norm(pvx, pvy)
        if action_mode == ACTION_SHIELDED:
            # The learner's command (its action on the unit disc × vi), the filter, and back to
            # an action: a command the filter passes is the action itself (no ·vi/vi rounding).
            ux, uy = unit_disc(learner[r, 0], learner[r, 1])
            cx, cy = ux * vi, uy * vi
            fx, fy = _separation_filter(cx, cy, rel, sensed_rel, sensed_rad, prm, grid, se,
                                        slim, prx, pry, prey_speed)
            passed = fx == cx and fy == cy
            if not passed:
                ux, uy = unit_disc(fx / vi, fy / vi)
            mode, os_, as_, pt = -1, m_oside[r], m_aside[r], m_partner[r]
            asp, rate, seen = m_aspect[r], m_rate[r], m_seen[r]
        else:
            passed = False
            cx, cy, mode, os_, as_, pt, asp, rate, seen = _paper_row(
                np.float64(o[o_sp]) * vi, o[o_form] > 0.5, prx, pry, pvx, pvy, orel, orad, rel,
                vel,
                oinf, olow, alpha[r], m_oside[r], m_aside[r], m_partner[r], m_aspect[r],
                m_rate[r], m_seen[r], prm, tracking, avoidance, offsets, s, walls[r])
            if action_mode == ACTION_RESIDUAL:
                rx, ry = unit_disc(learner[r, 0], learner[r, 1])
                rx, ry = rx * vi, ry * vi
                if rx != 0 or ry != 0:  # untouched rows keep the controller's bits exactly
                    sx, sy = unit_disc((cx + rx) / vi, (cy + ry) / vi)
                    cx, cy = sx * vi, sy * vi
            if avoidance == AVOID_ROBUST:
                cx, cy = _separation_filter(cx, cy, rel, sensed_rel, sensed_rad, prm, grid,
                                            s.e, s.lim, prx, pry, prey_speed)
            # sim.velocity_to_action: the command / vi on the unit disc.
            ux, uy = unit_disc(cx / vi, cy / vi)
        # As float32, then sim.clip_unit_disc of that action in float64 — except a learner's
        # command the shield passed: the simulator steps it as given (the direct action's bits).
        ax, ay = np.float32(ux), np.float32(uy)
        out_act[r, 0], out_act[r, 1] = ax, ay
        if passed:
            out_act64[r, 0], out_act64[r, 1] = ux, uy
        else:
            out_act64[r, 0], out_act64[r, 1] = unit_disc(np.float64(ax), np.float64(ay))
        out_mode[r], out_oside[r], out_aside[r], out_partner[r] = mode, os_, as_, pt
        out_aspect[r], out_rate[r], out_seen[r] = asp, rate, seen


@njit(cache=True, inline="always")
def _with_wall_discs(orel, orad, walls, sorel, sorad):
    """(centres (K + W, 2) m, radii (K + W,) m): the K obstacles ``orel``/``orad`` of one row,
    then each of its W walls ``walls`` (W, 2) m as the filter's disc (``_wall_disc``), written
    into ``sorel``/``sorad`` (K + W rows); with no wall (W = 0) the obstacles themselves. The
    one place every entry point (observations, views, the shield) lists the walls."""
    n_walls = walls.shape[0]
    if n_walls == 0:
        return orel, orad
    k_obs = orel.shape[0]
    for k in range(k_obs):
        sorel[k, 0], sorel[k, 1], sorad[k] = orel[k, 0], orel[k, 1], orad[k]
    for w in range(n_walls):
        q = k_obs + w
        sorel[q, 0], sorel[q, 1], sorad[q] = _wall_disc(walls[w, 0], walls[w, 1])
    return sorel, sorad


WALL_DISC_RADIUS = 1000.0
"""m: the radius of the disc that stands for a wall in the shielded filter (``_wall_disc``)."""


@njit(cache=True, inline="always")
def _wall_disc(wx, wy):
    """A wall as the separation filter's obstacle (x, y, radius): the disc of radius
    ``WALL_DISC_RADIUS`` tangent to the wall at its nearest point (``wx``, ``wy``) (m,
    egocentric), behind it. The filter bounds the velocity toward an obstacle's centre by its
    gap: here the wall's normal and the robot's distance to the wall, exactly as a half-plane
    (the disc's curvature is never read), to ~1e-13 m. A zero vector (the centre on the wall,
    which the arena's free space excludes) is no disc (radius 0: absent)."""
    dist = _norm(wx, wy)
    if dist <= 0.0:
        return 0.0, 0.0, 0.0
    f = (dist + WALL_DISC_RADIUS) / dist
    return wx * f, wy * f, WALL_DISC_RADIUS


@njit(cache=True, inline="always")
def unit_disc(x, y):
    """(x, y) scaled back onto the unit disc if longer than 1 (``sim.clip_unit_disc``): any
    finite vector keeps its direction, also one whose length overflows (scaled by its largest
    component first: a unit vector at full speed, not a zero one)."""
    n = _norm(x, y)
    if math.isinf(n):
        big = max(abs(x), abs(y))  # the largest entry becomes ±1
        bx, by = x / big, y / big
        nb = _norm(bx, by)
        return bx / nb, by / nb
    f = min(1.0, 1.0 / max(n, 1e-12))
    return x * f, y * f


@njit(cache=True)
def unit_disc_rows(a, out):
    """``unit_disc`` of every row of ``a`` (R, 2) into ``out`` (R, 2)."""
    for r in range(a.shape[0]):
        out[r, 0], out[r, 1] = unit_disc(a[r, 0], a[r, 1])


@njit(cache=True)
def prey_command_rows(heading, unit, turn, prey_speed, out_heading, out_speed):
    """The learned prey's command (B,) from its action ``unit`` (B, 2) on the unit disc and
    that action's direction ``turn`` rad (its own frame): heading ``heading + turn`` rad (kept
    where the action is ~zero: no direction), speed ``prey_speed`` × the action's length m/s."""
    for r in range(heading.shape[0]):
        length = _norm(unit[r, 0], unit[r, 1])
        out_heading[r] = heading[r] + turn[r] if length > 1e-9 else heading[r]
        out_speed[r] = prey_speed * length
