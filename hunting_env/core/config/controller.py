"""The paper's controller parameters (spec §2–§5): ``GuidanceParams`` and its rules."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .rules import (
    MAX_LENGTH,
    MAX_RATE,
    MAX_ROBOTS,
    Choice,
    Flag,
    Real,
    Rule,
    SequenceOf,
    _apply_rules,
)

TRACKING_LAWS = ("deviated", "pure", "collision_course")
AVOIDANCE_RULES = ("robust", "paper", "none")
DEG = math.pi / 180.0
PAPER_ALPHAS = (15 * DEG, -15 * DEG, 15 * DEG, -15 * DEG)
"""Table 1 deviation angles α0i (rad) for robots R1..R4."""


@dataclass(frozen=True)
class GuidanceParams:
    """Parameters of the paper's controller (spec §2–§5). Angles in rad, lengths in m.

    Every field is checked at construction (``GUIDANCE_RULES``): a wrong type raises
    ``TypeError``, a value outside the range in its docstring ``ValueError``, both naming the
    field. NumPy scalars and lists are accepted and stored as Python floats and tuples.
    """

    tracking: str = "deviated"
    """Tracking law: 'deviated' (θ = β + α, eq 5), 'pure' (α = 0, sec 5.1) or
    'collision_course' (α_cc = asin(vp sin ψ / vi), recomputed every step)."""
    alphas: tuple[float, ...] = PAPER_ALPHAS
    """Deviation angle α0i per robot (rad), cycled over robots: 1 to 16 angles, each
    |α| < π/2. Default: Table 1."""
    avoidance: str = "robust"
    """Robot–robot avoidance rule: 'robust' (default, spec §4 variant), 'paper' (as written)
    or 'none'."""
    margin: float = 0.2
    """Safety margin δ added to inflated radii (m), in [0, 1000]."""
    obstacle_range: float = 3.0
    """D_obs: obstacle mode activates within this distance of the inflated surface (m), in
    (0, 1000]."""
    avoid_range: float = 4.0
    """D_ca: robot pairs closer than this are checked for a collision course (m), in
    (0, 1000]."""
    velocity_range: float = 2.5
    """D_v: the velocity command (eq 12) is used when the pair is closer than this (m), in
    (0, 1000]."""
    formation_gain_radial: float = 1.5
    """k_r of the circle-formation law (1/s), in (0, 1000]."""
    formation_gain_angular: float = 1.0
    """k_φ of the circle-formation law (1/s), in (0, 1000]."""
    robust_step: float = 5 * DEG
    """Angular resolution of the robust variant's search over heading rotations (rad), in
    [π/180, π/6] (1°–30°): the search tries 2⌈π/step⌉ + 1 headings, so a finer step would
    cost memory and time without changing the behaviour measurably."""
    sense_walls: bool = True
    """In an arena, each robot senses the walls (its vector to the nearest point of each, from
    its own pose: what a range sensor gives; from the observation with ``observe_walls``): its
    last safety layer takes each wall as one more obstacle (no step brings it into a wall), its
    formation law treats the arc of the ring a wall cuts off as closed (the ring spreads over
    the rest), and the prey's velocity it feeds forward is cut at a wall. False: the paper's
    open-plane law exactly (v1's controller, which walls only stop). No effect without an
    arena. A policy over observations sees the walls only with ``observe_walls``."""
    keep_off_prey: bool = True
    """Under ``capture='enclosure'`` the last safety layer also keeps each robot off the prey:
    its velocity toward the prey may close at most (gap − |v_p|·dt − ε)/dt, the prey taking
    the rest of the gap (it may run at the robot at its full speed), so no step can bring a
    robot into contact with it (whatever the prey does, unless the robot is held where it is).
    False: v1's filter, which left the prey out. No effect under ``capture='contact'``, where
    touching the prey is the goal."""
    trap_ring: bool = True
    """Under ``capture='enclosure'``, a ring that cannot trap the prey shrinks until it can:
    N robots evenly on a ring of radius ρ keep a prey running out through a gap's bisector
    from crossing the fence before a robot reaches its run (the capture rule's *guarded*)
    iff ρ·(sin θ − λ cos θ) ≤ d + r_p, θ = π/N, λ = vi/|v_p| (from the robot's view of the
    prey). With λ > tan θ (every N ≥ 4 against a slower prey) every ring traps and l0 is kept;
    otherwise the ring's radius is min(l0, 0.85 × the largest that traps) — e.g. N = 3 at
    vp/vi = 0.9: l0 ≤ 1.94 m traps, the ring closes to 1.65 m. False: v1's ring at l0, which
    three robots at vp/vi = 0.9 hold open for l0 > 1.94 m. The formation metrics still measure
    the paper's l0 ring."""
    obstacle_arcs: bool = True
    """With N ≥ 5 robots, the formation law keeps the arc of the ring that an obstacle cuts
    off (the ring's points within R_o + d + δ of the obstacle's centre) empty: a robot inside
    it leaves by its nearer edge and none turns into it; an arc that fits inside a gap of the
    uniform ring leaves the paper's law as it is (the ring turns until the arc lies in a gap),
    a wider one holds the robots beside it at its edges with the others spread evenly between
    (``kernels.guidance._obstacle_gaps``). False, or N ≤ 4: v1's law, which keeps every slot
    of the uniform ring — a slot inside an obstacle next to the prey is unreachable, its robot
    is pushed around the obstacle and out of the capture band, and each time a founder leaves
    the band the capture rule's hold starts over (issue 22: a slow prey circling an obstacle,
    trapped for most of a 60 s episode and never held for the 4 s). Rings of three or four
    robots have no robot to spare for an arc's edge (each shift opens a gap the prey uses:
    measured on the issue-22 grid), so they keep v1's law."""

    def __post_init__(self) -> None:
        _apply_rules(self, GUIDANCE_RULES)


_LENGTH = Real(0.0, MAX_LENGTH, "m", lo_open=True)
_GAIN = Real(0.0, MAX_RATE, "1/s", lo_open=True)

GUIDANCE_RULES: dict[str, Rule] = {
    "tracking": Choice(TRACKING_LAWS),
    "alphas": SequenceOf(Real(-math.pi / 2, math.pi / 2, "rad", lo_open=True, hi_open=True),
                         1, MAX_ROBOTS, "angles (rad) with |α| < π/2"),
    "avoidance": Choice(AVOIDANCE_RULES),
    "margin": Real(0.0, MAX_LENGTH, "m"),
    "obstacle_range": _LENGTH,
    "avoid_range": _LENGTH,
    "velocity_range": _LENGTH,
    "formation_gain_radial": _GAIN,
    "formation_gain_angular": _GAIN,
    "robust_step": Real(DEG, 30 * DEG, "rad"),
    "sense_walls": Flag(),
    "keep_off_prey": Flag(),
    "trap_ring": Flag(),
    "obstacle_arcs": Flag(),
}
"""The allowed values of every GuidanceParams field."""
