"""Validation rules: how each configuration field is checked and normalised.

One rule object per kind of check (a bounded real, a bounded integer, a name from a list or a
registry, a sequence, a fixed-size record, an optional value, an instance of a class, a set of
named parameters). ``fields.HuntingConfig`` and ``fields.GuidanceParams`` hold one rule per
field; a registered scenario or prey declares its own parameters with the same rules
(``Param``). Wrong types raise TypeError, bad values ValueError, both starting with
"field=value" and saying what is allowed.

This module imports nothing from the project but the registry (a leaf).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ... import registry as _registry

# -- limits and rules -------------------------------------------------------------------------
# One rule object per kind of check (a bounded real, a bounded integer, a name from a list, a
# sequence, a fixed-size record, an optional value, an instance of a class). Every field of both
# dataclasses has one rule in CONFIG_RULES / GUIDANCE_RULES; __post_init__ applies them in field
# order, stores the normalised value (Python int/float/str, tuples of floats: NumPy scalars and
# lists are accepted as their Python values) and then checks the relations between fields.
# Wrong types raise TypeError, bad values ValueError, both starting with "field=value" and
# saying what is allowed. The rules are data: tests/test_fuzz.py derives invalid values from
# them, so a new field with a rule is fuzzed without editing the test.

MAX_ROBOTS = 16
"""Most robots (and most deviation angles) a configuration may have (count)."""
MAX_OBSTACLES = 16
"""Most random obstacles, and most obstacles in an observation (count)."""
MAX_FIXED_OBSTACLES = 64
"""Most fixed obstacles (count)."""
MAX_COORD = 1e6
"""Largest |coordinate| of a fixed obstacle or an arena wall (m)."""
MAX_LENGTH = 1e3
"""Largest radius, range or distance parameter (m)."""
MAX_SPEED = 1e3
"""Largest robot or prey speed (m/s)."""
MAX_RATE = 1e3
"""Largest gain, frequency or turn rate (1/s, rad/s), besides the gains' inf."""
MAX_WEIGHT = 1e6
"""Largest reward weight: sums of terms stay finite."""
MAX_CYCLES = 10**9
"""Longest episode (steps): every step count and time stays exact."""
MAX_DELAY_STEPS = 1000
"""Longest control delay (steps): ``control_delay_steps`` holds this many commands per robot."""


def _short(value: Any) -> str:
    """repr(value), shortened for long sequences (messages stay one readable line)."""
    text = repr(value)
    return text if len(text) <= 120 else text[:100] + " ... " + text[-15:]


def _check(cond: bool, name: str, allowed: str, value: Any) -> None:
    """Raise ``ValueError("name=value is invalid: allowed …")`` unless ``cond``."""
    if not cond:
        raise ValueError(f"{name}={_short(value)} is invalid: allowed {allowed}")


def _wrong_type(name: str, allowed: str, value: Any) -> TypeError:
    return TypeError(f"{name}={_short(value)} is invalid: allowed {allowed} "
                     f"(got {type(value).__name__})")


def _number(name: str, value: Any, kind: type, allowed: str) -> Any:
    """The number in ``value`` (a 0-d array unwrapped) if it is a ``kind`` (``numbers.Real``
    or ``numbers.Integral``; NumPy scalars are), else TypeError. A bool is not a number here:
    ``max_cycles=True`` is a mistake, not 1."""
    v = value[()] if isinstance(value, np.ndarray) and value.ndim == 0 else value
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, kind):
        raise _wrong_type(name, allowed, value)
    return v


def _fmt(x: float) -> str:
    """A bound for messages: multiples of π as such, other numbers in %g."""
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    for k in (1, 2, 3, 4, 6, 12, 180):
        m = x * k / math.pi
        if x != 0 and abs(m - round(m)) < 1e-9 and abs(round(m)) < 1000:
            num = {1: "π", -1: "-π"}.get(round(m), f"{round(m)}π")
            return num if k == 1 else f"{num}/{k}"
    return f"{x:g}"


class Rule:
    """How one field is checked and normalised."""

    def allowed(self) -> str:
        """What the rule allows, in words (used in every message)."""
        raise NotImplementedError

    def __call__(self, name: str, value: Any) -> Any:
        """The normalised value; raise TypeError/ValueError naming ``name`` if it is refused."""
        raise NotImplementedError


