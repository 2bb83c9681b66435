"""The robust rule's steering on a caller's own desired velocity (a public hook for scripted
controllers other than the paper's, e.g. ``baselines.strong_predators``).

The robust robot–robot rule (spec §4 variant) has two layers, both compiled in
``_guidance_kernels``: the cone search ``_clear_heading`` (the smallest rotation of a desired
heading whose velocity clears every relevant robot's collision cone, radius 2d + δ, and every
nearby obstacle's, R_o + d + δ) and the separation filter (``guidance.safety_filter``: no
contact possible within one step). The paper's controller calls both on the heading its laws
chose; :func:`robust_clear` runs the first on any heading and speed, so another strategy gets
exactly the same avoidance (no second copy of it), and then calls ``guidance.safety_filter``
itself.

The row loop is compiled without numba's disk cache (about 2 s on first use per process): a
cached kernel in this folder must be listed in ``_kernel_cache.DEPENDS`` (its stamp must cover
the ``_guidance_kernels`` code it compiles in), and that file belongs to the core.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _guidance_kernels as _k
from .config import HuntingConfig
from .observe import LocalView

__all__ = ["robust_clear"]


@njit  # not cached: see the module docstring
def _clear_rows(heading, speed, other_rel, other_vel, other_in_formation, relevant, side,
                orel, orad, prm, offsets, out_heading, out_speed, out_side, out_active):
    """``_clear_heading`` over R rows; the cone radius of robot j is 2d + δ, widened to
    2d + 2δ (hand-back hysteresis) while this robot is already avoiding (``side`` ≠ 0) and j
    is not in formation — as ``_robust_avoidance`` sets it."""
    nj, nk = other_rel.shape[1], orel.shape[1]
    d, margin = prm[_k.PRM_D], prm[_k.PRM_MARGIN]
    rad = np.empty(nj)
    infl = np.empty(nk)
    near = np.zeros(nk, np.bool_)
    for r in range(heading.shape[0]):
        for j in range(nj):
            rad[j] = 2 * d + (2 * margin if (side[r] != 0 and not other_in_formation[r, j])
                              else margin)
        h, active, s, sp = _k._clear_heading(heading[r], speed[r], other_rel[r], other_vel[r],
                                             relevant[r], side[r], rad, orel[r], orad[r], prm,
                                             offsets, infl, near)
        out_heading[r], out_speed[r], out_side[r], out_active[r] = h, sp, s, active


def robust_clear(view: LocalView, heading: np.ndarray, speed: np.ndarray,
                 relevant: np.ndarray, side: np.ndarray, cfg: HuntingConfig
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The robust rule's cone search on desired headings (rad, egocentric) and speeds (m/s).

    ``view``: the robots' views, leading shape (R,) (one row per robot); ``relevant`` (R, N−1)
    bool: the other robots this robot must avoid (the paper's controller passes the ones its
    priority rule makes it yield to); ``side`` (R,) int: the side kept from the last step
    (+1, −1, 0 = none). Obstacles within ``obstacle_range`` are always avoided. Returns
    (heading rad, speed m/s — raised to vi where every heading is blocked at ``speed`` —,
    side int8, active bool), each (R,). The result still has to pass
    ``guidance.safety_filter`` (the second layer) to rule contacts out within a step.
    """
    heading = np.ascontiguousarray(heading, dtype=np.float64)
    if heading.ndim != 1:
        raise ValueError(f"heading has shape {heading.shape}; expected (R,) rows")
    rows = heading.shape[0]
    n_others = cfg.n_robots - 1
    speed = np.ascontiguousarray(np.broadcast_to(speed, (rows,)), dtype=np.float64)
    relevant = np.ascontiguousarray(np.broadcast_to(relevant, (rows, n_others)), dtype=np.bool_)
    side = np.ascontiguousarray(np.broadcast_to(side, (rows,)), dtype=np.int64)
    prm, _, _, offsets, _ = _k.guidance_params(cfg)
    f = _k.rows_of
    out_h, out_sp = np.empty(rows), np.empty(rows)
    out_side, out_active = np.empty(rows, np.int64), np.empty(rows, np.bool_)
    _clear_rows(heading, speed, f(view.other_rel, rows, 2, np.float64),
                f(view.other_vel, rows, 2, np.float64),
                f(view.other_in_formation, rows, 1, np.bool_), relevant, side,
                f(view.obstacle_rel, rows, 2, np.float64),
                f(view.obstacle_radius, rows, 1, np.float64), prm, offsets,
                out_h, out_sp, out_side, out_active)
    return out_h, out_sp, out_side.astype(np.int8), out_active

