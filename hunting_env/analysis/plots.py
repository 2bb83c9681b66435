"""Matplotlib figures drawn from recorded runs: the paper's Fig. 5 and Fig. 6, and sweep charts.

Everything here draws from a :class:`~hunting_env.core.rollout.Trajectory` (one world over
time, recorded by ``run_scripted`` or a ``Recorder``) or from plain sweep results: never from an
env. Matplotlib is an optional dependency (the ``render`` extra) and is imported only when a
function here is called::

    from hunting_env.core import make_config
    from hunting_env.core.rollout import run_scripted
    from hunting_env.analysis import plots

    traj = run_scripted(make_config(scenario="paper"))   # the paper's Table 1 scenario
    fig = plots.paper_figure5(traj)             # paths (Fig. 5)
    fig.savefig("fig5_paths.png")
    plots.paper_figure6(traj).savefig("fig6_headings.png")   # headings (Fig. 6)

Positions are in m and shown in m; angles are radians internally and shown in degrees.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.rollout import Trajectory
from ..core.state import MODE_AVOIDANCE, MODE_FORMATION, MODE_NAMES, MODE_OBSTACLE
from ..extras import require

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

ROBOT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
                "tab:pink", "tab:olive", "tab:cyan", "tab:gray")
"""Robot i is drawn in ROBOT_COLORS[i % len(ROBOT_COLORS)]; the prey in black."""

_MODE_MARKERS = {MODE_OBSTACLE: "s", MODE_AVOIDANCE: "x", MODE_FORMATION: "o"}


def _pyplot() -> Any:
    """``matplotlib.pyplot`` on a non-interactive backend, or a clear ImportError."""
    matplotlib = require("matplotlib", "hunting_env.analysis.plots")
    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
        # Figures are written to files; never open windows (works headless and in tests).
        matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _new_axes(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    return fig, ax


def robot_color(i: int) -> str:
    """The colour robot ``i`` is drawn in."""
    return ROBOT_COLORS[i % len(ROBOT_COLORS)]


def unwrap_degrees(angle: np.ndarray, reference: float | None = None) -> np.ndarray:
    """Headings (T, ...) rad → continuous curves in degrees.

    Each curve is unwrapped in time (no ±360° jumps), then shifted by a whole number of turns
    so that its last value lies within 180° of ``reference`` (rad, e.g. the prey's final
    heading); without a reference, so that its first value lies in (−180°, 180°].
    """
    a = np.unwrap(np.asarray(angle, dtype=float), axis=0)
    if reference is None:
        turns = np.round(a[0] / (2 * math.pi))
    else:
        turns = np.round((a[-1] - float(reference)) / (2 * math.pi))
    return np.degrees(a - 2 * math.pi * turns)


def mode_switches(traj: Trajectory) -> list[list[tuple[float, str, str]]]:
    """Per robot, the controller's mode changes as (time s, from mode, to mode).

    ``traj.mode[t]`` is the mode of the step that led to instant t (``traj.mode[0]`` is the
    controller's initial memory, tracking), so a change between instants t−1 and t is reported
    at ``traj.time[t − 1]``: when the step that used the new mode began.
    """
    out: list[list[tuple[float, str, str]]] = []
    mode = traj.mode
    for i in range(mode.shape[1]):
        rows: list[tuple[float, str, str]] = []
        for t in range(1, mode.shape[0]):  # mode[0]: the memory's initial value, tracking
            a, b = int(mode[t - 1, i]), int(mode[t, i])
            if a != b:
                rows.append((float(traj.time[t - 1]), _mode_name(a), _mode_name(b)))
        out.append(rows)
    return out


def _mode_name(code: int) -> str:
    return MODE_NAMES[code] if 0 <= code < len(MODE_NAMES) else "actions"


def plot_paths(traj: Trajectory, ax: Axes | None = None, title: str | None = None,
               mark_modes: bool = True, legend: bool = True) -> Axes:
    """Fig. 5: paths of the prey and the robots in the Cartesian frame (m), equal aspect.

    Start positions are marked (robots: circles, prey: triangle), the robots' and prey's final
    discs are drawn to scale, the enclosing circle of radius l0 is drawn around the prey's final
    position, obstacles are grey discs, and (``mark_modes``) the first step of each obstacle
    (square), avoidance (×) and formation (ring) episode is marked on the robot's path.
    """
    plt = _pyplot()
    if ax is None:  # size the figure to the data, so the equal-aspect axes fill it
        pts = np.concatenate((traj.robot_pos.reshape(-1, 2), traj.prey_pos))
        span = np.maximum(pts.max(axis=0) - pts.min(axis=0), 1.0)
        height = float(np.clip(6.0 * span[1] / span[0] + 1.3, 3.5, 9.0))
    fig, ax = _new_axes(ax, (9.0, height) if ax is None else (0, 0))
    cfg = traj.cfg
    for c, r in zip(traj.obstacle_pos, traj.obstacle_radius, strict=True):
        if r > 0 and np.all(np.abs(c) < 1e5):  # parked obstacle slots are far away: skip
            ax.add_patch(plt.Circle(c, r, color="0.6", alpha=0.7, lw=0, zorder=1))
    prey = traj.prey_pos
    ax.plot(prey[:, 0], prey[:, 1], "k--", lw=1.6, label="prey", zorder=3)
    ax.plot(*prey[0], "k^", ms=9, zorder=4)
    ax.add_patch(plt.Circle(prey[-1], cfg.prey_radius, color="k", zorder=4))
    ax.add_patch(plt.Circle(prey[-1], cfg.formation_radius, fill=False, ls=":", lw=1.3,
                            color="k", zorder=2, label=f"l0 = {cfg.formation_radius:g} m circle"))
    for i in range(traj.robot_pos.shape[1]):
        col = robot_color(i)
        p = traj.robot_pos[:, i]
        ax.plot(p[:, 0], p[:, 1], "-", color=col, lw=1.4, label=f"R{i + 1}", zorder=3)
        ax.plot(*p[0], "o", color=col, ms=7, mfc="white", mew=2, zorder=4)
        ax.add_patch(plt.Circle(p[-1], cfg.robot_radius, color=col, zorder=4))
        if mark_modes:
            m = traj.mode[:, i]
            for code, marker in _MODE_MARKERS.items():
                onset = np.flatnonzero((m[1:] == code) & (m[:-1] != code)) + 1
                ax.plot(p[onset - 1, 0], p[onset - 1, 1], marker, color=col, ms=6,
                        mfc="none", zorder=5)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    if title is not None:
        ax.set_title(title)
    if legend:
        handles, labels = ax.get_legend_handles_labels()
        if mark_modes:
            from matplotlib.lines import Line2D

            names = {MODE_OBSTACLE: "obstacle mode", MODE_AVOIDANCE: "avoidance mode",
                     MODE_FORMATION: "formation mode"}
            for code, marker in _MODE_MARKERS.items():
                handles.append(Line2D([], [], ls="", marker=marker, color="0.3", mfc="none"))
                labels.append(names[code] + " starts")
        ax.legend(handles, labels, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  borderaxespad=0.0)
    return ax


def plot_headings(traj: Trajectory, ax: Axes | None = None, title: str | None = None) -> Axes:
    """Fig. 6: orientation angles θi of the robots and θp of the prey over time (degrees).

    Curves are unwrapped in time and each is placed within 180° of the prey's final heading,
    so a robot that tracks the prey is drawn on top of it. The enclosure time, when there is
    one, is a vertical dotted line.
    """
    fig, ax = _new_axes(ax, (6.4, 4.2))
    t = traj.time
    ref = float(traj.prey_heading[-1])
    ax.plot(t, unwrap_degrees(traj.prey_heading, ref), "k--", lw=2.0, label="θp (prey)")
    robots = unwrap_degrees(traj.robot_heading, ref)
    for i in range(robots.shape[1]):
        ax.plot(t, robots[:, i], "-", color=robot_color(i), lw=1.3, label=f"θ{i + 1} (R{i + 1})")
    tte = traj.metrics.get("time_to_enclose", math.nan)
    if tte is not None and math.isfinite(tte):
        ax.axvline(tte, color="0.4", ls=":", lw=1.2, label=f"enclosed at {tte:.1f} s")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("orientation angle (deg)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    if title is not None:
        ax.set_title(title)
    return ax


def paper_figure5(traj: Trajectory, title: str | None = None) -> Figure:
    """The paper's Fig. 5 (paths) as a new Figure."""
    ax = plot_paths(traj, title=title or "Paths of the prey and the robots (Fig. 5)")
    return ax.figure


def paper_figure6(traj: Trajectory, title: str | None = None) -> Figure:
    """The paper's Fig. 6 (orientation angles over time) as a new Figure."""
    ax = plot_headings(traj, title=title or "Orientation angles of the prey and robots (Fig. 6)")
    return ax.figure


def compare_paths(trajs: Mapping[str, Trajectory], title: str | None = None) -> Figure:
    """Path plots of several labelled trajectories stacked in one Figure (same scale).

    Each panel's title reports the enclosure time, the minimum robot separation and the number
    of robot–robot contacts.
    """
    plt = _pyplot()
    k = len(trajs)
    if k == 0:
        raise ValueError("compare_paths needs at least one trajectory")
    pts = np.concatenate([np.concatenate((t.robot_pos.reshape(-1, 2), t.prey_pos))
                          for t in trajs.values()])
    lo, hi = pts.min(axis=0) - 1.5, pts.max(axis=0) + 1.5
    span = hi - lo
    panel_h = float(np.clip(6.0 * span[1] / span[0] + 0.9, 2.5, 7.0))
    fig, axes = plt.subplots(k, 1, figsize=(9.0, panel_h * k + (0.4 if title else 0.0)),
                             layout="constrained", squeeze=False)
    for ax, (label, tr) in zip(axes[:, 0], trajs.items(), strict=True):
        m = tr.metrics
        tte = m.get("time_to_enclose", math.nan)
        sub = f"{label}: " + (f"enclosed at {tte:.1f} s" if math.isfinite(tte) else
                              "not enclosed")
        sub += (f", min separation {m.get('min_separation', math.nan):.2f} m, "
                f"{m.get('robot_collisions', 0)} robot–robot contacts")
        plot_paths(tr, ax=ax, title=sub, legend=ax is axes[0, 0])
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    if title:
        fig.suptitle(title)
    return fig


def plot_sweep(rows: Sequence[Mapping[str, Any]], title: str | None = None) -> Figure:
    """Bar charts of a sweep: enclosure rate and contact rates per prey × rule.

    ``rows``: one mapping per (prey, rule) with keys ``prey``, ``rule``, ``enclosure_rate``,
    ``robot_contact_rate`` and ``obstacle_contact_rate`` (fractions in [0, 1]).
    """
    plt = _pyplot()
    if not rows:
        raise ValueError("plot_sweep needs at least one row")
    preys = list(dict.fromkeys(r["prey"] for r in rows))
    rules = list(dict.fromkeys(r["rule"] for r in rows))
    table = {(r["prey"], r["rule"]): r for r in rows}
    panels = (("enclosure_rate", "enclosure rate"),
              ("robot_contact_rate", "episodes with robot–robot contact"),
              ("obstacle_contact_rate", "episodes with robot–obstacle contact"))
    fig, axes = plt.subplots(1, len(panels), figsize=(5.0 * len(panels), 4.0),
                             layout="constrained", sharey=True)
    x = np.arange(len(preys))
    width = 0.8 / max(len(rules), 1)
    for ax, (key, label) in zip(axes, panels, strict=True):
        for j, rule in enumerate(rules):
            vals = [table.get((p, rule), {}).get(key, math.nan) for p in preys]
            bars = ax.bar(x + (j - (len(rules) - 1) / 2) * width, vals, width, label=rule)
            ax.bar_label(bars, fmt="%.2f", fontsize=6, padding=1)
        ax.set_xticks(x, preys, rotation=30, ha="right")
        ax.set_ylim(0, 1.1)
        ax.set_title(label, fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].set_ylabel("fraction of episodes")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, title="avoidance rule", fontsize=8, loc="outside right upper")
    if title:
        fig.suptitle(title)
    return fig


def save(fig: Figure, path: str, dpi: int = 130) -> str:
    """Write ``fig`` to ``path`` (format from the suffix) and close it. Returns the path."""
    plt = _pyplot()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


__all__ = [
    "ROBOT_COLORS",
    "compare_paths",
    "mode_switches",
    "paper_figure5",
    "paper_figure6",
    "plot_headings",
    "plot_paths",
    "plot_sweep",
    "robot_color",
    "save",
    "unwrap_degrees",
]
