"""Where each episode is looked at from: the fixed camera window, chosen once at reset.

The camera never follows the agents (obstacles stay where they are on screen, unlike renderers
that auto-zoom). It is a guess from the initial layout and the prey's model: the prey's
predicted travel is run with the core's own ``prey_heading_command``, so a turning prey curves
and an evasive one runs for the largest opening. A run that strays out of it is still drawn
(:class:`~hunting_env.render.renderer.Renderer` marks whoever leaves the frame on its edge).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.config import HuntingConfig
from ..core.geometry import unit, wrap_angle
from ..core.prey import prey_heading_command
from ..core.state import WorldState

TRAVEL_TIME = 20.0
"""s: the camera leaves room for the prey's predicted travel for this long (a typical episode of
the paper controller encloses within it)."""
MAX_TRAVEL = 60.0
"""m: cap on that room, so a fast prey does not shrink everything to dots."""

_PATH_STEP = 0.5  # s: time step of the camera's prediction of the prey's path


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
        # a registered (non-compiled) prey: the camera guesses a straight line
        turn = (wrap_angle(prey_heading_command(s, cfg) - s.prey_heading) if cfg.builtin_prey
                else 0.0)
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

