"""``hunting-env figures``: the paper's Fig. 5 and Fig. 6 and the per-robot events, reproduced.

Runs the Table 1 scenario (``scenario='paper'`` with the other defaults: prey at (12, 12)
heading +x at 2 m/s, four robots at 3 m/s with α = ±15°) under the paper's controller until the
capture holds (v2: the prey trapped and held, see core.events) and on until the paper's own
criterion — the uniform ring on the l0 circle, ``time_to_formation`` — has held too, so Fig. 5
ends on the formed ring; and writes into ``--out`` (default ``figures/``):

- ``fig5_paths.png``: paths of the prey and the robots (Fig. 5);
- ``fig6_headings.png``: orientation angles θi and θp over time (Fig. 6);
- ``fig5_rules.png``: the paper's avoidance rule as written beside the robust rule (same
  scenario), unless ``--no-compare``;
- ``events.md``: per robot, the controller's mode switches with their times, the time to
  reach l0, the v1 capture rule (band, gap margin, hold) with the capture time and the paper's
  criterion (``time_to_formation``) beside it (also printed on stdout), for every rule drawn.

Example::

    hunting-env figures --out figures/                 # robust rule (the default)
    hunting-env figures --avoidance paper --out figures_paper/
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Any

import numpy as np

from ..core.config import AVOIDANCE_RULES, PREY_MODELS, HuntingConfig, make_config
from ..core.rollout import Recorder, Trajectory
from ..core.sim import HuntingSim
from ..outfiles import open_text, replacing


def paper_trajectory(avoidance: str = "robust", prey: str = "straight",
                     config: HuntingConfig | None = None) -> Trajectory:
    """The Table 1 scenario under the paper's controller, recorded until both the capture
    (termination) and the paper's formation criterion (``time_to_formation``) have held, or
    max_cycles. The world keeps stepping past the termination step (no reset) because v1's
    containment ends the episode before the ring is uniform; the figures show the formed ring.
    ``config`` (default ``HuntingConfig()``) gives the other settings; its random-obstacle
    count does not apply to Table 1."""
    cfg = make_config(config, scenario="paper", n_obstacles=None, avoidance=avoidance, prey=prey)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    rec = Recorder(sim)
    ended = False
    for _ in range(cfg.max_cycles):
        out = sim.step()
        rec.add()
        ended = ended or bool(out.terminated[0])
        if bool(out.truncated[0]) or (ended and np.isfinite(sim.metrics.time_to_formation[0])):
            break
    return rec.trajectory()


def _fmt_time(t: float) -> str:
    return f"{t:.1f}" if math.isfinite(t) else "—"


def _fmt_time2(t: float) -> str:
    return f"{t:.2f}" if math.isfinite(t) else "—"


def events_table(traj: Trajectory, title: str | None = None) -> str:
    """Markdown: one row per robot with its start, α, mode switches (time s: from → to), time
    to l0, path length, plus the run's enclosure time and contact counts."""
    from .plots import mode_switches  # plots imports matplotlib lazily: safe without it

    cfg = traj.cfg
    switches = mode_switches(traj)
    steps = np.linalg.norm(np.diff(traj.robot_pos, axis=0), axis=-1).sum(axis=0)
    m = traj.metrics
    lines = []
    if title:
        lines += [f"### {title}", ""]
    lines += [
        "| robot | start (m) | α (°) | mode switches (t s: from → to) | time to l0 (s) "
        "| path (m) |",
        "|---|---|---|---|---|---|",
    ]
    for i in range(traj.robot_pos.shape[1]):
        x, y = traj.robot_pos[0, i]
        sw = "; ".join(f"{t:.1f}: {a} → {b}" for t, a, b in switches[i]) or "none"
        t_l0 = m.get("time_to_l0", [math.nan] * (i + 1))[i]
        lines.append(f"| R{i + 1} | ({x:g}, {y:g}) | {math.degrees(cfg.alphas[i]):+.0f} | {sw} "
                     f"| {_fmt_time(t_l0)} | {steps[i]:.1f} |")
    lines += [
        "",
        f"- capture (v2, capture='{cfg.capture}'): trapped from "
        f"{_fmt_time2(m.get('time_to_enclose', math.nan))} s, held {cfg.hold_time_required:g} s "
        f"(guards within {cfg.enclose_band:g}·l0 of the prey and barriers leave no angular gap "
        f"≥ 180° − {math.degrees(cfg.enclose_gap_margin):g}°, every escape intercepted)",
        f"- the paper's criterion (formation: every robot within {cfg.enclose_radius_tol:g} m "
        f"of l0, gaps within {math.degrees(cfg.enclose_gap_tol):g}° of uniform, held "
        f"{cfg.enclose_hold_time:g} s): time_to_formation "
        f"{_fmt_time2(m.get('time_to_formation', math.nan))} s",
        f"- robot–robot contacts: {m.get('robot_collisions', 0)}, minimum separation "
        f"{m.get('min_separation', math.nan):.2f} m (contact below 2d = "
        f"{2 * cfg.robot_radius:g} m)",
        f"- prey: {cfg.prey}, θp0 = {math.degrees(cfg.paper_heading):g}°, vp = "
        f"{cfg.prey_speed:g} m/s; robots vi = {cfg.robot_speed:g} m/s, d = "
        f"{cfg.robot_radius:g} m, l0 = {cfg.formation_radius:g} m, dt = {cfg.dt:g} s; "
        f"avoidance rule: {cfg.controller.avoidance}",
        "",
    ]
    return "\n".join(lines)


