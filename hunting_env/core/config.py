"""Configuration: one frozen dataclass for the world and one for the paper's controller.

Every field carries its unit. Bad values raise ``ValueError`` naming the field and the allowed
range; derived quantities are properties, not stored fields.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

PREY_MODELS = ("straight", "sinusoid", "turn", "apollonius", "repulsive", "gap")
"""Scripted prey models by name (spec §6)."""
SCRIPTED_PREY = PREY_MODELS
SCENARIOS = ("random", "chase", "paper")
"""Scenario families (``hunting_env.core.scenarios``): 'random' (the default) and 'chase' draw
the start from the seed; 'paper' is Table 1."""
TRACKING_LAWS = ("deviated", "pure", "collision_course")
AVOIDANCE_RULES = ("robust", "paper", "none")
CAPTURE_MODES = ("enclosure", "contact")

DEG = math.pi / 180.0
PAPER_ALPHAS = (15 * DEG, -15 * DEG, 15 * DEG, -15 * DEG)
"""Table 1 deviation angles α0i (rad) for robots R1..R4."""


def _check(cond: bool, name: str, allowed: str, value: Any) -> None:
    if not cond:
        raise ValueError(f"{name}={value!r} is invalid: allowed {allowed}")


def _finite_pos(name: str, value: float, allow_zero: bool = False) -> None:
    ok = isinstance(value, (int, float)) and math.isfinite(value)
    ok = ok and (value >= 0 if allow_zero else value > 0)
    _check(ok, name, "a finite number " + (">= 0" if allow_zero else "> 0"), value)


@dataclass(frozen=True)
class GuidanceParams:
    """Parameters of the paper's controller (spec §2–§5). Angles in rad, lengths in m."""

    tracking: str = "deviated"
    """Tracking law: 'deviated' (θ = β + α, eq 5), 'pure' (α = 0, sec 5.1) or
    'collision_course' (α_cc = asin(vp sin ψ / vi), recomputed every step)."""
    alphas: tuple[float, ...] = PAPER_ALPHAS
    """Deviation angle α0i per robot (rad), cycled over robots; |α| < π/2. Default: Table 1."""
    avoidance: str = "robust"
    """Robot–robot avoidance rule: 'robust' (default, spec §4 variant), 'paper' (as written)
    or 'none'."""
    margin: float = 0.2
    """Safety margin δ added to inflated radii (m)."""
    obstacle_range: float = 3.0
    """D_obs: obstacle mode activates within this distance of the inflated surface (m)."""
    avoid_range: float = 4.0
    """D_ca: robot pairs closer than this are checked for a collision course (m)."""
    velocity_range: float = 2.5
    """D_v: the velocity command (eq 12) is used when the pair is closer than this (m)."""
    formation_gain_radial: float = 1.5
    """k_r of the circle-formation law (1/s)."""
    formation_gain_angular: float = 1.0
    """k_φ of the circle-formation law (1/s)."""
    robust_step: float = 5 * DEG
    """Angular resolution of the robust variant's search over heading rotations (rad)."""

    def __post_init__(self) -> None:
        _check(self.tracking in TRACKING_LAWS, "tracking", f"one of {TRACKING_LAWS}", self.tracking)
        _check(
            self.avoidance in AVOIDANCE_RULES, "avoidance", f"one of {AVOIDANCE_RULES}",
            self.avoidance,
        )
        ok = isinstance(self.alphas, tuple) and len(self.alphas) > 0 and all(
            isinstance(a, (int, float)) and math.isfinite(a) and abs(a) < math.pi / 2
            for a in self.alphas
        )
        _check(ok, "alphas", "a non-empty tuple of angles (rad) with |α| < π/2", self.alphas)
        for name in ("margin",):
            _finite_pos(name, getattr(self, name), allow_zero=True)
        for name in ("obstacle_range", "avoid_range", "velocity_range", "formation_gain_radial",
                     "formation_gain_angular"):
            _finite_pos(name, getattr(self, name))
        ok = isinstance(self.robust_step, (int, float)) and 0 < self.robust_step <= 30 * DEG
        _check(ok, "robust_step", "an angle in (0, π/6] rad", self.robust_step)


