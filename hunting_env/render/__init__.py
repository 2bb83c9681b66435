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
  DejaVu Sans (anti-aliased, from the glyph atlas of :mod:`hunting_env.render.text`);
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

One module per job; this package re-exports their public names (``from hunting_env.render
import Renderer`` is the way in):

- :mod:`~hunting_env.render.style`: colours and the smallest body size;
- :mod:`~hunting_env.render.camera`: the episode's fixed camera (:func:`camera_bounds`);
- :mod:`~hunting_env.render.raster`: anti-aliased shapes as NumPy coverage sets;
- :mod:`~hunting_env.render.text`: the DejaVu Sans glyph atlas and cached labels;
- :mod:`~hunting_env.render.legend`: the legend box;
- :mod:`~hunting_env.render.renderer`: :class:`Renderer`, a snapshot → a frame;
- :mod:`~hunting_env.render.window`: ``render_mode="human"`` (pygame);
- :mod:`~hunting_env.render.video`: :func:`render_trajectory`, :func:`save_video`;
- :mod:`~hunting_env.render.trails`: what an env keeps to draw a world (its camera and trails).
"""

from __future__ import annotations

import importlib
from typing import Any

from ..core.state import MODE_EXTERNAL, MODE_LABELS, MODE_NAMES

_HOMES: dict[str, str] = {
    **dict.fromkeys(("MAX_TRAVEL", "TRAVEL_TIME", "camera_bounds"), "camera"),
    "Renderer": "renderer",
    **dict.fromkeys(("VIDEO_SUFFIXES", "render_trajectory", "save_video"), "video"),
    **dict.fromkeys((
        "BACKGROUND_COLOUR", "Colour", "GRID_COLOUR", "GRID_MAJOR_COLOUR", "HEADING_COLOUR",
        "MIN_DISC_RADIUS_PX", "MODE_COLOURS", "OBSTACLE_COLOUR", "OBSTACLE_EDGE_COLOUR",
        "OUTSIDE_COLOUR", "PREY_COLOUR", "PREY_TRAIL_COLOUR", "RING_COLOUR", "TEXT_COLOUR",
        "TRAIL_COLOUR", "WALL_COLOUR"), "style"),
}
"""Public name → the module that defines it. Loaded on first access (PEP 562), so importing
``hunting_env.render.trails`` (every env does, at import) does not load the rasteriser: an env
that never renders never pays for it."""


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{home}", __name__), name)
    globals()[name] = value  # later look-ups are plain attributes
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    # the old module's __all__ (hunting_env/render.py before the split)
    "MODE_COLOURS", "MODE_EXTERNAL", "MODE_LABELS", "PREY_COLOUR", "RING_COLOUR", "TRAIL_COLOUR",
    "PREY_TRAIL_COLOUR", "OBSTACLE_COLOUR", "Renderer", "camera_bounds", "render_trajectory",
    "save_video",
    # its other public names, still importable from here
    "BACKGROUND_COLOUR", "Colour", "GRID_COLOUR", "GRID_MAJOR_COLOUR", "HEADING_COLOUR",
    "MAX_TRAVEL", "MIN_DISC_RADIUS_PX", "MODE_NAMES", "OBSTACLE_EDGE_COLOUR", "OUTSIDE_COLOUR",
    "TEXT_COLOUR", "TRAVEL_TIME", "VIDEO_SUFFIXES", "WALL_COLOUR",
]
