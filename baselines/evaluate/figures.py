"""The evaluation's pictures: comparison.png, trajectories.png and episode.gif.

matplotlib (the PNGs) and imageio + Pillow (the GIF) are optional extras ("render"), imported
only when a figure is drawn; :func:`check_figure_extras` says before the first episode which
are missing, so a run never ends without the files it was asked for.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hunting_env import outfiles
from hunting_env.core.rollout import Trajectory
from hunting_env.extras import MissingExtraError, check_installed

from .stats import CONFIDENCE

__all__ = ["GIF_FRAMES", "GIF_SIZE", "check_figure_extras", "plot_comparison",
           "plot_trajectories", "trajectory_sample", "write_figures", "write_gif"]

GIF_FRAMES = 60
"""At most this many frames in episode.gif (encoding costs ~70 ms a frame)."""
GIF_SIZE = 400  # px
"""Width and height of episode.gif (px)."""


def check_figure_extras(plots: bool, gif: bool) -> None:
    """MissingExtraError naming every output the installation cannot write (the figures need
    matplotlib, the GIF imageio and Pillow), the command that installs them and the flags that
    skip them — all at once, so one retry suffices."""
    needs = [(want, modules, what, flag) for want, modules, what, flag in (
        (plots, ("matplotlib",), "comparison.png and trajectories.png", "--no-plots"),
        (gif, ("imageio", "PIL"), "episode.gif", "--no-gif")) if want]
    missing = []
    for _, modules, what, flag in needs:
        try:
            check_installed(modules, f"writing {what}")
        except MissingExtraError as exc:
            missing.append((exc, what, flag))
    if missing:
        first = missing[0][0]
        whats = " and ".join(w for _, w, _ in missing)
        flags = " ".join(f for _, _, f in missing)
        msg = str(first).replace(f"writing {missing[0][1]}", f"writing {whats}", 1)
        raise MissingExtraError(f"{msg}; or skip them with {flags}", name=first.name)


def _outcome(metrics: Mapping[str, Any]) -> str:
    """An episode's end in words, for titles: "enclosed at 12.3 s" or "not enclosed"."""
    tte = metrics.get("time_to_enclose", math.nan)
    return f"enclosed at {tte:.1f} s" if tte is not None and math.isfinite(tte) else \
        "not enclosed"


