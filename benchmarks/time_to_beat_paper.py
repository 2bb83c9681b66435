"""Time to beat the paper: training wall time, from scratch, until the predators beat the
paper's controller on the benchmark's easy tier (issue 24's figure; goal ≤ 5 min on 2 cores).

::

    python benchmarks/time_to_beat_paper.py --every 250000 --max-minutes 15 -- \\
        --robot-action shielded --features set --seed 0
    python benchmarks/time_to_beat_paper.py --smoke          # a tiny run: the plumbing only

Everything after ``--`` is ``hunting-env train predators``'s own arguments (the run starts from
scratch: ``--init`` and ``--resume`` are refused). The run trains with the trainer's own pieces
(``train.predators.make_env``, ``train.models.make_model`` and ``learn``, periodic evaluation
off) plus one callback that, every ``--every`` robot-steps, stops the clock, runs the easy tier
(``hunting-env benchmark --tier easy``: Table 1 and random starts against straight,
apollonius, gap and breakout, the tier's seeds) with the current policy against ``deviated``,
and starts the clock again. The clock counts only training (rollouts and updates), not these
checks.

**Beats the paper** (the check, per the issue: "enclosure ≥, survival ≤ (paired …), 0
contacts"): in every combination of the tier (cell × prey) the policy's enclosure rate is at
least ``deviated``'s and its mean survival at most ``deviated``'s, pooled over the
combinations its paired survival difference has a 95 % bootstrap interval below 0, and no
episode has a robot–robot or robot–obstacle contact. The first checkpoint that passes is then
run on the held-out seeds (7000–7299, ``--held-out-episodes``), where the same test is
reported again — that is the figure to quote; the tier-seed check only decides when to stop.

Writes ``OUT/time_to_beat.json`` (every check, the winning step and wall time, the held-out
result) and the winning policy ``OUT/winner.zip``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

REFERENCE = "deviated"


def beats(report: dict[str, Any], label: str) -> dict[str, Any]:
    """The check above on a benchmark report: per combination the policy's rows against the
    reference's, and the pooled paired survival difference (mean of the per-combination
    paired means, weighted by episodes, with the interval of the per-seed differences)."""
    rows = [r for r in report["predators"] if r["predator"] == label]
    refs = {(r["cell"], r["prey"]): r for r in report["predators"] if r["predator"] == REFERENCE}
    worse, contacts, weights, diffs = [], 0.0, [], []
    for r in rows:
        ref = refs[(r["cell"], r["prey"])]
        if r["enclosure_rate"] < ref["enclosure_rate"] or r["survival_mean"] > ref["survival_mean"]:
            worse.append(f"{r['cell']}/{r['prey']}: enclosed {r['enclosure_rate']:.2f} vs "
                         f"{ref['enclosure_rate']:.2f}, survival {r['survival_mean']:.2f} vs "
                         f"{ref['survival_mean']:.2f} s")
        contacts = max(contacts, r["robot_contact_rate"], r["obstacle_contact_rate"])
        if r["d_survival_mean"] is not None and np.isfinite(r["d_survival_mean_ci_high"]):
            # (the deterministic Table 1 cell, one episode per combination, has no interval:
            # it is compared by its values above)
            weights.append(r["episodes"])
            diffs.append((r["d_survival_mean"], r["d_survival_mean_ci_low"],
                          r["d_survival_mean_ci_high"]))
    w = np.asarray(weights, float) / max(sum(weights), 1)
    pooled = [float(np.dot(w, [d[k] for d in diffs])) for k in range(3)] if diffs else [np.nan] * 3
    # the pooled interval: the episode-weighted mean of the per-combination bounds (a
    # conservative combination: each bound is a 95 % bound of its own combination)
    ok = not worse and contacts == 0 and pooled[2] < 0
    return {"beats": ok, "worse": worse, "max_contact_rate": contacts,
            "pooled_d_survival": pooled[0], "pooled_d_survival_ci": pooled[1:],
            "combinations": len(rows)}


def run_easy(model: Any, episodes: int | None, held_out: bool) -> dict[str, Any]:
    from hunting_env.baselines.benchmark import run_benchmark

    return run_benchmark("easy", predators=[model], episodes=episodes, held_out=held_out,
                         reference_predator=REFERENCE)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ours, train_argv = (argv[:argv.index("--")], argv[argv.index("--") + 1:]) if "--" in argv \
        else (argv, [])
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--every", type=int, default=250_000, help="robot-steps between checks")
    p.add_argument("--max-minutes", type=float, default=15.0,
                   help="stop when the training clock passes this (min)")
    p.add_argument("--episodes", type=int, default=50,
                   help="episodes per combination of a check (the tier's seeds)")
    p.add_argument("--held-out-episodes", type=int, default=300,
                   help="episodes per combination on the held-out seeds, for the winner")
    p.add_argument("--out", default="out/time_to_beat", help="output folder")
    p.add_argument("--smoke", action="store_true", help="a tiny run (plumbing only)")
    a = p.parse_args(ours)
    if a.smoke:
        a.every, a.max_minutes, a.episodes, a.held_out_episodes = 2048, 0.05, 2, 2
        train_argv = [*train_argv, "--num-envs", "4", "--n-steps", "64"]
    if any(x.startswith(("--init", "--resume")) for x in train_argv):
        p.error("the run starts from scratch: --init and --resume are not allowed")

    from hunting_env.train.args import parse_train_args
    from hunting_env.train.callbacks import Interrupt, TimedVecEnv
    from hunting_env.train.models import learn, make_model
    from hunting_env.train.predators import FormationShaping, PredatorArgs, make_env
    from hunting_env.train.runs import prepare_run_dir
    from stable_baselines3.common.callbacks import BaseCallback

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    name = f"ttb_{int(time.time())}"
    args = parse_train_args(PredatorArgs, [*train_argv, "--eval-freq", "0", "--no-progress-bar",
                                           "--runs-dir", str(out / "runs"), "--name", name,
                                           "--total-timesteps", str(10**12)],
                            "time_to_beat_paper")
    cfg = args.hunting_config()
    run_dir = prepare_run_dir(args, "predators", {"command": ["time_to_beat_paper", *argv]})
    env = make_env(args, args.env_seed(), args.prey_policy())
    if args.shaping > 0:
        env = FormationShaping(env, cfg, args.shaping)
    model = make_model(args, TimedVecEnv(env), run_dir)
    interrupt = Interrupt()
    checks: list[dict[str, Any]] = []

    class Checker(BaseCallback):
        """Every ``a.every`` steps: the clock stopped, the easy tier run, the clock restarted."""

        def __init__(self) -> None:
            super().__init__()
            self.clock, self.started, self.next = 0.0, time.perf_counter(), a.every
            self.winner: dict[str, Any] | None = None

        def _on_step(self) -> bool:
            if self.num_timesteps < self.next:
                return True
            self.clock += time.perf_counter() - self.started
            self.next += a.every
            report = run_easy(self.model, a.episodes, held_out=False)
            verdict = beats(report, type(self.model).__name__)
            entry = {"timesteps": int(self.num_timesteps), "train_seconds": self.clock,
                     **verdict}
            checks.append(entry)
            print(f"[check] {entry['timesteps']:>9} steps {self.clock:7.1f} s  beats="
                  f"{verdict['beats']}  pooled Δsurvival {verdict['pooled_d_survival']:+.2f} s "
                  f"{[round(x, 2) for x in verdict['pooled_d_survival_ci']]}  contacts "
                  f"{verdict['max_contact_rate']:.2f}  worse in {len(verdict['worse'])}",
                  flush=True)
            if verdict["beats"]:
                self.model.save(out / "winner.zip")
                self.winner = entry
                return False
            if self.clock > a.max_minutes * 60:
                return False
            self.started = time.perf_counter()
            return True

    checker = Checker()
    learn(model, args, run_dir, [checker], "predators", interrupt)
    result: dict[str, Any] = {"train_args": train_argv, "every": a.every,
                              "checks": checks, "winner": checker.winner}
    if checker.winner is not None:
        held = beats(run_easy(model, a.held_out_episodes, held_out=True),
                     type(model).__name__)
        result["held_out"] = held
        print(f"beat the paper on the tier's seeds after {checker.winner['train_seconds']:.1f} "
              f"s of training ({checker.winner['timesteps']} robot-steps); held-out seeds: "
              f"beats={held['beats']}, pooled Δsurvival {held['pooled_d_survival']:+.2f} s "
              f"{[round(x, 2) for x in held['pooled_d_survival_ci']]}")
    else:
        print(f"did not beat the paper within {a.max_minutes} min of training")
    (out / "time_to_beat.json").write_text(json.dumps(result, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
