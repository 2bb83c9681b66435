"""The scenario protocol and what every scenario shares: placement rules, given starts.

A **scenario family** is a start sampler, registered by name in ``hunting_env.registry.scenarios``
and picked by ``HuntingConfig.scenario``. The built-ins ('random', 'chase': ``ring``; 'paper':
``paper``) are registered the same way a user's is. A scenario is an object with:

- ``draws(cfg) -> int``: how many uniforms in [0, 1) one reset of one world consumes from that
  world's generator — fixed for a configuration (the seeding contract: a world's start is a
  function of its own row of uniforms only, so a batch of B resets equals B single resets with
  the same generators, and a partial reset draws nothing for the other worlds);
- ``sample(cfg, uniforms, start) -> Placement``: the starts of B worlds from ``uniforms``
  (B, draws(cfg)); ``start`` holds the fields a user gave (``starts.StartOptions``, or None):
  a scenario may use them (the built-ins draw the robots behind a given prey heading) or ignore
  them — the given fields replace the sampled ones afterwards either way;
- ``check(cfg)``: raise ``ValueError`` naming the fields when the configuration cannot be
  placed or sets something the scenario ignores (called when a ``HuntingConfig`` is built);
  ``Scenario.check`` refuses the common cases (random obstacles, ``prey_heading``);
- ``default_obstacles`` (count): random obstacles when ``n_obstacles`` is None;
- ``params`` (``{name: config.Param}``): what ``HuntingConfig.scenario_params`` may hold
  (checked and completed with defaults at construction; read as ``cfg.params["scenario"]``).

Subclass :class:`Scenario` for the defaults. Whatever a scenario returns is checked here
(shapes, finite values, bodies overlapping or outside the arena: the placement rules of the
built-ins, touching allowed) before a world starts from it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ... import registry
from .. import _start_kernels as sk
from ..config import HuntingConfig, Param
from ..geometry import angle_of, norm, wrap_angle
from ..starts import FAR, StartOptions
from ..state import WorldState

START_CLEARANCE = 0.1
"""m: random placement keeps at least this gap between the surfaces of any two bodies (robots,
prey, obstacles) and between a robot and a wall."""
_FAR = FAR  # m: an obstacle slot no candidate fitted is parked here with radius 0 (absent)


@dataclass
class Placement:
    """The starts of B worlds, as a scenario samples them (m, rad)."""

    prey_pos: np.ndarray
    """(B, 2) m."""
    prey_heading: np.ndarray
    """(B,) rad."""
    robot_pos: np.ndarray
    """(B, N, 2) m."""
    robot_heading: np.ndarray | None = None
    """(B, N) rad; None = the line of sight to the prey (from the final positions)."""
    obstacle_pos: np.ndarray | None = None
    """(B, M, 2) m, M = ``cfg.n_obstacles_total`` (random slots first, then the fixed
    obstacles); None = the fixed obstacles only (a scenario without random obstacles)."""
    obstacle_radius: np.ndarray | None = None
    """(B, M) m (0 = an empty slot); with ``obstacle_pos``."""


class Scenario:
    """Base of a scenario family (see the module docstring): subclass it and override
    ``draws`` and ``sample`` (and ``check`` for what the family needs of a configuration)."""

    default_obstacles: int = 0
    """Random obstacles when ``n_obstacles`` is None (count)."""
    random_obstacles: bool = False
    """Whether ``sample`` places ``cfg.n_random_obstacles`` random obstacles (else
    ``n_obstacles`` > 0 is refused)."""
    takes_prey_heading: bool = False
    """Whether the scenario uses ``HuntingConfig.prey_heading`` (else setting it is refused)."""
    heading_note: str = "which sets the prey's heading itself"
    """How the scenario gets the prey's heading, for the ``prey_heading`` refusal."""
    obstacle_note: str = "it places no random obstacles"
    """Why ``n_obstacles`` is refused, for that refusal."""
    params: Mapping[str, Param] = {}
    """The parameters ``HuntingConfig.scenario_params`` may hold."""

    def draws(self, cfg: HuntingConfig) -> int:
        """Uniforms one reset of one world consumes (fixed for ``cfg``)."""
        raise NotImplementedError

    def sample(self, cfg: HuntingConfig, uniforms: np.ndarray,
               start: StartOptions | None = None) -> Placement:
        """B worlds' starts from ``uniforms`` (B, draws(cfg)) in [0, 1)."""
        raise NotImplementedError

    def check(self, cfg: HuntingConfig) -> None:
        """``ValueError`` naming the fields for a setting the scenario ignores (``n_obstacles``
        without ``random_obstacles``, ``prey_heading`` without ``takes_prey_heading``) or a
        fixed obstacle outside the arena. Subclasses add their placement checks."""
        if cfg.n_obstacles and not self.random_obstacles:
            raise ValueError(
                f"n_obstacles={cfg.n_obstacles!r} is ignored by scenario={cfg.scenario!r} "
                f"({self.obstacle_note}): allowed None or 0, or a scenario that places random "
                f"obstacles ({_with_random_obstacles()}); fixed obstacles go in obstacles=")
        if cfg.prey_heading is not None and not self.takes_prey_heading:
            raise ValueError(
                f"prey_heading={cfg.prey_heading!r} is ignored by scenario={cfg.scenario!r}, "
                f"{self.heading_note}: allowed None, or a scenario that takes it "
                f"({_taking_prey_heading()})")
        fixed = _fixed_obstacles(cfg)
        if cfg.arena is not None and len(fixed):
            out = ~_inside(fixed[:, :2], fixed[:, 2], cfg.arena)
            if out.any():
                raise ValueError(
                    f"arena={cfg.arena!r} does not contain obstacles "
                    f"{[cfg.obstacles[i] for i in np.flatnonzero(out)]!r}: allowed an arena "
                    "that contains every fixed obstacle (x ± radius, y ± radius)")


