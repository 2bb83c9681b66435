"""Plane geometry shared by the kinematics, the controller, the prey and the metrics.

Angles are radians wrapped to (−π, π]. Arrays are batch-first; the last axis of a vector is xy.
"""

from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Wrap angles (rad) to (−π, π]."""
    return np.pi - np.mod(np.pi - a, TWO_PI)


def unit(theta: np.ndarray) -> np.ndarray:
    """Unit vectors (..., 2) of headings ``theta`` (rad)."""
    return np.stack((np.cos(theta), np.sin(theta)), axis=-1)


def angle_of(v: np.ndarray) -> np.ndarray:
    """Heading (rad) of vectors ``v`` (..., 2)."""
    return np.arctan2(v[..., 1], v[..., 0])


def norm(v: np.ndarray) -> np.ndarray:
    """Euclidean length of vectors (..., 2)."""
    return np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2)


def rotate(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (..., 2) by ``angle`` (rad), broadcast over the leading axes."""
    c, s = np.cos(angle), np.sin(angle)
    x, y = v[..., 0], v[..., 1]
    return np.stack((c * x - s * y, s * x + c * y), axis=-1)


def on_collision_course(rel_pos: np.ndarray, rel_vel: np.ndarray, radius: np.ndarray,
                        inside_counts: bool = True) -> np.ndarray:
    """Collision-cone test (Chakravarthy & Ghose 1998).

    ``rel_pos``: target centre minus own position (..., 2) m; ``rel_vel``: own velocity minus the
    target's (..., 2) m/s; ``radius``: combined radius (...) m. True where the straight relative
    path enters the disc in the future: the closing speed is positive and
    r²V_θ² < R²(V_θ² + V_r²). A point already inside the disc counts as on a collision course
    when ``inside_counts`` (else only while it is still closing in).
    """
    closing = np.sum(rel_pos * rel_vel, axis=-1)  # = r·(−V_r)·|v| up to the factor r
    cross = rel_pos[..., 0] * rel_vel[..., 1] - rel_pos[..., 1] * rel_vel[..., 0]
    v2 = np.sum(rel_vel * rel_vel, axis=-1)
    r2 = np.sum(rel_pos * rel_pos, axis=-1)
    inside = r2 < radius**2
    cone = (closing > 0) & ((cross**2 < radius**2 * v2) | inside)
    return (inside | cone) if inside_counts else cone


def closest_approach(rel_pos: np.ndarray, rel_vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Time (s) and distance (m) of closest approach of two points moving at constant velocity.

    ``rel_pos`` = p_j − p_i, ``rel_vel`` = v_j − v_i. t_cpa = −Δp·Δv/|Δv|² (0 where Δv = 0).
    """
    v2 = np.sum(rel_vel * rel_vel, axis=-1)
    safe = np.where(v2 > 1e-12, v2, 1.0)
    t = np.where(v2 > 1e-12, -np.sum(rel_pos * rel_vel, axis=-1) / safe, 0.0)
    d = norm(rel_pos + rel_vel * t[..., None])
    return t, d


def angular_gaps(bearing: np.ndarray, member: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angular gaps from each point to its nearest members counter-clockwise and clockwise.

    ``bearing`` (..., N) rad: bearings of N points around a centre; ``member`` (..., N) bool:
    which points count as neighbours. Returns (g_plus, g_minus), each (..., N) in (0, 2π]: the
    angle from point i to the nearest other member strictly counter-clockwise (clockwise); 2π
    where there is none. A coincident member (zero angle) is not a neighbour.
    """
    from .kernels.ring import gaps_batch

    shape = np.shape(bearing)
    n = shape[-1] if shape else 1
    b = np.ascontiguousarray(np.broadcast_to(bearing, shape), dtype=np.float64).reshape(-1, n)
    m = np.ascontiguousarray(np.broadcast_to(member, shape), dtype=np.bool_).reshape(-1, n)
    plus, minus = np.empty_like(b), np.empty_like(b)
    gaps_batch(b, m, plus, minus)
    return plus.reshape(shape), minus.reshape(shape)
