"""The seeded ring families 'random' and 'chase' (the 'paper' scenario is ``paper``).

``scenario`` (a ``HuntingConfig`` field) names a registered family; these two are:

- ``'random'`` (the default): the prey starts at the arena's centre (the origin without an
  arena) with a heading drawn uniformly from (−π, π]; robot i starts RING = 10–18 m from it, at
  the bearing ``φ0 + i·2π/N`` plus a jitter, φ0 drawn uniformly: robots come from all sides.
  ``n_obstacles`` (default 2) random obstacles are placed between the prey and the robots.
- ``'chase'``: the prey starts at the centre with a drawn heading θp and runs away from the
  robots, which start *behind* it: robot i at a range of CHASE_RANGE = 6–12 m and a bearing,
  seen from the prey, within CHASE_HALF_ANGLE = 45° of θp + π (dead astern), in its own slot
  ``θp + π − 45° + (i + ½)·90°/N`` plus a jitter. A tail chase: with a straight prey the
  robots close at vi − vp only (1 m/s with the defaults, 0.3 m/s with ``prey_speed=2.7``).
  Random obstacles only when ``n_obstacles`` asks for them (default 0).
Placement never overlaps. Every robot has its own window of bearings around the prey, ranges
``[r_min, r_max]`` (``start_region``): neighbouring windows are at least
``2·asin((2d + c)/(2·r_min))`` apart (c = START_CLEARANCE), so two robots always start
≥ 2d + c apart, and r_min ≥ d + d_prey + c keeps them off the prey (the jitter shrinks, or
r_min grows, where N robots need it). A robot's start is drawn in its window, up to
PLACEMENT_TRIES times until it is c clear of every fixed obstacle, and otherwise taken from an
exact search of its window's clear stretches. In an arena the outer range shrinks to 0.45 × the
shorter side and keeps every robot c inside the walls. Random obstacles keep clear of the
robots, the prey, each other and the fixed obstacles, and stay inside the arena; one that finds
no place in OBSTACLE_TRIES tries is absent from that episode (radius 0). Whether a
configuration can be placed is decided when the ``HuntingConfig`` is built (``RingScenario.check``):
a ``ValueError`` names the fields when it cannot (too many or too large robots for the range
or the arena, a fixed obstacle on the prey's start or leaving some window no room, an arena
that does not contain a fixed obstacle).

Random scenarios are drawn from each environment's own ``np.random.Generator``: a fixed number
of uniforms per reset (``RingScenario.draws``), each world's start a function of its own uniforms
only, so a batch of B resets equals B single resets with the same generators. The placement is
compiled (``_start_kernels``) around NumPy's atan2, bit for bit the former NumPy code's starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ... import registry
from .. import _start_kernels as sk
from ..config import HuntingConfig
from ..geometry import TWO_PI, angle_of, norm, unit, wrap_angle
from ..starts import StartOptions
from .base import _FAR, START_CLEARANCE, Placement, Scenario, _clear_of, _fixed_obstacles

RING = (10.0, 18.0)
"""m: robots start this far from the prey in a 'random' scenario. In an arena the outer bound
shrinks to 0.45 × its shorter side (and keeps every robot START_CLEARANCE inside the walls), the
inner one to 0.6 × the outer."""
CHASE_RANGE = (6.0, 12.0)
"""m: robots start this far behind the prey in a 'chase' scenario (shrunk to fit an arena like
RING)."""
CHASE_HALF_ANGLE = math.pi / 4
"""rad: in a 'chase' scenario every robot's bearing from the prey is within this of θp + π."""
JITTER = 0.35
"""Largest bearing jitter of a robot around its slot's centre, as a fraction of the slot (less
when the robots would otherwise overlap)."""
PLACEMENT_TRIES = 8
"""Random start candidates per robot (only more than the first matters, with fixed obstacles)."""
_SEARCH_RINGS = 16  # ranges (circles around the prey) the exact search of a window tries
OBSTACLE_RADIUS = (0.5, 1.5)  # m
OBSTACLE_TRIES = 24


