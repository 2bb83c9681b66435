"""``hunting-env train prey|predators|selfplay|exploit|rllib [options]`` (``--help`` after the
mode lists every option with its documentation and default).

A bad argument stops with one message and exit status 2, never a traceback: tyro reports what
it cannot parse or validate, and this dispatcher reports what a trainer refuses before it
trains (an existing run folder, a policy that does not load, a missing extra).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

MODES = {
    "prey": (
        "hunting_env.train.prey", "PPO/SAC prey against the paper's controller or a robot policy"),
    "predators": (
        "hunting_env.train.predators",
        "parameter-shared PPO robots against a scripted/learned prey"),
    "selfplay": (
        "hunting_env.train.selfplay",
        "alternating rounds, each side against a pool of the other's (--no-pool: its latest)"),
    "exploit": (
        "hunting_env.train.exploit",
        "best response against a frozen policy, its gain over the strongest scripted ones"),
    "rllib": (
        "hunting_env.train.rllib", "multi-agent PPO on RLlib (Ray), scales out: needs [rllib]"),
}

TRAIN_DISTRIBUTIONS = {"stable_baselines3": "stable-baselines3", "torch": "torch",
                       "tensorboard": "tensorboard", "tyro": "tyro", "rich": "rich"}
"""Top-level modules of the [train] extra → their distributions."""


def _usage() -> str:
    lines = ["usage: hunting-env train MODE [options]   (hunting-env train MODE --help)", "",
             "modes:"]
    lines += [f"  {name:<10} {help_}" for name, (_, help_) in MODES.items()]
    return "\n".join(lines)


def _missing_extra(exc: ImportError) -> str | None:
    """The one-line hint for a module of the [train] extra that is not installed, else None
    (worded as ``hunting_env.extras`` words it)."""
    root = (exc.name or "").split(".")[0]
    if not isinstance(exc, ModuleNotFoundError) or root not in TRAIN_DISTRIBUTIONS:
        return None
    return (f"hunting-env train needs {TRAIN_DISTRIBUTIONS[root]} (the [train] extra): "
            'pip install "hunting-env[train]" (for the CPU-only torch, first: pip install torch '
            "--index-url https://download.pytorch.org/whl/cpu)")


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch to ``train.<mode>.main(rest)``; an unknown mode prints the usage and returns 2,
    and so does an argument or set-up error (one line on stderr)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    mode, rest = argv[0], argv[1:]
    if mode not in MODES:
        print(f"hunting-env train: unknown mode {mode!r}; allowed: {', '.join(MODES)}\n\n"
              f"{_usage()}", file=sys.stderr)
        return 2
    prog = f"hunting-env train {mode}"
    try:
        return int(importlib.import_module(MODES[mode][0]).main(rest) or 0)
    except ImportError as exc:
        hint = _missing_extra(exc)
        if hint is None:
            raise
        print(hint, file=sys.stderr)
    except (ValueError, FileExistsError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