@dataclass(frozen=True)
class Real(Rule):
    """A real number (int, float or NumPy scalar; not bool) in an interval → float."""

    lo: float
    hi: float
    unit: str = ""
    lo_open: bool = False
    hi_open: bool = False
    inf: bool = False
    """+inf is allowed besides the interval (the gains' 'set directly')."""

    def allowed(self) -> str:
        text = (f"a real number in {'(' if self.lo_open else '['}{_fmt(self.lo)}, "
                f"{_fmt(self.hi)}{')' if self.hi_open else ']'}")
        text += f" {self.unit}" if self.unit else ""
        return text + (" or inf" if self.inf else "")

    def __call__(self, name: str, value: Any) -> float:
        v = _number(name, value, numbers.Real, self.allowed())
        try:
            x = float(v)
        except OverflowError:  # an int beyond float range is outside every interval
            _check(False, name, self.allowed(), value)
        inside = ((self.lo < x if self.lo_open else self.lo <= x)
                  and (x < self.hi if self.hi_open else x <= self.hi))
        _check(inside or (self.inf and x == math.inf), name, self.allowed(), value)
        return x


@dataclass(frozen=True)
class Integer(Rule):
    """An integer (int or NumPy integer; not bool, not float) in [lo, hi] → int."""

    lo: int
    hi: int
    unit: str = ""

    def allowed(self) -> str:
        return f"an integer in [{self.lo}, {self.hi}]" + (f" {self.unit}" if self.unit else "")

    def __call__(self, name: str, value: Any) -> int:
        v = _number(name, value, numbers.Integral, self.allowed())
        _check(self.lo <= v <= self.hi, name, self.allowed(), value)
        return int(v)


@dataclass(frozen=True)
class Flag(Rule):
    """A switch: a bool or NumPy bool (not an int: ``1`` is a mistake, not True) → bool."""

    def allowed(self) -> str:
        return "True or False"

    def __call__(self, name: str, value: Any) -> bool:
        v = value[()] if isinstance(value, np.ndarray) and value.ndim == 0 else value
        if not isinstance(v, (bool, np.bool_)):
            raise _wrong_type(name, self.allowed(), value)
        return bool(v)


@dataclass(frozen=True)
class Choice(Rule):
    """One of a few names → str."""

    options: tuple[str, ...]

    def allowed(self) -> str:
        return f"one of {self.options}"

    def __call__(self, name: str, value: Any) -> str:
        if not isinstance(value, str):
            raise _wrong_type(name, self.allowed(), value)
        _check(value in self.options, name, self.allowed(), value)
        return str(value)


@dataclass(frozen=True)
class Instance(Rule):
    """An instance of ``cls``, kept as is."""

    cls: type

    def allowed(self) -> str:
        return f"a {self.cls.__name__} instance"

    def __call__(self, name: str, value: Any) -> Any:
        if not isinstance(value, self.cls):
            raise _wrong_type(name, self.allowed(), value)
        return value


def _items(name: str, allowed: str, value: Any) -> list[Any]:
    """The entries of an ordered sequence (tuple, list, NumPy array); TypeError otherwise."""
    if isinstance(value, np.ndarray) and value.ndim >= 1:
        return list(value)
    if isinstance(value, (tuple, list)):
        return list(value)
    raise _wrong_type(name, allowed, value)


@dataclass(frozen=True)
class Record(Rule):
    """A fixed number of entries, each with its own rule → tuple."""

    items: tuple[Rule, ...]
    what: str
    """The entries in words, e.g. '(x m, y m, radius m)'."""

    def allowed(self) -> str:
        return f"{len(self.items)} real numbers {self.what}"

    def __call__(self, name: str, value: Any) -> tuple[Any, ...]:
        entries = _items(name, self.allowed(), value)
        _check(len(entries) == len(self.items), name, self.allowed(), value)
        return tuple(rule(f"{name}[{i}]", x) for i, (rule, x)
                     in enumerate(zip(self.items, entries, strict=True)))


@dataclass(frozen=True)
class SequenceOf(Rule):
    """min_len to max_len entries, each checked by ``item`` → tuple."""

    item: Rule
    min_len: int
    max_len: int
    what: str

    def allowed(self) -> str:
        return f"a sequence of {self.min_len} to {self.max_len} {self.what}"

    def __call__(self, name: str, value: Any) -> tuple[Any, ...]:
        entries = _items(name, self.allowed(), value)
        _check(self.min_len <= len(entries) <= self.max_len, name, self.allowed(), value)
        return tuple(self.item(f"{name}[{i}]", x) for i, x in enumerate(entries))


@dataclass(frozen=True)
class NoneOr(Rule):
    """None, or a value the inner rule accepts."""

    rule: Rule

    def allowed(self) -> str:
        return f"None or {self.rule.allowed()}"

    def __call__(self, name: str, value: Any) -> Any:
        return None if value is None else self.rule(name, value)


