"""Finite observation bounds for every view, and the clipping that keeps observations inside.

Normalisers need finite boxes (SuperSuit's ``normalize_obs_v0`` maps ``[low, high]`` onto
``[0, 1]``; Gymnasium's checkers warn on infinite bounds), so every observation feature has
one:

- bounded by physics: speeds, flags and angular gaps ``[0, 1]``; robot velocity components
  ``[−1, 1]`` (÷ ``robot_speed``); the prey's velocity components ``±prey_speed/robot_speed``;
- bounded by clipping: relative positions, ranges, obstacle radii and wall distances, in units of
  ``obs_length_scale`` (L), are unbounded on the open plane (a body may flee for a whole
  episode), so the views clip them to ``±OBS_POSITION_LIMIT`` (100 L: 1 km by default, far
  beyond anything a default episode reaches — at most about 34 L). An (x, y) pair is clipped by
  scaling it back into the box, so its bearing is kept; ranges, radii and wall distances are
  clipped per value.

The observation layout does not change (``hunting_env.core.observe``). The built-in controller
reads the core's unclipped observations; clipping only changes values beyond 100 L, where no
controller rule (obstacle, avoidance, formation ranges of a few m) is active and the bearing to
the prey, which tracking uses, is preserved.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium.spaces import Box
from numba import njit

from ..core.config import HuntingConfig
from ..core.observe import obs_size, prey_obs_layout, robot_layout

OBS_POSITION_LIMIT = 100.0
"""Relative positions, ranges, radii and wall distances are clipped to this (units of
``obs_length_scale``)."""

_PAIR = "xy"  # an (x, y) position pair (two features), clipped by scaling


def _blocks(cfg: HuntingConfig) -> tuple[dict, dict]:
    """Per-record bounds of each observation slice: (low, high) per feature, or ``_PAIR``."""
    lim, unit, signed = OBS_POSITION_LIMIT, (0.0, 1.0), (-1.0, 1.0)
    s = cfg.prey_speed / cfg.robot_speed  # |prey velocity| / robot_speed
    obstacle = (_PAIR, (0.0, lim), unit)  # x, y, radius, present
    robot = {
        "self_speed": (unit,),
        "self_in_formation": (unit,),
        "prey_pos": (_PAIR,),
        "prey_range": ((0.0, lim),),
        "prey_vel": ((-s, s), (-s, s)),
        "formation_gaps": (unit, unit),
        "obstacles": obstacle,
        "others": (_PAIR, signed, signed, unit, unit),
        "walls": (_PAIR,),  # observe_walls: a relative position, clipped as the others are
    }
    prey = {
        "self_speed": (unit,),
        "robots": (_PAIR, signed, signed, unit),
        "obstacles": obstacle,
        "walls": ((-lim, lim),),  # the initial state is not clamped into an arena: may be < 0
    }
    return robot, prey


def _layout_bounds(layout: dict[str, slice], blocks: dict
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(low, high, x indices of the position pairs) of one observation layout; each slice is
    its record repeated (obstacles and robots are lists of equal records)."""
    low: list[float] = []
    high: list[float] = []
    xs: list[int] = []
    for name, sl in layout.items():
        record = blocks[name]
        width = sum(2 if item == _PAIR else 1 for item in record)
        for _ in range((sl.stop - sl.start) // width):
            for item in record:
                if item == _PAIR:
                    xs.append(len(low))
                    low += [-OBS_POSITION_LIMIT] * 2
                    high += [OBS_POSITION_LIMIT] * 2
                else:
                    low.append(item[0])
                    high.append(item[1])
    assert len(low) == obs_size(layout)
    return (np.asarray(low, dtype=np.float32), np.asarray(high, dtype=np.float32),
            np.asarray(xs, dtype=np.intp))


@njit(cache=True)
def _clip_copy(src: np.ndarray, low: np.ndarray, high: np.ndarray, limit: float,
               out: np.ndarray) -> bool:
    """``out`` = ``src`` (M, D) clipped per value into [low, high] (D,), in one compiled,
    branch-free pass (NumPy's ufunc calls and temporaries were ≈ 12 % of a batched
    given-actions step). Returns True if some value is beyond ``limit`` or not finite: then
    ``out`` is not the answer, and the observations need the pair scaling of ``_Bounds.clip``.
    The selects are NumPy's (``minimum(a, b)``: a if a < b else b; ``maximum(a, b)``: a if
    a > b else b — equal values give b), so the values, signed zeros included, are those of
    ``clip``."""
    far = False
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            v = src[i, j]
            far |= not abs(v) <= limit
            h, lo = high[j], low[j]
            w = v if v < h else h
            out[i, j] = w if w > lo else lo
    return far


@dataclass(frozen=True)
class _Bounds:
    low: np.ndarray
    high: np.ndarray
    xs: np.ndarray  # x indices of (x, y) pairs; y = x + 1

    def box(self, repeat: int = 1) -> Box:
        """The Box of one observation, or of ``repeat`` concatenated ones."""
        return Box(np.tile(self.low, repeat), np.tile(self.high, repeat), dtype=np.float32)

    def clip(self, obs: np.ndarray) -> np.ndarray:
        """Clip observations (..., D) float32 in place into the box and return them."""
        if obs.size and not np.abs(obs).max() <= OBS_POSITION_LIMIT:  # rare: far bodies only
            x, y = obs[..., self.xs], obs[..., self.xs + 1]
            far = np.maximum(np.abs(x), np.abs(y))
            # Scale a pair back into the box, keeping its bearing; non-finite values (only
            # from configurations the core refuses) are clipped per value below.
            with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
                scale = np.where(far > OBS_POSITION_LIMIT, OBS_POSITION_LIMIT / far, 1.0)
            scale = np.where(np.isfinite(far), scale, 1.0).astype(obs.dtype)
            obs[..., self.xs], obs[..., self.xs + 1] = x * scale, y * scale
        np.minimum(obs, self.high, out=obs)  # np.clip, without its per-call overhead
        np.maximum(obs, self.low, out=obs)
        return obs

    def clipped(self, obs: np.ndarray) -> np.ndarray:
        """A fresh array: observations (..., D) float32 clipped into the box (``clip`` of a
        copy, the same values; one compiled pass where no body is far)."""
        out = np.empty(obs.shape, np.float32)
        if obs.dtype != np.float32 or not obs.size or _clip_copy(
                obs.reshape(-1, obs.shape[-1]), self.low, self.high,
                np.float32(OBS_POSITION_LIMIT), out.reshape(-1, obs.shape[-1])):
            out[...] = obs
            self.clip(out)
        return out


class ObservationBounds:
    """The bounds of a configuration's robot and prey observations, and their clipping."""

    def __init__(self, cfg: HuntingConfig) -> None:
        robot_blocks, prey_blocks = _blocks(cfg)
        n, k = cfg.n_robots, cfg.obs_obstacles
        self.robot = _Bounds(*_layout_bounds(robot_layout(cfg), robot_blocks))
        """Bounds of one robot observation (``robot_layout(cfg)``: with the walls under
        ``observe_walls`` in an arena)."""
        self.prey = _Bounds(*_layout_bounds(prey_obs_layout(n, k), prey_blocks))
        """Bounds of the prey's observation (``prey_obs_layout``)."""
