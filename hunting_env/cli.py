"""The ``hunting-env`` command: ``benchmark``, ``figures``, ``sweep``, ``evaluate``, ``train``.

Each sub-command lives with the code it runs and is imported only when called (``evaluate``
from ``baselines``, ``train`` from ``train``: the one place this package reaches them, lazily).
A sub-command that needs an optional extra which is not installed (``train`` without
stable-baselines3, say) stops with one line naming the install command (exit status 2), not a
traceback. A run that has to compile the kernels (numba's cache is empty: the first run after
an install or an update) says so on stderr, once, when the compilation starts — the library
itself says it (``core._kernel_cache.COMPILE_NOTICE``, from Python too); ``warm`` compiles
them ahead.
"""

from __future__ import annotations

import importlib
import sys

from .extras import MissingExtraError, hint

COMMANDS = {
    "benchmark": ("hunting_env.baselines.benchmark.cli",
                  "the tiered benchmark: fixed cells and seeds, easy to expert, leaderboard"),
    "evaluate": ("hunting_env.baselines.evaluate",
                 "evaluate policies × prey × scenarios (the main job)"),
    "figures": ("hunting_env.analysis.figures",
                "reproduce the paper's Fig. 5 and Fig. 6 and its events"),
    "sweep": ("hunting_env.analysis.sweep",
              "seeded sweep of random scenarios, paper vs robust rule"),
    "train": ("hunting_env.train.cli",
              "train: prey | predators | selfplay | exploit (Stable-Baselines3) | rllib"),
    "warm": ("hunting_env.core.warm", "compile the numba kernels into the disk cache now"),
}


def _usage() -> str:
    lines = ["usage: hunting-env COMMAND [options]   (hunting-env COMMAND --help)", "",
             "commands:"]
    lines += [f"  {name:<10} {help_}" for name, (_, help_) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"hunting-env: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    try:
        module = importlib.import_module(COMMANDS[name][0])
        return int(module.main(rest) or 0)
    except ImportError as exc:
        line = hint(exc, f"hunting-env {name}")
        if line is None:
            raise
        if isinstance(exc, MissingExtraError):  # its message names the feature, not the command
            line = f"hunting-env {name}: {line}"
        print(line, file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
