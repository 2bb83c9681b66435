"""Self-play: the robots and the prey take turns, each training against the other's latest frozen
policy.

::

    hunting-env train selfplay --rounds 3 --total-timesteps 100000
    hunting-env train selfplay --rounds 2 --total-timesteps 1000000 \\
        --robots-start baselines/policies/predators_ppo.zip \\
        --prey-start baselines/policies/prey_ppo.zip

Round k trains the robots for ``total_timesteps`` against the prey of round k−1 (round 0: the
scripted ``--prey`` model, or ``--prey-start``), then the prey for ``total_timesteps`` against
the robots just trained. Each side's model carries over from round to round (``--resume`` of
its previous ``last.zip``, so its step count continues). Every side's segment is a normal run
folder inside ``runs/<name>/`` (``round0_predators/``, ``round0_prey/``, …) with its own args.json,
TensorBoard logs and evaluations.

After each round the three match-ups are measured on the same evaluation episodes:

- ``learned_vs_learned``: this round's robots vs this round's prey,
- ``robots_vs_scripted``: this round's robots vs the scripted ``--prey`` model,
- ``paper_vs_prey``: the paper's controller vs this round's prey,

and written to ``selfplay.json`` and plotted (enclosure rate and time to enclose per round) in
``selfplay.png``.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hunting_env.core.config import PREY_MODELS, SCENARIOS, HuntingConfig

from . import predators as predators_mod
from . import prey as prey_mod
from .common import (
    TrainArgs,
    _check,
    evaluate_matchup,
    parse_args,
    prepare_run_dir,
    write_json,
)

MATCHUPS = ("learned_vs_learned", "robots_vs_scripted", "paper_vs_prey")


@dataclasses.dataclass
class SelfPlayArgs(TrainArgs):
    """Alternate training of robots and prey, each against the other's latest frozen policy."""

    total_timesteps: int = 100_000
    """Timesteps per side per round."""
    rounds: int = 3
    """Rounds; each trains the robots, then the prey."""
    prey: str = "apollonius"
    """Scripted prey the robots face in round 0 (and the scripted reference every round)."""
    scenario: str = "random"
    """Scenario: 'random' (seeded placements, 2 obstacles) or 'paper' (Table 1)."""
    robots_start: str = ""
    """Robot policy .zip to start from (e.g. baselines/policies/predators_ppo.zip); empty = new."""
    prey_start: str = ""
    """Prey policy .zip to start from, which round 0's robots face; empty = the scripted --prey."""
    plot: bool = True
    """Save selfplay.png (needs matplotlib)."""

    def validate(self) -> None:
        # before the base class builds the HuntingConfig, so the error names --scenario
        _check(self.scenario in SCENARIOS, "scenario", f"one of {SCENARIOS}", self.scenario)
        _check(self.prey in PREY_MODELS, "prey", f"one of {PREY_MODELS}", self.prey)
        super().validate()
        _check(isinstance(self.rounds, int) and self.rounds >= 1, "rounds", "an integer >= 1",
               self.rounds)
        for name in ("robots_start", "prey_start"):
            v = getattr(self, name)
            _check(not v or (v.endswith(".zip") and Path(v).is_file()), name,
                   "empty or an existing SB3 .zip", v)
        _check(not self.export, "export", "empty for selfplay (each round has its own folder)",
               self.export)

    def base_config(self) -> HuntingConfig:
        return HuntingConfig(scenario=self.scenario, n_robots=4, prey=self.prey)

    def default_name(self) -> str:
        return f"selfplay_{self.algo}_seed{self.seed}"


def _side_args(cls: type, args: SelfPlayArgs, name: str, resume: str, **extra: Any) -> Any:
    common = {f.name: getattr(args, f.name) for f in dataclasses.fields(TrainArgs)}
    common.update(name=name, runs_dir=str(args.run_dir()), resume=resume, overwrite=True,
                  export="", scenario=args.scenario)
    common.update(extra)
    return cls(**common)


def train(args: SelfPlayArgs, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run all rounds; returns the per-round metrics (also in selfplay.json)."""
    run_dir = prepare_run_dir(args, "selfplay", extra)
    cfg = args.hunting_config()
    history: list[dict[str, Any]] = []
    prey_zip, robots_zip = args.prey_start, args.robots_start
    for k in range(args.rounds):
        # robots first: round 0 hunts the scripted prey, later rounds the latest learned prey
        pred_args = _side_args(predators_mod.PredatorArgs, args, f"round{k}_predators",
                               robots_zip, prey=prey_zip or args.prey)
        pred_out = predators_mod.train(pred_args)
        robots_zip = str(Path(pred_out["run_dir"]) / "last.zip")
        prey_args = _side_args(prey_mod.PreyArgs, args, f"round{k}_prey", prey_zip,
                               predators=robots_zip)
        prey_out = prey_mod.train(prey_args)
        prey_zip = str(Path(prey_out["run_dir"]) / "last.zip")

        robots = prey_mod.load_policy(robots_zip, args.device)
        prey = prey_mod.load_policy(prey_zip, args.device)
        row: dict[str, Any] = {"round": k, "robots": robots_zip, "prey": prey_zip}
        row["learned_vs_learned"] = evaluate_matchup(cfg, args.eval_episodes, args.eval_seed,
                                                     robot_policy=robots, prey_policy=prey)
        row["robots_vs_scripted"] = evaluate_matchup(cfg, args.eval_episodes, args.eval_seed,
                                                     robot_policy=robots)
        row["paper_vs_prey"] = evaluate_matchup(cfg, args.eval_episodes, args.eval_seed,
                                                prey_policy=prey)
        history.append(row)
        write_json(run_dir / "selfplay.json", history)
        if args.verbose:
            print(json.dumps(row, indent=1, default=str))
    if args.plot:
        plot_rounds(history, run_dir / "selfplay.png", args.prey)
    return {"run_dir": str(run_dir), "rounds": history}


def plot_rounds(history: list[dict[str, Any]], path: Path, prey_name: str) -> None:
    """Enclosure rate and time to enclose per round for each match-up."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = {"learned_vs_learned": "learned robots vs learned prey",
              "robots_vs_scripted": f"learned robots vs {prey_name} prey",
              "paper_vs_prey": "paper controller vs learned prey"}
    rounds = [h["round"] for h in history]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for key in MATCHUPS:
        ax1.plot(rounds, [h[key]["enclosure_rate"] for h in history], "o-", label=labels[key])
        ax2.plot(rounds, [h[key]["censored_time_to_enclose"] for h in history], "o-",
                 label=labels[key])
    ax1.set(xlabel="round", ylabel="enclosure rate", ylim=(-0.05, 1.05),
            title="Enclosure rate within max_cycles")
    ax2.set(xlabel="round", ylabel="time to enclose (s; never = episode length)",
            title="Time to enclose")
    for ax in (ax1, ax2):
        ax.set_xticks(rounds)
        ax.grid(alpha=0.3)
    ax1.legend(fontsize=8)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(SelfPlayArgs, argv, "hunting-env train selfplay",
                      SelfPlayArgs.__doc__ or "")
    out = train(args, {"command": ["hunting-env", "train", "selfplay", *(argv or [])]})
    print(f"run folder: {out['run_dir']}")
    for row in out["rounds"]:
        print(f"round {row['round']}: " + ", ".join(
            f"{k}: enclosure {row[k]['enclosure_rate']:.2f}, "
            f"time {row[k]['censored_time_to_enclose']:.1f} s" for k in MATCHUPS))
    return 0