def save_figure(fig: Any, path: str, dpi: int = 130) -> str:
    """``plots.save`` (:mod:`hunting_env.analysis.plots`) without following a symlink planted at
    ``path``: the figure is written to a fresh file beside it that then replaces it
    (``outfiles.replacing``; the suffix, which picks the format, is kept). Returns ``path``."""
    from . import plots

    with replacing(path) as tmp:
        plots.save(fig, str(tmp), dpi=dpi)
    return path


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hunting-env figures",
        description="Reproduce the paper's Fig. 5 (paths) and Fig. 6 (orientation angles) for "
                    "the Table 1 scenario, with a table of per-robot events.")
    p.add_argument("--out", default="figures", help="output folder (default: figures/)")
    p.add_argument("--avoidance", default="robust", choices=[r for r in AVOIDANCE_RULES],
                   help="robot–robot avoidance rule for Fig. 5/6 (default: robust)")
    p.add_argument("--prey", default="straight", choices=list(PREY_MODELS),
                   help="scripted prey model (the paper: straight)")
    p.add_argument("--no-compare", action="store_true",
                   help="skip the paper-rule vs robust-rule comparison figure")
    p.add_argument("--dpi", type=int, default=130, help="PNG resolution (default 130)")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``hunting-env figures``; returns the exit status."""
    args = _parser().parse_args(argv)
    from . import plots  # raises a clear ImportError without matplotlib

    os.makedirs(args.out, exist_ok=True)
    traj = paper_trajectory(args.avoidance, args.prey)
    rule = f"{args.avoidance} avoidance rule"
    written = [
        save_figure(plots.paper_figure5(traj, title=f"Fig. 5: paths ({rule})"),
                    os.path.join(args.out, "fig5_paths.png"), dpi=args.dpi),
        save_figure(plots.paper_figure6(traj, title=f"Fig. 6: orientation angles ({rule})"),
                    os.path.join(args.out, "fig6_headings.png"), dpi=args.dpi),
    ]
    tables = [events_table(traj, f"Table 1 scenario, {rule}, prey {args.prey}")]
    if not args.no_compare:
        runs = {r: (traj if r == args.avoidance else paper_trajectory(r, args.prey))
                for r in ("paper", "robust")}
        fig = plots.compare_paths({f"{r} rule": t for r, t in runs.items()},
                                  title="Robot–robot avoidance: the paper's rule as written vs "
                                        "the robust rule (Table 1 scenario)")
        written.append(save_figure(fig, os.path.join(args.out, "fig5_rules.png"), dpi=args.dpi))
        tables += [events_table(t, f"Table 1 scenario, {r} avoidance rule, prey {args.prey}")
                   for r, t in runs.items() if r != args.avoidance]
    text = "\n".join(tables)
    path = os.path.join(args.out, "events.md")
    with open_text(path) as f:  # never through a symlink planted there
        f.write("# Per-robot events\n\n" + text)
    written.append(path)
    sys.stdout.write(text + "\n")
    sys.stdout.write("wrote " + ", ".join(written) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
