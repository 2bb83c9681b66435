"""Self-play: the robots and the prey take turns, each training against the other's latest frozen
policy.

::

    hunting-env train selfplay --rounds 3 --total-timesteps 100000
    hunting-env train selfplay --rounds 2 --total-timesteps 1000000 \\
        --robots-start baselines/policies/predators_ppo.zip \\
        --prey-start baselines/policies/prey_ppo.zip

Round k trains the robots for ``total_timesteps`` against the prey of round k−1 (round 0: the
scripted ``--prey`` model, or ``--prey-start``), then the prey for ``total_timesteps`` against
the robots just trained. Each side's model carries over from round to round: a side's run of
round k starts from its round k−1 ``last.zip`` (``--init``: the weights, the step count from 0).
Every side's segment is a normal run folder inside ``runs/<name>/`` (``round0_predators/``,
``round0_prey/``, …) with its own args.json, TensorBoard logs and evaluations.

After each round the three match-ups are measured on the same evaluation episodes:

- ``learned_vs_learned``: this round's robots vs this round's prey,
- ``robots_vs_scripted``: this round's robots vs the scripted ``--prey`` model,
- ``paper_vs_prey``: the paper's controller vs this round's prey,

and written to ``selfplay.json`` and plotted (enclosure rate and time to enclose per round) in
``selfplay.png``.

Ctrl-C stops the side that is training (its ``last.zip`` saved) and the rounds;
``--resume runs/<name>`` goes on where they stopped: finished sides are kept, the interrupted
one resumes, the rest run as they would have.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

from hunting_env.core.config import PREY_MODELS, SCENARIOS, HuntingConfig

from . import predators as predators_mod
from . import prey as prey_mod
from .args import RESUME_MAY_CHANGE, TrainArgs, check, ignored_by_prey_model, parse_train_args
from .evaluation import evaluate_matchup, robots_config
from .models import load_policy
from .runs import ARGS, LAST, TIMING, prepare_run_dir, write_json

MATCHUPS = ("learned_vs_learned", "robots_vs_scripted", "paper_vs_prey")
SIDES = ("predators", "prey")


@dataclasses.dataclass
class SelfPlayArgs(TrainArgs):
    """Alternate training of robots and prey, each against the other's latest frozen policy."""

    resume_may_change: ClassVar[frozenset[str]] = RESUME_MAY_CHANGE | {"rounds", "plot"}

    total_timesteps: int = 100_000
    """Target total of each side's run in each round (timesteps per side per round)."""
    rounds: int = 3
    """Rounds; each trains the robots, then the prey."""
    prey: str = "apollonius"
    """Scripted prey the robots face in round 0 (and the scripted reference every round)."""
    scenario: str = "random"
    """Scenario: 'random' (seeded placements, 2 obstacles), 'chase' or 'paper'."""
    robots_start: str = ""
    """Robot policy .zip to start from (e.g. baselines/policies/predators_ppo.zip); empty = new."""
    prey_start: str = ""
    """Prey policy .zip to start from, which round 0's robots face; empty = the scripted --prey."""
    plot: bool = True
    """Save selfplay.png (needs matplotlib)."""

    def validate(self) -> None:
        # before the base class builds the HuntingConfig, so the error names --scenario
        check(self.scenario in SCENARIOS, "scenario", f"one of {SCENARIOS}", self.scenario)
        check(self.prey in PREY_MODELS, "prey", f"one of {PREY_MODELS}", self.prey)
        super().validate()
        check(isinstance(self.rounds, int) and self.rounds >= 1, "rounds", "an integer >= 1",
              self.rounds)
        for name in ("robots_start", "prey_start"):
            v = getattr(self, name)
            check(not v or (v.endswith(".zip") and Path(v).is_file()), name,
                  "empty or an existing SB3 .zip", v)
        check(not self.export, "export", "empty for selfplay (each round has its own folder)",
              self.export)
        check(not self.init, "init", "empty for selfplay (--robots-start, --prey-start)",
              self.init)

    @classmethod
    def resumed_run(cls, spec: str) -> Path:
        path = Path(spec)
        check((path / ARGS).is_file() and path.is_dir(), "resume",
              "a selfplay run folder (holding args.json)", spec)
        return path

    def validate_resume(self) -> None:
        self.resumed_run(self.resume)  # each side's segment checks its own target

    def start_timesteps(self) -> int:
        return 0

    def base_config(self) -> HuntingConfig:
        return HuntingConfig(scenario=self.scenario, n_robots=4, prey=self.prey)

    def ignored_config(self) -> dict[str, str]:
        out = super().ignored_config()
        out["prey"] = "set it with --prey"
        out.update(ignored_by_prey_model(self.prey))
        return out

    def default_name(self) -> str:
        return f"selfplay_{self.algo}_seed{self.seed}"


