"""The legend in a frame's top-right corner: a disc per controller mode, the prey, the l0
circle and the grid step.

Drawn once into the renderer's cached background; the renderer copies the box back over each
frame (the legend is opaque and on top, as in matplotlib).
"""

from __future__ import annotations

import numpy as np

from ..core.state import MODE_EXTERNAL, MODE_LABELS, MODE_NAMES
from .raster import _blend, _disc, _ring_coverage
from .style import (
    BACKGROUND_COLOUR,
    GRID_MAJOR_COLOUR,
    MODE_COLOURS,
    PREY_COLOUR,
    RING_COLOUR,
    Colour,
)
from .text import Labels


def draw_legend(bg: np.ndarray, labels: Labels, view: tuple[int, int, int, int], pad: int,
                grid_step: float) -> tuple[int, int, int, int] | None:
    """Draw the legend into ``bg`` at the top right of ``view`` (col0, row0, col1, row1 px,
    the camera's pixel box), ``pad`` px inside it; ``grid_step`` (m) is the grid's spacing.

    Returns the legend's box (row0, row1, col0, col1) px, or None when the frame is too small
    for one (then nothing is drawn)."""
    face = labels.font
    entries: list[tuple[str, Colour | None]] = [
        (MODE_LABELS[m], MODE_COLOURS[m]) for m in range(len(MODE_NAMES))]
    entries += [(MODE_LABELS[MODE_EXTERNAL] + " actions", MODE_COLOURS[MODE_EXTERNAL]),
                ("prey", PREY_COLOUR), ("l0 circle", RING_COLOUR),
                (f"grid {grid_step:g} m", None)]
    line = face.height  # px per entry
    symbol = face.size  # px: the column of disc symbols
    text_w = max(labels.width(label) for label, _ in entries)
    box_w, box_h = text_w + symbol + 3 * pad, line * len(entries) + 2 * pad
    right, top = view[2] - pad, view[1] + pad
    left = right - box_w
    if left < bg.shape[1] // 2 or top + box_h > view[3]:
        return None  # frame too small for a legend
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
        labels.draw(bg, label, row, left + 2 * pad + symbol)
    return top, top + box_h, left, right