@dataclass(frozen=True)
class HuntingConfig:
    """The world: robots, prey, obstacles, time, episode rules and rewards.

    Lengths in m, speeds in m/s, angles in rad, times in s, gains in 1/s.
    """

    n_robots: int = 4
    """Number of predator robots N (1–16; enclosure needs N ≥ 3)."""
    robot_speed: float = 3.0
    """vi: the robots' top (and nominal) speed (m/s)."""
    prey_speed: float = 2.0
    """vp: the prey's speed (m/s)."""
    robot_radius: float = 0.3
    """d: robots are discs of this radius (m)."""
    prey_radius: float = 0.3
    """The prey's disc radius (m); contact capture when a robot touches it."""
    formation_radius: float = 2.0
    """l0: radius of the enclosing circle; formation mode starts when r ≤ l0 (m)."""
    formation_exit_factor: float = 2.5
    """A robot leaves formation mode when its range exceeds this × l0 (hysteresis)."""
    dt: float = 0.1
    """Control step (s): one env step."""
    substeps: int = 1
    """Internal integration sub-steps per control step. Only finite heading gains need more than
    one: straight motion under a held heading and the speed response are integrated exactly."""
    speed_gain: float = math.inf
    """k1 of eq 12, v̇ = −k1 (v − v_des) (1/s); inf = the speed is set directly."""
    heading_gain: float = math.inf
    """k2 of eq 13, θ̇ = −k2 wrap(θ − θ_des) (1/s); inf = the heading is set directly
    (the paper's holonomic robots in tracking mode)."""
    prey: str = "straight"
    """Scripted prey model: one of PREY_MODELS."""
    prey_heading: float | None = None
    """The prey's initial heading θp0 (rad) in the 'paper' scenario; None = 0 (+x, filled in:
    Table 1 does not give it). 'random' and 'chase' draw it from the seed: setting it there
    raises ``ValueError``."""
    prey_turn_rate: float = math.pi / 2
    """Maximum prey turn rate (rad/s): its path stays continuous (assumption 4)."""
    sinusoid_amplitude: float = 30 * DEG
    """A of the sinusoid prey θp = θ0 + A sin(Ωt) (rad)."""
    sinusoid_frequency: float = 0.5
    """Ω of the sinusoid prey (rad/s)."""
    turn_rate: float = 0.2
    """ω of the constant-turn prey θp = θ0 + ωt (rad/s)."""
    apollonius_headings: int = 48
    """Candidate headings the Apollonius prey evaluates (count)."""
    scenario: str = "random"
    """Where an episode starts (``hunting_env.core.scenarios`` documents the geometry):
    'random' (default: robots 10–18 m from the prey on all sides, heading and bearings drawn
    from the seed), 'chase' (robots 6–12 m behind the prey, within 45° of its tail, drawn) or
    'paper' (Table 1, N = 4; the same episode for every seed). Placement never overlaps bodies;
    a configuration it cannot place raises ``ValueError`` when the config is built."""
    n_obstacles: int | None = None
    """Random obstacles placed between the prey and the robots (count, 0–16); None = the
    scenario's default: 2 ('random'), 0 ('chase'). 'paper' has none (n_obstacles > 0 raises)."""
    obstacles: tuple[tuple[float, float, float], ...] = ()
    """Fixed circular obstacles (x m, y m, radius m), added to any scenario. They must lie inside
    the arena and clear of the start (random placement keeps robots 0.1 m clear of them)."""
    arena: tuple[float, float, float, float] | None = None
    """Walled rectangle (x_min, y_min, x_max, y_max) in m; None = the unbounded plane. It must
    contain the start: 'random' and 'chase' centre the prey in it and shrink the robots' start
    range to fit; with 'paper' it must contain the Table 1 bodies."""
    capture: str = "enclosure"
    """What terminates an episode: 'enclosure' (enclosed and held) or 'contact'."""
    enclose_radius_tol: float = 0.1
    """ε_r: max |ρi − l0| for enclosure (m)."""
    enclose_gap_tol: float = 5 * DEG
    """ε_g: max |gap − 2π/N| for enclosure (rad)."""
    enclose_hold_time: float = 1.0
    """The enclosure must hold this long to count (s)."""
    max_cycles: int = 600
    """Episode truncation (env steps)."""
    obs_obstacles: int = 2
    """Nearest obstacles in each observation (count)."""
    obs_length_scale: float = 10.0
    """Lengths in observations are divided by this (m)."""
    controller: GuidanceParams = field(default_factory=GuidanceParams)
    """The paper's controller (scripted robots)."""
    reward_progress: float = 1.0
    """Weight of the per-robot progress toward the l0 circle (per m, normalised by vi·dt)."""
    reward_formation: float = 0.05
    """Weight of the per-step bonus for a robot in formation mode."""
    reward_enclose: float = 10.0
    """Bonus to every robot when enclosure is held (penalty for the prey)."""
    reward_capture: float = 10.0
    """Bonus to the touching robot on contact capture (penalty for the prey)."""
    reward_collision: float = 1.0
    """Penalty per robot–robot contact onset (each robot of the pair)."""
    reward_obstacle: float = 1.0
    """Penalty per robot–obstacle contact onset."""
    reward_time: float = 0.01
    """Per-step time penalty for robots (and survival reward for the prey)."""

    def __post_init__(self) -> None:
        ok = isinstance(self.n_robots, int) and 1 <= self.n_robots <= 16
        _check(ok, "n_robots", "an integer in [1, 16]", self.n_robots)
        for name in ("robot_speed", "prey_speed", "robot_radius", "formation_radius", "dt",
                     "sinusoid_frequency", "prey_turn_rate", "obs_length_scale",
                     "enclose_radius_tol", "enclose_gap_tol"):
            _finite_pos(name, getattr(self, name))
        for name in ("prey_radius", "sinusoid_amplitude", "enclose_hold_time", "reward_progress",
                     "reward_formation", "reward_enclose", "reward_capture", "reward_collision",
                     "reward_obstacle", "reward_time"):
            _finite_pos(name, getattr(self, name), allow_zero=True)
        for name in ("speed_gain", "heading_gain"):
            v = getattr(self, name)
            _check(isinstance(v, (int, float)) and v > 0 and not math.isnan(v), name,
                   "a number > 0 (1/s), inf for direct setting", v)
        _check(isinstance(self.substeps, int) and 1 <= self.substeps <= 1000, "substeps",
               "an integer in [1, 1000]", self.substeps)
        _check(isinstance(self.prey, str) and self.prey in PREY_MODELS, "prey",
               f"one of {PREY_MODELS}", self.prey)
        _check(self.scenario in SCENARIOS, "scenario", f"one of {SCENARIOS}", self.scenario)
        if self.scenario == "paper":
            _check(self.n_robots == 4, "n_robots", "4 with scenario='paper' (Table 1)",
                   self.n_robots)
        _check(self.n_obstacles is None
               or (isinstance(self.n_obstacles, int) and 0 <= self.n_obstacles <= 16),
               "n_obstacles", "None or an integer in [0, 16]", self.n_obstacles)
        _check(isinstance(self.obs_obstacles, int) and 0 <= self.obs_obstacles <= 16,
               "obs_obstacles", "an integer in [0, 16]", self.obs_obstacles)
        _check(isinstance(self.max_cycles, int) and self.max_cycles >= 1, "max_cycles",
               "an integer >= 1", self.max_cycles)
        _check(self.capture in CAPTURE_MODES, "capture", f"one of {CAPTURE_MODES}", self.capture)
        _check(isinstance(self.formation_exit_factor, (int, float))
               and 1.0 < self.formation_exit_factor < 100, "formation_exit_factor",
               "a number in (1, 100)", self.formation_exit_factor)
        _check(isinstance(self.apollonius_headings, int) and 4 <= self.apollonius_headings <= 720,
               "apollonius_headings", "an integer in [4, 720]", self.apollonius_headings)
        v = self.prey_heading
        _check(v is None or (isinstance(v, (int, float)) and math.isfinite(v)), "prey_heading",
               "None or a finite number (rad)", v)
        _check(isinstance(self.turn_rate, (int, float)) and math.isfinite(self.turn_rate),
               "turn_rate", "a finite number", self.turn_rate)
        ok = isinstance(self.obstacles, tuple) and all(
            isinstance(o, tuple) and len(o) == 3 and all(math.isfinite(float(x)) for x in o)
            and o[2] > 0 for o in self.obstacles)
        _check(ok, "obstacles", "a tuple of (x, y, radius) tuples with radius > 0 (m)",
               self.obstacles)
        if self.arena is not None:
            a = self.arena
            ok = (isinstance(a, tuple) and len(a) == 4 and all(math.isfinite(float(x)) for x in a)
                  and a[2] - a[0] > 4 * self.formation_radius
                  and a[3] - a[1] > 4 * self.formation_radius)
            _check(ok, "arena", "None or (x_min, y_min, x_max, y_max) m, each side > 4·l0", a)
        _check(self.prey_speed < self.robot_speed or True, "prey_speed", "", self.prey_speed)
        _check(isinstance(self.controller, GuidanceParams), "controller",
               "a GuidanceParams instance", self.controller)
        self._check_scenario_settings()

    def _check_scenario_settings(self) -> None:
        """Settings the scenario would ignore raise; so does a start it cannot place."""
        if self.scenario == "paper" and self.n_obstacles:
            raise ValueError(f"n_obstacles={self.n_obstacles!r} is ignored by scenario='paper' "
                             "(Table 1 has no random obstacles): allowed None or 0, or "
                             "scenario='random'/'chase'; fixed obstacles go in obstacles=")
        if self.scenario != "paper" and self.prey_heading is not None:
            raise ValueError(f"prey_heading={self.prey_heading!r} is ignored by scenario="
                             f"{self.scenario!r}, which draws the prey's heading from the seed: "
                             "allowed None, or scenario='paper'")
        from .scenarios import check_start  # scenarios imports this module

        check_start(self)

    # -- derived -----------------------------------------------------------------------------
    @property
    def n_random_obstacles(self) -> int:
        """Random obstacles per episode: ``n_obstacles`` or the scenario's default (count)."""
        from .scenarios import n_random_obstacles

        return n_random_obstacles(self)

    @property
    def n_obstacles_total(self) -> int:
        """Obstacles in every episode: the random ones plus the fixed ones (count)."""
        return self.n_random_obstacles + len(self.obstacles)

    @property
    def paper_heading(self) -> float:
        """The prey's initial heading in the 'paper' scenario (rad): prey_heading, 0 if None."""
        return 0.0 if self.prey_heading is None else float(self.prey_heading)

    @property
    def formation_spacing(self) -> float:
        """l1 = 2 l0 sin(π/N): neighbour spacing on the final circle (m)."""
        return 2 * self.formation_radius * math.sin(math.pi / self.n_robots)

    @property
    def hold_steps(self) -> int:
        """Steps the enclosure must hold to count."""
        return max(1, int(round(self.enclose_hold_time / self.dt)))

    @property
    def alphas(self) -> tuple[float, ...]:
        """The controller's deviation angle per robot (rad), cycled to N robots."""
        a = self.controller.alphas
        return tuple(a[i % len(a)] for i in range(self.n_robots))

    def replace(self, **changes: Any) -> HuntingConfig:
        """A copy with ``changes``; unknown names raise ``TypeError``."""
        return make_config(self, **changes)


