"""Flat, numeric infos for every view, derived generically from ``Metrics.summary_columns()``.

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
``Metrics.summary_columns()`` returns (new metrics flow through without edits):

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

from .core.config import HuntingConfig
from .core.state import MODE_EXTERNAL, MODE_LABELS, Metrics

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
yet), 0 tracking, 1 obstacle, 2 avoidance, 3 formation (``hunting_env.core.state.MODE_*``).
``MODE_EXTERNAL`` is −1."""
__all__ = ["LENGTH_KEY", "MODE_CODES", "MODE_EXTERNAL", "NOT_HAPPENED", "PREFIX", "RESERVED_KEYS",
           "VALID", "EpisodeInfo", "per_robot"]
RESERVED_KEYS = ("episode", "terminal_observation", "final_info", "final_obs", "_final_info",
                 "_final_obs", "TimeLimit.truncated")
"""Info keys other libraries own (SB3, Gymnasium vector, Gymnasium wrappers)."""


def _flatten(name: str, column: Any, out: dict[str, np.ndarray]) -> None:
    """Metric ``name``'s ``column`` (one value per world: a (k,) array; (k, ...) for a list
    per world; a Mapping of such) as flat numeric (k,) columns of ``out`` (NaN/inf kept)."""
    if isinstance(column, Mapping):
        for key, v in column.items():
            _flatten(f"{name}_{key}", v, out)
        return
    col = np.asarray(column)
    if col.ndim > 1:  # one entry per robot (or per any trailing index), in order
        flat = col.reshape(col.shape[0], -1)
        for i in range(flat.shape[1]):
            _flatten(f"{name}_{i}", flat[:, i], out)
    elif col.ndim == 1 and col.dtype.kind in "biu":  # bools become 0/1
        out[name] = col.astype(np.int64)
    elif col.ndim == 1 and col.dtype.kind == "f":
        out[name] = col.astype(np.float64)
    else:
        raise TypeError(f"metric {name!r} = {column!r} ({col.dtype}) cannot be an info: "
                        "Metrics.summary_columns() must give numbers, bools, lists or dicts")


def _one_row(summary: Mapping[str, Any]) -> dict[str, Any]:
    """A ``summary`` of plain values (nested Mappings included) as one-row columns."""
    return {k: _one_row(v) if isinstance(v, Mapping) else np.asarray([v])
            for k, v in summary.items()}


class EpisodeInfo:
    """Turns ``Metrics.summary_columns()`` of one configuration into flat ``last_episode_*``
    info entries (see the module docstring for the rules), for many ended worlds at once
    (:meth:`flat_columns`, :meth:`rows`) or one (:meth:`flat`)."""

    def __init__(self, cfg: HuntingConfig) -> None:
        fresh = Metrics.fresh(1, cfg.n_robots, cfg.n_obstacles_total).summary_columns([0])
        raw: dict[str, np.ndarray] = {}
        for k, v in fresh.items():
            _flatten(PREFIX + k, v, raw)
        self.kinds = {k: int if v.dtype.kind == "i" else float for k, v in raw.items()}
        """Flat metric key → its type (int or float)."""
        self.flagged = tuple(k for k, v in raw.items()
                             if v.dtype.kind == "f" and not np.isfinite(v[0]))
        """The metrics that may not happen: each has a ``_valid`` flag."""
        self.keys = tuple(self._keys())
        """Every key an info gets, in order."""
        self.initial = self.rows(self.flat_columns(fresh, np.zeros(1, np.int64)))[0]
        """The entries before any episode has ended."""

    def _keys(self) -> list[str]:
        keys: list[str] = []
        for k in self.kinds:
            keys.append(k)
            if k in self.flagged:
                keys.append(k + VALID)
        return [*keys, LENGTH_KEY]

    def flat_columns(self, columns: Mapping[str, Any], lengths: Any) -> dict[str, np.ndarray]:
        """The info entries of k ended episodes, as (k,) columns in :attr:`keys` order (int64
        or float64): ``columns`` = ``Metrics.summary_columns(idx)``, ``lengths`` (k,) their
        lengths in steps."""
        raw: dict[str, np.ndarray] = {}
        for k, v in columns.items():
            _flatten(PREFIX + k, v, raw)
        if raw.keys() != self.kinds.keys():
            raise ValueError(f"Metrics.summary_columns() changed its keys: {sorted(raw)} "
                             f"instead of {sorted(self.kinds)}; infos must keep the same keys")
        out: dict[str, np.ndarray] = {}
        for k in self.kinds:
            v = raw[k]
            if v.dtype.kind == "f":
                real = np.isfinite(v)
                # not happened, or non-finite though not flagged: never NaN or inf in infos
                out[k] = np.where(real, v, NOT_HAPPENED)
                if k in self.flagged:
                    out[k + VALID] = real.astype(np.int64)
            else:
                out[k] = v
        out[LENGTH_KEY] = np.asarray(lengths, dtype=np.int64)
        return out

    @staticmethod
    def rows(columns: Mapping[str, np.ndarray]) -> list[dict[str, int | float]]:
        """:meth:`flat_columns`' columns as one dict of Python numbers per episode."""
        keys = list(columns)
        return [dict(zip(keys, row, strict=True))
                for row in zip(*(c.tolist() for c in columns.values()), strict=True)]

    def flat(self, summary: Mapping[str, Any], length: int) -> dict[str, int | float]:
        """The info entries of one episode of ``length`` steps with metrics ``summary``
        (``Metrics.summary(b)``; the same rules, on a one-row column)."""
        return self.rows(self.flat_columns(_one_row(summary), [length]))[0]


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
