"""The look of a frame: colours (RGB 0–255) of every element and the smallest body size.

One table for every drawing module of :mod:`hunting_env.render` (and for matplotlib legends
that want to match a frame), so a colour is changed in one place.
"""

from __future__ import annotations

import numpy as np

from ..core.state import MODE_EXTERNAL, MODE_NAMES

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

_MODE_LUT = np.array([MODE_COLOURS[m] for m in range(-1, len(MODE_NAMES))], dtype=np.float32)
"""MODE_COLOURS as a float32 table indexed by mode code + 1 (one gather per frame)."""
