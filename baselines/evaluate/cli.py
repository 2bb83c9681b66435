"""``hunting-env evaluate``'s command line: the parser and ``main(argv)``, nothing else.

Every job is another module's: names and files (``specs``), the run (``run``), the table and
files (``report``). ``--import MODULE`` imports a module before any name is resolved, so a
controller it registers (``hunting_env.registry.register_controller``) can be named with
``--predators``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from hunting_env.core.config import HuntingConfig
from hunting_env.extras import MissingExtraError

from .report import markdown_table, table_notes, timing_line
from .run import DEFAULT_TORCH_THREADS, cap_torch_threads, prepare_evaluation, run_evaluation
from .settings import (
    DEFAULT_CELLS,
    DEFAULT_EPISODES,
    DEFAULT_OUT,
    DEFAULT_PREDATORS,
    DEFAULT_PREY,
    DEFAULT_SCENARIOS,
    SCENARIOS,
)
from .specs import PREDATORS, PREY, SHIPPED_PREDATORS, SHIPPED_PREY

__all__ = ["build_parser", "import_modules", "main"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a refusal is one line (the message), not the whole usage block."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The command's parser (the epilog lists the names, settings and default cells)."""
    p = _Parser(
        prog="hunting-env evaluate",
        description="Evaluate predator policies × prey policies × scenarios with 95% confidence\n"
                    "intervals; writes results.json, results.csv, episodes.csv, comparison.png,\n"
                    "trajectories.png and episode.gif into --out (and the table to stdout).\n"
                    "Every argument, policy file and the output folder are checked before the\n"
                    "first episode runs.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="predators: " + ", ".join(PREDATORS) + ", a shipped policy ("
               + ", ".join(SHIPPED_PREDATORS) + "), an SB3 .zip or an exported .npz, or a\n"
               "           controller a module registers (--import MODULE; see\n"
               "           hunting_env.baselines.controllers)\n"
               "prey:      " + ", ".join(PREY) + ", a shipped policy (" + ", ".join(SHIPPED_PREY)
               + "), an SB3 .zip or an exported .npz\n"
               "policy files: a .zip is loaded without unpickling anything (one that needs a\n"
               "           pickle is refused; --trust-pickle for files you trust); an .npz\n"
               "           (an SB3 model in the code-free format, as the shipped policies, or a\n"
               "           NumPy export) holds numbers and one JSON string only\n"
               "scenarios: " + ", ".join(SCENARIOS) + "\n"
               "default cells (scenario: prey, against every default predator):\n"
               + "\n".join(f"  {s}: {' '.join(q)}" for s, q in DEFAULT_CELLS.items()) + "\n"
               "labels:    LABEL=NAME or LABEL=PATH names a policy in the results; two policy\n"
               "           files with the same name are told apart by their folders (a/best,\n"
               "           b/best)\n\n"
               "table columns:\n" + table_notes())
    p.add_argument("--predators", nargs="+", default=list(DEFAULT_PREDATORS),
                   metavar="[LABEL=]NAME|ZIP|NPZ",
                   help="predator policies (default: %(default)s)")
    p.add_argument("--prey", nargs="+", default=None, metavar="[LABEL=]NAME|ZIP|NPZ",
                   help="prey policies (default: with --scenarios, " + " ".join(DEFAULT_PREY)
                   + "; without, the default cells below)")
    p.add_argument("--scenarios", nargs="+", default=None, metavar="NAME",
                   help="scenarios (default: with --prey, " + " ".join(DEFAULT_SCENARIOS)
                   + "; without, the default cells below)")
    p.add_argument("--episodes", type=int, default=DEFAULT_EPISODES, metavar="N",
                   help="episodes per combination (a deterministic combination on the paper "
                        "scenario runs 1; default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="episode b is seeded SEED + b, SEED >= 0 "
                   "(default: %(default)s)")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                   help="output folder, created if missing (default: %(default)s)")
    p.add_argument("--max-cycles", type=int, default=None, metavar="N",
                   help=f"episode truncation in steps (default: {HuntingConfig().max_cycles})")
    p.add_argument("--no-gif", action="store_true", help="skip episode.gif")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--torch-threads", type=int, default=DEFAULT_TORCH_THREADS, metavar="N",
                   help="torch threads of the SB3 policies, as training caps them; 0 = torch's "
                        "default (default: %(default)s)")
    p.add_argument("--import", dest="imports", action="append", default=[], metavar="MODULE",
                   help="import MODULE (a dotted name, from the current folder or installed) "
                        "before resolving names, so the controllers it registers with "
                        "hunting_env.registry.register_controller can be named in --predators; "
                        "repeatable")
    p.add_argument("--trust-pickle", action="store_true",
                   help="load .zip policies with their pickles, as SB3's load() does: code in "
                        "the file runs, so only for files you trust (default: a .zip is loaded "
                        "without unpickling anything, and one that needs a pickle is refused)")
    return p


def import_modules(names: Sequence[str]) -> None:
    """Import each module of ``--import`` (a dotted name; the current folder is on the path,
    as for ``python -m``), so the controllers it registers can be named. A module that cannot
    be imported raises ``ValueError`` naming it."""
    if names and os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.insert(0, os.getcwd())
    for name in names:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise ValueError(f"--import {name}: {type(exc).__name__}: {exc}; allowed the dotted "
                             "name of an importable module (e.g. mypkg.controllers, from the "
                             "current folder or an installed package)") from None


def main(argv: Sequence[str] | None = None) -> int:
    """``hunting-env evaluate [options]``: check everything, run, print the table, write the
    folder. A refused input (a bad name, a damaged or foreign .zip, an unwritable --out, a
    missing extra) prints one line and returns 2 before any episode runs."""
    parser = build_parser()
    args = parser.parse_args(argv)
    for flag, value in (("--episodes", args.episodes), ("--max-cycles", args.max_cycles)):
        if value is not None and value < 1:
            parser.error(f"{flag}={value} is invalid: allowed an integer >= 1")
    if args.seed < 0:
        parser.error(f"--seed={args.seed} is invalid: allowed an integer >= 0")
    if args.torch_threads < 0:
        parser.error(f"--torch-threads={args.torch_threads} is invalid: allowed an integer >= 0 "
                     "(0 = torch's default)")
    try:
        import_modules(args.imports)
        plan = prepare_evaluation(args.predators, args.prey, args.scenarios, args.episodes,
                                  args.seed, args.out, args.max_cycles, gif=not args.no_gif,
                                  plots=not args.no_plots, trust_pickle=args.trust_pickle)
    except (MissingExtraError, ValueError, TypeError) as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    for note in plan.notes:
        print(f"{parser.prog}: note: {note}", file=sys.stderr)
    cap_torch_threads(args.torch_threads)
    report = run_evaluation(plan, progress=False if args.no_progress else None)
    print(markdown_table(report["results"]))
    print("\n" + table_notes())
    print("\n" + timing_line(report["timing"]))
    print(f"results in {args.out}/")
    return 0
