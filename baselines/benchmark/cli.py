"""``hunting-env benchmark``: the command line of :func:`run.run_benchmark` (argparse only).

::

    hunting-env benchmark                              # every tier, every entry, both tables
    hunting-env benchmark --tier hard --predator mine=runs/a/best.zip
    hunting-env benchmark --tier all --prey ppo --held-out --out out/bench-heldout
    hunting-env benchmark --quick                      # a smoke run (4 short episodes)
    hunting-env benchmark --list                       # the tiers, cells and seeds
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from hunting_env.extras import MissingExtraError

from . import report as rep
from . import suites
from .run import prepare_benchmark, run_plan

DEFAULT_OUT = "out/benchmark"


class _Parser(argparse.ArgumentParser):
    """argparse, but a refusal is one line (the message), not the whole usage block."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="hunting-env benchmark",
        description="The tiered benchmark: fixed cells and seeds from easy (the paper's world) "
                    "to expert\n(a prey faster than the robots, N = 3, clutter, arenas). Two "
                    "tables (predators\nagainst each tier's prey suite, prey against its "
                    "predator suite), paired comparisons\nagainst a reference on the same seeds, "
                    "a leaderboard. Writes benchmark.json, predators.csv,\nprey.csv, "
                    "episodes.csv, leaderboard.md and report.md into --out.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="tiers:     " + ", ".join(f"{t.name} (seeds {t.seed_base}-"
                                         f"{t.seed_base + suites.SEED_SPAN - 1}, "
                                         f"{t.episodes} episodes)"
                                         for t in suites.TIERS.values())
               + f"\n           --held-out: seeds {suites.HELD_OUT_SEED}-"
               f"{suites.HELD_OUT_SEED + suites.HELD_OUT_EPISODES - 1} for every tier\n"
               "predators: " + ", ".join(suites.PREDATOR_ENTRIES) + ", or a .zip/.npz, "
               "LABEL=PATH\nprey:      " + ", ".join(suites.PREY_ENTRIES) + ", or a .zip/.npz, "
               "LABEL=PATH\nWith --predator only, the predator table runs (the reference "
               "added); with --prey only,\nthe prey table; with neither, every entry on both.")
    p.add_argument("--tier", default="all", metavar="NAME",
                   help="easy, medium, hard, expert or all (default: %(default)s)")
    p.add_argument("--predator", "--predators", nargs="+", default=None, dest="predators",
                   metavar="[LABEL=]NAME|ZIP|NPZ", help="predator entries to benchmark")
    p.add_argument("--prey", nargs="+", default=None, metavar="[LABEL=]NAME|ZIP|NPZ",
                   help="prey entries to benchmark")
    p.add_argument("--episodes", type=int, default=None, metavar="N",
                   help="episodes per combination (default: each tier's; at most "
                        f"{suites.SEED_SPAN}, {suites.HELD_OUT_EPISODES} with --held-out)")
    p.add_argument("--held-out", action="store_true",
                   help=f"seed episode b {suites.HELD_OUT_SEED} + b (a range no tier uses)")
    p.add_argument("--quick", action="store_true",
                   help="smoke run: 4 episodes of at most 150 steps per combination")
    p.add_argument("--max-cycles", type=int, default=None, metavar="N",
                   help="another episode length in steps (results then differ from the "
                        "published ones)")
    p.add_argument("--reference-predator", default=None, metavar="NAME",
                   help=f"paired reference of the predator table (default: "
                        f"{suites.REFERENCE['predator']})")
    p.add_argument("--reference-prey", default=None, metavar="NAME",
                   help=f"paired reference of the prey table (default: "
                        f"{suites.REFERENCE['prey']})")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                   help="output folder, created if missing (default: %(default)s)")
    p.add_argument("--jobs", type=int, default=0, metavar="N",
                   help="worker processes, each running whole combinations (the same results "
                        "for any N); 0 = one per core (default: %(default)s)")
    p.add_argument("--no-progress", action="store_true", help="no per-tier progress lines")
    p.add_argument("--torch-threads", type=int, default=1, metavar="N",
                   help="torch threads of SB3 policies; 0 = torch's default (default: 1)")
    p.add_argument("--trust-pickle", action="store_true",
                   help="load .zip policies with their pickles (only for files you trust)")
    p.add_argument("--render", default=None, metavar="JSON",
                   help="print the leaderboard and headroom of an earlier run's benchmark.json "
                        "(as markdown, for the README and docs) and exit")
    p.add_argument("--list", action="store_true", help="print the tiers (cells, suites, seeds) "
                   "and the entries, and exit")
    return p


