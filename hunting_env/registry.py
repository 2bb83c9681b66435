"""The extension point: scenario families, scripted prey and scripted controllers by name.

A user adds a scenario family, a scripted prey model or a scripted robot controller without
touching the core, and the built-ins are registered the same way::

    from hunting_env import registry

    registry.register_prey("zigzag", "mypkg.prey:Zigzag", description="turns every 2 s")
    registry.register_controller("slow", "mypkg.ctl:make_slow_pursuit")

    "zigzag" in registry.prey            # True
    registry.prey.get("zigzag")          # imports mypkg.prey on first use: the Zigzag object

What an entry *is* (its protocol) belongs to the registry that holds it, and is documented
there: ``scenarios`` and ``prey`` in ``hunting_env.core`` (see ``docs/extending.md``),
``controllers`` in ``baselines``. This module only keeps names.

Rules (Gymnasium's lazy entry points, JaxMARL's scenario-as-data; unlike both, duplicates
are refused):

- **Lazy.** An entry given as ``"module:attr"`` is imported on first ``get``, so registering
  costs nothing and a spawned process (SubprocVecEnv, RLlib runners, ``core.worker``) that
  imports the same module resolves the same names. Register in an importable module (a
  package's ``__init__``, say), not in ``__main__``, or a spawned process will not see it.
- **Names are forever.** Registering a name twice raises ``ValueError`` — configs are cache
  keys, and a silently replaced entry would change what a cached config means. There is no
  un-register.
- **Unknown names** raise ``ValueError`` naming every registered name, in the house style
  ``field=value is invalid: allowed …``.

This module imports nothing from the project: it is a leaf of the import graph.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Entry", "Registry", "controllers", "prey", "register_controller",
           "register_prey", "register_scenario", "resolve", "scenarios"]

NAME_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_.\-]{0,63}")
"""A registered name: a letter, then up to 63 letters, digits, ``_``, ``.`` or ``-``."""
_ENTRY_PATTERN = re.compile(r"[A-Za-z_][\w.]*:[A-Za-z_][\w.]*")


def resolve(target: str) -> Any:
    """The object a ``"module:attr"`` string names (``attr`` may be dotted: ``mod:Cls.make``)."""
    if not isinstance(target, str) or not _ENTRY_PATTERN.fullmatch(target):
        raise ValueError(f"entry={target!r} is invalid: allowed a 'module:attribute' string "
                         "(e.g. 'mypkg.prey:Zigzag') or the object itself")
    module_name, _, attr = target.partition(":")
    obj: Any = importlib.import_module(module_name)
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ImportError(f"entry {target!r}: module {module_name!r} has no attribute "
                              f"{attr!r}") from None
    return obj


@dataclass
class Entry:
    """One registered name: what it points at (resolved lazily) and what it says it is."""

    name: str
    target: Any
    """The object, or a ``"module:attr"`` string not imported yet."""
    description: str = ""
    builtin: bool = False
    """Registered by hunting_env itself as part of a fixed vocabulary: for prey, a model
    compiled in the core (``HuntingConfig.builtin_prey``: the strong prey ``interception``, a
    predictor, registers as a user's would, ``builtin=False`` with ``shipped=True``); for
    scenarios, the core's families; for controllers, those of ``baselines.controllers``."""
    meta: dict[str, Any] = field(default_factory=dict)
    """Anything the owning registry's protocol records beside the object."""
    _resolved: bool = False

    def load(self) -> Any:
        """The object (importing a ``"module:attr"`` target on first call)."""
        if not self._resolved:
            if isinstance(self.target, str):
                self.target = resolve(self.target)
            self._resolved = True
        return self.target


class Registry:
    """Names → entries of one kind (``"scenario"``, ``"prey"``, ``"controller"``).

    Iterating gives the names in registration order (built-ins first).
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, Entry] = {}

    def register(self, name: str, target: Any, *, description: str = "",
                 builtin: bool = False, **meta: Any) -> Entry:
        """Register ``target`` (an object or ``"module:attr"``) under ``name``; returns the entry.

        Raises ``ValueError`` for a name that is taken or malformed, ``TypeError`` for a
        description that is not a string.
        """
        if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
            raise ValueError(f"{self.kind} name {name!r} is invalid: allowed a string matching "
                             f"{NAME_PATTERN.pattern!r} (a letter, then letters, digits, "
                             "'_', '.' or '-')")
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered "
                             f"(by {self._entries[name].target!r}); names cannot be replaced: "
                             "pick another name")
        if isinstance(target, str):
            if not _ENTRY_PATTERN.fullmatch(target):
                raise ValueError(f"entry={target!r} is invalid: allowed a 'module:attribute' "
                                 "string (e.g. 'mypkg.prey:Zigzag') or the object itself")
        elif target is None:
            raise ValueError(f"entry=None is invalid for {self.kind} {name!r}: allowed a "
                             "'module:attribute' string or the object itself")
        if not isinstance(description, str):
            raise TypeError(f"description must be a str, got {type(description).__name__}")
        entry = Entry(name, target, description, builtin, dict(meta))
        self._entries[name] = entry
        return entry

    def entry(self, name: Any) -> Entry:
        """The entry of ``name``; ``ValueError`` naming every registered name otherwise."""
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            raise ValueError(f"{self.kind}={name!r} is invalid: allowed "
                             f"{', '.join(map(repr, self._entries)) or 'none registered'}"
                             ) from None

    def get(self, name: Any) -> Any:
        """The object registered as ``name`` (imported now if it was given as a string)."""
        return self.entry(name).load()

    def names(self) -> tuple[str, ...]:
        """Every registered name, in registration order."""
        return tuple(self._entries)

    def builtin_names(self) -> tuple[str, ...]:
        """The names hunting_env registers itself."""
        return tuple(n for n, e in self._entries.items() if e.builtin)

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._entries))

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, names={list(self._entries)})"


scenarios = Registry("scenario")
"""Scenario families (start samplers): objects with the ``hunting_env.core.scenarios.Scenario``
protocol (``draws``, ``sample``, ``check``, ``default_obstacles``, ``params``)."""
prey = Registry("prey")
"""Scripted prey models. A user entry is a factory ``factory(cfg) -> predictor`` (SB3's
``predict()`` over the prey's observation rows (B, Dp) → actions (B, 2)), run by
``hunting_env.core.sim.HuntingSim`` when ``cfg.prey`` names it; ``params=`` (meta) declares its
``prey_params``. The built-ins are compiled (meta ``compiled``: their ``PREY_CODES`` key)."""
controllers = Registry("controller")
"""Scripted robot controllers (the names ``hunting-env evaluate`` takes). Protocol:
``baselines.controllers``."""


def register_scenario(name: str, target: Any, *, description: str = "", **meta: Any) -> Entry:
    """Register a scenario family under ``name`` (see ``scenarios``): ``target`` is an object
    with the ``hunting_env.core.scenarios.Scenario`` protocol (or its ``"module:attr"``)."""
    return scenarios.register(name, target, description=description, **meta)


def register_prey(name: str, target: Any, *, description: str = "", **meta: Any) -> Entry:
    """Register a scripted prey model under ``name`` (see ``prey``): ``target`` is a factory
    ``factory(cfg) -> predictor`` (or its ``"module:attr"``); ``params={name: Param}`` declares
    what ``HuntingConfig.prey_params`` may hold. The name ``'agent'`` is taken (the envs' learned
    prey)."""
    if name == "agent":
        raise ValueError("prey name 'agent' is reserved (prey='agent' is the learned prey): "
                         "pick another name")
    return prey.register(name, target, description=description, **meta)


def register_controller(name: str, target: Any, *, description: str = "",
                        **meta: Any) -> Entry:
    """Register a scripted robot controller under ``name`` (see ``controllers``)."""
    return controllers.register(name, target, description=description, **meta)


# -- the built-ins, registered the way a user registers (lazy strings: nothing is imported) --
_BUILTIN_PREY = {
    "straight": "runs straight on at its initial heading",
    "sinusoid": "θp = θ0 + A sin(Ωt) (sinusoid_amplitude, sinusoid_frequency)",
    "turn": "θp = θ0 + ωt (turn_rate)",
    "apollonius": "heads where it gets farthest before any robot can reach it",
    "repulsive": "runs along the sum of the robots' inverse-square repulsions",
    "gap": "runs for the bisector of the widest gap between the robots' bearings",
    "jink": "the gap prey swinging ±30° about the bisector at its turn limit",
    "breakout": "breaks through the ring's widest gap between the robots still on their way",
}
for _name, _text in _BUILTIN_PREY.items():
    prey.register(_name, "hunting_env.core.prey:prey_heading_command", description=_text,
                  builtin=True, compiled=_name)
for _name, _target, _text in (
        ("random", "hunting_env.core.scenarios.ring:RANDOM",
         "robots 10–18 m from the prey on all sides, drawn from the seed"),
        ("chase", "hunting_env.core.scenarios.ring:CHASE",
         "robots 6–12 m behind the prey, within 45° of its tail, drawn from the seed"),
        ("paper", "hunting_env.core.scenarios.paper:PAPER",
         "Table 1: the same start for every seed")):
    scenarios.register(_name, _target, description=_text, builtin=True)
del _name, _target, _text
# Shipped outside the core, registered exactly as a user's prey: a predictor factory.
prey.register("interception", "hunting_env.baselines.strong_prey:make_strong_prey",
              description="k-capture over Apollonius time-to-reach: runs where the m-th robot "
                          "needs longest (baselines.strong_prey)", shipped=True)
