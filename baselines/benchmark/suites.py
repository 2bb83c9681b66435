"""The benchmark's tiers and entries, as data: what runs, on which seeds, against whom.

A **tier** is a fixed list of **cells**; a cell is a world (one of ``hunting-env evaluate``'s
scenarios, ``baselines.evaluate.SCENARIOS``, plus HuntingConfig overrides) and two opponent
suites: the **prey suite** every predator entry meets there (the predator table) and the
**predator suite** every prey entry meets there (the prey table). Episode b of every
combination of a tier is seeded ``seed_base + b`` (the same worlds for every entry: paired
comparisons); ``--held-out`` seeds episode b ``HELD_OUT_SEED + b`` instead, a range no tier
uses (:func:`seed_range`).

An **entry** is a predator or prey by name: a built-in controller or scripted prey of
``hunting-env evaluate``, a shipped learned policy, or a factory ``module:function`` that makes
a predictor from a cell's ``HuntingConfig`` (the strong scripted entries). Tiers and the
command name entries through one lookup (:func:`entry`), so a new one is one line in
``PREDATOR_ENTRIES`` / ``PREY_ENTRIES`` (or :func:`register_entry` from Python). An entry marked
``optional`` whose module is not there (the strong entries before their branches merge) is
skipped with a one-line note instead of failing the run.

The tier definitions are fixed: :func:`suite_digest` hashes them, and the test suite checks the
digest and the table in ``docs/benchmark.md`` (:func:`tiers_markdown`), so a change to a cell, a
suite, a seed or a default is a visible, documented change.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from hunting_env.baselines.evaluate import SCENARIOS

from hunting_env.core.config import HuntingConfig

SIDES = ("predator", "prey")
SEED_SPAN = 1000
"""Episodes a tier can run on its own seeds: tier seeds are ``seed_base … seed_base + 999``."""
HELD_OUT_SEED = 7000
"""First held-out seed (``--held-out``): episode b is seeded 7000 + b, for every tier."""
HELD_OUT_EPISODES = 300
"""Held-out seeds are 7000–7299: at most 300 episodes per combination with ``--held-out``."""
ARENA_24 = (-12.0, -12.0, 12.0, 12.0)
"""m: a walled 24 m × 24 m square centred on the prey's start."""
ARENA_18 = (-9.0, -9.0, 9.0, 9.0)
"""m: a walled 18 m × 18 m square (the robots' start ring shrinks to fit)."""
WALLS = {"observe_walls": True}
"""The arena cells' robots observe the walls (``observe_walls``): a policy over observations
(``encircle``) keeps off them as the built-in controller does; a policy trained without the
field runs on the observations' prefix (``envs.predictors.fit_robot_policy``)."""
REALISM = {"sensing_range": 8.0, "obs_noise_std": 0.1, "control_delay_steps": 2}
"""The robotics-realism overrides of the ``fast-sensing`` cell (docs: *Robotics realism*): a
robot sees 8 m, its observed positions/velocities carry σ = 0.1 noise, its commands act 2 steps
(0.2 s) late."""


@dataclass(frozen=True)
class Cell:
    """One world of a tier and the opponents met there."""

    name: str
    """Unique within its tier (the tables' ``cell`` column)."""
    scenario: str
    """A scenario of ``hunting-env evaluate`` (``baselines.evaluate.SCENARIOS``)."""
    extra: Mapping[str, Any]
    """HuntingConfig overrides on top of the scenario's (speeds, N, obstacles, arena...)."""
    prey: tuple[str, ...]
    """The prey suite: prey entries every predator entry meets here (the predator table)."""
    predators: tuple[str, ...]
    """The predator suite: predator entries every prey entry meets here (the prey table)."""
    about: str = ""

    def overrides(self) -> dict[str, Any]:
        """The HuntingConfig fields this cell sets (the scenario's, then ``extra``)."""
        return {**SCENARIOS[self.scenario], **dict(self.extra)}

    def missing_fields(self) -> list[str]:
        """Overrides this HuntingConfig does not have (a realism option of a later version):
        the cell is then skipped with a note, not run with the option silently dropped."""
        known = {f.name for f in dataclasses.fields(HuntingConfig)}
        return [k for k in self.overrides() if k not in known]

    def config(self, max_cycles: int | None = None) -> HuntingConfig:
        """The cell's HuntingConfig (``max_cycles`` overrides the episode length, e.g.
        ``--quick``)."""
        extra = {} if max_cycles is None else {"max_cycles": int(max_cycles)}
        return HuntingConfig().replace(**self.overrides(), **extra)


