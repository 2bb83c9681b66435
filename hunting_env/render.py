"""Frames of the hunting world: NumPy rasterisation of a ``Snapshot`` into an RGB ``uint8`` image.

The renderer draws from a :class:`~hunting_env.core.rollout.Snapshot` (one world at one instant,
with optional trails) and never looks inside an environment, so the PettingZoo env, the vector
env, the Gymnasium wrappers and recorded :class:`~hunting_env.core.rollout.Trajectory` objects
all share this one drawing code.

Typical use::

    from hunting_env.core.rollout import run_scripted
    from hunting_env.render import render_trajectory, save_video
    traj = run_scripted(HuntingConfig())
    save_video(render_trajectory(traj, every=2, title="paper scenario"), "hunt.gif", fps=10)

or, step by step::

    renderer = Renderer(700, 700, bounds=camera_bounds(cfg, sim.state))   # once, at reset
    frame = renderer.render(snapshot(sim.state, cfg, mode=sim.memory.mode[0]))

What a frame shows (world y points up):

- a light grid every 1 m (every 2, 5, 10, … m when zoomed out, so lines stay ≥ 10 px apart);
- obstacles as grey discs of their true radius;
- robots as anti-aliased discs of their true radius (at least ``MIN_DISC_RADIUS_PX``) coloured
  by controller mode (:data:`MODE_COLOURS`; −1 = driven by external actions), each with a dark
  anti-aliased heading mark;
- the prey (:data:`PREY_COLOUR`) with its heading mark, and the l0 circle (``formation_radius``)
  around it as a thin anti-aliased ring (:data:`RING_COLOUR`);
- trails: the robots' recent paths (:data:`TRAIL_COLOUR`) and the prey's
  (:data:`PREY_TRAIL_COLOUR`) as thin polylines;
- the time (top left), a legend (top right) and, optionally, a title strip across the top, in
  DejaVu Sans (anti-aliased, from the glyph atlas of ``hunting_env/_font.py``);
- an arrowhead on the frame's edge pointing to any robot or prey outside the frame (the prey's
  labelled with its distance beyond the edge).

The camera is fixed for a whole episode (:func:`camera_bounds`, chosen at reset): obstacles stay
where they are on screen, unlike renderers that auto-zoom to follow the agents. It is a guess
from the initial layout and the prey's model; a run that strays out of it is still drawn, and
whoever leaves the frame is marked on its edge rather than lost.

Speed: the grid, obstacles, legend and title are drawn once into a cached background; each
frame copies it, draws discs in small bounding boxes, trails as vectorised point sets, and the
ring, heading marks and text as cached or vectorised coverage masks. This NumPy path measured
faster than drawing the same scene with pygame's C primitives and converting the surface to an
array (see ``benchmarks/bench_render.py --compare-pygame``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ._font import font
from .core.config import HuntingConfig
from .core.geometry import unit, wrap_angle
from .core.prey import prey_heading_command
from .core.rollout import Snapshot, Trajectory
from .core.state import MODE_EXTERNAL, MODE_LABELS, MODE_NAMES, WorldState
from .extras import install_command

Colour = tuple[int, int, int]

MODE_COLOURS: dict[int, Colour] = {
    MODE_EXTERNAL: (96, 96, 96),  # dark grey
    0: (0, 114, 178),  # tracking: blue
    1: (230, 159, 0),  # obstacle: orange
    2: (148, 103, 189),  # avoidance: purple
    3: (0, 158, 115),  # formation: bluish green
    4: (86, 180, 233),  # joining: sky blue
}
"""RGB (0–255) fill of a robot by controller mode code (``MODE_*`` in ``core/state.py``,
−1 = external actions). Colour-blind-friendly (Okabe–Ito-based); for a matplotlib legend use
``np.array(MODE_COLOURS[m]) / 255`` with label ``MODE_LABELS[m]``."""


PREY_COLOUR: Colour = (220, 30, 30)
RING_COLOUR: Colour = (225, 105, 105)
"""The l0 circle (``formation_radius``) around the prey."""
TRAIL_COLOUR: Colour = (150, 160, 185)
PREY_TRAIL_COLOUR: Colour = (245, 165, 165)
OBSTACLE_COLOUR: Colour = (172, 172, 172)
OBSTACLE_EDGE_COLOUR: Colour = (115, 115, 115)
HEADING_COLOUR: Colour = (25, 25, 25)
BACKGROUND_COLOUR: Colour = (255, 255, 255)
GRID_COLOUR: Colour = (234, 234, 234)
GRID_MAJOR_COLOUR: Colour = (214, 214, 214)
OUTSIDE_COLOUR: Colour = (238, 238, 238)
"""Letterbox outside the camera bounds (when their aspect differs from the frame's)."""
WALL_COLOUR: Colour = (60, 60, 60)
TEXT_COLOUR: Colour = (40, 40, 40)

MIN_DISC_RADIUS_PX = 3.0
"""Robots and the prey are drawn at least this big (px) however far the camera is zoomed out."""

TRAVEL_TIME = 20.0
"""s: the camera leaves room for the prey's predicted travel for this long (a typical episode of
the paper controller encloses within it)."""
MAX_TRAVEL = 60.0
"""m: cap on that room, so a fast prey does not shrink everything to dots."""

_TRAIL_SPACING_PX = 1.5  # a 2 px pen leaves no gaps at this spacing, even diagonally
_PATH_STEP = 0.5  # s: time step of the camera's prediction of the prey's path
_SAMPLE_PX = 0.5  # spacing of the points that make up a line or ring (px): no gaps at 1 px width
_GRID_MIN_PX = 10.0  # grid lines at least this far apart (px)
_MAX_AA_MARK_PX = 40.0  # bodies up to this radius (px) get anti-aliased heading marks
_ARROW_DIRECTIONS = 64  # off-camera arrowheads point in one of this many directions
_MARK_DIRECTIONS = 128  # heading marks are drawn in one of this many directions
_GRID_STEPS = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0)  # m
_MODE_LUT = np.array([MODE_COLOURS[m] for m in range(-1, len(MODE_NAMES))], dtype=np.float32)


# --------------------------------------------------------------------------------------------
# camera


def _square_window(lo: np.ndarray, hi: np.ndarray, margin: float) -> np.ndarray:
    """The square (x_min, y_min, x_max, y_max) m centred on box [lo, hi], ``margin`` m around."""
    centre = (lo + hi) / 2
    half = float(np.max(hi - lo)) / 2 + margin
    return np.array([centre[0] - half, centre[1] - half, centre[0] + half, centre[1] + half])


def _predicted_prey_path(cfg: HuntingConfig, state: WorldState, b: int) -> np.ndarray:
    """Points (K, 2) m of the prey's path over the next ``TRAVEL_TIME`` s (at most ``MAX_TRAVEL``
    m, at most one episode) if the robots stood still: its scripted model (the core's
    ``prey_heading_command``, so a turning prey curves and an evasive one runs for the largest
    opening) under its turn-rate limit, in coarse ``_PATH_STEP`` s steps."""
    s = state.take(b).copy()
    speed = float(s.prey_speed[0])
    horizon = min(TRAVEL_TIME, cfg.max_cycles * cfg.dt, MAX_TRAVEL / max(speed, 1e-9))  # s
    steps = int(math.ceil(horizon / _PATH_STEP))
    pts = np.empty((steps + 1, 2))
    pts[0] = s.prey_pos[0]
    max_turn = cfg.prey_turn_rate * _PATH_STEP  # rad per step
    for k in range(steps):
        turn = wrap_angle(prey_heading_command(s, cfg) - s.prey_heading) if cfg.builtin_prey else 0.0  # noqa: E501 (a registered prey: a straight-line guess)
        s.prey_heading = wrap_angle(s.prey_heading + np.clip(turn, -max_turn, max_turn))
        s.prey_pos = s.prey_pos + speed * _PATH_STEP * unit(s.prey_heading)
        s.time = s.time + _PATH_STEP
        pts[k + 1] = s.prey_pos[0]
    return pts