def plot_comparison(rows: Sequence[Mapping[str, Any]], confidence: float = CONFIDENCE) -> Any:
    """Enclosure rate, time to enclose (mean over the enclosed episodes only) and the shares of
    episodes with a robot–robot and a robot–obstacle contact per combination, with interval
    error bars: one column per measure, one row per scenario (with the prey it ran: the
    default cells run different prey per scenario), groups of bars by prey, one colour per
    predator. Each row's slots are its own prey (a row of one prey fills its panels as a row
    of eight does) and each row has its own time axis (a 50 s row does not squash a 12–15 s
    one); the rates share 0–1. Returns a matplotlib Figure."""
    from matplotlib.figure import Figure

    scen = list(dict.fromkeys(r["scenario"] for r in rows))
    preds = list(dict.fromkeys(r["predator"] for r in rows))
    prey_of = {s: list(dict.fromkeys(r["prey"] for r in rows if r["scenario"] == s))
               for s in scen}
    table = {(r["predator"], r["prey"], r["scenario"]): r for r in rows}
    most = max(len(q) for q in prey_of.values())
    panel_w = min(6.0, max(3.6, 1.2 + most * (0.2 + 0.1 * len(preds))))  # in: titles fit
    fig = Figure(figsize=(4 * panel_w, 1.0 + 2.5 * len(scen)), layout="constrained")
    axes = fig.subplots(len(scen), 4, squeeze=False)  # own y axes: each row its own times
    width = 0.8 / len(preds)
    pct = round(100 * confidence)
    panels = (("enclosure_rate", "enclosure_rate_ci_low", "enclosure_rate_ci_high",
               f"enclosure rate\n(Wilson {pct}% CI)"),
              ("time_to_enclose_mean", "time_to_enclose_mean_ci_low",
               "time_to_enclose_mean_ci_high",
               f"time to enclose (s), enclosed episodes\nonly (mean, bootstrap {pct}% CI)"),
              ("robot_collision_episode_rate", "robot_collision_episode_rate_ci_low",
               "robot_collision_episode_rate_ci_high",
               f"episodes with robot–robot contact\n(Wilson {pct}% CI)"),
              ("obstacle_collision_episode_rate", "obstacle_collision_episode_rate_ci_low",
               "obstacle_collision_episode_rate_ci_high",
               f"episodes with robot–obstacle contact\n(Wilson {pct}% CI)"))
    for r, s in enumerate(scen):
        preys = prey_of[s]
        x = np.arange(len(preys))
        for c, (key, lo_key, hi_key, title) in enumerate(panels):
            ax = axes[r, c]
            for j, p in enumerate(preds):
                got = [table.get((p, q, s)) for q in preys]
                val = np.array([np.nan if g is None else g[key] for g in got], dtype=float)
                lo = np.array([np.nan if g is None else g[lo_key] for g in got], dtype=float)
                hi = np.array([np.nan if g is None else g[hi_key] for g in got], dtype=float)
                # ≥ 0: a bootstrap interval of equal values can sit an ulp off the mean
                err = np.stack((np.where(np.isfinite(lo), np.maximum(val - lo, 0.0), 0.0),
                                np.where(np.isfinite(hi), np.maximum(hi - val, 0.0), 0.0)))
                ok = np.isfinite(val)  # no bar where undefined (e.g. never enclosed)
                pos = x + (j - (len(preds) - 1) / 2) * width
                ax.bar(pos[ok], val[ok], width, yerr=err[:, ok], capsize=2,
                       label=p if (r, c) == (0, 0) else None, color=f"C{j}",
                       error_kw={"lw": 0.8})
                if key == "time_to_enclose_mean":  # say why a bar is missing
                    for u in pos[~ok & np.array([g is not None for g in got])]:
                        ax.text(u, 0.03, "none enclosed", rotation=90, fontsize=7,
                                ha="center", va="bottom", color=f"C{j}",
                                transform=ax.get_xaxis_transform())
            if key == "obstacle_collision_episode_rate" and all(
                    not np.isfinite(t.get("min_obstacle_clearance_mean") or np.nan)
                    for t in rows if t["scenario"] == s):
                ax.text(0.5, 0.5, "no obstacles\nin this scenario", ha="center", va="center",
                        fontsize=9, color="0.4", transform=ax.transAxes)
            ax.set_xticks(x, preys, rotation=25, ha="right", fontsize=8)
            # this row's prey fill the panel (slots sized to the row, not to the widest one)
            ax.set_xlim(-0.5, len(preys) - 0.5)
            ax.grid(True, axis="y", alpha=0.3)
            ax.tick_params(axis="y", labelsize=8)
            if key.endswith("rate"):
                ax.set_ylim(0, 1.05)
            if r == 0:
                ax.set_title(title, fontsize=10)
            if c == 0:
                ax.set_ylabel(f"scenario '{s}'", fontsize=10)
    fig.legend(title="predators", loc="outside upper center", ncols=min(len(preds), 6),
               fontsize=9)
    return fig


def trajectory_sample(trajs: Mapping[tuple[str, str, str], Trajectory]
                      ) -> tuple[dict[tuple[str, str, str], Trajectory], str]:
    """The episodes ``trajectories.png`` shows: for every scenario, each predator's episode
    against one prey — the first prey of the run where the scenario ran it, else the
    scenario's own first (the default cells run e.g. only ``breakout`` on
    ``random-faster``: a single prey for all would leave those scenarios out). Returns
    (``{(predator, prey, scenario): trajectory}``, the first prey's name)."""
    first = next(iter(trajs))[1] if trajs else ""
    shown: dict[str, str] = {}
    for _, q, s in trajs:
        if s not in shown or (q == first and shown[s] != first):
            shown[s] = q
    return {k: v for k, v in trajs.items() if shown[k[2]] == k[1]}, first


