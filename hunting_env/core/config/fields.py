"""Configuration fields: one frozen dataclass for the world and one for the paper's controller.

Every field carries its unit and its allowed range (in its docstring, and as a rule in
``CONFIG_RULES`` / ``GUIDANCE_RULES``, built from ``rules``). A wrong type raises
``TypeError``, a bad value ``ValueError``, both at construction, naming the field and what is
allowed; derived quantities are properties, not stored fields.

The prey model and the scenario are names in ``hunting_env.registry`` (``Registered`` rules):
what a scenario requires of the other fields (``Scenario.check``) and its default obstacle
count are asked of the registered object when a configuration is built, so this module imports
no scenario code — configuration and scenarios point one way (scenarios → config).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, fields, replace
from typing import Any

from ... import registry
from .._stack import user_stacklevel
from .controller import (
    _LENGTH,
    DEG,
    GuidanceParams,
)
from .rules import (
    MAX_COORD,
    MAX_CYCLES,
    MAX_DELAY_STEPS,
    MAX_FIXED_OBSTACLES,
    MAX_LENGTH,
    MAX_OBSTACLES,
    MAX_RATE,
    MAX_ROBOTS,
    MAX_SPEED,
    MAX_WEIGHT,
    Choice,
    Flag,
    Instance,
    Integer,
    NoneOr,
    Params,
    ParamValues,
    Real,
    Record,
    Registered,
    Rule,
    SequenceOf,
    _apply_rules,
    _check,
    check_params,
)

PREY_MODELS = registry.prey.builtin_names()
"""The built-in scripted prey models by name (``hunting_env.core.prey``, registered in
``hunting_env.registry.prey`` with ``builtin=True``): the paper's kinds (spec §6) and the hard
'jink' and 'breakout'. ``HuntingConfig.prey`` also takes any name registered later."""
SCRIPTED_PREY = PREY_MODELS
SCENARIOS = registry.scenarios.builtin_names()
"""The built-in scenario families (``hunting_env.core.scenarios``, registered in
``hunting_env.registry.scenarios``): 'random' (the default) and 'chase' draw the start from
the seed; 'paper' is Table 1. ``HuntingConfig.scenario`` also takes any name registered
later."""
CAPTURE_MODES = ("enclosure", "contact")
ROBOT_ACTIONS = ("direct", "residual", "shielded")
"""What a robot action means: 'direct' (the desired velocity), 'residual' (added to the
paper controller's command before its last safety layer) or 'shielded' (the desired velocity
through that safety layer; ``HuntingConfig.robot_action``)."""

HOLD_MARGIN = 1e-6
"""s added to 2 R_b / vp in ``HuntingConfig.hold_time_required``: makes its bound strict."""
_COORD = Real(-MAX_COORD, MAX_COORD, "m")
_WEIGHT = Real(0.0, MAX_WEIGHT)




@dataclass(frozen=True)
class HuntingConfig:
    """The world: robots, prey, obstacles, time, episode rules and rewards.

    Lengths in m, speeds in m/s, angles in rad, times in s, gains in 1/s. Every field is checked
    at construction (``CONFIG_RULES``, then the relations between fields): a wrong type raises
    ``TypeError``, a value outside the range in its docstring ``ValueError``, both naming the
    field and what is allowed. NumPy scalars, 0-d arrays, lists and arrays are accepted and
    stored as Python ints, floats and tuples. Two settings are allowed with a ``UserWarning``:
    a prey at least as fast as the robots (prey_speed ≥ robot_speed, the propositions'
    no-capture case: neither enclosure nor contact can then be forced), and an enclosure hold
    longer than the episode (no episode can end by enclosure).
    """

    n_robots: int = 4
    """Number of predator robots N, 1–16 (enclosure needs N ≥ 3)."""
    robot_speed: float = 3.0
    """vi: the robots' top (and nominal) speed (m/s), in [0.001, 1000]."""
    prey_speed: float = 2.0
    """vp: the prey's speed (m/s), in [0.001, 1000] (a warning when ≥ robot_speed)."""
    robot_radius: float = 0.3
    """d: robots are discs of this radius (m), in [0.001, 1000]."""
    prey_radius: float = 0.3
    """The prey's disc radius (m), in [0, 1000]; contact capture when a robot touches it."""
    formation_radius: float = 2.0
    """l0: radius of the enclosing circle; formation mode starts when r ≤ l0 (m), in
    (0, 1000]; with capture='enclosure' also > robot_radius + prey_radius and, for N ≥ 3, with
    the neighbours' spacing 2 l0 sin(π/N) ≥ 2 robot_radius + controller.margin (N robots fit
    on the circle with the avoidance rule's safety margin δ; at the defaults N = 16 needs
    l0 ≥ 2.05 m)."""
    formation_exit_factor: float = 2.5
    """A robot leaves formation mode when its range exceeds this × l0 (hysteresis), in
    (1, 100)."""
    dt: float = 0.1
    """Control step (s): one env step, in [0.0001, 10]. With capture='enclosure' a hold
    (hold_time_required) longer than max_cycles steps warns: no episode could end by
    enclosure."""
    substeps: int = 1
    """Internal integration sub-steps per control step, 1–1000. Only finite heading gains need
    more than one: straight motion under a held heading and the speed response are integrated
    exactly."""
    speed_gain: float = math.inf
    """k1 of eq 12, v̇ = −k1 (v − v_des) (1/s), in [0.001, 1e6] or inf = the speed is set
    directly."""
    heading_gain: float = math.inf
    """k2 of eq 13, θ̇ = −k2 wrap(θ − θ_des) (1/s), in [0.001, 1e6] or inf = the heading is set
    directly (the paper's holonomic robots in tracking mode)."""
    prey: str = "straight"
    """Scripted prey model: a name in ``hunting_env.registry.prey`` — a built-in (PREY_MODELS,
    compiled) or one a user registered (``register_prey``: a predictor over the prey's
    observation rows, run by the simulator in every view)."""
    prey_params: ParamValues = ()
    """Parameters of a registered prey model (a dict name → value, stored as sorted (name,
    value) pairs), checked against what ``register_prey(..., params=...)`` declares; every
    declared parameter is filled in (defaults included). The built-ins take none (their
    parameters are the fields below)."""
    prey_heading: float | None = None
    """The prey's initial heading θp0 (rad) in the 'paper' scenario, in [−1000, 1000] (wrapped
    to (−π, π]); None = 0 (+x, filled in: Table 1 does not give it). 'random' and 'chase'
    draw it from the seed: setting it there raises ``ValueError``."""
    prey_turn_rate: float = math.pi / 2
    """Maximum prey turn rate (rad/s), in (0, 1000]: its path stays continuous
    (assumption 4)."""
    sinusoid_amplitude: float = 30 * DEG
    """A of the sinusoid prey θp = θ0 + A sin(Ωt) (rad), in [0, π]."""
    sinusoid_frequency: float = 0.5
    """Ω of the sinusoid prey (rad/s), in (0, 1000]."""
    turn_rate: float = 0.2
    """ω of the constant-turn prey θp = θ0 + ωt (rad/s), in [−1000, 1000]."""
    apollonius_headings: int = 48
    """Candidate headings the Apollonius prey evaluates (count), 4–720."""
    prey_avoid_surfaces: bool = True
    """True (v2) or False (v1): every built-in scripted prey keeps its disc off the obstacles it
    observes and the walls — a desired heading that would touch one within the step and a
    look-ahead becomes the nearest reachable free one (``kernels.prey._keep_off_surfaces``)."""
    prey_avoid_robots: bool = True
    """True (v2) or False (v1): under enclosure capture every built-in scripted prey keeps its
    disc off the robots — a desired heading whose step or short look-ahead would touch a robot
    (each robot keeping its velocity) becomes the nearest reachable one that does not, in the
    same safety layer as ``prey_avoid_surfaces`` (``kernels.prey.robot_lookahead``). A prey
    does not run into a predator; a robot touching the prey is then the robot's doing, which
    the controller's ``keep_off_prey`` answers for. No effect under contact capture (a touch
    is the capture there)."""
    scenario: str = "random"
    """Where an episode starts: a name in ``hunting_env.registry.scenarios``
    (``register_scenario`` adds families; ``hunting_env.core.scenarios`` documents the
    built-ins' geometry): 'random' (default: robots 10–18 m from the prey on all sides,
    heading and bearings drawn from the seed), 'chase' (robots 6–12 m behind the prey, within
    45° of its tail, drawn) or 'paper' (Table 1, N = 4; the same episode for every seed).
    Placement never overlaps bodies; a configuration it cannot place raises ``ValueError`` when
    the config is built."""
    scenario_params: ParamValues = ()
    """Parameters of the scenario family (a dict name → value, stored as sorted (name, value)
    pairs), checked against its ``Scenario.params``; every declared parameter is filled in
    (defaults included). The built-ins take none."""
    n_obstacles: int | None = None
    """Random obstacles placed between the prey and the robots (count, 0–16); None = the
    scenario's default: 2 ('random'), 0 ('chase'). 'paper' has none (n_obstacles > 0 raises)."""
    obstacles: tuple[tuple[float, float, float], ...] = ()
    """Fixed circular obstacles (x m, y m, radius m), added to any scenario: at most 64, with
    |x|, |y| ≤ 1e6 and radius in (0, 1000]. They must lie inside the arena and clear of the
    start (random placement keeps robots 0.1 m clear of them)."""
    arena: tuple[float, float, float, float] | None = None
    """Walled rectangle (x_min, y_min, x_max, y_max) in m, |coordinates| ≤ 1e6, each side
    > 4·l0; None = the unbounded plane. It must contain the start: 'random' and 'chase' centre
    the prey in it and shrink the robots' start range to fit; with 'paper' it must contain the
    Table 1 bodies."""
    capture: str = "enclosure"
    """What terminates an episode: 'enclosure' (the prey trapped and held for
    hold_time_required: see ``core.events``; needs n_robots ≥ 3) or 'contact' (the first
    robot–prey contact)."""
    robot_action: str = "direct"
    """What an external robot action means: 'direct' = the desired velocity (fraction of vi,
    egocentric); 'residual' = a velocity (same units) added to the paper controller's command
    (``controller``) before its last safety layer — the robust rule's separation filter, none
    under the other rules — so a zero action drives the robots exactly as the built-in
    controller does; 'shielded' = the desired velocity as in 'direct', in place of the paper
    command, through the robust rule's separation filter (the controller's last safety layer)
    under every ``controller.avoidance`` rule: a command that obeys passes unchanged, one that
    could bring the robot into contact with another robot or an observed obstacle within the
    step becomes the nearest that cannot (safe-RL shielding; the paper controller itself does
    not run, its memory is not advanced). Robots without actions run the controller either
    way."""
    # -- enclosure: the capture test (contained, and held) and the formation test (a metric).
    enclose_band: float = 1.5
    """R_b = enclose_band × l0 (dimensionless, in [1, 100]): the robots within R_b of the prey
    are its *guards* (only they close the ring; a robot farther away is ignored, no veto), and a
    barrier blocks the escape bearings whose ray meets it within R_b. A hold's founders must
    stay within R_b. No lower edge: a robot nearer than l0 only tightens the ring."""
    enclose_gap_margin: float = 10 * DEG
    """Closed needs every angular gap around the prey left uncovered by the guards' bearings and
    the barriers' blocked intervals to be < π − enclose_gap_margin (rad, in
    [0, π − 2π/max(N, 3))): with robots only, the prey is then strictly inside the guards'
    convex hull, at least ρ·sin(margin/2) from its edge."""
    enclose_escape_headings: int = 72
    """M, the evenly spaced escape headings (plus every uncovered gap's bisector) of the
    *guarded* test (count, 8–720): each unblocked heading must be intercepted by a guard
    before the prey's run along it leaves the ring. 72 = every 5°."""
    enclose_hold_time: float = 1.0
    """The least hold (s), in [0, 1e9]: trapped without a break, every founder in the band, for
    hold_time_required = max(enclose_hold_time, 2 R_b / vp) (2 R_b / (vp − vi) when the prey is
    the faster) = enclosed (timed by bisection within its step). 2 R_b / vp is the longest a
    motionless robot stays within R_b of a prey running straight at vp, and 2 R_b / (vp − vi)
    the longest any robot does when the prey is faster, so no motionless ring holds a straight
    prey and no ring holds a straight prey that outruns it. Also the formation test's hold. A
    hold longer than max_cycles steps warns (see dt)."""
    enclose_radius_tol: float = 0.1
    """ε_r of the formation test (the paper's geometric goal, metric ``time_to_formation``; not
    the capture test since v1): max |ρi − l0| (m), in (0, 1000]; below l0 with
    capture='enclosure'."""
    enclose_gap_tol: float = 5 * DEG
    """ε_g of the formation test: max |gap − 2π/N| (rad), in (0, π]."""
    max_cycles: int = 600
    """Episode truncation (env steps), 1–10⁹."""
    obs_obstacles: int = 2
    """Nearest obstacles in each observation (count), 0–16."""
    obs_length_scale: float = 10.0
    """Lengths in observations are divided by this (m), in [0.001, 1e6]: float32 observations
    stay finite and keep their resolution."""
    observe_walls: bool = False
    """True or False: in an arena, robot observations end with the walls, which the controllers
    then read (absent without an arena; the layout without them is a prefix: core/observe.py)."""
    # -- robotics realism (``hunting_env.core.realism``): every option off by default.
    sensing_range: float | None = None
    """R (m), in (0, 1000] or None = unlimited: a robot observes only the bodies whose nearest
    point lies within R of its centre; an unseen prey is observed as its last sighting moved on
    at its last seen velocity, unseen robots and obstacles as absent slots."""
    obs_noise_std: float = 0.0
    """σ of the zero-mean Gaussian noise on every position (m) and velocity (m/s) component a
    robot observes of the prey, the other robots and the obstacles, in [0, 1000]; 0 = exact.
    Seeded with the world (same seed, same noise); own speed and flags stay exact."""
    control_delay_steps: int = 0
    """k: a robot's command (scripted or external) takes effect k control steps later, 0–1000;
    the first k steps after a reset hold each robot's start velocity."""
    controller: GuidanceParams = field(default_factory=GuidanceParams)
    """The paper's controller (scripted robots): a GuidanceParams."""
    reward_progress: float = 1.0
    """Weight of the per-robot progress toward the l0 circle (per m, normalised by vi·dt), in
    [0, 1e6] (as every reward weight)."""
    reward_formation: float = 0.05
    """Weight of the per-step bonus for a robot in formation mode, in [0, 1e6]."""
    reward_enclose: float = 10.0
    """Bonus to every robot when enclosure is held (penalty for the prey), in [0, 1e6]."""
    reward_capture: float = 10.0
    """Bonus to the touching robot on contact capture (penalty for the prey), in [0, 1e6]."""
    reward_collision: float = 1.0
    """Penalty per robot–robot contact onset (each robot of the pair), in [0, 1e6]."""
    reward_obstacle: float = 1.0
    """Penalty per robot–obstacle contact onset, in [0, 1e6]."""
    reward_time: float = 0.01
    """Per-step time penalty for robots (and survival reward for the prey), in [0, 1e6]."""

    def __post_init__(self) -> None:
        _apply_rules(self, CONFIG_RULES)
        self._check_scenario()  # placement first: its errors say what cannot be placed
        self._check_relations()

    def _check_relations(self) -> None:
        """Ranges that depend on other fields (each field alone is already valid)."""
        d, rp, l0, n = self.robot_radius, self.prey_radius, self.formation_radius, self.n_robots
        if self.capture == "enclosure":
            _check(n >= 3, "n_robots", "≥ 3 with capture='enclosure' (fewer robots cannot close "
                   "a ring around the prey; use capture='contact')", n)
            # The enclosure's geometry must be reachable. With capture='contact', l0 only says
            # where the formation law takes over, and l0 below contact distance is how pure
            # pursuit to contact is run (Proposition 3).
            _check(l0 > d + rp, "formation_radius",
                   f"> robot_radius + prey_radius = {d + rp:g} m with capture='enclosure' "
                   "(robots on the l0 circle must not touch the prey)", l0)
            if n >= 3:
                # Neighbours on the l0 ring, 2 l0 sin(π/N) apart, must keep the avoidance
                # rule's spacing 2d + δ: a tighter ring cannot be formed without contact.
                gap = 2 * d + self.controller.margin
                need = self.min_formation_radius
                _check(l0 >= need, "formation_radius",
                       f">= (2·robot_radius + controller.margin) / (2 sin(π/N)) = {need:.6g} m "
                       f"with n_robots={n}, robot_radius={d:g}, controller.margin="
                       f"{self.controller.margin:g} (N robots on the l0 circle must be "
                       f"2·robot_radius + margin = {gap:g} m apart; the smallest formation_radius"
                       f" that works, in mm: {math.ceil(need * 1000) / 1000:g} m)", l0)
            _check(self.enclose_radius_tol < l0, "enclose_radius_tol",
                   f"a tolerance (m) in (0, formation_radius = {l0:g}) with "
                   "capture='enclosure'", self.enclose_radius_tol)
        # A uniform ring (gaps 2π/N) must be able to contain the prey.
        top = math.pi - 2 * math.pi / max(n, 3)
        _check(self.enclose_gap_margin < top, "enclose_gap_margin",
               f"an angle (rad) in [0, π − 2π/max(N, 3)) = [0, {top:.4f}) with n_robots={n}",
               self.enclose_gap_margin)
        if self.capture == "enclosure" and self.hold_steps > self.max_cycles:
            # A warning, not an error: short episodes (smoke tests, TimeLimit wrappers, MPE's
            # max_cycles=25 habit) are legitimate; they just cannot end by enclosure.
            warnings.warn(
                f"enclose_hold_time={self.enclose_hold_time:g} s gives a hold of "
                f"hold_time_required={self.hold_time_required:g} s (at least "
                f"2·enclose_band·formation_radius/prey_speed, or /(prey_speed − robot_speed) "
                f"for a faster prey) = {self.hold_steps} steps of "
                f"dt={self.dt:g} s, more than max_cycles={self.max_cycles}: no episode can end "
                "by enclosure (raise max_cycles or dt, or shorten enclose_hold_time or "
                "enclose_band)",
                UserWarning, stacklevel=user_stacklevel())
        if self.prey_speed >= self.robot_speed:
            warnings.warn(
                f"prey_speed={self.prey_speed:g} >= robot_speed={self.robot_speed:g}: the robots "
                "cannot force an enclosure or a contact (capture needs vi > vp)",
                UserWarning, stacklevel=user_stacklevel())

    def _check_scenario(self) -> None:
        """The registered prey's and scenario's parameters, the arena, then what the scenario
        requires (``Scenario.check``: settings it would ignore, a start it cannot place)."""
        prey = registry.prey.entry(self.prey)
        object.__setattr__(self, "prey_params", check_params(
            "prey_params", self.prey_params, _declared(prey), f"prey {self.prey!r}"))
        scenario = registry.scenarios.get(self.scenario)
        object.__setattr__(self, "scenario_params", check_params(
            "scenario_params", self.scenario_params, _declared(registry.scenarios.entry(
                self.scenario), scenario), f"scenario {self.scenario!r}"))
        if self.arena is not None:
            x0, y0, x1, y1 = self.arena
            side = 4 * self.formation_radius
            _check(x1 - x0 > side and y1 - y0 > side, "arena",
                   f"None or (x_min, y_min, x_max, y_max) m with each side > 4·l0 = {side:g} m",
                   self.arena)
        scenario.check(self)

    # -- derived -----------------------------------------------------------------------------
    @property
    def n_random_obstacles(self) -> int:
        """Random obstacles per episode: ``n_obstacles`` or the scenario's default (count)."""
        if self.n_obstacles is not None:
            return self.n_obstacles
        return int(registry.scenarios.get(self.scenario).default_obstacles)

    @property
    def builtin_prey(self) -> bool:
        """Whether ``prey`` is a built-in (compiled) model; False for a registered predictor."""
        return registry.prey.entry(self.prey).builtin

    @property
    def params(self) -> dict[str, dict[str, Any]]:
        """The registered prey's and scenario's parameters as dicts:
        ``{"prey": {...}, "scenario": {...}}`` (what a factory or ``Scenario.sample`` reads)."""
        return {"prey": dict(self.prey_params), "scenario": dict(self.scenario_params)}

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
    def hold_time_required(self) -> float:
        """H (s): how long a capture hold must last: max(enclose_hold_time, 2 R_b / v_rel + 1e-6)
        with R_b = enclose_band · l0 and v_rel = vp − vi for a prey faster than the robots
        (vp > vi), else vp. A founder stays within R_b of a prey running straight for at most
        2 R_b / (the prey's speed relative to it): at least vp against a robot that does not
        move, at least vp − vi against any robot when the prey is the faster — so no motionless
        ring holds a straight prey, and no ring at all holds a straight prey that outruns it.
        The 1 µs (≫ the 1e-9 s event tolerance) makes the bounds strict. At vp = vi a ring can
        keep pace with the prey, and only the motionless bound applies."""
        band = self.enclose_band * self.formation_radius
        v_rel = self.prey_speed - self.robot_speed
        if v_rel <= 0.0:
            v_rel = self.prey_speed
        return max(self.enclose_hold_time, 2.0 * band / v_rel + HOLD_MARGIN)

    @property
    def min_formation_radius(self) -> float:
        """The smallest l0 (m) on which the N robots fit with the avoidance rule's spacing:
        (2·robot_radius + controller.margin) / (2 sin(π/N)) for N ≥ 3 (neighbours on the l0
        circle are 2 l0 sin(π/N) apart); robot_radius + prey_radius for N < 3. With
        capture='enclosure' a smaller formation_radius is refused at construction."""
        if self.n_robots < 3:
            return self.robot_radius + self.prey_radius
        gap = 2 * self.robot_radius + self.controller.margin
        return gap / (2 * math.sin(math.pi / self.n_robots))

    @property
    def hold_steps(self) -> int:
        """hold_time_required in control steps, rounded (≥ 1). The hold itself is timed within
        its step (bisection), not counted in steps."""
        return max(1, int(round(self.hold_time_required / self.dt)))

    @property
    def alphas(self) -> tuple[float, ...]:
        """The controller's deviation angle per robot (rad), cycled to N robots."""
        a = self.controller.alphas
        return tuple(a[i % len(a)] for i in range(self.n_robots))

    def replace(self, **changes: Any) -> HuntingConfig:
        """A copy with ``changes``; unknown names raise ``TypeError``."""
        return make_config(self, **changes)