def _builtin_names(test: str) -> str:
    names = [n for n in registry.scenarios.builtin_names()
             if getattr(registry.scenarios.get(n), test)]
    return "scenario=" + "/".join(map(repr, names))


def _with_random_obstacles() -> str:
    return _builtin_names("random_obstacles")


def _taking_prey_heading() -> str:
    return _builtin_names("takes_prey_heading")


def scenario_of(cfg: HuntingConfig) -> Any:
    """The registered scenario object ``cfg.scenario`` names."""
    return registry.scenarios.get(cfg.scenario)


def n_random_obstacles(cfg: HuntingConfig) -> int:
    """Random obstacles per episode: ``n_obstacles``, or the scenario's default when None."""
    return cfg.n_random_obstacles


def draws_per_reset(cfg: HuntingConfig) -> int:
    """Uniform numbers one reset consumes from an environment's generator."""
    return int(scenario_of(cfg).draws(cfg))


def check_start(cfg: HuntingConfig) -> None:
    """Raise ``ValueError`` (naming the fields) if ``cfg``'s start cannot be placed: the
    scenario's ``check`` (called by ``HuntingConfig.__post_init__``)."""
    scenario_of(cfg).check(cfg)


# -- placement rules shared by every scenario ---------------------------------------------------
def _fixed_obstacles(cfg: HuntingConfig) -> np.ndarray:
    return np.array(cfg.obstacles, dtype=float).reshape(-1, 3)


def _clear_of(pos: np.ndarray, fixed: np.ndarray, radius: float) -> np.ndarray:
    """(…) bool: discs of ``radius`` at ``pos`` (…, 2) are START_CLEARANCE clear of ``fixed``
    (the start kernels' rule, ``_start_kernels.clear_of_fixed``)."""
    pos = np.asarray(pos, dtype=np.float64)
    flat = np.ascontiguousarray(pos.reshape(-1, 2))
    out = np.empty(flat.shape[0], dtype=bool)
    sk.clear_of_fixed(flat, np.ascontiguousarray(fixed, dtype=np.float64).reshape(-1, 3),
                      float(radius), START_CLEARANCE, out)
    return out.reshape(pos.shape[:-1])


def _inside(pos: np.ndarray, radius: np.ndarray, arena: tuple[float, ...]) -> np.ndarray:
    """(P,) bool: discs of ``radius`` (P,) at ``pos`` (P, 2) lie inside ``arena`` (the start
    kernels' rule, ``_start_kernels.inside_arena``)."""
    out = np.empty(len(pos), dtype=bool)
    sk.inside_arena(np.ascontiguousarray(pos, dtype=np.float64),
                    np.ascontiguousarray(radius, dtype=np.float64),
                    np.asarray(arena, dtype=np.float64), out)
    return out