def list_text() -> str:
    lines = [suites.tiers_markdown(), "", f"suite digest {suites.suite_digest()}", "",
             "predators: " + ", ".join(f"{e.name} ({e.kind})"
                                       for e in suites.PREDATOR_ENTRIES.values()),
             "prey: " + ", ".join(f"{e.name} ({e.kind})" for e in suites.PREY_ENTRIES.values())]
    return "\n".join(lines)


def render(path: str) -> str:
    """The leaderboard, headroom and timing of a ``benchmark.json`` as markdown."""
    import json
    from pathlib import Path

    data = json.loads(Path(path).read_text(encoding="utf-8"))
    s = data["settings"]
    # the strongest prey again from the episodes (this version's rule, also for older files)
    kinds = {(side, e.name): e.kind for side in suites.SIDES for e in suites.ENTRIES[side].values()}
    for side, board in data["leaderboard"].items():
        kinds.update({(side, e[side]): e["kind"] for e in board})
    for tier, h in data["headroom"].items():
        h["strongest"] = rep.strongest_prey(
            [r for r in data["episodes"] if r["tier"] == tier
             and kinds.get(("predator", r["predator"])) == "scripted"
             and kinds.get(("prey", r["prey"])) == "scripted"], s["confidence"])
    head = (f"Suite digest `{s['suite_digest']}`, seeds "
            + "; ".join(f"{t} {r}" for t, r in s["seeds"].items())
            + (" (held out)" if s["held_out"] else "") + "; " + rep.timing_line(data) + ".")
    return "\n".join([head, "", rep.leaderboard_markdown(data), rep.headroom_markdown(data)])


def main(argv: Sequence[str] | None = None) -> int:
    """Check everything, run, print the leaderboard and the headroom, write the folder. A
    refused input prints one line and returns 2 before any episode runs."""
    from hunting_env.baselines.evaluate import cap_torch_threads

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.list:
        print(list_text())
        return 0
    if args.render is not None:
        try:
            print(render(args.render))
        except (OSError, ValueError, KeyError) as exc:
            print(f"{parser.prog}: error: --render {args.render!r}: {exc!r}", file=sys.stderr)
            return 2
        return 0
    if args.jobs < 0:
        parser.error(f"--jobs={args.jobs} is invalid: allowed an integer >= 0 (0 = one per core)")
    if args.torch_threads < 0:
        parser.error(f"--torch-threads={args.torch_threads} is invalid: allowed an integer >= 0")
    try:
        plan = prepare_benchmark(args.tier, args.predators, args.prey, args.episodes,
                                 args.held_out, args.quick, args.max_cycles,
                                 args.reference_predator, args.reference_prey, args.out,
                                 trust_pickle=args.trust_pickle)
    except (MissingExtraError, ValueError, TypeError) as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    cap_torch_threads(args.torch_threads)
    jobs = args.jobs or os.cpu_count() or 1
    report = run_plan(plan, progress=not args.no_progress, jobs=jobs)
    for note in report["notes"]:
        print(f"{parser.prog}: note: {note}", file=sys.stderr)
    if plan.out is not None:
        report["files"] = rep.write_outputs(report, plan.out)
    print(rep.leaderboard_markdown(report))
    print(rep.headroom_markdown(report))
    print(rep.timing_line(report))
    print(f"results in {args.out}/ (report.md: every cell with its paired comparison)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
