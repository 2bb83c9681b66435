"""The paper controller's parameters as the kernels read them: codes, indices, the packed array.

The kernels of ``guidance*.py`` take their parameters as one float64 array (``PRM_*``
indices) and two codes (tracking law, avoidance rule); ``guidance_params`` packs them from a
``HuntingConfig`` (read by attribute: this file imports no Python-side module), with the
search offsets and the separation filter's grid. Module constants here are compiled into the
kernels (numba freezes globals), hence a kernel source of its own in ``_cache.DEPENDS``.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

EPS_ANGLE = 1e-3  # rad kept inside ±π/2 when an obstacle leaves no admissible tangent
TIE_TOL = 1e-5  # relative: ranges closer than this count as equal in the priority rule
SEPARATION_EPS = 0.02  # m kept free beyond contact by the separation filter (float32 views)
PROJECTION_SWEEPS = 4  # cyclic projections of the separation filter before its grid fallback
PROJECTION_TOL = 1e-9  # m/s: a projected velocity this close to its constraints is feasible
PREY_RELAX_STEPS = 8  # bisections of the prey row's limit where it cannot hold (≈ vi/256 m/s)

MODE_TRACKING, MODE_OBSTACLE, MODE_AVOIDANCE, MODE_FORMATION, MODE_JOINING = 0, 1, 2, 3, 4
TRACK_DEVIATED, TRACK_PURE, TRACK_COLLISION_COURSE = 0, 1, 2
AVOID_ROBUST, AVOID_PAPER, AVOID_NONE = 0, 1, 2
TRACKING_CODES = {"deviated": TRACK_DEVIATED, "pure": TRACK_PURE,
                  "collision_course": TRACK_COLLISION_COURSE}
AVOIDANCE_CODES = {"robust": AVOID_ROBUST, "paper": AVOID_PAPER, "none": AVOID_NONE}
# What the fused controller (``guidance_rows.guidance_obs_rows``) does with a learner's action:
# none given (the controller's own command), added to the paper command before the separation
# filter (robot_action='residual'), or in place of the paper command, then the separation
# filter under every avoidance rule (robot_action='shielded').
ACTION_SCRIPTED, ACTION_RESIDUAL, ACTION_SHIELDED = 0, 1, 2

MOVING_SPEED = 1e-6  # m/s: a slower prey has no heading to estimate a turn from
TURN_ITERATIONS = 3  # fixed-point iterations of the turn-rate estimate (contraction ≈ vp·dt/2r)
CLOSING_GAP_MARGIN = math.pi / 6  # rad: contact closing starts once every gap < π − this
JOIN_SPACINGS = 2.0  # a robot this many safety spacings (2d + δ) outside the l0 ring joins it
JOIN_TARGET = 0.8  # × l0: a joining robot aims inside the ring, so it crosses l0 and latches

# Indices into the parameter array.
(PRM_VI, PRM_D, PRM_MARGIN, PRM_OBSTACLE_RANGE, PRM_AVOID_RANGE, PRM_VELOCITY_RANGE, PRM_KR,
 PRM_KPHI, PRM_L0, PRM_DT, PRM_PREY_TURN, PRM_CLOSING, PRM_CLOSE_ALL, PRM_GAP_LIMIT,
 PRM_JOIN_REACH, PRM_PREY_R, PRM_KEEP_OFF_PREY, PRM_TRAP_RING, PRM_RING_HALF) = range(19)
PRM_OBSTACLE_ARCS = 19  # controller.obstacle_arcs (its own line: other switches may follow)
N_PRM = 20
ARCS_MIN_ROBOTS = 5  # controller.obstacle_arcs: smaller rings keep v1's uniform slots (measured)
TRAP_FACTOR = 0.85  # the trapping ring's radius: this share of the largest that traps


@lru_cache(maxsize=64)  # configs are frozen and hashable; the arrays are only read
def guidance_params(cfg) -> tuple[np.ndarray, int, int, np.ndarray, np.ndarray]:
    """(parameters, tracking code, avoidance code, search offsets (C,) rad, separation grid
    (S·H, 2) m/s) of ``cfg`` (a HuntingConfig) for the kernels.

    The offsets and the grid are built here with NumPy, exactly as the laws define them
    (offsets 0, +s, −s, +2s, … up to π; grid: 7 speeds in [0, vi] × 2⌈π/s⌉ headings)."""
    p = cfg.controller
    prm = np.empty(N_PRM)
    prm[PRM_VI] = cfg.robot_speed
    prm[PRM_D] = cfg.robot_radius
    prm[PRM_MARGIN] = p.margin
    prm[PRM_OBSTACLE_RANGE] = p.obstacle_range
    prm[PRM_AVOID_RANGE] = p.avoid_range
    prm[PRM_VELOCITY_RANGE] = p.velocity_range
    prm[PRM_KR] = p.formation_gain_radial
    prm[PRM_KPHI] = p.formation_gain_angular
    prm[PRM_L0] = cfg.formation_radius
    prm[PRM_DT] = cfg.dt
    prm[PRM_PREY_TURN] = cfg.prey_turn_rate
    # Contact capture's final phase (guidance.closing_robots): whether robots close at all,
    # and whether all of them fit around the prey at contact range (else the lowest index).
    prm[PRM_CLOSING] = 1.0 if cfg.capture == "contact" else 0.0
    contact = cfg.robot_radius + cfg.prey_radius
    prm[PRM_CLOSE_ALL] = float(2 * contact * math.sin(math.pi / cfg.n_robots)
                               >= 2 * cfg.robot_radius + p.margin)
    prm[PRM_GAP_LIMIT] = math.pi - CLOSING_GAP_MARGIN
    prm[PRM_JOIN_REACH] = join_reach(cfg)
    prm[PRM_PREY_R] = cfg.prey_radius
    # The separation filter keeps robots off the prey where touching it is not the goal.
    prm[PRM_KEEP_OFF_PREY] = 1.0 if p.keep_off_prey and cfg.capture == "enclosure" else 0.0
    prm[PRM_TRAP_RING] = 1.0 if p.trap_ring and cfg.capture == "enclosure" else 0.0
    prm[PRM_RING_HALF] = math.pi / max(cfg.n_robots, 1)  # half the gap of a uniform ring, rad
    prm[PRM_OBSTACLE_ARCS] = 1.0 if p.obstacle_arcs and cfg.n_robots >= ARCS_MIN_ROBOTS else 0.0
    k = int(math.ceil(math.pi / p.robust_step))
    steps = np.arange(1, k + 1, dtype=float) * p.robust_step
    offsets = np.concatenate(([0.0], np.stack((steps, -steps), axis=1).ravel()))
    angles = np.arange(2 * k) * (math.pi / k)
    speeds = cfg.robot_speed * np.linspace(0.0, 1.0, 7)
    grid = np.stack((speeds[:, None] * np.cos(angles)[None, :],
                     speeds[:, None] * np.sin(angles)[None, :]), axis=-1).reshape(-1, 2)
    return (prm, TRACKING_CODES[p.tracking], AVOIDANCE_CODES[p.avoidance], offsets,
            np.ascontiguousarray(grid))


def join_reach(cfg) -> float:
    """R_join (m): robots within this range of the prey are the ring's members — those in
    formation mode, and the ones still on their way (*joining*: they run the formation law,
    and the members space the ring counting them; ``_member_gaps``). l0 + JOIN_SPACINGS·(2d + δ):
    a robot held off by the cooperative avoidance's cone of a robot on the ring (radius 2d + δ)
    waits about one safety spacing outside it, so two spacings take every such latecomer in.
    0 (nobody joins) when l0 ≤ d + r_p — robots on the l0 ring would touch the prey
    (capture='contact' with l0 below contact distance is pure pursuit to contact, Proposition
    3) — and with N < 3 robots, which share no ring (the tracking laws then run up to l0)."""
    d, l0 = cfg.robot_radius, cfg.formation_radius
    if l0 <= d + cfg.prey_radius or cfg.n_robots < 3:
        return 0.0
    return l0 + JOIN_SPACINGS * (2 * d + cfg.controller.margin)