@dataclass(frozen=True)
class Tier:
    """A named, fixed list of cells with its own seeds and default episode count."""

    name: str
    about: str
    seed_base: int
    """Episode b of every combination is seeded ``seed_base + b``."""
    episodes: int
    """Default episodes per combination (a deterministic combination on the paper scenario
    runs one: every seed gives the same episode)."""
    cells: tuple[Cell, ...]

    def cell(self, name: str) -> Cell:
        for c in self.cells:
            if c.name == name:
                return c
        raise ValueError(f"cell {name!r} is invalid for tier {self.name!r}: allowed one of "
                         f"{[c.name for c in self.cells]}")


_SCRIPTED_PREDATORS = ("deviated", "collision_course")
_MEDIUM_PREY = ("gap", "breakout", "interception")
TIERS: dict[str, Tier] = {t.name: t for t in (
    Tier("easy", "the paper's world: Table 1 and random starts, vp/vi = 2/3, N = 4", 1000, 100, (
        Cell("paper", "paper", {}, ("straight", "apollonius", "gap", "breakout"),
             _SCRIPTED_PREDATORS, "Table 1 (deterministic: one episode per combination)"),
        Cell("random", "random", {}, ("straight", "apollonius", "gap", "breakout"),
             _SCRIPTED_PREDATORS, "random starts, 2 obstacles"),
    )),
    Tier("medium", "tail chases and vp/vi = 0.9 in the open, hard built-in prey", 2000, 100, (
        Cell("chase", "chase", {}, ("jink", "breakout", "interception"), _SCRIPTED_PREDATORS,
             "robots start 6-12 m behind the prey"),
        Cell("random-fast", "random-fast", {}, _MEDIUM_PREY, _SCRIPTED_PREDATORS,
             "vp = 2.7 m/s (0.9 vi), 2 obstacles"),
        Cell("clutter-fast", "random-fast", {"n_obstacles": 8}, _MEDIUM_PREY,
             _SCRIPTED_PREDATORS, "vp = 2.7 m/s, 8 obstacles"),
    )),
    Tier("hard", "walls, clutter, N = 3 and vp/vi up to 0.93", 3000, 100, (
        Cell("arena-fast", "random-fast", {"n_obstacles": 4, "arena": ARENA_24, **WALLS},
             ("gap", "jink", "breakout", "interception"), (*_SCRIPTED_PREDATORS, "encircle"),
             "vp = 2.7 m/s, 24 m walled arena, 4 obstacles"),
        Cell("n3-arena", "random", {"n_robots": 3, "prey_speed": 2.4, "n_obstacles": 4,
                                    "arena": ARENA_24, **WALLS},
             ("gap", "breakout", "interception"), (*_SCRIPTED_PREDATORS, "encircle"),
             "N = 3, vp = 2.4 m/s (0.8 vi), 24 m arena, 4 obstacles"),
        Cell("random-faster", "random-faster", {}, ("breakout", "interception"),
             (*_SCRIPTED_PREDATORS, "encircle"), "vp = 2.8 m/s (0.93 vi), 2 obstacles"),
        Cell("fast-sensing", "random-fast", REALISM, ("gap", "breakout", "interception"),
             (*_SCRIPTED_PREDATORS, "encircle"),
             "vp = 2.7 m/s; robots see 8 m, σ = 0.1 m noise, commands 2 steps late"),
    )),
    Tier("expert", "a prey faster than the robots (vp = 3.3 > vi = 3 m/s) in arenas, and N = 3 "
                   "at vp/vi = 0.9", 4000, 100, (
        Cell("x-arena", "random", {"prey_speed": 3.3, "n_obstacles": 4, "arena": ARENA_24,
                                  **WALLS},
             ("gap", "jink", "breakout", "interception"), (*_SCRIPTED_PREDATORS, "encircle"),
             "vp = 3.3 m/s (1.1 vi), 24 m arena, 4 obstacles"),
        Cell("x-arena-small", "random", {"prey_speed": 3.3, "arena": ARENA_18, **WALLS},
             ("gap", "breakout", "interception"), (*_SCRIPTED_PREDATORS, "encircle"),
             "vp = 3.3 m/s, 18 m arena, 2 obstacles"),
        Cell("n3-fast", "random-n3-fast", {}, ("breakout", "interception"),
             (*_SCRIPTED_PREDATORS, "encircle"), "N = 3, vp = 2.7 m/s (0.9 vi), 2 obstacles"),
    )),
)}
"""The tiers, easy → expert (``docs/benchmark.md`` tabulates them)."""
TIER_NAMES = tuple(TIERS)


