"""One predators policy at every N: a ``--features set`` policy reported at N = 3–8.

Train it once (at N = 4, the default), then run it here at each N beside the paper's
controller::

    hunting-env train predators --features set --name set
    python examples/set_policy_any_n.py runs/set/best.zip --episodes 100 --prey apollonius

Each N runs the same weights (``hunting_env.policies.features.for_n_robots`` rebuilds the
policy for that N's observations and loads the trained ``state_dict``), on seeded episodes of
the training world (``scenario='random'``) with only ``n_robots`` changed; the paper's
controller runs the same seeds. Columns: the enclosure rate, the mean time to enclose (s, over
enclosed episodes), the fractions of episodes with a robot–robot and a robot–obstacle contact.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from typing import Any

from hunting_env.core.config import HuntingConfig


def report_any_n(model: Any, ns: Sequence[int] = (3, 4, 5, 6, 7, 8), episodes: int = 32,
                 prey: str = "apollonius", seed: int = 10_000, max_cycles: int | None = None,
                 controller: bool = True) -> list[dict[str, Any]]:
    """One row per N and predator (the policy, and the paper's controller if ``controller``):
    ``evaluate_matchup``'s metrics of ``episodes`` seeded episodes (seeds ``seed``…)."""
    from hunting_env.train.evaluation import evaluate_matchup

    from hunting_env.policies.features import for_n_robots

    base = HuntingConfig(scenario="random", prey=prey)
    if max_cycles is not None:
        base = base.replace(max_cycles=max_cycles)
    rows = []
    for n in ns:
        cfg = base.replace(n_robots=n)
        policy = for_n_robots(model, cfg)
        sides = [("policy", policy, cfg.replace(robot_action=policy.robot_action))]
        if controller:
            sides.append(("paper controller", None, cfg))
        for name, robots, c in sides:
            rows.append({"N": n, "predators": name,
                         **evaluate_matchup(c, episodes, seed, robot_policy=robots)})
    return rows


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    lines = ["| N | predators | enclosed | time to enclose (s) | robot contact "
             "| obstacle contact |", "|---|---|---|---|---|---|"]
    for r in rows:
        t = r["time_to_enclose"]
        lines.append(f"| {r['N']} | {r['predators']} | {r['enclosure_rate']:.2f} | "
                     f"{'–' if math.isnan(t) else f'{t:.1f}'} | {r['robot_contact_rate']:.2f} | "
                     f"{r['obstacle_contact_rate']:.2f} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    from hunting_env.policies import safe_load

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("policy", help="a predators .zip or .npz trained with --features set")
    p.add_argument("--episodes", type=int, default=32)
    p.add_argument("--prey", default="apollonius")
    p.add_argument("--n", type=int, nargs="+", default=[3, 4, 5, 6, 7, 8])
    p.add_argument("--max-cycles", type=int, default=None)
    p.add_argument("--seed", type=int, default=10_000,
                   help="seed of the first episode (7000: the held-out range)")
    args = p.parse_args(argv)
    model = safe_load.load_sb3(args.policy)
    print(markdown(report_any_n(model, args.n, args.episodes, args.prey, seed=args.seed,
                                max_cycles=args.max_cycles)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