@dataclass(frozen=True)
class StartRegion:
    """Where a 'random' or 'chase' scenario starts its robots (derived from the config).

    Robot i's window: bearings (seen from the prey) ``first + (i ± jitter_frac)·slot``, ranges
    ``[r_min, r_max]``; ``first`` is drawn (random: uniformly; chase: θp + π − half + slot/2).
    """

    centre: tuple[float, float]
    """The prey's start (m)."""
    r_min: float
    """m."""
    r_max: float
    """m."""
    slot: float
    """rad between the centres of neighbouring windows."""
    jitter_frac: float
    """Half-width of a window as a fraction of ``slot`` (≤ JITTER)."""

    @property
    def jitter(self) -> float:
        """rad: half-width of a window."""
        return self.jitter_frac * self.slot


def _is_chase(cfg: HuntingConfig) -> bool:
    """Whether ``cfg``'s scenario is a chase ring (robots behind the prey)."""
    return bool(getattr(registry.scenarios.get(cfg.scenario), "chase", False))


def _centre(cfg: HuntingConfig) -> tuple[float, float]:
    if cfg.arena is None:
        return (0.0, 0.0)
    x0, y0, x1, y1 = cfg.arena
    return ((x0 + x1) / 2, (y0 + y1) / 2)


def start_region(cfg: HuntingConfig) -> StartRegion:
    """The robots' start region of a 'random' or 'chase' config; ``ValueError`` naming the
    fields when the robots cannot be placed without overlapping."""
    d, c, n = cfg.robot_radius, START_CLEARANCE, cfg.n_robots
    chase = _is_chase(cfg)
    lo, hi = CHASE_RANGE if chase else RING
    where = f"scenario={cfg.scenario!r}"
    if cfg.arena is not None:
        x0, y0, x1, y1 = cfg.arena
        side = min(x1 - x0, y1 - y0)
        hi = min(hi, 0.45 * side, side / 2 - d - c)  # v0's bound; every robot c inside walls
        lo = min(lo, 0.6 * hi)
        where += f" in arena={cfg.arena!r}"
    near = d + cfg.prey_radius + c  # closest a robot's centre may start to the prey's
    if hi < near:
        raise ValueError(
            f"arena={cfg.arena!r} is too small for robot_radius={d!r} and "
            f"prey_radius={cfg.prey_radius!r}: robots must start between {near:g} m (clear of "
            f"the prey) and {hi:g} m (clear of the walls) from its centre; allowed a larger arena "
            "or smaller radii")
    lo = max(lo, near)
    span = 2 * CHASE_HALF_ANGLE if chase else TWO_PI
    slot = span / n
    if n == 1:
        return StartRegion(_centre(cfg), lo, hi, slot, JITTER)
    sep = 2 * d + c  # centre distance two robots must keep

    def chord_angle(r: float) -> float:  # smallest bearing difference keeping sep at range r
        return 2 * math.asin(sep / (2 * r)) if sep < 2 * r else math.inf

    # Two robots at ranges ≥ r whose bearings differ by Δ ≤ π are ≥ 2 r sin(Δ/2) apart, so it
    # suffices to space the windows at the inner range. Move the inner range out if that lets
    # the full jitter fit; otherwise keep less jitter.
    widest = slot * (1 - 2 * JITTER)
    lo = max(lo, min(hi, sep / (2 * math.sin(widest / 2))))
    need = chord_angle(lo)
    if need > slot:
        room = (f"in the {math.degrees(span):g}° sector behind the prey"
                if chase else "around the prey")
        raise ValueError(
            f"n_robots={n} robots with robot_radius={d!r} do not fit {room} at {lo:g}–{hi:g} m "
            f"from it ({where}): neighbours need {math.degrees(need):.1f}° of bearing, "
            f"{math.degrees(slot):.1f}° each is available; allowed fewer or smaller robots"
            + (" or a larger arena" if cfg.arena is not None else ""))
    return StartRegion(_centre(cfg), lo, hi, slot, min(JITTER, (1 - need / slot) / 2))