def tiers(name: str | Any) -> list[Tier]:
    """``"all"`` → every tier in order, a tier's name → that tier; else ValueError naming what
    is allowed."""
    if name == "all":
        return list(TIERS.values())
    if isinstance(name, str) and name in TIERS:
        return [TIERS[name]]
    raise ValueError(f"tier {name!r} is invalid: allowed one of {[*TIER_NAMES, 'all']}")


def seed_range(tier: Tier, episodes: int, held_out: bool = False) -> range:
    """The seeds a combination of ``tier`` runs (episode b seeded ``range[b]``): the tier's own
    ``seed_base … + episodes − 1`` (at most :data:`SEED_SPAN`) or, ``held_out``, the held-out
    7000 … (at most :data:`HELD_OUT_EPISODES`). ValueError past the range's end: two ranges
    never share a seed."""
    first, span = (HELD_OUT_SEED, HELD_OUT_EPISODES) if held_out else (tier.seed_base, SEED_SPAN)
    if isinstance(episodes, bool) or not isinstance(episodes, int) or not 1 <= episodes <= span:
        which = "held-out seeds 7000-7299" if held_out else f"tier {tier.name!r}'s seeds " \
            f"{tier.seed_base}-{tier.seed_base + SEED_SPAN - 1}"
        raise ValueError(f"episodes={episodes!r} is invalid: allowed an integer in [1, {span}] "
                         f"({which})")
    return range(first, first + episodes)


# -- entries -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Entry:
    """A predator or prey the benchmark knows by name."""

    name: str
    side: str
    """'predator' or 'prey'."""
    kind: str
    """'scripted', 'learned' or 'user' (the leaderboard's column; 'scripted' entries count
    for the headroom figures)."""
    spec: Any = None
    """What ``baselines.evaluate.resolve_predator`` / ``resolve_prey`` takes: a name, a policy
    file path or a predictor object (None when ``factory`` makes it)."""
    factory: str | Callable[[HuntingConfig], Any] | None = None
    """``"module:function"`` or a callable: cell config → a predictor (or a name / path), made
    afresh for every cell (a strategy may read N, speeds, l0 from the config)."""
    about: str = ""
    optional: bool = False
    """A missing module skips the entry with a note (not an error)."""

    def make(self, cfg: HuntingConfig) -> Any:
        """The spec for ``cfg``: ``spec``, or the factory's product (its module imported now;
        a missing optional module raises :class:`EntryUnavailable`)."""
        if self.factory is None:
            return self.spec
        fn = self.factory
        if isinstance(fn, str):
            module, _, attr = fn.partition(":")
            try:
                mod = importlib.import_module(module)
            except ModuleNotFoundError as exc:
                if self.optional and exc.name is not None and module.startswith(exc.name):
                    raise EntryUnavailable(
                        f"skipped {self.side} {self.name!r}: {module} is not in this "
                        "installation yet (an optional entry)") from None
                raise
            fn = getattr(mod, attr, None)
            if not callable(fn):
                raise ValueError(f"{self.side} entry {self.name!r}: {self.factory!r} names "
                                 "nothing callable")
        return fn(cfg)


class EntryUnavailable(LookupError):
    """An optional entry whose module is not installed (its message is the skip note)."""


def _builtin(side: str, name: str, kind: str, about: str) -> Entry:
    return Entry(name, side, kind, spec=name, about=about)


PREDATOR_ENTRIES: dict[str, Entry] = {e.name: e for e in (
    _builtin("predator", "deviated", "scripted", "the paper's controller: deviated pursuit "
             "α = ±15°, robust avoidance"),
    _builtin("predator", "deviated-paper", "scripted", "α = ±15° with the paper's avoidance "
             "rule as written"),
    _builtin("predator", "pure", "scripted", "pure pursuit α = 0, robust avoidance"),
    _builtin("predator", "collision_course", "scripted", "collision-course deviation α_cc, "
             "robust avoidance"),
    _builtin("predator", "residual", "learned", "shipped residual PPO over the paper's "
             "controller (N = 4)"),
    _builtin("predator", "shielded", "learned", "shipped PPO predators from scratch: any N "
             "(set features), direct commands through the safety filter"),
    _builtin("predator", "encircle", "scripted", "the strong scripted predator: interception "
             "slots on an Apollonius-guarded ring (baselines/strong_predators.py)"),
)}
"""Predator entries by name, in leaderboard order."""
PREY_ENTRIES: dict[str, Entry] = {e.name: e for e in (
    *(_builtin("prey", m, "scripted", f"built-in scripted prey '{m}'") for m in (
        "straight", "sinusoid", "turn", "apollonius", "repulsive", "gap", "jink", "breakout")),
    _builtin("prey", "random", "scripted", "uniformly random actions (a floor)"),
    _builtin("prey", "ppo", "learned", "shipped PPO prey (N = 4)"),
    _builtin("prey", "interception", "scripted", "the strong scripted prey: k-capture over "
             "Apollonius time-to-reach (baselines/strong_prey.py)"),
)}
"""Prey entries by name, in leaderboard order."""
ENTRIES: dict[str, dict[str, Entry]] = {"predator": PREDATOR_ENTRIES, "prey": PREY_ENTRIES}
REFERENCE = {"predator": "deviated", "prey": "breakout"}
"""The default reference of the paired comparisons: the paper's controller; the strongest
built-in prey (the one the built-in predators enclose least, ``docs/baselines.md``)."""


