"""``hunting-env train prey|predators|selfplay|rllib [options]`` (``--help`` after the mode lists
every option with its documentation and default)."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

MODES = {
    "prey": ("train.prey", "PPO/SAC prey against the paper's controller or a robot policy"),
    "predators": ("train.predators", "parameter-shared PPO robots against a scripted/learned prey"),
    "selfplay": ("train.selfplay", "alternating rounds, each side against the other's latest"),
    "rllib": ("train.rllib", "multi-agent PPO on RLlib (Ray), scales out: needs [rllib]"),
}


def _usage() -> str:
    lines = ["usage: hunting-env train MODE [options]   (hunting-env train MODE --help)", "",
             "modes:"]
    lines += [f"  {name:<10} {help_}" for name, (_, help_) in MODES.items()]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch to ``train.<mode>.main(rest)``; an unknown mode prints the usage and returns 2."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    mode, rest = argv[0], argv[1:]
    if mode not in MODES:
        print(f"hunting-env train: unknown mode {mode!r}; allowed: {', '.join(MODES)}\n\n"
              f"{_usage()}", file=sys.stderr)
        return 2
    return int(importlib.import_module(MODES[mode][0]).main(rest) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
