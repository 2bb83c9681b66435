"""Flat, numeric infos for every view, derived generically from ``Metrics.summary()``.

Every info value is a Python ``int`` or ``float`` (never NaN or inf, never a string, list or
nested dict), and every info dict has the same keys from ``reset()`` on, so that PettingZoo's
seed test, TorchRL's spec inference, SB3/SuperSuit's merging of reset infos and RLlib's
batching all work. No key is one another library reserves (``episode``,
``terminal_observation``, ``final_info``, ``final_obs``, ``_final_…``).

Episode metrics appear under ``last_episode_<metric>``: the metrics of the **latest episode
that ended** (before any has ended: the values of a fresh episode and
``last_episode_length = 0``). They change only on the step an episode ends and are repeated in
the infos of the following reset, so a reset's infos that replace the last step's (SuperSuit's
vector wrapper, next-step autoreset) still carry them. The rules, applied to whatever
``Metrics.summary()`` returns (new metrics flow through without edits):

- a bool becomes 0/1 (``int``), an int stays an ``int``, a float a ``float``;
- a list (one value per robot) becomes one key per entry: ``last_episode_time_to_l0_0`` …;
- a metric that is NaN or ±inf in a fresh episode ("not happened": event times, a minimum over
  pairs or obstacles that do not exist) gets a flag ``<key>_valid`` (1 = a real value) and the
  finite sentinel ``NOT_HAPPENED`` (−1.0) when it did not happen;
- ``last_episode_length``: the episode's length in steps.

The running metrics of the current episode, unflattened (NaN = not happened), stay available
from each env's ``episode_metrics()``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..core.config import HuntingConfig
from ..core.state import MODE_EXTERNAL, MODE_LABELS, Metrics

PREFIX = "last_episode_"
"""Prefix of the episode-metric info keys."""
NOT_HAPPENED = -1.0
"""The value of a metric that did not happen (its ``_valid`` flag is 0)."""
VALID = "_valid"
"""Suffix of the flag saying a metric's value is real (1) or ``NOT_HAPPENED`` (0)."""
LENGTH_KEY = PREFIX + "length"
"""Steps of the latest episode that ended (0: none has ended yet)."""
MODE_CODES = MODE_LABELS
"""Every ``mode`` info code and its name: −1 external (driven by actions, or no step taken
yet), 0 tracking, 1 obstacle, 2 avoidance, 3 formation, 4 joining the ring
(``hunting_env.core.state.MODE_*``).
``MODE_EXTERNAL`` is −1."""
__all__ = ["LENGTH_KEY", "MODE_CODES", "MODE_EXTERNAL", "NOT_HAPPENED", "PREFIX", "RESERVED_KEYS",
           "VALID", "EpisodeInfo", "per_robot"]
RESERVED_KEYS = ("episode", "terminal_observation", "final_info", "final_obs", "_final_info",
                 "_final_obs", "TimeLimit.truncated")
"""Info keys other libraries own (SB3, Gymnasium vector, Gymnasium wrappers)."""


def _flatten(name: str, value: Any, out: dict[str, Any]) -> None:
    """``value`` of metric ``name`` as flat numeric entries of ``out`` (NaN/inf kept)."""
    # Scalars first: they are most metrics, and a Mapping test (an ABC) is the slow one.
    if isinstance(value, (bool, np.bool_, int, np.integer)):  # bools become 0/1
        out[name] = int(value)
    elif isinstance(value, (float, np.floating)):
        out[name] = float(value)
    elif isinstance(value, (list, tuple, np.ndarray)):
        for i, v in enumerate(np.asarray(value).reshape(-1).tolist()):
            _flatten(f"{name}_{i}", v, out)
    elif isinstance(value, Mapping):
        for k, v in value.items():
            _flatten(f"{name}_{k}", v, out)
    else:
        raise TypeError(f"metric {name!r} = {value!r} ({type(value).__name__}) cannot be an "
                        "info: Metrics.summary() must return numbers, bools, lists or dicts")