def _camera(cfg: HuntingConfig, points: np.ndarray, obstacle_pos: np.ndarray,
            obstacle_radius: np.ndarray) -> tuple[float, float, float, float]:
    """A square window around ``points`` (K, 2) m with room for the formation around the prey,
    grown to show whole any obstacle touching it (the arena instead when there is one)."""
    if cfg.arena is not None:
        return tuple(float(v) for v in cfg.arena)  # type: ignore[return-value]
    # Room for the l0 circle of robots around the prey wherever it ends up, and a little more.
    margin = cfg.formation_radius + 2 * max(cfg.robot_radius, cfg.prey_radius) + 1.0  # m
    lo, hi = points.min(axis=0), points.max(axis=0)
    win = _square_window(lo, hi, margin)
    # Obstacles touching that window are part of the scene: grow it to show them whole. Far
    # ones (parked unused slots, decorations kilometres away) are not.
    if obstacle_pos.size:
        c, r = obstacle_pos.reshape(-1, 2), obstacle_radius.reshape(-1)
        near = ((c[:, 0] + r > win[0]) & (c[:, 0] - r < win[2])
                & (c[:, 1] + r > win[1]) & (c[:, 1] - r < win[3]))
        if near.any():
            lo = np.minimum(lo, (c[near] - r[near, None]).min(axis=0) + margin - 0.5)
            hi = np.maximum(hi, (c[near] + r[near, None]).max(axis=0) - margin + 0.5)
            win = _square_window(lo, hi, margin)
    return tuple(float(v) for v in win)  # type: ignore[return-value]


def camera_bounds(cfg: HuntingConfig, state: WorldState, b: int = 0
                  ) -> tuple[float, float, float, float]:
    """A fixed camera (x_min, y_min, x_max, y_max) in m for world ``b``, chosen once at reset.

    With ``cfg.arena`` set it is the arena. Otherwise it is a square containing the initial
    robots and prey and the prey's predicted travel: ``TRAVEL_TIME`` s (at most ``MAX_TRAVEL``
    m) of its scripted model with the robots standing still — straight on along its initial
    heading for the 'straight' prey, curving for 'turn', away through the largest opening for
    the evasive models. Around that, a margin of l0 + 2 radii + 1 m for the formation, and any
    obstacle touching the window is shown whole. Keep it for the whole episode: the camera
    never follows the agents, so static obstacles never appear to move.
    """
    if not isinstance(cfg, HuntingConfig):
        raise TypeError(f"cfg must be a HuntingConfig, got {type(cfg).__name__}")
    if not isinstance(state, WorldState):
        raise TypeError(f"state must be a WorldState, got {type(state).__name__}")
    if not (isinstance(b, (int, np.integer)) and 0 <= b < state.batch_size):
        raise ValueError(f"b={b!r} is invalid: allowed an integer in [0, {state.batch_size})")
    b = int(b)
    if cfg.arena is not None:
        return _camera(cfg, state.prey_pos[b][None], state.obstacle_pos[b],
                       state.obstacle_radius[b])
    points = np.concatenate((state.robot_pos[b], _predicted_prey_path(cfg, state, b)))
    return _camera(cfg, points, state.obstacle_pos[b], state.obstacle_radius[b])


def _check_bounds(bounds: object) -> tuple[float, float, float, float]:
    try:
        x0, y0, x1, y1 = (float(v) for v in bounds)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise ValueError(f"bounds={bounds!r} is invalid: allowed (x_min, y_min, x_max, y_max) m, "
                         "e.g. camera_bounds(cfg, state)") from None
    if not (all(map(math.isfinite, (x0, y0, x1, y1))) and x1 > x0 and y1 > y0):
        raise ValueError(f"bounds={bounds!r} is invalid: allowed finite (x_min, y_min, x_max, "
                         "y_max) m with x_max > x_min and y_max > y_min")
    return x0, y0, x1, y1


# --------------------------------------------------------------------------------------------
# anti-aliased coverage: (flat pixel index, alpha) sets blended onto a frame


def _blend(frame: np.ndarray, idx: np.ndarray, alpha: np.ndarray, colour: Sequence[float]
           ) -> None:
    """frame.flat pixels ``idx`` (row·width + column, distinct) := mix towards ``colour`` by
    ``alpha`` (0–1 coverage)."""
    flat = frame.reshape(-1, 3)
    sub = flat[idx].astype(np.float32)
    col = np.asarray(colour, dtype=np.float32)
    flat[idx] = sub + alpha[:, None] * (col - sub) + 0.5


def _blend_union(frame: np.ndarray, idx: np.ndarray, alpha: np.ndarray, colour: Sequence[float]
                 ) -> None:
    """:func:`_blend` of possibly repeated pixels (shapes in one colour that overlap): each
    pixel once, at its largest coverage — not a later zero overwriting an earlier stroke."""
    keep = alpha > 0.0
    idx, alpha = idx[keep], alpha[keep]
    if idx.size == 0:
        return
    order = np.argsort(idx, kind="stable")
    idx, alpha = idx[order], alpha[order]
    first = np.flatnonzero(np.concatenate(([True], idx[1:] != idx[:-1])))
    _blend(frame, idx[first], np.maximum.reduceat(alpha, first), colour)


