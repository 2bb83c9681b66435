"""The renderer: a :class:`~hunting_env.core.rollout.Snapshot` (one world at one instant, with
optional trails) drawn into an RGB ``uint8`` frame.

:class:`Renderer` holds one episode's fixed camera (metres → pixels), its cached background
(letterbox, grid, arena walls, obstacles, title strip and legend, redrawn only when the
obstacles change) and its sprite caches; each frame copies the background and draws the
trails, the l0 ring, the bodies, their heading marks, off-camera arrowheads and the time over
it. The shapes come from :mod:`~hunting_env.render.raster`, the text from
:mod:`~hunting_env.render.text`, the legend from :mod:`~hunting_env.render.legend`, and
``show`` hands frames to :mod:`~hunting_env.render.window`. It never looks inside an
environment, so every env and recorded trajectories share this one drawing code.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..core.rollout import Snapshot
from ..core.state import MODE_EXTERNAL, MODE_LABELS, MODE_NAMES
from .camera import _check_bounds
from .legend import draw_legend
from .raster import (
    _blend,
    _blend_union,
    _boxes_disjoint,
    _disc,
    _discs,
    _plot_points,
    _ring_coverage,
    _segment_points,
    _segments_coverage,
    _triangles_coverage,
)
from .style import (
    _MODE_LUT,
    BACKGROUND_COLOUR,
    GRID_COLOUR,
    GRID_MAJOR_COLOUR,
    HEADING_COLOUR,
    MIN_DISC_RADIUS_PX,
    MODE_COLOURS,
    OBSTACLE_COLOUR,
    OBSTACLE_EDGE_COLOUR,
    OUTSIDE_COLOUR,
    PREY_COLOUR,
    PREY_TRAIL_COLOUR,
    RING_COLOUR,
    TRAIL_COLOUR,
    WALL_COLOUR,
)
from .text import Labels, font
from .window import Window

_TRAIL_SPACING_PX = 1.5  # a 2 px pen leaves no gaps at this spacing, even diagonally
_GRID_MIN_PX = 10.0  # grid lines at least this far apart (px)
_MAX_AA_MARK_PX = 40.0  # bodies up to this radius (px) get anti-aliased heading marks
_ARROW_DIRECTIONS = 64  # off-camera arrowheads point in one of this many directions
_MARK_DIRECTIONS = 128  # heading marks are drawn in one of this many directions
_GRID_STEPS = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0)  # m


def _grid_step(scale: float) -> float:
    """Smallest of 1, 2, 5, 10, … m whose grid lines are at least ``_GRID_MIN_PX`` apart."""
    for step in _GRID_STEPS:
        if step * scale >= _GRID_MIN_PX:
            return step
    return _GRID_STEPS[-1]


class Renderer:
    """Draws :class:`Snapshot` objects into (height, width, 3) ``uint8`` RGB frames.

    Args:
        width: frame width (px).
        height: frame height (px).
        bounds: the fixed camera (x_min, y_min, x_max, y_max) in m, usually
            :func:`~hunting_env.render.camera.camera_bounds` at reset. When its aspect differs
            from the frame's, the world keeps a uniform scale (discs stay round) and the rest is
            letterboxed.
        arena: walls (x_min, y_min, x_max, y_max) m to draw as a dark outline (``cfg.arena``).
        legend: draw the legend (modes, prey, l0 circle, grid step) in the top-right corner.
        show_time: write the snapshot's time (s) in the top-left corner.
        title: a line of text in a strip across the top of the frame (the world is drawn
            below it), cut with '…' if too long; None = no strip.

    Text is DejaVu Sans from a glyph atlas (:mod:`hunting_env.render.text`), sized to the
    frame. ``render`` needs only NumPy (no display); ``show`` puts frames in a pygame window.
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
        self._labels = Labels(self._font)
        self._rings: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}
        self._arrows: dict[tuple[int, float], list] = {}
        self._marks: dict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._window = Window()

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
            self._labels.draw(bg, text, self._pad,
                              max((w - self._labels.width(text)) // 2, self._pad))
        if self.legend:
            self._legend_box = draw_legend(bg, self._labels, self._view, self._pad, step)
        return bg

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
            self._labels.draw(frame, f"t {float(snap.time):.1f} s", self._view[1] + self._pad,
                              self._view[0] + self._pad)
        return frame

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
            tw, th = self._labels.width(text), self._font.height
            u = unit_d[-1]
            anchor = tips[-1] - (lengths[-1] + 2 * self._pad) * u
            col = int(np.clip(anchor[0] - tw * (0.5 + 0.5 * u[0]), 0, max(w - tw, 0)))
            row = int(np.clip(anchor[1] - th * (0.5 + 0.5 * u[1]), top, max(h - th, top)))
            self._labels.draw(frame, text, row, col)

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
        ``RuntimeError``: use ``render_mode="rgb_array"`` and
        :func:`~hunting_env.render.video.save_video` instead.
        Closing the window closes it; the next call opens a new one
        (:class:`~hunting_env.render.window.Window`).
        """
        self._window.show(frame, fps)

    def close(self) -> None:
        """Close the window, if one is open (safe to call any time, repeatedly)."""
        self._window.close()
