"""Anti-aliased text in frames: DejaVu Sans from a glyph atlas shipped with the package.

The atlas (``_font_dejavu.npz`` beside this file, ~50 KB) holds every glyph of :data:`CHARS` at
each size of :data:`SIZES`, rasterised once with FreeType (Pillow's ``ImageFont``) from the
DejaVu Sans file that matplotlib ships, so drawing text needs nothing but NumPy and costs one
small alpha mask per label (cached by :class:`Labels`). DejaVu fonts are free to redistribute
(Bitstream Vera licence). Rebuild it (after changing :data:`CHARS` or :data:`SIZES`) with::

    python -m hunting_env.render.text        # needs matplotlib and Pillow
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .raster import _blend
from .style import TEXT_COLOUR, Colour

ATLAS_PATH = Path(__file__).with_name("_font_dejavu.npz")
SIZES = (9, 10, 11, 12, 13, 14, 16, 18, 20, 24, 28, 32)
"""Font sizes in the atlas (px per em; a line is ≈ 1.17 em high)."""
CHARS = "".join(chr(c) for c in range(32, 127)) + "×–—°±≈·…αβθπψ←→↑↓"
"""Characters in the atlas; any other character is drawn as '?'."""


@dataclass(frozen=True)
class Font:
    """One size of the atlas: per character an alpha bitmap (line height × width, 0–1), the
    column of the pen at which the bitmap starts (``left``, px) and the pen's advance (px).

    Text is laid out from each glyph's cached pixel list (:meth:`pixels`), so a new label — the
    time, a distance — costs a few concatenations, not a rasterisation."""

    size: int
    height: int
    """Line height (px): ascent + descent."""
    glyphs: dict[str, tuple[np.ndarray, int, float]]
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    def _glyph(self, ch: str) -> tuple[np.ndarray, int, int, float]:
        """The pixels of ``ch`` as one (3, K) array of rows, columns and coverage, its left,
        width and advance (px)."""
        got = self._cache.get(ch)
        if got is None:
            bitmap, left, advance = self.glyphs.get(ch) or self.glyphs["?"]
            ii, jj = np.nonzero(bitmap > 1 / 255)
            packed = np.stack((ii, jj, bitmap[ii, jj])).astype(np.float32)
            got = self._cache[ch] = (packed, left, bitmap.shape[1], advance)
        return got

    def pixels(self, text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """Rows, columns (each pixel once) and coverage (0–1) of ``text`` on one line with its
        top-left corner at (0, 0), and its width (px)."""
        pen, xs, ws, parts = 0.0, [], [], []
        for ch in text:
            packed, left, w, advance = self._glyph(ch)
            xs.append(int(round(pen)) + left)
            ws.append(w)
            parts.append(packed)
            pen += advance
        if not parts:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty, np.zeros(0, dtype=np.float32), 0
        lo = min(0, min(xs))
        hi = max(int(math.ceil(pen)), max(x + w for x, w in zip(xs, ws, strict=True)))
        cat = np.concatenate(parts, axis=1)  # one copy for the whole line
        shift = np.repeat(np.array(xs) - lo, [p.shape[1] for p in parts])
        ii, jj, alpha = cat[0].astype(np.int64), cat[1].astype(np.int64) + shift, cat[2]
        if any(a + wa > b for a, wa, b in zip(xs, ws, xs[1:], strict=False)):
            # neighbouring glyphs share columns: each pixel once, at its darker coverage
            key = ii * (hi - lo) + jj
            order = np.argsort(key, kind="stable")
            key, ii, jj, alpha = key[order], ii[order], jj[order], alpha[order]
            first = np.flatnonzero(np.concatenate(([True], key[1:] != key[:-1])))
            ii, jj, alpha = ii[first], jj[first], np.maximum.reduceat(alpha, first)
        return ii, jj, alpha, hi - lo

    def width(self, text: str) -> int:
        """Width (px) of ``text``."""
        return self.pixels(text)[3]

    def mask(self, text: str) -> np.ndarray:
        """Alpha (height, width) float32 in [0, 1] of ``text`` on one line, pen from x = 0."""
        ii, jj, alpha, width = self.pixels(text)
        out = np.zeros((self.height, width), dtype=np.float32)
        out[ii, jj] = alpha
        return out

    def fit(self, text: str, width: int) -> str:
        """``text``, cut with '…' so that it is at most ``width`` px wide."""
        if self.width(text) <= width:
            return text
        while text and self.width(text + "…") > width:
            text = text[:-1]
        return text.rstrip() + "…"


@functools.cache
def _atlas() -> dict[str, np.ndarray]:
    with np.load(ATLAS_PATH) as data:
        return {k: data[k] for k in data.files}


def font(px: float) -> Font:
    """The largest atlas size ≤ ``px`` (the smallest if ``px`` is below every size)."""
    return _font(max([s for s in SIZES if s <= px] or [SIZES[0]]))


@functools.cache
def _font(size: int) -> Font:
    atlas = _atlas()
    chars = "".join(map(chr, atlas["chars"]))
    strip = atlas[f"strip_{size}"].astype(np.float32) / 255.0
    meta, advance = atlas[f"meta_{size}"], atlas[f"advance_{size}"]
    glyphs = {ch: (strip[:, x:x + w], int(left), float(adv))
              for ch, (x, w, left), adv in zip(chars, meta, advance, strict=True)}
    return Font(size, strip.shape[0], glyphs)


class Labels:
    """Text drawn into frames in one :class:`Font`: each label's pixel mask is laid out once
    and cached (bounded) by its text, since the legend and most labels recur every frame."""

    def __init__(self, face: Font) -> None:
        self.font = face
        self._cache: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, int]] = {}

    def pixels(self, text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """Rows, columns and coverage of ``text``'s pixels from its top-left corner, and its
        width (px) (:meth:`Font.pixels`, cached)."""
        got = self._cache.get(text)
        if got is None:
            if len(self._cache) > 4096:
                self._cache.clear()
            got = self._cache[text] = self.font.pixels(text)
        return got

    def width(self, text: str) -> int:
        """Width (px) of ``text``."""
        return self.pixels(text)[3]

    def draw(self, frame: np.ndarray, text: str, row: int, col: int,
             colour: Colour = TEXT_COLOUR) -> None:
        """Blend ``text`` into ``frame`` with its top-left corner at pixel (row, col); the parts
        outside the frame are cut."""
        h, w = frame.shape[:2]
        ii, jj, alpha, _ = self.pixels(text)
        ii, jj = ii + row, jj + col
        ok = (ii >= 0) & (ii < h) & (jj >= 0) & (jj < w)
        _blend(frame, ii[ok] * w + jj[ok], alpha[ok], colour)


def build_atlas(path: Path = ATLAS_PATH) -> None:
    """Rasterise :data:`CHARS` at :data:`SIZES` from matplotlib's DejaVu Sans into ``path``."""
    import matplotlib
    from PIL import Image, ImageDraw, ImageFont

    ttf = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
    arrays: dict[str, np.ndarray] = {"chars": np.array([ord(c) for c in CHARS], np.uint32)}
    for size in SIZES:
        face = ImageFont.truetype(str(ttf), size)
        ascent, descent = face.getmetrics()
        height = ascent + descent
        bitmaps, meta, advances = [], [], []
        x = 0
        for ch in CHARS:
            left, _, right, _ = face.getbbox(ch, anchor="la")
            pad = 2
            canvas = Image.new("L", (max(right, 1) - min(left, 0) + 2 * pad, height), 0)
            ImageDraw.Draw(canvas).text((pad - min(left, 0), 0), ch, font=face, fill=255,
                                        anchor="la")
            a = np.asarray(canvas)
            cols = np.flatnonzero(a.any(axis=0))
            c0, c1 = (int(cols[0]), int(cols[-1]) + 1) if cols.size else (0, 0)
            bitmaps.append(a[:, c0:c1])
            meta.append((x, c1 - c0, c0 - pad + min(left, 0)))
            advances.append(face.getlength(ch))
            x += c1 - c0
        arrays[f"strip_{size}"] = np.concatenate(bitmaps, axis=1).astype(np.uint8)
        arrays[f"meta_{size}"] = np.array(meta, dtype=np.int32)
        arrays[f"advance_{size}"] = np.array(advances, dtype=np.float32)
    np.savez_compressed(path, **arrays)


if __name__ == "__main__":
    build_atlas()
    print(f"wrote {ATLAS_PATH} ({ATLAS_PATH.stat().st_size / 1024:.0f} KB)")