def _body_gaps(pos: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """(P, P) m: surface gaps between the discs ``radius`` (P,) at ``pos`` (P, 2), +inf on the
    diagonal. The overlap rule of every start: a gap < 0 overlaps, touching (0) is allowed."""
    gap = norm(pos[:, None] - pos[None]) - radius[:, None] - radius[None]
    np.fill_diagonal(gap, np.inf)
    return gap


def _obstacle_gaps(pos: np.ndarray, radius: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
    """(P, K) m: surface gaps of the discs ``radius`` (P,) at ``pos`` (P, 2) to ``obstacles``
    (K, 3) (x, y, radius), by the rule of ``_body_gaps`` (< 0 overlaps)."""
    return norm(pos[:, None] - obstacles[:, :2]) - obstacles[:, 2] - radius[:, None]


# -- a batch of starts ---------------------------------------------------------------------------
def _checked(cfg: HuntingConfig, name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """A scenario's output ``value`` as a fresh float64 array of ``shape``, all finite; else
    ``ValueError`` naming the scenario and the array."""
    a = np.array(value, dtype=np.float64)
    if a.shape != shape or not np.isfinite(a).all():
        raise ValueError(f"scenario {cfg.scenario!r}: sample() returned {name} of shape "
                         f"{a.shape}: allowed finite values of shape {shape}")
    return a


def initial_state(cfg: HuntingConfig, uniforms: np.ndarray,
                  start: StartOptions | None = None) -> WorldState:
    """B initial worlds from ``uniforms`` (B, draws_per_reset(cfg)) in [0, 1): the scenario's
    ``sample``, checked.

    ``start``: given fields of these B worlds (``starts.StartOptions``), which replace the
    drawn ones; what depends on the bodies (robot headings not given: the line of sight; the
    built-ins' random obstacles not given: placed against the final prey and robots) follows
    the final ones, and the result is checked (``check_given_start``: ``ValueError`` naming
    the entry)."""
    b, n = uniforms.shape[0], cfg.n_robots
    if start is not None and not any(start.any(k) for k in start.given):
        start = None
    scenario = scenario_of(cfg)
    pl = scenario.sample(cfg, uniforms, start)
    builtin = registry.scenarios.entry(cfg.scenario).builtin
    if builtin:  # the built-ins' arrays are fresh and of the right shapes
        robot_pos, prey_pos, prey_heading = pl.robot_pos, pl.prey_pos, pl.prey_heading
    else:
        robot_pos = _checked(cfg, "robot_pos", pl.robot_pos, (b, n, 2))
        prey_pos = _checked(cfg, "prey_pos", pl.prey_pos, (b, 2))
        prey_heading = wrap_angle(_checked(cfg, "prey_heading", pl.prey_heading, (b,)))
    if start is not None:
        start.put("robot_pos", robot_pos)
        start.put("prey_pos", prey_pos)
        start.put("prey_heading", prey_heading)
    if pl.robot_heading is None:
        heading = angle_of(prey_pos[:, None, :] - robot_pos)
    else:
        heading = pl.robot_heading if builtin else wrap_angle(
            _checked(cfg, "robot_heading", pl.robot_heading, (b, n)))
    if pl.obstacle_pos is None:
        fixed = _fixed_obstacles(cfg)
        if cfg.n_random_obstacles:
            raise ValueError(f"scenario {cfg.scenario!r}: sample() returned no obstacles, but "
                             f"the configuration has {cfg.n_random_obstacles} random ones")
        obstacle_pos = np.broadcast_to(fixed[:, :2], (b, len(fixed), 2)).copy()
        obstacle_radius = np.broadcast_to(fixed[:, 2], (b, len(fixed))).copy()
    elif builtin:
        obstacle_pos, obstacle_radius = pl.obstacle_pos, pl.obstacle_radius
    else:
        m = cfg.n_obstacles_total
        obstacle_pos = _checked(cfg, "obstacle_pos", pl.obstacle_pos, (b, m, 2))
        obstacle_radius = _checked(cfg, "obstacle_radius", pl.obstacle_radius, (b, m))
    state = WorldState(
        robot_pos=robot_pos,
        robot_heading=heading,
        robot_speed=np.full((b, n), float(cfg.robot_speed)),
        prey_pos=prey_pos,
        prey_heading=prey_heading,
        prey_speed=np.full(b, float(cfg.prey_speed)),
        prey_heading0=prey_heading.copy(),
        obstacle_pos=obstacle_pos,
        obstacle_radius=obstacle_radius,
        in_formation=np.zeros((b, n), dtype=bool),
        time=np.zeros(b),
        steps=np.zeros(b, dtype=np.int64),
    )
    if start is not None:
        start.put("robot_heading", state.robot_heading)
        start.put("robot_speed", state.robot_speed)
        start.put("prey_speed", state.prey_speed)
        g = start.given["obstacles"]
        if g.any():
            state.obstacle_pos[g] = start.values["obstacles"][g, :, :2]
            state.obstacle_radius[g] = start.values["obstacles"][g, :, 2]
        check_given_start(state, start, cfg)
    elif not builtin:
        check_sampled_start(state, cfg)
    return state


def check_scenario(cfg: HuntingConfig, batch: int = 6, seed: int = 0) -> None:
    """Check ``cfg``'s scenario against the seeding contract (for a user's tests; cf.
    PettingZoo's ``seed_test``): ``batch`` worlds reset together equal the same worlds reset one
    by one with the same uniforms, twice the same uniforms give the same starts, and every start
    passes the placement rules. Raises ``AssertionError`` saying which part failed."""
    k = draws_per_reset(cfg)
    u = np.random.default_rng(seed).random((batch, k))
    together = initial_state(cfg, u)
    check_sampled_start(together, cfg)
    again = initial_state(cfg, u.copy())
    for name in ("robot_pos", "robot_heading", "prey_pos", "prey_heading", "obstacle_pos",
                 "obstacle_radius"):
        a = getattr(together, name)
        if not np.array_equal(a, getattr(again, name)):
            raise AssertionError(f"scenario {cfg.scenario!r}: {name} differs between two "
                                 "samples of the same uniforms (a start must be a function of "
                                 "its uniforms only)")
        for b in range(batch):
            if not np.array_equal(a[b], getattr(initial_state(cfg, u[b:b + 1]), name)[0]):
                raise AssertionError(f"scenario {cfg.scenario!r}: world {b}'s {name} in a batch "
                                     f"of {batch} differs from its single reset (a world's start "
                                     "must depend on its own row of uniforms only)")


def check_sampled_start(state: WorldState, cfg: HuntingConfig) -> None:
    """Raise ``ValueError`` naming the scenario and the world if a registered scenario's start
    has a body outside the arena, two bodies overlapping or a body in an obstacle (the rules of
    the built-ins' placement; touching is allowed)."""
    n = cfg.n_robots
    radius = np.array([cfg.robot_radius] * n + [cfg.prey_radius])
    for b in range(state.batch_size):
        pos = np.concatenate((state.robot_pos[b], state.prey_pos[b][None]))
        obs = np.concatenate((state.obstacle_pos[b], state.obstacle_radius[b][:, None]), axis=1)
        obs = obs[obs[:, 2] > 0]
        bad = ""
        if cfg.arena is not None and not _inside(pos, radius, cfg.arena).all():
            bad = f"a body outside arena={cfg.arena!r}"
        elif (_body_gaps(pos, radius) < 0).any():
            bad = "two bodies overlapping"
        elif len(obs) and (_obstacle_gaps(pos, radius, obs) < 0).any():
            bad = "a body overlapping an obstacle"
        if bad:
            raise ValueError(f"scenario {cfg.scenario!r}: sample() placed world {b} with {bad} "
                             "(robots 0..N-1 then the prey at "
                             f"{np.round(pos, 6).tolist()} m): allowed starts whose bodies at "
                             "most touch, inside the arena and outside every obstacle")


def _describe(kind: str, i: int, given: bool, cfg: HuntingConfig, path: str) -> str:
    """How body ``kind`` i is named in a refusal: by its entry when given, else as drawn."""
    name = {"robot": f"robot {i}", "prey": "the prey", "obstacle": f"obstacle {i}"}[kind]
    if given:
        return name
    if kind == "obstacle":
        m = n_random_obstacles(cfg)
        origin = "a fixed obstacle of the config" if i >= m else "drawn by the scenario"
        return f"{name} ({origin}; give {path.format(key=repr('obstacles'))} to replace them)"
    key = "robot_pos" if kind == "robot" else "prey_pos"
    return f"{name} (drawn by the scenario; give {path.format(key=repr(key))} too)"


def check_given_start(state: WorldState, start: StartOptions, cfg: HuntingConfig) -> None:
    """Raise ``ValueError`` naming the entry if a world with given fields has a body outside the
    arena, two bodies overlapping, or a body overlapping an obstacle (``_body_gaps`` and
    ``_inside``: the rules of ``check_start``; touching is allowed, obstacles may overlap each
    other). The entry named is the given one (of two given ones, the later)."""
    d, dp = cfg.robot_radius, cfg.prey_radius
    n = cfg.n_robots
    for b in range(state.batch_size):
        if not start.given_rows(b):
            continue
        tmpl = start.paths[b]
        g_rob, g_prey = bool(start.given["robot_pos"][b]), bool(start.given["prey_pos"][b])
        g_obs = bool(start.given["obstacles"][b])

        def entry(key: str, item: int | None = None, _t: str = tmpl) -> str:
            return _t.format(key=repr(key)) + ("" if item is None else f"[{item}]")

        pos = np.concatenate((state.robot_pos[b], state.prey_pos[b][None]))
        radius = np.array([d] * n + [dp])
        obs = np.concatenate((state.obstacle_pos[b], state.obstacle_radius[b][:, None]), axis=1)
        real = np.flatnonzero(obs[:, 2] > 0)
        if cfg.arena is not None:
            arena = cfg.arena
            out = ~_inside(pos, radius, arena)
            for p in np.flatnonzero(out):
                if (p < n and g_rob) or (p == n and g_prey):
                    who, e = (f"robot {p}", entry("robot_pos", int(p))) if p < n else \
                        ("the prey", entry("prey_pos"))
                    r = float(radius[p])
                    raise ValueError(
                        f"{e}: {who} at {_xy(pos[p])} m (radius {r!r} m) is outside "
                        f"arena={arena!r}: allowed x in [{arena[0] + r:g}, {arena[2] - r:g}], "
                        f"y in [{arena[1] + r:g}, {arena[3] - r:g}] m")
            if g_obs and real.size:
                out = ~_inside(obs[real, :2], obs[real, 2], arena)
                if out.any():
                    k = int(real[np.flatnonzero(out)[0]])
                    raise ValueError(
                        f"{entry('obstacles', k)}: obstacle {k} {_xy(obs[k])} m is not inside "
                        f"arena={arena!r}: allowed obstacles with x ± radius and y ± radius "
                        "inside it")
        gap = _body_gaps(pos, radius)
        given_body = np.array([g_rob] * n + [g_prey])
        for i, j in zip(*np.nonzero(np.triu(gap < 0)), strict=True):
            i, j = int(i), int(j)  # i < j; j == n is the prey
            if not (given_body[i] or given_body[j]):
                continue
            if j == n and not g_prey:  # a given robot overlaps the drawn prey
                e, who, other = entry("robot_pos", i), f"robot {i}", \
                    _describe("prey", 0, False, cfg, tmpl)
            elif j == n and not g_rob:
                e, who, other = entry("prey_pos"), "the prey", \
                    _describe("robot", i, False, cfg, tmpl)
            elif j == n:
                e, who, other = entry("robot_pos", i), f"robot {i}", "the prey"
            else:
                e, who, other = entry("robot_pos", j), f"robot {j}", f"robot {i}"
            centre = float(np.hypot(*(pos[j] - pos[i])))
            raise ValueError(
                f"{e}: {who} overlaps {other} (centres {centre:.6g} m apart, radii "
                f"{float(radius[i])!r} + {float(radius[j])!r} m): allowed bodies that at most "
                "touch")
        if real.size:
            ogap = _obstacle_gaps(pos, radius, obs[real])
            for p, q in zip(*np.nonzero(ogap < 0), strict=True):
                p, k = int(p), int(real[q])
                body_given = bool(given_body[p])
                if not (body_given or g_obs):
                    continue
                kind = "robot" if p < n else "prey"
                if body_given:
                    e = entry("robot_pos", p) if p < n else entry("prey_pos")
                    who = f"robot {p}" if p < n else "the prey"
                    other = _describe("obstacle", k, g_obs, cfg, tmpl)
                else:
                    e, who = entry("obstacles", k), f"obstacle {k}"
                    other = _describe(kind, p, False, cfg, tmpl)
                raise ValueError(
                    f"{e}: {who} overlaps {other} (body at {_xy(pos[p])} m, radius "
                    f"{float(radius[p])!r} m; obstacle {_xy(obs[k])} m): allowed bodies "
                    "outside every obstacle (touching allowed)")


def _xy(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{float(x):.6g}" for x in v) + ")"