def plot_trajectories(trajs: Mapping[tuple[str, str, str], Trajectory], title: str = "") -> Any:
    """Paths of prey and robots (``hunting_env.analysis.plots.plot_paths``): one panel per recorded
    episode ``{(predator, prey, scenario): trajectory}``, rows = scenario × prey, columns =
    predators, one legend for all (prey path and start, robots R1…RN and their starts, the l0
    circle at the end, obstacles)."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from hunting_env.analysis.plots import plot_paths

    preds = list(dict.fromkeys(k[0] for k in trajs))
    lines = list(dict.fromkeys((k[2], k[1]) for k in trajs))
    fig = Figure(figsize=(3.9 * len(preds), 3.6 * len(lines) + 1.0), layout="constrained")
    axes = fig.subplots(len(lines), len(preds), squeeze=False)
    for ax in axes.ravel():
        ax.set_visible(False)
    handles: dict[str, Any] = {}
    for (p, q, s), tr in trajs.items():
        ax = axes[lines.index((s, q)), preds.index(p)]
        ax.set_visible(True)
        plot_paths(tr, ax=ax, title=f"{p} × {q} × {s}\n{_outcome(tr.metrics)}",
                   mark_modes=False, legend=False)
        ax.title.set_fontsize(10)
        ax.tick_params(labelsize=8)
        ax.xaxis.label.set_fontsize(9)
        ax.yaxis.label.set_fontsize(9)
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    extra = {"prey start": Line2D([], [], ls="", marker="^", color="k", ms=8),
             "robot start": Line2D([], [], ls="", marker="o", color="0.3", mfc="white", mew=2),
             "obstacle": Patch(color="0.6", alpha=0.7, lw=0)}
    order = ["prey", "prey start"] + [k for k in handles if k.startswith("R")]
    order += ["robot start"] + [k for k in handles if k.startswith("l0")] + ["obstacle"]
    merged = {**handles, **extra}
    fig.legend([merged[k] for k in order if k in merged], [k for k in order if k in merged],
               loc="outside lower center", ncols=min(len(order), 9), fontsize=9,
               frameon=False)
    if title:
        fig.suptitle(title, fontsize=12)
    return fig


def write_figures(rows: Sequence[Mapping[str, Any]],
                  trajs: Mapping[tuple[str, str, str], Trajectory], out: Path,
                  confidence: float = CONFIDENCE, seed: int = 0) -> dict[str, str]:
    """Write comparison.png (:func:`plot_comparison`) and trajectories.png
    (:func:`plot_trajectories` of :func:`trajectory_sample`) into ``out``; their paths by kind.
    ``seed``: the evaluation's, named in the title (episode 0 is seeded with it)."""
    from hunting_env.analysis import plots as hplots

    files: dict[str, str] = {}
    fig = plot_comparison(rows, confidence=confidence)
    files["comparison_png"] = str(out / "comparison.png")
    with outfiles.replacing(files["comparison_png"]) as tmp:
        hplots.save(fig, str(tmp))
    sample, prey = trajectory_sample(trajs)
    fig = plot_trajectories(sample, f"Paths in episode 0 (seed {seed}) of each predator × "
                                    f"scenario, against the prey '{prey}'"
                                    + ("" if len({k[1] for k in sample}) == 1 else
                                       " where the scenario ran it, else its first prey"))
    files["trajectories_png"] = str(out / "trajectories.png")
    with outfiles.replacing(files["trajectories_png"]) as tmp:
        hplots.save(fig, str(tmp), dpi=130)
    return files


def write_gif(trajs: Mapping[tuple[str, str, str], Trajectory], out: Path) -> dict[str, str]:
    """Write episode.gif (episode 0 of the first combination, at most :data:`GIF_FRAMES`
    frames of :data:`GIF_SIZE` px) into ``out``; its path by kind (nothing without episodes)."""
    if not trajs:
        return {}
    from hunting_env.render import render_trajectory, save_video

    (pred, prey, scen), traj = next(iter(trajs.items()))
    # ≤ GIF_FRAMES frames: GIF encoding (colour quantisation) costs ~70 ms a frame.
    every = max(1, math.ceil(len(traj) / GIF_FRAMES))
    title = f"{pred} vs {prey}, {scen} scenario, episode 0: {_outcome(traj.metrics)}"
    frames = render_trajectory(traj, width=GIF_SIZE, height=GIF_SIZE, every=every, title=title)
    path = str(out / "episode.gif")
    with outfiles.replacing(path) as tmp:
        save_video(frames, tmp, fps=min(30.0, 1.0 / (traj.cfg.dt * every)))
    return {"gif": path}