class EpisodeInfo:
    """Turns ``Metrics.summary()`` dicts of one configuration into flat ``last_episode_*``
    info entries (see the module docstring for the rules)."""

    def __init__(self, cfg: HuntingConfig) -> None:
        fresh = Metrics.fresh(1, cfg.n_robots, cfg.n_obstacles_total).summary(0)
        flat: dict[str, Any] = {}
        for k, v in fresh.items():
            _flatten(PREFIX + k, v, flat)
        self.kinds = {k: type(v) for k, v in flat.items()}
        """Flat metric key → its type (int or float)."""
        self.flagged = tuple(k for k, v in flat.items()
                             if isinstance(v, float) and not math.isfinite(v))
        """The metrics that may not happen: each has a ``_valid`` flag."""
        self.keys = tuple(self._keys())
        """Every key an info gets, in order."""
        self._plan = tuple((k, kind, k + VALID if k in self.flagged else None)
                           for k, kind in self.kinds.items())  # flat()'s loop, precomputed
        # flat()'s fast path, for a summary shaped like the fresh one (every value a Python
        # bool, int or float, or a list of them of the fresh length): (key, list length or
        # None for a number) in the fresh summary's order, which is the plan's.
        self._sizes = tuple((k, len(v) if isinstance(v, list) else None)
                            for k, v in fresh.items()) \
            if all(_plain(v) for v in fresh.values()) else None
        self._summary_keys = frozenset(fresh)
        self.initial = self.flat(fresh, length=0)
        """The entries before any episode has ended."""

    def _keys(self) -> list[str]:
        keys: list[str] = []
        for k in self.kinds:
            keys.append(k)
            if k in self.flagged:
                keys.append(k + VALID)
        return [*keys, LENGTH_KEY]

    def flat(self, summary: Mapping[str, Any], length: int) -> dict[str, int | float]:
        """The info entries of an episode of ``length`` steps with metrics ``summary``."""
        values = self._plain_values(summary)
        out = self._entries(self._values(summary) if values is None else values)
        out[LENGTH_KEY] = int(length)
        return out

    def _plain_values(self, summary: Mapping[str, Any]) -> list[Any] | None:
        """The flat metric values in the plan's order, read straight from a summary shaped like
        the fresh one; None for any other (the general rules, :meth:`_values`, decide)."""
        if self._sizes is None or summary.keys() != self._summary_keys:
            return None
        values: list[Any] = []
        for key, size in self._sizes:
            v = summary[key]
            if size is None and type(v) in _PLAIN:
                values.append(v)
            elif (size is not None and type(v) is list and len(v) == size
                  and all(type(x) in _PLAIN for x in v)):
                values.extend(v)
            else:
                return None
        return values

    def _values(self, summary: Mapping[str, Any]) -> list[Any]:
        """The flat metric values in the plan's order by the module's rules, whatever the
        summary's values are (nested dicts, tuples, NumPy values …)."""
        raw: dict[str, Any] = {}
        for k, v in summary.items():
            _flatten(PREFIX + k, v, raw)
        if raw.keys() != self.kinds.keys():
            raise ValueError(f"Metrics.summary() changed its keys: {sorted(raw)} instead of "
                             f"{sorted(self.kinds)}; infos must keep the same keys")
        return [raw[k] for k in self.kinds]

    def _entries(self, values: list[Any]) -> dict[str, int | float]:
        """The info entries (all but the length) of flat metric ``values`` in the plan's order:
        each of its kind, NOT_HAPPENED with a 0 flag where it is not finite."""
        out: dict[str, int | float] = {}
        for (k, kind, valid_key), v in zip(self._plan, values, strict=True):
            v = kind(v)
            real = math.isfinite(v)
            # not happened, or non-finite though not flagged: never NaN or inf in infos
            out[k] = v if real else NOT_HAPPENED
            if valid_key is not None:
                out[valid_key] = int(real)
        return out


_PLAIN = (bool, int, float)
"""The value types :meth:`EpisodeInfo._plain_values` reads directly (exact types)."""


def _plain(value: Any) -> bool:
    """A summary value of :meth:`EpisodeInfo._plain_values`' shape: a plain number or a list of
    them."""
    return type(value) in _PLAIN or (type(value) is list
                                     and all(type(v) in _PLAIN for v in value))


def per_robot(name: str, values: np.ndarray) -> dict[str, int | float]:
    """``{name_0: values[0], …}`` as Python numbers (per-robot entries of a flat info)."""
    return {f"{name}_{i}": v for i, v in enumerate(np.asarray(values).tolist())}


def check_flat(info: Mapping[str, Any], where: str = "info") -> None:
    """Raise ``AssertionError`` unless ``info`` is flat, numeric, finite and unreserved (the
    contract above; used by the tests)."""
    for k, v in info.items():
        assert isinstance(k, str) and k not in RESERVED_KEYS and not k.startswith("_final"), \
            f"{where}: reserved key {k!r}"
        assert isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(
            v, (bool, np.bool_)), f"{where}[{k!r}] = {v!r} is not a number"
        assert math.isfinite(v), f"{where}[{k!r}] = {v!r} is not finite"
