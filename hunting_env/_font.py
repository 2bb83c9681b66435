"""Anti-aliased text for the renderer, from a glyph atlas of DejaVu Sans shipped with the package.

The atlas (``_font_dejavu.npz``, ~50 KB) holds every glyph of :data:`CHARS` at each size of
:data:`SIZES`, rasterised once with FreeType (Pillow's ``ImageFont``) from the DejaVu Sans file
that matplotlib ships, so drawing text needs nothing but NumPy and costs one small alpha mask
per label (cached by the renderer). DejaVu fonts are free to redistribute (Bitstream Vera
licence). Rebuild it (after changing :data:`CHARS` or :data:`SIZES`) with::

    python -m hunting_env._font        # needs matplotlib and Pillow
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ATLAS_PATH = Path(__file__).with_name("_font_dejavu.npz")
SIZES = (9, 10, 11, 12, 13, 14, 16, 18, 20, 24, 28, 32)
"""Font sizes in the atlas (px per em; a line is ≈ 1.17 em high)."""
CHARS = "".join(chr(c) for c in range(32, 127)) + "×–—°±≈·…αβθπψ←→↑↓"
"""Characters in the atlas; any other character is drawn as '?'."""


@dataclass(frozen=True)
class Font:
    """One size of the atlas: per character an alpha bitmap (line height × width, 0–1), the
    column of the pen at which the bitmap starts (``left``, px) and the pen's advance (px)."""

    size: int
    height: int
    """Line height (px): ascent + descent."""
    glyphs: dict[str, tuple[np.ndarray, int, float]]

    def width(self, text: str) -> int:
        """Width (px) of ``text`` drawn by :meth:`mask`."""
        return self.mask(text).shape[1]

    def mask(self, text: str) -> np.ndarray:
        """Alpha (height, width) float32 in [0, 1] of ``text`` on one line, pen from x = 0."""
        pen, placed = 0.0, []
        for ch in text:
            bitmap, left, advance = self.glyphs.get(ch) or self.glyphs["?"]
            placed.append((int(round(pen)) + left, bitmap))
            pen += advance
        lo = min([0] + [x for x, _ in placed])
        hi = max([int(math.ceil(pen))] + [x + b.shape[1] for x, b in placed])
        out = np.zeros((self.height, hi - lo), dtype=np.float32)
        for x, bitmap in placed:
            sub = out[:, x - lo:x - lo + bitmap.shape[1]]
            np.maximum(sub, bitmap, out=sub)  # overlapping glyph edges: keep the darker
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