def _apply_rules(obj: Any, rules: dict[str, Rule]) -> None:
    """Check every field of the frozen dataclass ``obj`` that has a rule, and store the
    normalised value."""
    for f in fields(obj):
        rule = rules.get(f.name)
        if rule is not None:
            object.__setattr__(obj, f.name, rule(f.name, getattr(obj, f.name)))


def _finite_pos(name: str, value: float, allow_zero: bool = False) -> None:
    """A finite number > 0 (>= 0 with ``allow_zero``). Prefer a rule in CONFIG_RULES."""
    Real(0.0, math.inf, lo_open=not allow_zero, hi_open=True)(name, value)


class Registered(Choice):
    """A name registered in ``table`` (a ``hunting_env.registry.Registry``) → str.

    Looked up when a value is checked, so a name registered after this rule was built is
    accepted and every refusal lists the names registered at that moment. ``options`` holds
    the built-in names (always registered: what tests draw valid values from)."""

    def __init__(self, table: _registry.Registry) -> None:  # noqa: D107 (no dataclass init)
        object.__setattr__(self, "table", table)

    @property
    def options(self) -> tuple[str, ...]:  # type: ignore[override]
        return self.table.builtin_names()

    def allowed(self) -> str:
        return f"a registered {self.table.kind} name, one of {self.table.names()}"

    def __call__(self, name: str, value: Any) -> str:
        if not isinstance(value, str):
            raise _wrong_type(name, self.allowed(), value)
        _check(value in self.table, name, self.allowed(), value)
        return str(value)

    def __repr__(self) -> str:
        return f"Registered({self.table.kind!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Registered) and other.table is self.table

    def __hash__(self) -> int:
        return hash((Registered, id(self.table)))


@dataclass(frozen=True)
class Param:
    """One parameter a registered scenario or prey declares: its rule and its default (checked
    by the rule when a configuration uses it)."""

    rule: Rule
    default: Any
    doc: str = ""
    """What it is, with its unit (for docs and messages)."""


ParamValues = tuple[tuple[str, Any], ...]
"""Named parameters as a configuration stores them: (name, value) pairs sorted by name."""


@dataclass(frozen=True)
class Params(Rule):
    """Named parameters: a mapping name → value, or a sequence of (name, value) pairs → a tuple
    of pairs sorted by name (frozen and hashable: configurations are cache keys).

    Only the form is checked here (names are strings, values numbers, strings or bools, no name
    twice); which names exist and what values they allow is declared by the registered scenario
    or prey the configuration names (``check_params``)."""

    of: str
    """Whose parameters, in words (e.g. 'the scenario')."""

    def allowed(self) -> str:
        return f"a dict of {self.of}'s parameters (name: number or string), or () for none"

    def __call__(self, name: str, value: Any) -> ParamValues:
        if isinstance(value, Mapping):
            pairs = list(value.items())
        elif isinstance(value, (tuple, list)):
            pairs = []
            for item in value:
                if not (isinstance(item, (tuple, list)) and len(item) == 2):
                    raise _wrong_type(name, self.allowed(), value)
                pairs.append((item[0], item[1]))
        else:
            raise _wrong_type(name, self.allowed(), value)
        out: dict[str, Any] = {}
        for key, v in pairs:
            if not isinstance(key, str):
                raise _wrong_type(name, self.allowed() + " with string names", value)
            _check(key not in out, name, self.allowed() + " naming each parameter once", value)
            if isinstance(v, np.generic):
                v = v.item()
            if not isinstance(v, (numbers.Real, str, bool)):
                raise _wrong_type(f"{name}[{key!r}]", "a number, a string or a bool", v)
            out[key] = v
        return tuple(sorted(out.items()))


def check_params(name: str, values: ParamValues, declared: Mapping[str, Param],
                 owner: str) -> ParamValues:
    """``values`` (a ``Params`` rule's output) checked against ``declared`` and completed with
    the defaults → the sorted pairs of every declared parameter. An undeclared name, or a value
    its rule refuses, raises naming ``name[key]`` and ``owner`` (e.g. "scenario 'ambush'")."""
    given = dict(values)
    unknown = sorted(set(given) - set(declared))
    if unknown:
        what = (f"names from {sorted(declared)}" if declared
                else f"() — {owner} takes no parameters")
        raise ValueError(f"{name}={_short(dict(values))} is invalid: {unknown[0]!r} is not a "
                         f"parameter of {owner}: allowed {what}")
    out = {}
    for key, param in declared.items():
        if not isinstance(param, Param):
            raise TypeError(f"{owner} declares parameter {key!r} as {param!r}: allowed a "
                            "hunting_env.core.config.Param(rule, default)")
        out[key] = param.rule(f"{name}[{key!r}]", given.get(key, param.default))
    return tuple(sorted(out.items()))
