"""``hunting-env sweep``: a seeded sweep of random scenarios, the paper's rule beside the robust.

For every obstacle count (default 2 and 0), every scripted prey model and every avoidance rule
(default ``paper`` and ``robust``), ``--episodes`` random scenarios (default 500) run as one
batch, ``HuntingSim(cfg, batch_size=episodes)`` seeded ``--seed`` (episode b is the single
world seeded seed + b, so every prey × rule sees the same scenarios). Each episode's metrics are
taken when it ends (enclosure held, or ``max_cycles``); stepping stops when every episode has
ended. Reported per prey × rule: enclosure rate, median time to enclose, the fraction of
episodes with a robot–robot contact and with a robot–obstacle contact, the minimum separation
and obstacle clearance, and the seeds of failing episodes.

Writes into ``--out`` (default ``sweep/``): ``sweep.md`` (tables, also on stdout),
``sweep.json`` (every number, the settings, the command and the runtime) and
``sweep_obstacles{M}.png`` (bar charts of enclosure and contact rates per prey × rule).

With ``--check`` the exit status is 1 if the robust rule misses its targets: no robot–robot
and no robot–obstacle contact in any episode, and enclosure in ≥ 95 % of episodes against the
straight and the accelerating (sinusoid, turn) prey.

Example::

    hunting-env sweep --episodes 500 --out sweep/ --check

Grids (``--grid NAME``): every cell of a product of settings — robots N, formation radius l0
(m; ``min`` = the smallest the config accepts for that N, rounded up to the cm), obstacle
count, speed ratio vp/vi, scripted prey and arena (``off`` = the open plane, ``on`` = a
24 m × 24 m walled square about the prey's start) — runs ``--episodes`` random scenarios
(the robust rule unless ``--rules`` says otherwise). ``GRIDS`` holds the presets: ``v2`` (the
issue-22 acceptance grid: N 3–16, l0 1.5/2/3/5 m, 0/4/8 obstacles, vp/vi 0.5/0.7/0.9/0.95,
every prey, with and without an arena: 10,752 cells), ``v2-risk`` (the cells most at risk: N
9–16 at l0 1.5 m and at each N's smallest l0, vp/vi 0.9 and 0.95, the breakout, Apollonius
and jink prey, 8 obstacles, in the arena) and ``smoke`` (8 small cells, for tests).
``--robots``, ``--l0``, ``--obstacles``, ``--ratio``, ``--prey``, ``--arena`` replace a
preset's axis. A cell the config refuses (e.g. 16 robots on a 1.5 m ring) is reported as
refused with the config's message, not run. Each cell's episode limit is the config's
max_cycles or, if longer, twice the time a tail chase from the far edge of the start ring
needs at vi − vp (``--max-cycles`` overrides).

Reported per cell: the enclosure rate under the current capture rule; contacts of every kind
(robot–robot and robot–obstacle contact onsets, robot–prey touches, and any other
``*_collisions`` count the metrics carry), up to each episode's end and over the hold window
after an enclosure; and what a guard-based rule would see — the robots within the capture
band (enclose_band × l0) at the episode's end, whether those guards alone enclose the prey
(every angular gap between their bearings < π, at least 3 of them), and, for enclosed
episodes, whether over the next H (the capture rule's hold) every robot stays in the band (the
post-enclosure sag) and the guards enclose the prey at every step. The ten worst cells
(lowest enclosure rate, then most contacts) come first in ``sweep.md``; ``sweep.json`` holds
every cell. With ``--check`` the exit status is 1 if an accepted cell has a contact or
encloses fewer than 95 % of its episodes.

    hunting-env sweep --grid v2-risk --episodes 5 --out sweep-risk/

This module is the command (options, output files); the runs are in
:mod:`~hunting_env.analysis.sweep_run` and the targets and tables in
:mod:`~hunting_env.analysis.sweep_report`, whose public names it re-exports.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

from ..core.config import AVOIDANCE_RULES, PREY_MODELS, HuntingConfig, make_config
from ..outfiles import open_text
from .figures import save_figure
from .sweep_report import (
    TARGET_CELL_ENCLOSURE,
    TARGET_ENCLOSURE,
    TARGET_PREY,
    _cell_name,
    check_grid,
    check_targets,
    grid_markdown,
    markdown,
    worst_cells,
)
from .sweep_run import (
    ARENA_HALF,
    GRID_AXES,
    GRID_EPISODES,
    GRIDS,
    cell_config,
    grid_cells,
    guards_enclose,
    run_batch,
    run_cell,
    run_grid,
    smallest_formation_radius,
)


def _items(values: Sequence[str] | None, name: str) -> list[str] | None:
    """The entries of a list option: space-separated like ``evaluate``'s (``--prey a b``);
    comma-separated entries (``--prey a,b``, the old form) still work, with a note on
    stderr that they are deprecated."""
    if values is None:
        return None
    items = [x.strip() for v in values for x in v.split(",") if x.strip()]
    if any("," in v for v in values):
        print(f"hunting-env sweep: note: comma-separated --{name} is deprecated; separate the "
              f"entries with spaces (--{name} {' '.join(items)})", file=sys.stderr)
    return items


def _choices(values: list[str] | None, allowed: Sequence[str], name: str,
             parser: argparse.ArgumentParser) -> list[str] | None:
    if values is None:
        return None
    bad = [x for x in values if x not in allowed]
    if bad or not values:
        parser.error(f"--{name}: {bad or values!r} not allowed; choose from {', '.join(allowed)}")
    return values


def _numbers(values: list[str] | None, kind: type, name: str, allowed: str,
             parser: argparse.ArgumentParser, ok: Any, extra: Sequence[str] = ()) -> list | None:
    if values is None:
        return None
    out = []
    for x in values:
        if x in extra:
            out.append(x)
            continue
        try:
            v = kind(x)
        except ValueError:
            v = None
        if v is None or not ok(v):
            parser.error(f"--{name}: {x!r} is invalid: allowed {allowed}")
        out.append(v)
    if not out:
        parser.error(f"--{name}: empty list: allowed {allowed}")
    return out


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hunting-env sweep",
        description="Seeded sweep of random scenarios: every prey model, the paper's avoidance "
                    "rule beside the robust one, with and without obstacles; or, with --grid, "
                    "every cell of a grid of robots × l0 × obstacles × vp/vi × prey × arena.")
    p.add_argument("--grid", choices=list(GRIDS), default=None,
                   help="run a named grid of cells: " + ", ".join(GRIDS)
                   + " (see the module docstring)")
    p.add_argument("--episodes", type=int, default=None,
                   help="random scenarios per prey × rule × obstacle count (default 500), or per "
                        "grid cell (default: v2 20, v2-risk 5, smoke 2)")
    p.add_argument("--seed", type=int, default=0, help="base seed: episode b uses seed + b")
    p.add_argument("--obstacles", nargs="+", default=None, metavar="M",
                   help="obstacle counts (default 2 0; with --grid: the grid's)")
    p.add_argument("--prey", nargs="+", default=None, metavar="NAME",
                   help="prey models (default: all; with --grid: the grid's)")
    p.add_argument("--rules", nargs="+", default=None, metavar="RULE",
                   help="avoidance rules (default paper robust; with --grid: robust)")
    p.add_argument("--robots", nargs="+", default=None, metavar="N",
                   help="with --grid: robot counts, 1–16 (default: the grid's)")
    p.add_argument("--l0", nargs="+", default=None, metavar="M|min",
                   help="with --grid: formation radii (m), or 'min' = the smallest each N "
                        "fits on (default: the grid's)")
    p.add_argument("--ratio", nargs="+", default=None, metavar="R",
                   help="with --grid: speed ratios vp/vi in (0, 10] (default: the grid's)")
    p.add_argument("--arena", nargs="+", default=None, metavar="on|off",
                   help="with --grid: 'on' (walled 24 m square) and/or 'off' (default: the grid's)")
    p.add_argument("--max-cycles", type=int, default=None,
                   help="episode length limit in steps (default: the config's max_cycles; with "
                        "--grid, longer where a tail chase at vi − vp needs it)")
    p.add_argument("--out", default="sweep", help="output folder (default sweep/)")
    p.add_argument("--no-plot", action="store_true", help="skip the bar-chart figures")
    p.add_argument("--check", action="store_true",
                   help="exit 1 if the robust rule misses its targets (with --grid: if any "
                        "accepted cell has a contact or encloses < 95 %%)")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``hunting-env sweep``; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    counts = _numbers(_items(args.obstacles, "obstacles"), int, "obstacles",
                      "integers in [0, 16]", parser, lambda v: 0 <= v <= 16)
    prey = _choices(_items(args.prey, "prey"), PREY_MODELS, "prey", parser)
    rules = _choices(_items(args.rules, "rules"), AVOIDANCE_RULES, "rules", parser)
    robots = _numbers(_items(args.robots, "robots"), int, "robots", "integers in [1, 16]",
                      parser, lambda v: 1 <= v <= 16)
    l0s = _numbers(_items(args.l0, "l0"), float, "l0", "lengths (m) in (0, 1000] or 'min'",
                   parser, lambda v: 0 < v <= 1000, extra=("min",))
    ratios = _numbers(_items(args.ratio, "ratio"), float, "ratio", "numbers in (0, 10]", parser,
                      lambda v: 0 < v <= 10)
    arenas = _choices(_items(args.arena, "arena"), ("on", "off"), "arena", parser)
    if args.grid is None and any(x is not None for x in (robots, l0s, ratios, arenas)):
        parser.error("--robots, --l0, --ratio and --arena need --grid")
    episodes = args.episodes if args.episodes is not None else (
        500 if args.grid is None else GRID_EPISODES[args.grid])
    if episodes < 1:
        parser.error(f"--episodes={episodes} is invalid: allowed an integer >= 1")
    if args.max_cycles is not None and args.max_cycles < 1:
        parser.error(f"--max-cycles={args.max_cycles} is invalid: allowed an integer >= 1")
    command = "hunting-env sweep " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.grid is not None:
        axes = dict(GRIDS[args.grid])
        for key, val in (("robots", robots), ("l0", l0s), ("obstacles", counts),
                         ("ratio", ratios), ("prey", prey)):
            if val is not None:
                axes[key] = tuple(val)
        if arenas is not None:
            axes["arena"] = tuple(a == "on" for a in arenas)
        return _main_grid(args, axes, episodes, rules or ["robust"], command.strip())
    counts = [2, 0] if counts is None else counts
    prey = list(PREY_MODELS) if prey is None else prey
    rules = ["paper", "robust"] if rules is None else rules
    args.episodes = episodes
    base = HuntingConfig() if args.max_cycles is None else make_config(
        max_cycles=args.max_cycles)
    t0 = time.perf_counter()
    rows = []
    for m in counts:
        for p in prey:
            for rule in rules:
                row = run_batch(p, rule, m, args.episodes, args.seed, base)
                rows.append(row)
                print(f"[sweep] {m} obstacles, {p:<10} {rule:<7} enclosed "
                      f"{100 * row['enclosure_rate']:5.1f} %, robot contact "
                      f"{100 * row['robot_contact_rate']:5.1f} %, obstacle contact "
                      f"{100 * row['obstacle_contact_rate']:5.1f} % "
                      f"({row['runtime_s']:.1f} s)", file=sys.stderr, flush=True)
    runtime = time.perf_counter() - t0
    missed = check_targets(rows)
    text = markdown(rows, base.robot_radius)
    text += (f"Command: `{command.strip()}` — {runtime:.0f} s.\n\n"
             + ("Robust-rule targets met: no contact in any episode, enclosure ≥ "
                f"{100 * TARGET_ENCLOSURE:.0f} % against {', '.join(TARGET_PREY)} prey.\n"
                if not missed else "Robust-rule targets MISSED:\n"
                + "".join(f"- {s}\n" for s in missed)))
    os.makedirs(args.out, exist_ok=True)
    written = []
    path = os.path.join(args.out, "sweep.md")
    with open_text(path) as f:  # never through a symlink planted there
        f.write("# Sweep of random scenarios\n\n" + text)
    written.append(path)
    path = os.path.join(args.out, "sweep.json")
    with open_text(path) as f:  # never through a symlink planted there
        json.dump({"command": command.strip(), "episodes": args.episodes, "seed": args.seed,
                   "obstacle_counts": counts, "runtime_s": runtime, "targets_missed": missed,
                   "rows": rows}, f, indent=1, allow_nan=True)
    written.append(path)
    if not args.no_plot:
        from . import plots

        for m in counts:
            sub = [r for r in rows if r["n_obstacles"] == m]
            last = args.seed + args.episodes - 1
            fig = plots.plot_sweep(sub, title=f"{args.episodes} random scenarios, {m} obstacles "
                                              f"(seeds {args.seed}–{last})")
            written.append(save_figure(fig, os.path.join(args.out, f"sweep_obstacles{m}.png")))
    sys.stdout.write(text)
    sys.stdout.write("wrote " + ", ".join(written) + "\n")
    return 1 if (args.check and missed) else 0


def _main_grid(args: argparse.Namespace, axes: dict[str, tuple], episodes: int,
               rules: list[str], command: str) -> int:
    """``main`` with ``--grid``: run the cells, write sweep.md and sweep.json (no figures)."""
    base = HuntingConfig()
    t0 = time.perf_counter()
    rows = run_grid(axes, episodes, args.seed, rules, base, args.max_cycles, log=sys.stderr)
    runtime = time.perf_counter() - t0
    missed = check_grid(rows)
    text = grid_markdown(rows)
    text += (f"Command: `{command}` — {runtime:.0f} s.\n\n"
             + ("Every accepted cell: 0 contacts, enclosure ≥ "
                f"{100 * TARGET_CELL_ENCLOSURE:.0f} %.\n" if not missed else
                f"{len(missed)} cells miss the targets (0 contacts, ≥ "
                f"{100 * TARGET_CELL_ENCLOSURE:.0f} % enclosed).\n"))
    os.makedirs(args.out, exist_ok=True)
    md = os.path.join(args.out, "sweep.md")
    with open_text(md) as f:  # never through a symlink planted there
        f.write(f"# Sweep of grid {args.grid!r}\n\n" + text)
    js = os.path.join(args.out, "sweep.json")
    with open_text(js) as f:
        json.dump({"command": command, "grid": args.grid,
                   "axes": {k: list(v) for k, v in axes.items()}, "episodes": episodes,
                   "seed": args.seed, "rules": rules, "runtime_s": runtime,
                   "targets_missed": missed, "worst": [_cell_name(r) for r in worst_cells(rows)],
                   "rows": rows}, f, indent=1, allow_nan=True)
    sys.stdout.write(text)
    sys.stdout.write(f"wrote {md}, {js}\n")
    return 1 if (args.check and missed) else 0


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = ["ARENA_HALF", "GRIDS", "GRID_AXES", "GRID_EPISODES", "TARGET_CELL_ENCLOSURE",
           "TARGET_ENCLOSURE", "TARGET_PREY", "cell_config", "check_grid", "check_targets",
           "grid_cells", "grid_markdown", "guards_enclose", "main", "markdown", "run_batch",
           "run_cell", "run_grid", "smallest_formation_radius", "worst_cells"]