def _check_side(side: str) -> str:
    if side not in SIDES:
        raise ValueError(f"side={side!r} is invalid: allowed one of {list(SIDES)}")
    return side


def entry(side: str, name: str) -> Entry:
    """The registered entry ``name`` of ``side``; else ValueError naming the allowed names."""
    table = ENTRIES[_check_side(side)]
    if isinstance(name, str) and name in table:
        return table[name]
    raise ValueError(f"{side} entry {name!r} is invalid: allowed one of {list(table)}, a policy "
                     "file (.zip/.npz), LABEL=SPEC or an object with predict()")


def register_entry(side: str, name: str, spec: Any = None, *,
                   factory: str | Callable[[HuntingConfig], Any] | None = None,
                   about: str = "", kind: str = "user") -> Entry:
    """Register a predictor, policy file or factory under ``name`` so ``--predator NAME`` /
    ``--prey NAME`` and :func:`run_benchmark`'s lists find it (this process only). A name
    already taken raises ValueError (pass another)."""
    table = ENTRIES[_check_side(side)]
    if not isinstance(name, str) or not name or "=" in name:
        raise ValueError(f"name={name!r} is invalid: allowed a non-empty string without '='")
    if name in table:
        raise ValueError(f"{side} entry {name!r} exists: allowed a name not in {list(table)}")
    if (spec is None) == (factory is None):
        raise ValueError("give exactly one of spec (a name, path or predictor) and factory "
                         "(config -> predictor)")
    table[name] = Entry(name, side, kind, spec=spec, factory=factory, about=about)
    return table[name]


def unregister_entry(side: str, name: str) -> None:
    """Remove an entry :func:`register_entry` added (built-in entries stay)."""
    e = entry(side, name)
    if e.kind != "user":
        raise ValueError(f"{side} entry {name!r} is built in: allowed a user-registered name")
    del ENTRIES[side][name]


# -- the fixed definition ----------------------------------------------------------------------
def suite_definition() -> list[dict[str, Any]]:
    """Every tier as plain data (the cells' resolved overrides, the suites, seeds, defaults)."""
    return [{"tier": t.name, "seed_base": t.seed_base, "episodes": t.episodes,
             "cells": [{"cell": c.name, "overrides": {k: list(v) if isinstance(v, tuple) else v
                                                       for k, v in c.overrides().items()},
                        "prey": list(c.prey), "predators": list(c.predators)}
                       for c in t.cells]}
            for t in TIERS.values()] + [{"held_out": [HELD_OUT_SEED,
                                                      HELD_OUT_SEED + HELD_OUT_EPISODES - 1]}]


def suite_digest() -> str:
    """SHA-256 (first 16 hex digits) of :func:`suite_definition`: results name it, so two
    leaderboards are comparable only when their digests agree."""
    text = json.dumps(suite_definition(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _fmt_override(k: str, v: Any) -> str:
    if isinstance(v, tuple):
        v = "(" + ", ".join(f"{x:g}" for x in v) + ")"
    return f"{k}={v}"


def tiers_markdown() -> str:
    """The tier table of ``docs/benchmark.md`` (a test checks the page holds it verbatim)."""
    lines = ["| tier | seeds | episodes | cell | world (HuntingConfig overrides) | prey suite "
             "| predator suite |", "|---|---|---|---|---|---|---|"]
    for t in TIERS.values():
        for c in t.cells:
            world = ", ".join(_fmt_override(k, v) for k, v in c.overrides().items()
                              if v is not None)
            lines.append(f"| {t.name} | {t.seed_base}–{t.seed_base + SEED_SPAN - 1} | "
                         f"{t.episodes} | `{c.name}` | {world} | {', '.join(c.prey)} | "
                         f"{', '.join(c.predators)} |")
    return "\n".join(lines)


@dataclass
class Skips:
    """Notes of what did not run and why, each once, in order."""

    notes: list[str] = field(default_factory=list)

    def add(self, note: str) -> None:
        if note not in self.notes:
            self.notes.append(note)