def _box_grid(shape: tuple[int, int], corner: np.ndarray, size: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """K boxes ``size`` × ``size`` px with top-left pixels ``corner`` (K, 2) (j, i): the
    pixel-centre x (K, 1, S) and y (K, S, 1) px, the flat indices (K, S, S) and an in-frame
    mask (K, S, S)."""
    h, w = shape
    off = np.arange(size)
    cols = corner[:, 0, None] + off  # (K, S)
    rows = corner[:, 1, None] + off
    idx = rows[:, :, None] * w + cols[:, None, :]
    inside = (((rows >= 0) & (rows < h))[:, :, None] & ((cols >= 0) & (cols < w))[:, None, :])
    return (cols + 0.5)[:, None, :], (rows + 0.5)[:, :, None], idx, inside


def _segments_coverage(shape: tuple[int, int], p0: np.ndarray, p1: np.ndarray, width: float
                       ) -> tuple[np.ndarray, np.ndarray, bool]:
    """Anti-aliased strokes of ``width`` px along short segments p0[k] → p1[k] (px): flat
    pixel indices, coverage (distance to the segment, ramped over one pixel), and whether the
    strokes' boxes are disjoint (then no pixel repeats)."""
    half = width / 2
    lo = np.floor(np.minimum(p0, p1) - half - 1).astype(np.int64)
    d = p1 - p0
    size = int(np.ceil((np.abs(d).max() if len(p0) else 0) + width + 3))
    x, y, idx, inside = _box_grid(shape, lo, size)
    dx, dy = d[:, 0, None, None], d[:, 1, None, None]
    rx, ry = x - p0[:, 0, None, None], y - p0[:, 1, None, None]
    t = np.clip((rx * dx + ry * dy) / np.maximum(dx * dx + dy * dy, 1e-12), 0.0, 1.0)
    ex, ey = rx - t * dx, ry - t * dy
    alpha = half + 0.5 - np.sqrt(ex * ex + ey * ey)
    ok = inside & (alpha > 0.0)
    return idx[ok], np.minimum(alpha[ok], 1.0).astype(np.float32), _boxes_disjoint(lo, size)


def _boxes_disjoint(corner: np.ndarray, size: int) -> bool:
    """Whether K boxes ``size`` px wide with top-left corners (K, 2) share no pixel."""
    k = len(corner)
    if k < 2:
        return True
    gap = np.abs(corner[:, None, :] - corner[None, :, :]).max(axis=-1)
    gap.flat[::k + 1] = size  # a box does not collide with itself
    return bool((gap >= size).all())


def _triangles_coverage(shape: tuple[int, int], tips: np.ndarray, dirs: np.ndarray,
                        lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Anti-aliased isosceles triangles (arrowheads) with tips (K, 2) px pointing along unit
    ``dirs`` (K, 2), ``lengths`` (K,) px long and as wide: flat indices and coverage."""
    lengths = np.asarray(lengths, dtype=np.float64)
    normal = np.stack((-dirs[:, 1], dirs[:, 0]), axis=1)
    base = tips - lengths[:, None] * dirs
    side = 0.5 * lengths[:, None] * normal
    verts = np.stack((tips, base + side, base - side), 1)  # (K, 3, 2)
    lo = np.floor(verts.min(axis=1) - 1).astype(np.int64)
    size = int(np.ceil(lengths.max() * 1.2 + 3))
    x, y, idx, inside = _box_grid(shape, lo, size)
    centroid = verts.mean(axis=1)
    inner = np.full(idx.shape, np.inf, dtype=np.float64)
    for k in range(3):  # signed distance inside each edge
        a, e = verts[:, k], verts[:, (k + 1) % 3] - verts[:, k]
        n = np.stack((e[:, 1], -e[:, 0]), axis=1) / np.hypot(e[:, 0], e[:, 1])[:, None]
        n *= np.sign(((centroid - a) * n).sum(axis=1))[:, None]  # pointing inwards
        inner = np.minimum(inner, (x - a[:, 0, None, None]) * n[:, 0, None, None]
                           + (y - a[:, 1, None, None]) * n[:, 1, None, None])
    alpha = np.clip(inner + 0.5, 0.0, 1.0).astype(np.float32)
    ok = inside & (alpha > 0.0)
    return idx[ok], alpha[ok]


def _ring_band(v: float, u: float, outer: float, inner: float, rows: np.ndarray,
               w: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (row, column) of ``rows`` whose centres lie between the circles of radius
    ``inner`` and ``outer`` around (u, v) px (columns clipped to [0, w) unless w is None)."""
    dy2 = (rows + 0.5 - v) ** 2
    xo = np.sqrt(np.maximum(outer * outer - dy2, 0.0))
    xi = np.sqrt(np.maximum(inner * inner - dy2, 0.0))
    # pixel centres j + 0.5 in [u + xi, u + xo] (right) and [u − xo, u − xi] (left)
    lo_r, hi_r = np.ceil(u + xi - 0.5), np.floor(u + xo - 0.5)
    lo_l, hi_l = np.ceil(u - xo - 0.5), np.floor(u - xi - 0.5)
    merged = lo_r <= hi_l + 1  # near the top and bottom the two spans meet: take them once
    hi_l = np.where(merged, np.maximum(hi_l, hi_r), hi_l)
    lo_r = np.where(merged, hi_r + 1, lo_r)
    lo, hi = np.concatenate((lo_l, lo_r)), np.concatenate((hi_l, hi_r))
    if w is not None:
        lo, hi = np.maximum(lo, 0), np.minimum(hi, w - 1)
    lo, hi = lo.astype(np.int64), hi.astype(np.int64)
    count = np.maximum(hi - lo + 1, 0)
    ii = np.repeat(np.concatenate((rows, rows)), count)
    start = np.repeat(lo - (np.cumsum(count) - count), count)  # column = start + running index
    return ii, start + np.arange(ii.size)


_RING_CACHE_MAX_PX = 2048.0
"""Rings up to this radius (px) reuse their band of pixel offsets; larger ones (zoomed far in)
are computed per frame on the frame's rows only."""


def _ring_coverage(shape: tuple[int, int], u: float, v: float, radius: float, width: float,
                   cache: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Anti-aliased circle of ``radius`` px around (u, v), ``width`` px wide: flat indices (each
    pixel once) and coverage. Only pixels near the circle are visited: O(radius), never
    O(radius²). With a ``cache`` (dict), the band of offsets from the centre's pixel is built
    once per radius, so a frame only shifts it and ramps the coverage."""
    h, w = shape
    band = width / 2 + 0.5  # coverage > 0 within this distance of the circle (px)
    if cache is not None and radius <= _RING_CACHE_MAX_PX:
        key = (round(radius, 6), width)
        offsets = cache.get(key)
        if offsets is None:
            if len(cache) > 64:
                cache.clear()
            reach = radius + band + 1.0  # the centre may sit anywhere in its pixel: ±0.71 px
            rows = np.arange(-math.ceil(reach), math.ceil(reach) + 1)
            offsets = cache[key] = _ring_band(0.5, 0.5, reach, max(radius - band - 1.0, 0.0),
                                              rows, None)
        i0, j0 = math.floor(v), math.floor(u)
        ii, jj = offsets[0] + i0, offsets[1] + j0
        ok = (ii >= 0) & (ii < h) & (jj >= 0) & (jj < w)
        ii, jj = ii[ok], jj[ok]
    else:
        rows = np.arange(max(math.floor(v - radius - band), 0),
                         min(math.ceil(v + radius + band) + 1, h))
        ii, jj = _ring_band(v, u, radius + band, max(radius - band, 0.0), rows, w)
    dist = np.hypot(jj + 0.5 - u, ii + 0.5 - v)
    alpha = np.clip(band - np.abs(dist - radius), 0.0, 1.0).astype(np.float32)
    on = alpha > 0.0
    return ii[on] * w + jj[on], alpha[on]


# --------------------------------------------------------------------------------------------
# rasterisation primitives (pixel coordinates: column u, row v, continuous; pixel (i, j) covers
# [j, j+1) × [i, i+1))


def _disc(frame: np.ndarray, u: float, v: float, radius: float, colour: Sequence[float]) -> None:
    """Anti-aliased filled disc of ``radius`` px at (u, v), drawn inside its bounding box."""
    h, w = frame.shape[:2]
    j0, j1 = max(int(u - radius - 1), 0), min(int(u + radius + 2), w)
    i0, i1 = max(int(v - radius - 1), 0), min(int(v + radius + 2), h)
    if j0 >= j1 or i0 >= i1:
        return
    dx = np.arange(j0, j1, dtype=np.float32) + (0.5 - u)
    dy = np.arange(i0, i1, dtype=np.float32) + (0.5 - v)
    dist = np.sqrt(dy[:, None] ** 2 + dx[None, :] ** 2)
    # Coverage ramps over one pixel at the edge; interior pixels get exactly ``colour``.
    alpha = np.clip(radius + 0.5 - dist, 0.0, 1.0)[..., None]
    sub = frame[i0:i1, j0:j1]
    col = np.asarray(colour, dtype=np.float32)
    sub[...] = sub + alpha * (col - sub) + 0.5


def _discs(frame: np.ndarray, centres: np.ndarray, radii: np.ndarray, colours: np.ndarray
           ) -> None:
    """Anti-aliased discs (K centres (u, v) px, K radii px, K RGB), later ones on top.

    Discs whose boxes are disjoint and inside the frame are blended in one gather/scatter (the
    usual case: a few robots apart from each other); otherwise they are drawn one by one.
    """
    h, w = frame.shape[:2]
    k = len(radii)
    size = int(2 * float(radii.max()) + 4)
    corner = np.floor(centres - radii[:, None]).astype(np.int64) - 1  # (K, 2) of (j0, i0)
    inside = ((corner >= 0).all() and (corner[:, 0] + size <= w).all()
              and (corner[:, 1] + size <= h).all())
    if k > 1 and inside:
        inside = _boxes_disjoint(corner, size)
    if not inside:
        for (u, v), r, c in zip(centres, radii, colours, strict=True):
            _disc(frame, float(u), float(v), float(r), c)
        return
    off = np.arange(size)
    rows = corner[:, 1, None] + off  # (K, S)
    cols = corner[:, 0, None] + off
    dy = (rows + 0.5 - centres[:, 1, None]).astype(np.float32)
    dx = (cols + 0.5 - centres[:, 0, None]).astype(np.float32)
    dist = np.sqrt(dy[:, :, None] ** 2 + dx[:, None, :] ** 2)  # (K, S, S)
    alpha = np.clip(radii.astype(np.float32)[:, None, None] + 0.5 - dist, 0.0, 1.0)[..., None]
    flat = frame.reshape(-1, 3)
    idx = rows[:, :, None] * w + cols[:, None, :]
    sub = flat[idx]
    flat[idx] = sub + alpha * (colours[:, None, None, :] - sub) + 0.5


_FRACTIONS: dict[int, np.ndarray] = {}


def _fractions(n: int) -> np.ndarray:
    """(1, n+1, 1) evenly spaced fractions 0 … 1, cached (a few sizes recur every frame)."""
    t = _FRACTIONS.get(n)
    if t is None:
        t = _FRACTIONS[n] = np.linspace(0.0, 1.0, n + 1)[None, :, None]
    return t


def _clip_segments(p0: np.ndarray, p1: np.ndarray, size: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Segments p0[k] → p1[k] (px) cut to the square [−2, size]² (Liang–Barsky); segments
    wholly outside become zero-length at (−2, −2), which draws nothing."""
    d = p1 - p0
    lo, hi = np.zeros(len(p0)), np.ones(len(p0))
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis in (0, 1):
            for q, p in ((p0[:, axis] + 2.0, -d[:, axis]), (size - p0[:, axis], d[:, axis])):
                t = q / p
                lo = np.where(p < 0, np.maximum(lo, t), lo)
                hi = np.where(p > 0, np.minimum(hi, t), hi)
                hi = np.where((p == 0) & (q < 0), -1.0, hi)  # parallel and outside
    keep = lo <= hi
    a = np.where(keep[:, None], p0 + lo[:, None] * d, -2.0)
    b = np.where(keep[:, None], p0 + hi[:, None] * d, -2.0)
    return a, b


def _segment_points(p0: np.ndarray, p1: np.ndarray, max_samples: int,
                    spacing: float = _SAMPLE_PX, with_segment: bool = False):
    """Points (K', 2) at most ``spacing`` px apart along segments p0[k] → p1[k] (ends too).

    With ``with_segment`` also the segment index (K',) of each point. At most ``max_samples``
    + 1 points per segment: a segment longer than that (a jump far off-frame) gets sparser.
    """
    d = p1 - p0
    length = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    n = np.minimum(np.ceil(length / spacing).astype(np.int64), max_samples)
    if len(n) and int(n.max()) >= max_samples:
        # Some segment spans more than the whole frame (a jump off-screen): sample only the
        # part of each segment inside the frame instead.
        p0, p1 = _clip_segments(p0, p1, max_samples / 4)
        return _segment_points(p0, p1, max_samples, spacing, with_segment)
    longest = int(n.max()) if len(n) else 0
    if longest * len(n) <= 2 * int(n.sum()) + 2 * len(n):
        # Similar lengths (trails, heading marks): one sample count for all, pure broadcasting.
        pts = (p0[:, None, :] + _fractions(longest) * d[:, None, :]).reshape(-1, 2)
        if not with_segment:
            return pts
        return pts, np.repeat(np.arange(len(n)), longest + 1)
    n = n + 1
    seg = np.repeat(np.arange(len(n)), n)
    start = np.cumsum(n) - n
    t = (np.arange(seg.size) - start[seg]) / np.maximum(n[seg] - 1, 1)
    pts = p0[seg] + t[:, None] * d[seg]
    return (pts, seg) if with_segment else pts


def _plot_points(frame: np.ndarray, pts: np.ndarray, colour: Colour, width: int = 1) -> None:
    """Set the pixels under points (K, 2) of (u, v) px to ``colour`` with a ``width`` px square
    pen; pens reaching past the frame edge are skipped. Coordinates must be finite (< 1e15)."""
    h, w = frame.shape[:2]
    if width > 1:
        pts = pts - (width - 1) / 2  # centre the pen on the point
    p = np.floor(pts).astype(np.int64)
    j, i = p[:, 0], p[:, 1]
    # Negatives become huge as unsigned: one comparison per axis tests both ends.
    ok = (j.view(np.uint64) <= w - width) & (i.view(np.uint64) <= h - width)
    idx = (i * w + j)[ok]
    if width > 1:
        idx = (idx[:, None] + (np.arange(width)[:, None] * w + np.arange(width)).ravel()).ravel()
    _set_pixels(frame, idx, colour)


def _set_pixels(frame: np.ndarray, idx: np.ndarray, colour: Sequence[int]) -> None:
    """frame.flat pixels ``idx`` (row·width + column) := ``colour``. One scalar write per
    channel into the flat bytes: several times faster than writing RGB rows by fancy index."""
    flat = frame.reshape(-1)
    i3 = idx * 3
    flat[i3] = colour[0]
    i3 += 1
    flat[i3] = colour[1]
    i3 += 1
    flat[i3] = colour[2]


def _grid_step(scale: float) -> float:
    """Smallest of 1, 2, 5, 10, … m whose grid lines are at least ``_GRID_MIN_PX`` apart."""
    for step in _GRID_STEPS:
        if step * scale >= _GRID_MIN_PX:
            return step
    return _GRID_STEPS[-1]


# --------------------------------------------------------------------------------------------
# the renderer


class Renderer:
    """Draws :class:`Snapshot` objects into (height, width, 3) ``uint8`` RGB frames.

    Args:
        width: frame width (px).
        height: frame height (px).
        bounds: the fixed camera (x_min, y_min, x_max, y_max) in m, usually
            :func:`camera_bounds` at reset. When its aspect differs from the frame's, the world
            keeps a uniform scale (discs stay round) and the rest is letterboxed.
        arena: walls (x_min, y_min, x_max, y_max) m to draw as a dark outline (``cfg.arena``).
        legend: draw the legend (modes, prey, l0 circle, grid step) in the top-right corner.
        show_time: write the snapshot's time (s) in the top-left corner.
        title: a line of text in a strip across the top of the frame (the world is drawn
            below it), cut with '…' if too long; None = no strip.

    Text is DejaVu Sans from a glyph atlas (``hunting_env/_font.py``), sized to the frame.
    ``render`` needs only NumPy (no display); ``show`` puts frames in a pygame window.
    """

    def __init__(self, width: int = 700, height: int = 700,
                 bounds: Sequence[float] | None = None, *,
                 arena: Sequence[float] | None = None, legend: bool = True,
                 show_time: bool = True, title: str | None = None) -> None:
        for name, v in (("width", width), ("height", height)):
            if not (isinstance(v, (int, np.integer)) and 16 <= v <= 8192):
                raise ValueError(f"{name}={v!r} is invalid: allowed an integer in [16, 8192] px")
        if bounds is None:
            raise ValueError("bounds is required: a fixed camera (x_min, y_min, x_max, y_max) m, "
                             "e.g. camera_bounds(cfg, state) at reset")
        if title is not None and not isinstance(title, str):
            raise TypeError(f"title must be a str or None, got {type(title).__name__}")
        self.width, self.height = int(width), int(height)
        self.bounds = _check_bounds(bounds)
        self.arena = None if arena is None else _check_bounds(arena)
        self.legend, self.show_time = bool(legend), bool(show_time)
        self.title = title or None
        self._font = font(max(11.0, min(self.width, self.height) / 42))
        self._pad = max(3, self._font.size // 3)  # px between text and the frame's edges
        top = self._font.height + 2 * self._pad if self.title else 0
        if top > self.height // 3:  # a tiny frame: no room for a title strip
            top, self.title = 0, None
        self._top = top
        """Rows of the title strip; the world is drawn in rows [_top, height)."""
        x0, y0, x1, y1 = self.bounds
        self.scale = min(self.width / (x1 - x0), (self.height - top) / (y1 - y0))
        """Pixels per metre."""
        # Pixel (u, v) of world (x, y): u = x·scale + _off_u, v = _off_v − y·scale (y up).
        self._off_u = (self.width - (x1 - x0) * self.scale) / 2 - x0 * self.scale
        self._off_v = top + (self.height - top - (y1 - y0) * self.scale) / 2 + y1 * self.scale
        self._mul = np.array([self.scale, -self.scale])
        self._add = np.array([self._off_u, self._off_v])
        (u0, v1), (u1, v0) = self.world_to_pixel(np.array([[x0, y0], [x1, y1]]))
        self._view = (max(int(round(u0)), 0), max(int(round(v0)), top),
                      min(int(round(u1)), self.width), min(int(round(v1)), self.height))
        """Pixel box (col0, row0, col1, row1) of the camera bounds (inside any letterbox)."""
        self._max_samples = 4 * (self.width + self.height)  # cap per segment (off-screen jumps)
        self._bg: np.ndarray | None = None
        self._bg_key: tuple | None = None
        self._labels: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, int]] = {}
        self._rings: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}
        self._arrows: dict[tuple[int, float], list] = {}
        self._marks: dict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._window = None
        self._clock = None

    # -- coordinates ----------------------------------------------------------------------------
    def world_to_pixel(self, xy: np.ndarray | Sequence[float]) -> np.ndarray:
        """Continuous pixel coordinates (..., 2) = (column, row) of world points (..., 2) m.

        The pixel containing a point is ``frame[floor(row), floor(column)]``.
        """
        return np.asarray(xy, dtype=np.float64) * self._mul + self._add

    def _disc_radius_px(self, radius: float) -> float:
        return max(radius * self.scale, MIN_DISC_RADIUS_PX)

    # -- static background -------------------------------------------------------------------
    def _background(self, obstacle_pos: np.ndarray, obstacle_radius: np.ndarray) -> np.ndarray:
        """The cached grid + obstacles + legend, redrawn only when the obstacles change."""
        pos = np.asarray(obstacle_pos, dtype=np.float64)
        rad = np.asarray(obstacle_radius, dtype=np.float64)
        key = (pos.shape, pos.tobytes(), rad.tobytes())  # bytes compare: cheaper than allclose
        if key != self._bg_key or self._bg is None:
            if pos.shape != (rad.size, 2) or rad.ndim != 1:
                raise ValueError(f"snapshot.obstacle_pos {pos.shape} / obstacle_radius "
                                 f"{rad.shape}: allowed (M, 2) m and (M,) m")
            self._bg = self._draw_background(pos, rad)
            self._bg_key = key
        return self._bg

    def _draw_background(self, obstacle_pos: np.ndarray, obstacle_radius: np.ndarray
                         ) -> np.ndarray:
        h, w = self.height, self.width
        self._legend_box: tuple[int, int, int, int] | None = None  # rows, cols (px) if drawn
        bg = np.empty((h, w, 3), dtype=np.uint8)
        bg[...] = OUTSIDE_COLOUR
        x0, y0, x1, y1 = self.bounds
        (u0, v1), (u1, v0) = self.world_to_pixel(np.array([[x0, y0], [x1, y1]]))
        c0, c1 = max(int(round(u0)), 0), min(int(round(u1)), w)
        r0, r1 = max(int(round(v0)), 0), min(int(round(v1)), h)
        r0 = max(r0, self._top)
        bg[r0:r1, c0:c1] = BACKGROUND_COLOUR
        step = _grid_step(self.scale)
        for axis, (lo, hi) in enumerate(((x0, x1), (y0, y1))):
            for k in range(math.ceil(lo / step), math.floor(hi / step) + 1):
                colour = GRID_MAJOR_COLOUR if k % 5 == 0 else GRID_COLOUR
                if axis == 0:
                    j = int(math.floor(self.world_to_pixel([k * step, 0.0])[0]))
                    if c0 <= j < c1:
                        bg[r0:r1, j] = colour
                else:
                    i = int(math.floor(self.world_to_pixel([0.0, k * step])[1]))
                    if r0 <= i < r1:
                        bg[i, c0:c1] = colour
        if self.arena is not None:
            # 2 px walls on the arena's edge, kept inside the frame (the camera is often the
            # arena itself, whose edge is the frame's edge).
            ax0, ay0, ax1, ay1 = self.arena
            (wu0, wv1), (wu1, wv0) = self.world_to_pixel(np.array([[ax0, ay0], [ax1, ay1]]))
            j0, j1 = (min(max(int(round(x)), 1), w - 1) for x in (wu0, wu1))
            i0, i1 = (min(max(int(round(x)), 1), h - 1) for x in (wv0, wv1))
            if j1 > j0 and i1 > i0:
                bg[i0 - 1:i0 + 1, j0 - 1:j1 + 1] = WALL_COLOUR
                bg[i1 - 1:i1 + 1, j0 - 1:j1 + 1] = WALL_COLOUR
                bg[i0 - 1:i1 + 1, j0 - 1:j0 + 1] = WALL_COLOUR
                bg[i0 - 1:i1 + 1, j1 - 1:j1 + 1] = WALL_COLOUR
        centres = self.world_to_pixel(np.asarray(obstacle_pos, dtype=np.float64).reshape(-1, 2))
        for (u, v), r in zip(centres, np.asarray(obstacle_radius).reshape(-1), strict=True):
            rp = float(r) * self.scale
            _disc(bg, u, v, rp, OBSTACLE_EDGE_COLOUR)
            _disc(bg, u, v, max(rp - 1.5, 0.5), OBSTACLE_COLOUR)
        if self.title:
            bg[:self._top] = BACKGROUND_COLOUR
            bg[self._top - 1] = GRID_MAJOR_COLOUR
            text = self._font.fit(self.title, w - 2 * self._pad)
            self._label(bg, text, self._pad, max((w - self._text(text)[3]) // 2, self._pad))
        if self.legend:
            self._draw_legend(bg, step)
        return bg

    def _draw_legend(self, bg: np.ndarray, grid_step: float) -> None:
        face, pad = self._font, self._pad
        entries: list[tuple[str, Colour | None]] = [
            (MODE_LABELS[m], MODE_COLOURS[m]) for m in range(len(MODE_NAMES))]
        entries += [(MODE_LABELS[MODE_EXTERNAL] + " actions", MODE_COLOURS[MODE_EXTERNAL]),
                    ("prey", PREY_COLOUR), ("l0 circle", RING_COLOUR),
                    (f"grid {grid_step:g} m", None)]
        line = face.height  # px per entry
        symbol = face.size  # px: the column of disc symbols
        text_w = max(self._text(label)[3] for label, _ in entries)
        box_w, box_h = text_w + symbol + 3 * pad, line * len(entries) + 2 * pad
        right, top = self._view[2] - pad, self._view[1] + pad
        left = right - box_w
        if left < self.width // 2 or top + box_h > self._view[3]:
            return  # frame too small for a legend
        self._legend_box = (top, top + box_h, left, right)
        bg[top:top + box_h, left:right] = BACKGROUND_COLOUR
        bg[top, left:right] = bg[top + box_h - 1, left:right] = GRID_MAJOR_COLOUR
        bg[top:top + box_h, left] = bg[top:top + box_h, right - 1] = GRID_MAJOR_COLOUR
        shape = bg.shape[:2]
        for k, (label, colour) in enumerate(entries):
            row = top + pad + k * line
            u, v = left + pad + symbol / 2, row + line / 2
            if label == "l0 circle":
                _blend(bg, *_ring_coverage(shape, u, v, 0.36 * symbol, 1.3), colour)
            elif colour is not None:
                _disc(bg, u, v, 0.3 * symbol, colour)
            self._label(bg, label, row, left + 2 * pad + symbol)

    # -- per frame ----------------------------------------------------------------------------
    def render(self, snap: Snapshot) -> np.ndarray:
        """The frame (height, width, 3) ``uint8`` RGB of ``snap`` (a new array every call)."""
        robot_pos = np.asarray(snap.robot_pos, dtype=np.float64)
        if robot_pos.ndim != 2 or robot_pos.shape[1] != 2:
            raise ValueError(f"snapshot.robot_pos has shape {robot_pos.shape}: allowed (N, 2) m")
        n = robot_pos.shape[0]
        mode = np.asarray(snap.mode)
        if mode.shape != (n,):
            raise ValueError(f"snapshot.mode has shape {mode.shape}: allowed ({n},), one code "
                             "per robot")
        if n and (mode.min() < MODE_EXTERNAL or mode.max() >= len(MODE_NAMES)):
            raise ValueError(f"snapshot.mode holds {np.unique(mode).tolist()}: allowed codes "
                             f"{sorted(MODE_COLOURS)} ({MODE_LABELS})")
        heading = np.asarray(snap.robot_heading, dtype=np.float64)
        if heading.shape != (n,):
            raise ValueError(f"snapshot.robot_heading has shape {heading.shape}: allowed ({n},) "
                             "rad")
        prey_pos = np.asarray(snap.prey_pos, dtype=np.float64)
        if prey_pos.shape != (2,):
            raise ValueError(f"snapshot.prey_pos has shape {prey_pos.shape}: allowed (2,) m")
        # Robots then the prey, as one (N+1, 2) block: one conversion, one batch of discs.
        bodies = np.concatenate((robot_pos, prey_pos[None]))
        headings = np.append(heading, float(snap.prey_heading))
        if not (np.isfinite(bodies).all() and np.isfinite(headings).all()):
            raise ValueError("snapshot positions / headings contain non-finite values: allowed "
                             "finite positions (m) and headings (rad)")

        frame = self._background(snap.obstacle_pos, snap.obstacle_radius).copy()

        # Trails first: everything else is drawn over them.
        if snap.prey_trail is not None and len(snap.prey_trail) > 1:
            p = self._pixels(snap.prey_trail, "prey_trail", (2,))
            pts = _segment_points(p[:-1], p[1:], self._max_samples, _TRAIL_SPACING_PX)
            _plot_points(frame, pts, PREY_TRAIL_COLOUR, width=2)
        if snap.robot_trail is not None and len(snap.robot_trail) > 1:
            p = self._pixels(snap.robot_trail, "robot_trail", (n, 2))  # (T, N, 2)
            pts = _segment_points(p[:-1].reshape(-1, 2), p[1:].reshape(-1, 2), self._max_samples,
                                  _TRAIL_SPACING_PX)
            _plot_points(frame, pts, TRAIL_COLOUR, width=2)

        px = bodies * self._mul + self._add  # (N+1, 2) (u, v)
        shape = frame.shape[:2]
        ring_r = float(snap.formation_radius) * self.scale
        # one ring: its pixels are distinct, so a plain blend
        _blend(frame, *_ring_coverage(shape, px[n, 0], px[n, 1], ring_r, 1.5, self._rings),
               RING_COLOUR)

        rr = self._disc_radius_px(float(snap.robot_radius))
        rp = self._disc_radius_px(float(snap.prey_radius))
        radii = np.full(n + 1, rr)
        radii[n] = rp
        colours = np.empty((n + 1, 3), dtype=np.float32)
        colours[:n] = _MODE_LUT[mode.astype(np.int64) + 1]
        colours[n] = PREY_COLOUR
        _discs(frame, px, radii, colours)

        # Heading marks start inside the disc, clear of its centre pixel (which keeps the fill
        # colour), and poke out beyond it; rows grow downward, hence −sin.
        pen = 2.0 if rr >= 6 else 1.5  # px
        if rr <= _MAX_AA_MARK_PX:
            self._heading_marks(frame, px, headings, radii, pen)
        else:  # zoomed far in: sprites would be huge, and at this size aliasing is invisible
            d = np.stack((np.cos(headings), -np.sin(headings)), axis=-1)
            r = radii[:, None]
            p0, p1 = px + 0.5 * r * d, px + (r + np.maximum(4.0, 0.8 * r)) * d
            _plot_points(frame, _segment_points(p0, p1, self._max_samples), HEADING_COLOUR,
                         width=max(2, int(rr / 10)))

        self._mark_offscreen(frame, px, n, colours)
        if self._legend_box is not None:  # the legend is opaque and on top, as in matplotlib
            r0, r1, c0, c1 = self._legend_box
            frame[r0:r1, c0:c1] = self._bg[r0:r1, c0:c1]
        if self.show_time:
            self._label(frame, f"t {float(snap.time):.1f} s", self._view[1] + self._pad,
                        self._view[0] + self._pad)
        return frame

    def _text(self, text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """Rows, columns and coverage of ``text``'s pixels from its top-left corner, and its
        width (px); cached (bounded) by text: the legend and most labels recur."""
        got = self._labels.get(text)
        if got is None:
            if len(self._labels) > 4096:
                self._labels.clear()
            got = self._labels[text] = self._font.pixels(text)
        return got

    def _label(self, frame: np.ndarray, text: str, row: int, col: int) -> None:
        """Blend ``text`` with its top-left corner at pixel (row, col) in TEXT_COLOUR."""
        ii, jj, alpha, _ = self._text(text)
        ii, jj = ii + row, jj + col
        ok = (ii >= 0) & (ii < self.height) & (jj >= 0) & (jj < self.width)
        _blend(frame, ii[ok] * self.width + jj[ok], alpha[ok], TEXT_COLOUR)

    def _heading_marks(self, frame: np.ndarray, px: np.ndarray, headings: np.ndarray,
                       radii: np.ndarray, pen: float) -> None:
        """Anti-aliased heading marks of bodies at ``px`` (K, 2) px: strokes that start inside
        each disc, clear of its centre pixel (which keeps the fill colour), and poke out
        beyond it. Each is a cached sprite — one per 128th of a turn, disc radius and
        quarter-pixel phase of the centre — so a frame only shifts and blends them."""
        h, w = frame.shape[:2]
        steps = np.round(headings / (2 * math.pi) * _MARK_DIRECTIONS).astype(np.int64)
        base = np.floor(px).astype(np.int64)
        phase = ((px - base) >= 0.5).astype(np.int64)
        parts = []
        for k in range(len(px)):
            key = (int(steps[k]) % _MARK_DIRECTIONS, float(radii[k]), pen,
                   int(phase[k, 0]), int(phase[k, 1]))
            sprite = self._marks.get(key)
            if sprite is None:
                if len(self._marks) > 4096:
                    self._marks.clear()
                a = 2 * math.pi * key[0] / _MARK_DIRECTIONS
                d = np.array([[math.cos(a), -math.sin(a)]])  # rows grow downward
                r = key[1]
                reach = int(math.ceil(r + max(4.0, 0.8 * r) + pen + 2))
                c = np.array([[reach + 0.25 + 0.5 * key[3], reach + 0.25 + 0.5 * key[4]]])
                start = min(r, 0.5 * r + pen / 2 + 1.0)
                size = 2 * reach + 1
                idx, alpha, _ = _segments_coverage((size, size), c + start * d,
                                                   c + (r + max(4.0, 0.8 * r)) * d, pen)
                sprite = self._marks[key] = (idx // size - reach, idx % size - reach, alpha)
            parts.append(sprite)
        counts = [len(p[2]) for p in parts]
        ii = np.concatenate([p[0] for p in parts]) + np.repeat(base[:, 1], counts)
        jj = np.concatenate([p[1] for p in parts]) + np.repeat(base[:, 0], counts)
        alpha = np.concatenate([p[2] for p in parts])
        ok = (ii >= 0) & (ii < h) & (jj >= 0) & (jj < w)
        # marks of distant bodies never share a pixel (the usual case): a plain blend
        reach = int(math.ceil(max(float(r) + max(4.0, 0.8 * float(r)) for r in radii) + pen + 2))
        blend = _blend if _boxes_disjoint(base - reach, 2 * reach + 1) else _blend_union
        blend(frame, ii[ok] * w + jj[ok], alpha[ok], HEADING_COLOUR)

    def _arrow(self, step: int, length: float, colour: Sequence[float]
               ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, Sequence[float]]]:
        """The arrowhead pointing along direction ``step`` (of ``_ARROW_DIRECTIONS``) with its
        tip at pixel (0, 0): a dark outline, then the fill — (row offsets, column offsets,
        coverage, colour) each, the offsets cached per direction and length."""
        key = (step, length)
        sprite = self._arrows.get(key)
        if sprite is None:
            a = 2 * math.pi * step / _ARROW_DIRECTIONS
            d = np.array([[math.cos(a), math.sin(a)]])
            r = int(math.ceil(length + 6))
            shape, tip = (2 * r + 1, 2 * r + 1), np.array([[r + 0.5, r + 0.5]])
            sprite = []
            for t, ln in ((tip, length + 2.5), (tip - 1.2 * d, length)):
                idx, alpha = _triangles_coverage(shape, t, d, np.array([ln]))
                sprite.append((idx // shape[1] - r, idx % shape[1] - r, alpha))
            self._arrows[key] = sprite
        (oi, oj, oa), (fi, fj, fa) = sprite
        return [(oi, oj, oa, HEADING_COLOUR), (fi, fj, fa, colour)]

    def _mark_offscreen(self, frame: np.ndarray, px: np.ndarray, n: int, colours: np.ndarray
                        ) -> None:
        """An arrowhead on the frame's edge pointing to each body outside it (the prey's with
        its distance beyond the edge): the fixed camera never loses anyone silently."""
        h, w, top = self.height, self.width, self._top
        out = (px[:, 0] < 0) | (px[:, 0] >= w) | (px[:, 1] < top) | (px[:, 1] >= h)
        if not out.any():
            return
        ks = np.flatnonzero(out)
        centre = np.array([w / 2, (top + h) / 2])
        d = px[ks] - centre
        dist = np.hypot(d[:, 0], d[:, 1])  # > 0: the centre is inside the frame
        size = max(8.0, 0.9 * self._font.size)  # px: the prey's arrowhead
        margin = 2.0 + 0.2 * size
        half = np.array([w / 2 - margin, (h - top) / 2 - margin])
        with np.errstate(divide="ignore"):
            t = np.min(half / np.abs(d), axis=1)  # to the frame's edge, inset by the margin
        tips, unit_d = centre + t[:, None] * d, d / dist[:, None]
        lengths = np.where(ks == n, size, 0.75 * size)
        # Arrowheads from cached sprites, one per 64th of a turn and size: a marker costs a
        # few array operations, not a rasterisation, however many bodies stray.
        steps = np.round(np.arctan2(unit_d[:, 1], unit_d[:, 0]) / (2 * math.pi)
                         * _ARROW_DIRECTIONS).astype(np.int64) % _ARROW_DIRECTIONS
        for j, kb in enumerate(ks):
            ti, tj = int(round(tips[j, 1])), int(round(tips[j, 0]))
            for di, dj, alpha, colour in self._arrow(int(steps[j]), float(lengths[j]),
                                                     colours[kb]):
                ii, jj = di + ti, dj + tj
                ok = (ii >= 0) & (ii < h) & (jj >= 0) & (jj < w)
                _blend(frame, ii[ok] * w + jj[ok], alpha[ok], colour)
        if ks[-1] == n:  # the prey (last body): its distance beyond the edge, by the marker
            gap = np.hypot(max(-px[n, 0], 0.0, px[n, 0] - w),
                           max(top - px[n, 1], 0.0, px[n, 1] - h)) / self.scale  # m
            # whole metres: the label (and its cached mask) changes only every metre or so
            text = f"prey {max(1, round(gap))} m off-camera"
            tw, th = self._text(text)[3], self._font.height
            u = unit_d[-1]
            anchor = tips[-1] - (lengths[-1] + 2 * self._pad) * u
            col = int(np.clip(anchor[0] - tw * (0.5 + 0.5 * u[0]), 0, max(w - tw, 0)))
            row = int(np.clip(anchor[1] - th * (0.5 + 0.5 * u[1]), top, max(h - th, top)))
            self._label(frame, text, row, col)

    def _pixels(self, trail: np.ndarray, name: str, tail: tuple[int, ...]) -> np.ndarray:
        """Pixel coordinates of a (T, *tail) trail in m, checked."""
        t = np.asarray(trail, dtype=np.float64)
        if t.shape[1:] != tail:
            raise ValueError(f"snapshot.{name} has shape {t.shape}: allowed (T, "
                             f"{', '.join(map(str, tail))}) m")
        if not np.isfinite(t).all():
            raise ValueError(f"snapshot.{name} contains non-finite values: allowed finite "
                             "positions (m)")
        return t * self._mul + self._add

    # -- human mode ---------------------------------------------------------------------------
    def show(self, frame: np.ndarray, fps: float | None = None) -> None:
        """Show ``frame`` in a pygame window (opened on first call), at most ``fps`` frames/s.

        Needs a display (``DISPLAY`` or ``WAYLAND_DISPLAY``, or ``SDL_VIDEODRIVER`` set, e.g.
        ``dummy`` for headless tests) and pygame (``pip install pygame-ce``); otherwise raises
        ``RuntimeError``: use ``render_mode="rgb_array"`` and :func:`save_video` instead.
        Closing the window closes it; the next call opens a new one.
        """
        frame = np.asarray(frame)
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise ValueError(f"frame has shape {frame.shape} dtype {frame.dtype}: allowed "
                             "(H, W, 3) uint8")
        pygame = _human_pygame()
        size = (frame.shape[1], frame.shape[0])
        if (self._window is None or pygame.display.get_surface() is None
                or self._window.get_size() != size):
            try:
                pygame.display.init()
                pygame.display.set_caption("hunting_env")
                self._window = pygame.display.set_mode(size)
            except pygame.error as e:
                raise RuntimeError(
                    f"render_mode='human' could not open a window ({e}); check DISPLAY / "
                    "WAYLAND_DISPLAY, or use render_mode='rgb_array'") from e
            driver = pygame.display.get_driver()
            asked = os.environ.get("SDL_VIDEODRIVER", "").lower()
            if driver in ("offscreen", "dummy") and driver not in asked:
                # SDL quietly falls back to an invisible window when the display is unusable.
                pygame.display.quit()
                self._window = None
                raise RuntimeError(
                    f"render_mode='human' found no usable display (SDL fell back to its "
                    f"'{driver}' driver; DISPLAY={os.environ.get('DISPLAY')!r}); use "
                    "render_mode='rgb_array', or set SDL_VIDEODRIVER=dummy to allow an "
                    "invisible window")
            self._clock = pygame.time.Clock()
        image = pygame.image.frombuffer(np.ascontiguousarray(frame).tobytes(),
                                        (frame.shape[1], frame.shape[0]), "RGB")
        self._window.blit(image, (0, 0))
        pygame.display.flip()
        if any(event.type == pygame.QUIT for event in pygame.event.get()):
            self.close()
            return
        if fps is not None and self._clock is not None:
            self._clock.tick(fps)

    def close(self) -> None:
        """Close the window, if one is open (safe to call any time, repeatedly)."""
        if self._window is not None:
            import pygame

            pygame.display.quit()
            self._window = None
            self._clock = None


def _human_pygame():
    """pygame, ready for a window, or RuntimeError saying what is missing."""
    if not any(os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")):
        raise RuntimeError(
            "render_mode='human' needs a display, and none was found (DISPLAY, WAYLAND_DISPLAY "
            "and SDL_VIDEODRIVER are all unset). Use render_mode='rgb_array' and save frames "
            "with hunting_env.render.save_video, or set SDL_VIDEODRIVER=dummy for a headless "
            "window.")
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError:
        raise RuntimeError(
            "render_mode='human' needs pygame-ce (the [render] extra): "
            f"{install_command('render')}; or use render_mode='rgb_array'.") from None
    return pygame


# --------------------------------------------------------------------------------------------
# trajectories and videos


def render_trajectory(traj: Trajectory, width: int = 700, height: int = 700, every: int = 1,
                      trail: int | None = 100, instants: Sequence[int] | None = None,
                      **renderer_kwargs) -> list[np.ndarray]:
    """Frames of a recorded trajectory: instants 0, every, 2·every, … and always the last (or
    exactly ``instants``, indices into the trajectory).

    One fixed camera for the whole run: the square around everything the robots and the prey
    did (with :func:`camera_bounds`'s margin and obstacles), or the arena. ``trail``: instants
    of trail behind each robot and the prey (None = since the start). Extra keyword arguments
    go to :class:`Renderer` (e.g. ``title``).
    """
    if not isinstance(traj, Trajectory):
        raise TypeError(f"traj must be a Trajectory, got {type(traj).__name__}")
    if not (isinstance(every, (int, np.integer)) and every >= 1):
        raise ValueError(f"every={every!r} is invalid: allowed an integer >= 1")
    if not (trail is None or (isinstance(trail, (int, np.integer)) and trail >= 1)):
        raise ValueError(f"trail={trail!r} is invalid: allowed None or an integer >= 1")
    if len(traj) == 0:
        raise ValueError("traj is empty: allowed a trajectory with at least one instant")
    if instants is not None:
        instants = list(instants)
        bad = [t for t in instants if not (isinstance(t, (int, np.integer))
                                           and -len(traj) <= t < len(traj))]
        if bad:
            raise ValueError(f"instants {bad} are invalid: allowed indices in "
                             f"[-{len(traj)}, {len(traj)}) of the trajectory")
    cfg = traj.cfg
    points = np.concatenate((traj.robot_pos.reshape(-1, 2), traj.prey_pos))
    bounds = _camera(cfg, points, traj.obstacle_pos, traj.obstacle_radius)
    renderer_kwargs.setdefault("arena", cfg.arena)
    renderer = Renderer(width, height, bounds=bounds, **renderer_kwargs)
    steps = list(range(0, len(traj), every))
    if steps[-1] != len(traj) - 1:
        steps.append(len(traj) - 1)
    if instants is not None:
        steps = [int(t) % len(traj) for t in instants]
    return [renderer.render(traj.snapshot(t, trail)) for t in steps]


VIDEO_SUFFIXES = (".gif", ".mp4")


def save_video(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: float = 10) -> Path:
    """Write ``frames`` ((H, W, 3) uint8, all one size) as a GIF or MP4 chosen by suffix.

    GIF uses imageio's Pillow writer (loops forever); MP4 (H.264) needs imageio-ffmpeg
    (``pip install imageio-ffmpeg``). Returns the path written.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"path={str(path)!r} has suffix {suffix!r}: allowed {VIDEO_SUFFIXES}")
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 1000):
        raise ValueError(f"fps={fps!r} is invalid: allowed a number in (0, 1000] frames/s")
    frames = list(frames)
    if not frames:
        raise ValueError("frames is empty: allowed a non-empty sequence of (H, W, 3) uint8")
    shape = np.shape(frames[0])
    for k, f in enumerate(frames):
        f = np.asarray(f)
        if f.shape != shape or f.dtype != np.uint8 or len(shape) != 3 or shape[2] != 3:
            raise ValueError(f"frames[{k}] has shape {f.shape} dtype {f.dtype}: allowed "
                             f"(H, W, 3) uint8, all the shape of frames[0] {shape}")
    try:
        import imageio.v3 as iio
    except ImportError:
        raise RuntimeError("save_video needs imageio (the [render] extra): "
                           f"{install_command('render')}") from None
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise RuntimeError(
                "writing .mp4 needs imageio-ffmpeg: pip install imageio-ffmpeg, or save a "
                ".gif instead") from None
        import imageio

        # macro_block_size=2: even sizes suffice for yuv420p, so 700×700 is not resized.
        imageio.mimsave(path, frames, fps=fps, macro_block_size=2)
    else:
        iio.imwrite(path, np.stack(frames), duration=1000.0 / fps, loop=0)
    return path


__all__ = [
    "MODE_COLOURS", "MODE_EXTERNAL", "MODE_LABELS", "PREY_COLOUR", "RING_COLOUR", "TRAIL_COLOUR",
    "PREY_TRAIL_COLOUR", "OBSTACLE_COLOUR", "Renderer", "camera_bounds", "render_trajectory",
    "save_video",
]