def _uncovered(arcs: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The parts of the circle no arc (start rad, length rad) covers, as (a, b) with a < b."""
    if not arcs:
        return [(-math.pi, math.pi)]
    if max(length for _, length in arcs) >= TWO_PI:
        return []
    spans = sorted((float(wrap_angle(st)), float(wrap_angle(st)) + length) for st, length in arcs)
    merged = [list(spans[0])]
    for st, en in spans[1:]:
        if st <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], en)
        else:
            merged.append([st, en])
    wrap_end = merged[-1][1] - TWO_PI  # the last arc may run past −π round to the first ones
    gaps = [(max(merged[i][1], wrap_end), merged[i + 1][0]) for i in range(len(merged) - 1)]
    gaps.append((merged[-1][1], merged[0][0] + TWO_PI))
    return [(lo, hi) for lo, hi in gaps if hi > lo]


@lru_cache(maxsize=64)
def _free_arcs(region: StartRegion, fixed: tuple, radius: float) -> np.ndarray:
    """(F, 3): range (m) and bearing interval (a, b) rad, seen from the prey, of every stretch of
    _SEARCH_RINGS circles around the prey where a robot is clear of the fixed obstacles.

    On a circle of radius r an obstacle at distance ρ, bearing φ blocks exactly the bearings
    with cos(θ − φ) > (r² + ρ² − reach²)/(2 r ρ) (law of cosines), reach = its radius + the
    robot's + START_CLEARANCE (+ 1 µm, so that the stretches' ends are clear after rounding).
    """
    obs = np.array(fixed, dtype=float).reshape(-1, 3)
    rel = obs[:, :2] - np.asarray(region.centre)
    rho, phi = norm(rel), angle_of(rel)  # rho > 0: check_start keeps obstacles off the prey
    reach = obs[:, 2] + radius + START_CLEARANCE + 1e-6
    rows = []
    for r in np.linspace(region.r_min, region.r_max, _SEARCH_RINGS):
        cos_edge = (r**2 + rho**2 - reach**2) / (2 * r * rho)
        if (cos_edge <= -1).any():  # an obstacle covers the whole circle
            continue
        half = np.arccos(np.minimum(cos_edge[cos_edge < 1], 1.0))
        arcs = list(zip(phi[cos_edge < 1] - half, 2 * half, strict=True))
        rows += [(r, lo, hi) for lo, hi in _uncovered(arcs)]
    return np.array(rows, dtype=float).reshape(-1, 3)


def _search_windows(region: StartRegion, middle: np.ndarray, prefer: np.ndarray,
                    spread: np.ndarray, fixed: tuple, radius: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """A start position clear of the fixed obstacles in each window centred at bearings
    ``middle`` (M,) rad: positions (M, 2) m and found (M,) bool. On the _free_arcs stretch that
    meets the window at the range nearest ``prefer`` (M,) m, the bearing a fraction ``spread``
    (M,) in [0, 1) of the way across their common part."""
    free = _free_arcs(region, fixed, radius)
    mid = np.asarray(middle, dtype=float)[:, None]
    if not free.size:
        return np.zeros((mid.shape[0], 2)), np.zeros(mid.shape[0], dtype=bool)
    j = region.jitter
    # Each stretch in its 2π-turn nearest the window's centre, cut to the window.
    shift = TWO_PI * np.round((mid - (free[:, 1] + free[:, 2]) / 2) / TWO_PI)
    lo = np.maximum(free[:, 1] + shift, mid - j)  # (M, F)
    hi = np.minimum(free[:, 2] + shift, mid + j)
    meets = lo <= hi
    pick = np.argmin(np.where(meets, np.abs(free[:, 0] - np.asarray(prefer)[:, None]), np.inf),
                     axis=1)
    rows = np.arange(mid.shape[0])
    bearing = lo[rows, pick] + np.asarray(spread) * (hi[rows, pick] - lo[rows, pick])
    pos = np.asarray(region.centre) + free[pick, 0][:, None] * unit(bearing)
    return pos, meets.any(axis=1)


def _every_window_has_room(region: StartRegion, fixed: tuple, radius: float) -> bool:
    """Whether a window centred at any bearing meets a clear stretch (exactly, on the rings)."""
    free = _free_arcs(region, fixed, radius)
    j = region.jitter
    # A window centred at ψ meets (a, b) iff ψ ∈ (a − j, b + j): these must cover the circle.
    return not _uncovered([(a - j, b - a + 2 * j) for _, a, b in free])


def _blocked_message(cfg: HuntingConfig, region: StartRegion) -> str:
    return (f"obstacles={cfg.obstacles!r} leave a robot no start position: "
            f"scenario={cfg.scenario!r} starts robots {region.r_min:g}–{region.r_max:g} m from "
            f"the prey at {region.centre}, each within ±{math.degrees(region.jitter):.1f}° of "
            f"its bearing slot, {START_CLEARANCE:g} m clear of every obstacle (robot_radius="
            f"{cfg.robot_radius!r}, n_robots={cfg.n_robots}); allowed fixed obstacles that leave "
            "room in every direction")


@lru_cache(maxsize=64)  # configs are frozen and hashable; the arrays are only read
def _start_params(cfg: HuntingConfig) -> tuple:
    """What the start kernels take from a 'random' or 'chase' config: (region, parameters
    (N_SP,), fixed obstacles (F, 3), arena (4,), has_arena, chase, robot candidates,
    where their further uniforms start, random obstacles)."""
    region = start_region(cfg)
    prm = np.empty(sk.N_SP)
    prm[sk.SP_CX], prm[sk.SP_CY] = region.centre
    prm[sk.SP_R_MIN], prm[sk.SP_R_SPAN] = region.r_min, region.r_max - region.r_min
    prm[sk.SP_SLOT], prm[sk.SP_JITTER2] = region.slot, 2 * region.jitter_frac
    prm[sk.SP_CHASE_FIRST] = CHASE_HALF_ANGLE
    prm[sk.SP_ROBOT_R], prm[sk.SP_CLEARANCE] = cfg.robot_radius, START_CLEARANCE
    prm[sk.SP_OBS_R0] = OBSTACLE_RADIUS[0]
    prm[sk.SP_OBS_R_SPAN] = OBSTACLE_RADIUS[1] - OBSTACLE_RADIUS[0]
    prm[sk.SP_PREY_CLEAR] = max(3.0, cfg.prey_radius + 1.0)
    prm[sk.SP_FAR] = _FAR
    arena = np.zeros(4) if cfg.arena is None else np.asarray(cfg.arena, dtype=float)
    m, n = cfg.n_random_obstacles, cfg.n_robots
    tries = PLACEMENT_TRIES if cfg.obstacles else 1
    return (region, prm, _fixed_obstacles(cfg), arena, cfg.arena is not None,
            _is_chase(cfg), tries, 2 + 2 * n + m * OBSTACLE_TRIES * 4, m)


def _random(cfg: HuntingConfig, u: np.ndarray, start: StartOptions | None = None
            ) -> tuple[np.ndarray, ...]:
    """Prey positions (B, 2), headings (B,), robot positions (B, N, 2) and headings (B, N),
    obstacle centres (B, M, 2) and radii (B, M) of a 'random' or 'chase' scenario: the start
    kernels (``_start_kernels``) around NumPy's atan2, which they must not replace (its SVML
    values differ from the C library's by an ulp; v0's seeds keep v0's starts).

    ``start``: given prey heading (drawn robots of 'chase' start behind it: its uniform is the
    one that draws it), then given prey and robot positions replace the drawn ones before the
    lines of sight and the random obstacles are computed from them."""
    # Uniforms: [0] prey heading, [1:1+N] ranges, [1+N] bearing of the first slot ('random'),
    # [2+N:2+2N] bearing jitters, then the obstacles, then (only with fixed obstacles) the robots'
    # further start candidates — v0's layout, so v0's seeds keep v0's starts.
    region, prm, fixed, arena, has_arena, chase, tries, k_further, m = _start_params(cfg)
    u = np.ascontiguousarray(u, dtype=np.float64)
    if start is not None and start.any("prey_heading"):
        g = start.given["prey_heading"]
        u = u.copy()
        u[g, 0] = (start.values["prey_heading"][g] + math.pi) / TWO_PI  # its draw's inverse
    b, n = u.shape[0], cfg.n_robots
    robot_pos, prey_pos, prey_heading = np.empty((b, n, 2)), np.empty((b, 2)), np.empty(b)
    missed = np.zeros((b, n) if len(fixed) else (0, 0), dtype=bool)
    search = np.empty((b, n, 3) if len(fixed) else (0, 0, 3))
    vec = np.empty((2 if m else 1, b, n, 2))
    if sk.place_robots(u, prm, fixed, chase, tries, k_further, robot_pos, prey_pos, prey_heading,
                       missed, search, vec):  # rare: some window is mostly blocked
        found_pos, found = _search_windows(region, search[missed, 0], search[missed, 1],
                                           search[missed, 2], cfg.obstacles, cfg.robot_radius)
        if not (found & _clear_of(found_pos, fixed, cfg.robot_radius)).all():
            raise ValueError(_blocked_message(cfg, region))  # check_start rules this out
        robot_pos[missed] = found_pos
        sk.start_vectors(robot_pos, prey_pos, vec)
    if start is not None:
        start.put("prey_heading", prey_heading)
        start.put("prey_pos", prey_pos)
        start.put("robot_pos", robot_pos)
        sk.start_vectors(robot_pos, prey_pos, vec)
    angle = angle_of(vec)  # NumPy's atan2 (see above): [0] line of sight, [1] robot bearings
    obstacle_pos, obstacle_radius = np.empty((b, m + len(fixed), 2)), np.empty((b, m + len(fixed)))
    if m + len(fixed):
        sk.place_obstacles(u, prm, fixed, arena, has_arena, OBSTACLE_TRIES, 2 + 2 * n, robot_pos,
                           prey_pos, angle[-1], obstacle_pos, obstacle_radius)
    los = angle[0].copy()  # the robots' headings: an array of their own, not a view
    return prey_pos, prey_heading, robot_pos, los, obstacle_pos, obstacle_radius


class RingScenario(Scenario):
    """A seeded ring family: robots in bearing windows around the prey ('random': all around,
    RING; 'chase': behind it, CHASE_RANGE), random obstacles between them (module
    docstring)."""

    random_obstacles = True
    heading_note = "which draws the prey's heading from the seed"

    def __init__(self, chase: bool, default_obstacles: int) -> None:
        self.chase = chase
        self.default_obstacles = default_obstacles

    def draws(self, cfg: HuntingConfig) -> int:
        """2 + 2N + (random obstacles) × OBSTACLE_TRIES × 4, plus N (PLACEMENT_TRIES − 1) × 2
        further robot candidates with fixed obstacles — v0's layout, so v0's seeds keep v0's
        starts."""
        n = cfg.n_robots
        further = n * (PLACEMENT_TRIES - 1) * 2 if cfg.obstacles else 0
        return 2 + 2 * n + cfg.n_random_obstacles * OBSTACLE_TRIES * 4 + further

    def check(self, cfg: HuntingConfig) -> None:
        """The robots fit their windows (``start_region``), the fixed obstacles are clear of
        the prey's start and leave every window room."""
        super().check(cfg)
        fixed = _fixed_obstacles(cfg)
        region = start_region(cfg)
        if len(fixed):
            if not _clear_of(np.asarray(region.centre), fixed, cfg.prey_radius):
                raise ValueError(
                    f"obstacles={cfg.obstacles!r} overlap the prey's start at {region.centre} "
                    f"(scenario={cfg.scenario!r} starts the prey at the arena's centre, or the "
                    f"origin): allowed obstacles at least {START_CLEARANCE:g} m clear of it")
            if not _every_window_has_room(region, cfg.obstacles, cfg.robot_radius):
                raise ValueError(_blocked_message(cfg, region))

    def sample(self, cfg: HuntingConfig, uniforms: np.ndarray,
               start: StartOptions | None = None) -> Placement:
        prey_pos, prey_heading, robot_pos, los, obstacle_pos, obstacle_radius = _random(
            cfg, uniforms, start)
        return Placement(prey_pos, prey_heading, robot_pos, los, obstacle_pos, obstacle_radius)


RANDOM = RingScenario(chase=False, default_obstacles=2)
"""The registered 'random' scenario (the default)."""
CHASE = RingScenario(chase=True, default_obstacles=0)
"""The registered 'chase' scenario."""