_CONFIG_FIELDS = {f.name for f in fields(HuntingConfig)}
_GUIDANCE_FIELDS = {f.name for f in fields(GuidanceParams)}


def make_config(config: HuntingConfig | None = None, **overrides: Any) -> HuntingConfig:
    """``config`` (default: ``HuntingConfig()``) with ``overrides``.

    Controller fields (``tracking``, ``avoidance``, ``alphas``, …) may be given at top level too.
    An unknown name raises ``TypeError`` listing the allowed names.
    """
    config = config if config is not None else HuntingConfig()
    if not isinstance(config, HuntingConfig):
        raise TypeError(f"config must be a HuntingConfig, got {type(config).__name__}")
    top = {k: v for k, v in overrides.items() if k in _CONFIG_FIELDS}
    ctl = {k: v for k, v in overrides.items() if k in _GUIDANCE_FIELDS}
    unknown = set(overrides) - _CONFIG_FIELDS - _GUIDANCE_FIELDS
    if unknown:
        raise TypeError(
            f"unknown configuration key(s) {sorted(unknown)}; allowed: "
            f"{sorted(_CONFIG_FIELDS | _GUIDANCE_FIELDS)}"
        )
    for key in ("obstacles",):
        if key in top and isinstance(top[key], list):
            top[key] = tuple(tuple(float(x) for x in o) for o in top[key])
    if "alphas" in ctl and isinstance(ctl["alphas"], list):
        ctl["alphas"] = tuple(ctl["alphas"])
    if "arena" in top and isinstance(top["arena"], list):
        top["arena"] = tuple(top["arena"])
    if ctl:
        top["controller"] = replace(top.get("controller", config.controller), **ctl)
    return replace(config, **top)
