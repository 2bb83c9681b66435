"""The robust rule's steering on a caller's own desired velocity (a public hook for scripted
controllers other than the paper's, e.g. ``baselines.strong_predators``).

The robust robot–robot rule (spec §4 variant) has two layers, both compiled in
``kernels/guidance_avoid.py``: the cone search ``_clear_heading`` (the smallest rotation of a
desired heading whose velocity clears every relevant robot's collision cone, radius 2d + δ, and
every nearby obstacle's, R_o + d + δ) and the separation filter (``guidance.safety_filter``: no
contact possible within one step). The paper's controller calls both on the heading its laws
chose; :func:`robust_clear` runs the first on any heading and speed, so another strategy gets
exactly the same avoidance (no second copy of it), and then calls ``guidance.safety_filter``
itself.

The row loop is ``kernels.guidance_avoid.clear_heading_rows`` (compiled and cached with the
other avoidance kernels).
"""

from __future__ import annotations

import numpy as np

from .config import HuntingConfig
from .guidance import rows_of
from .kernels.guidance_avoid import clear_heading_rows
from .kernels.guidance_params import guidance_params
from .observe import LocalView

__all__ = ["robust_clear"]


def robust_clear(view: LocalView, heading: np.ndarray, speed: np.ndarray,
                 relevant: np.ndarray, side: np.ndarray, cfg: HuntingConfig,
                 prey_cone: float | np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The robust rule's cone search on desired headings (rad, egocentric) and speeds (m/s).

    ``view``: the robots' views, leading shape (R,) (one row per robot); ``relevant`` (R, N−1)
    bool: the other robots this robot must avoid (the paper's controller passes the ones its
    priority rule makes it yield to); ``side`` (R,) int: the side kept from the last step
    (+1, −1, 0 = none). A robot j's cone has radius 2d + δ, widened to 2d + 2δ (hand-back
    hysteresis) while this robot is already avoiding and j is not in formation — as the
    paper's controller sets it. Obstacles within ``obstacle_range`` are always avoided.
    ``prey_cone`` (m, a number or (R,) per row; NaN in a row: not there): also keep the
    velocity relative to the prey out of the cone of this radius around it (None: the prey is
    not avoided, as in the paper's controller).

    Returns (heading rad, speed m/s — raised to vi where every heading is blocked at
    ``speed`` —, side int8, active bool), each (R,). The result still has to pass
    ``guidance.safety_filter`` (the second layer) to rule contacts out within a step.
    """
    heading = np.ascontiguousarray(heading, dtype=np.float64)
    if heading.ndim != 1:
        raise ValueError(f"heading has shape {heading.shape}; expected (R,) rows")
    rows = heading.shape[0]
    n_others = cfg.n_robots - 1
    speed = np.ascontiguousarray(np.broadcast_to(speed, (rows,)), dtype=np.float64)
    relevant = np.broadcast_to(np.asarray(relevant, dtype=np.bool_), (rows, n_others))
    side = np.ascontiguousarray(np.broadcast_to(side, (rows,)), dtype=np.int64)
    prm, _, _, offsets, _ = guidance_params(cfg)
    f = rows_of
    rel = f(view.other_rel, rows, 2, np.float64)
    vel = f(view.other_vel, rows, 2, np.float64)
    widen = (side != 0)[:, None] & ~f(view.other_in_formation, rows, 1, np.bool_)
    margin = cfg.controller.margin
    rad = 2 * cfg.robot_radius + np.where(widen, 2 * margin, margin)
    if prey_cone is not None:
        rel = np.concatenate((rel, f(view.prey_rel, rows, 1, np.float64)[:, None]), axis=1)
        vel = np.concatenate((vel, f(view.prey_vel, rows, 1, np.float64)[:, None]), axis=1)
        cone = np.broadcast_to(np.asarray(prey_cone, dtype=np.float64), (rows,))
        relevant = np.concatenate((relevant, np.isfinite(cone)[:, None]), axis=1)
        rad = np.concatenate((rad, np.where(np.isfinite(cone), cone, 0.0)[:, None]), axis=1)
    out_h, out_sp = np.empty(rows), np.empty(rows)
    out_side, out_active = np.empty(rows, np.int64), np.empty(rows, np.bool_)
    clear_heading_rows(heading, speed, np.ascontiguousarray(rel), np.ascontiguousarray(vel),
                np.ascontiguousarray(relevant), np.ascontiguousarray(rad), side,
                f(view.obstacle_rel, rows, 2, np.float64),
                f(view.obstacle_radius, rows, 1, np.float64), prm, offsets,
                out_h, out_sp, out_side, out_active)
    return out_h, out_sp, out_side.astype(np.int8), out_active