CONFIG_RULES: dict[str, Rule] = {
    "n_robots": Integer(1, MAX_ROBOTS),
    "robot_speed": Real(1e-3, MAX_SPEED, "m/s"),
    "prey_speed": Real(1e-3, MAX_SPEED, "m/s"),
    "robot_radius": Real(1e-3, MAX_LENGTH, "m"),
    "prey_radius": Real(0.0, MAX_LENGTH, "m"),
    "formation_radius": _LENGTH,
    "formation_exit_factor": Real(1.0, 100.0, lo_open=True, hi_open=True),
    "dt": Real(1e-4, 10.0, "s"),
    "substeps": Integer(1, 1000),
    "speed_gain": Real(1e-3, 1e6, "1/s", inf=True),
    "heading_gain": Real(1e-3, 1e6, "1/s", inf=True),
    "prey": Registered(registry.prey),
    "prey_params": Params("the prey model"),
    "prey_heading": NoneOr(Real(-MAX_RATE, MAX_RATE, "rad")),
    "prey_turn_rate": Real(0.0, MAX_RATE, "rad/s", lo_open=True),
    "sinusoid_amplitude": Real(0.0, math.pi, "rad"),
    "sinusoid_frequency": Real(0.0, MAX_RATE, "rad/s", lo_open=True),
    "turn_rate": Real(-MAX_RATE, MAX_RATE, "rad/s"),
    "apollonius_headings": Integer(4, 720),
    "prey_avoid_surfaces": Flag(),
    "prey_avoid_robots": Flag(),
    "scenario": Registered(registry.scenarios),
    "scenario_params": Params("the scenario"),
    "n_obstacles": NoneOr(Integer(0, MAX_OBSTACLES)),
    "obstacles": SequenceOf(Record((_COORD, _COORD, _LENGTH), "(x m, y m, radius m)"), 0,
                            MAX_FIXED_OBSTACLES, "obstacles (x m, y m, radius m)"),
    "arena": NoneOr(Record((_COORD,) * 4, "(x_min, y_min, x_max, y_max) m")),
    "capture": Choice(CAPTURE_MODES),
    "robot_action": Choice(ROBOT_ACTIONS),
    "enclose_band": Real(1.0, 100.0),
    "enclose_gap_margin": Real(0.0, math.pi, "rad", hi_open=True),
    "enclose_radius_tol": _LENGTH,
    "enclose_gap_tol": Real(0.0, math.pi, "rad", lo_open=True),
    "enclose_escape_headings": Integer(8, 720),
    "enclose_hold_time": Real(0.0, 1e9, "s"),
    "max_cycles": Integer(1, MAX_CYCLES),
    "obs_obstacles": Integer(0, MAX_OBSTACLES),
    "obs_length_scale": Real(1e-3, 1e6, "m"),
    "observe_walls": Flag(),
    "sensing_range": NoneOr(Real(0.0, MAX_LENGTH, "m", lo_open=True)),
    "obs_noise_std": Real(0.0, MAX_LENGTH, "m (positions) and m/s (velocities)"),
    "control_delay_steps": Integer(0, MAX_DELAY_STEPS, "steps"),
    "controller": Instance(GuidanceParams),
    "reward_progress": _WEIGHT,
    "reward_formation": _WEIGHT,
    "reward_enclose": _WEIGHT,
    "reward_capture": _WEIGHT,
    "reward_collision": _WEIGHT,
    "reward_obstacle": _WEIGHT,
    "reward_time": _WEIGHT,
}
"""The allowed values of every HuntingConfig field (relations between fields are checked in
``HuntingConfig._check_relations`` / ``_check_scenario``)."""

def _declared(entry: registry.Entry, obj: Any = None) -> dict[str, Any]:
    """The parameters a registered prey or scenario declares: its ``params=`` meta, else the
    ``params`` attribute of its object (``obj``, or the entry's, loaded)."""
    if "params" in entry.meta:
        return dict(entry.meta["params"])
    if obj is None and not entry.builtin:
        obj = entry.load()
    return dict(getattr(obj, "params", None) or {})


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
    if ctl:
        # The rule refuses a non-GuidanceParams controller before replace() would.
        base = CONFIG_RULES["controller"]("controller", top.get("controller", config.controller))
        top["controller"] = replace(base, **ctl)
    return replace(config, **top)