def _side_args(cls: type, args: SelfPlayArgs, name: str, init: str, **extra: Any) -> Any:
    """The arguments of one side's run of a round: the shared ones, its folder inside the
    self-play folder, resumed if an earlier segment was interrupted there, else started from
    ``init`` (that side's previous model; '' = new)."""
    common = {f.name: getattr(args, f.name) for f in dataclasses.fields(TrainArgs)}
    folder = args.run_dir() / name
    resume = str(folder) if (folder / LAST).is_file() and args.resume else ""
    common.update(name=name, runs_dir=str(args.run_dir()), resume=resume, init="" if resume
                  else init, overwrite=True, export="", scenario=args.scenario)
    common.update(extra)
    return cls(**common)


def _finished(run_dir: Path) -> bool:
    """The side's run in ``run_dir`` reached its target (timing.json says so)."""
    path = run_dir / TIMING
    return path.is_file() and not json.loads(path.read_text()).get("interrupted", True)


def _side(module: Any, cls: type, args: SelfPlayArgs, name: str, init: str,
          **extra: Any) -> tuple[str, dict[str, Any] | None]:
    """Train (or resume, or reuse when finished) one side's run of a round; returns its
    last.zip and its output (None when reused)."""
    folder = args.run_dir() / name
    if args.resume and _finished(folder):
        return str(folder / LAST), None
    out = module.train(_side_args(cls, args, name, init, **extra))
    return str(folder / LAST), out


def train(args: SelfPlayArgs, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run (or resume) all rounds; returns the per-round metrics (also in selfplay.json) and
    ``interrupted`` (Ctrl-C stopped a side)."""
    run_dir = prepare_run_dir(args, "selfplay", extra)
    cfg = args.hunting_config()
    path = run_dir / "selfplay.json"
    history: list[dict[str, Any]] = json.loads(path.read_text()) if (
        args.resume and path.is_file()) else []
    prey_zip, robots_zip = args.prey_start, args.robots_start
    if history:
        prey_zip, robots_zip = history[-1]["prey"], history[-1]["robots"]
    interrupted = False
    for k in range(len(history), args.rounds):
        # robots first: round 0 hunts the scripted prey, later rounds the latest learned prey
        robots_zip, out = _side(predators_mod, predators_mod.PredatorArgs, args,
                                f"round{k}_predators", robots_zip, prey=prey_zip or args.prey)
        if out is not None and out["timing"]["interrupted"]:
            interrupted = True
            break
        prey_zip, out = _side(prey_mod, prey_mod.PreyArgs, args, f"round{k}_prey", prey_zip,
                              predators=robots_zip)
        if out is not None and out["timing"]["interrupted"]:
            interrupted = True
            break
        robots, prey = load_policy(robots_zip, args.device), load_policy(prey_zip, args.device)
        row: dict[str, Any] = {"round": k, "robots": robots_zip, "prey": prey_zip}
        rcfg = robots_config(cfg, robots)
        row["learned_vs_learned"] = evaluate_matchup(rcfg, args.eval_episodes, args.eval_seed,
                                                     robot_policy=robots, prey_policy=prey)
        row["robots_vs_scripted"] = evaluate_matchup(rcfg, args.eval_episodes, args.eval_seed,
                                                     robot_policy=robots)
        row["paper_vs_prey"] = evaluate_matchup(cfg, args.eval_episodes, args.eval_seed,
                                                prey_policy=prey)
        history.append(row)
        write_json(path, history)
        if args.verbose:
            print(json.dumps(row, indent=1, default=str))
    if args.plot and history:
        plot_rounds(history, run_dir / "selfplay.png", args.prey)
    return {"run_dir": str(run_dir), "rounds": history, "interrupted": interrupted}


def matchup_labels(prey_name: str) -> dict[str, str]:
    return {"learned_vs_learned": "learned robots vs learned prey",
            "robots_vs_scripted": f"learned robots vs {prey_name} prey",
            "paper_vs_prey": "paper controller vs learned prey"}


def plot_rounds(history: list[dict[str, Any]], path: Path, prey_name: str) -> None:
    """Enclosure rate and time to enclose per round for each match-up."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = matchup_labels(prey_name)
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
    args = parse_train_args(SelfPlayArgs, argv, "hunting-env train selfplay")
    out = train(args, {"command": ["hunting-env", "train", "selfplay", *(argv or [])]})
    from .report import print_rounds

    print_rounds(out["rounds"], matchup_labels(args.prey), out["run_dir"])
    if out["interrupted"]:
        print(f"interrupted: resume with hunting-env train selfplay --resume {out['run_dir']}")
    return 130 if out["interrupted"] else 0
