"""Anti-aliased rasterisation in NumPy: discs, strokes, rings, triangles and point sets.

Pixel coordinates throughout: column u, row v, continuous; pixel (i, j) covers [j, j+1) ×
[i, i+1). Shapes are computed as coverage sets — flat pixel indices (row·width + column) with
an alpha 0–1 each — and blended onto a (H, W, 3) ``uint8`` frame in one gather/scatter, or
drawn inside their bounding boxes; nothing visits a whole frame. Why NumPy and not pygame's C
primitives: this path measured faster once the frame has to become an array anyway
(``benchmarks/bench_render.py --compare-pygame``). Used by the renderer, the legend, the text
and the off-camera markers; it knows nothing of the world or of metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .style import Colour

_SAMPLE_PX = 0.5  # spacing of the points that make up a line or ring (px): no gaps at 1 px width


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

