"""Per-runner sampling rate of ``hunting-env train rllib``: the PettingZoo path vs the batched one.

An RLlib env runner steps W worlds as one vector env: ``--vector-env pettingzoo`` is RLlib's
``make_vec`` over W ``ParallelPettingZooEnv`` stepped by RLlib's own loop (W core calls, and
per world and agent RLlib's episode and connector bookkeeping, every step), ``--vector-env
batched`` one ``HuntingBatchEnv`` of W worlds sampled by ``train.rllib_vector``'s runner (one
compiled env call and one forward pass per module per step, episodes built from arrays once per
call). The module, its action distribution and what the learner gets are the same, so the
ratio is what a runner gains.

Each measurement is one ``hunting-env train rllib --benchmark-steps N --num-env-runners 0``
process (the driver's own runner samples: one runner's rate, no actor traffic), a fresh
process for every run, the settings alternated (pettingzoo, batched, pettingzoo, …) so a change
in the machine's load hits both alike; the figure is the median over ``--repeats``::

    python benchmarks/bench_rllib.py --worlds 8 64 256 --repeats 3 \
        --json benchmarks/results_rllib.json
    python benchmarks/bench_rllib.py --smoke     # a few seconds per process: does it still run?
    python benchmarks/bench_rllib.py --worlds 64 --critic central   # robots' central critic

Needs the ``[rllib]`` venv (``.venv-rllib``). Steps per run: ``--steps-per-world`` × W (at
least a few episodes' worth of env steps per world would be ~200; 32 keeps a run short).
The batch is as many steps (``--train-batch-size`` = steps × W), so each sample call is
32 steps of every world, as in training with ``--train-batch-size 32×W`` on one runner (a
small batch over many worlds is a short fragment, and the batched runner's cost per call, not
per step, then weighs more).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

VECTOR_ENVS = ("pettingzoo", "batched")


def one_run(vector_env: str, worlds: int, steps: int, batch: int, critic: str = "local"
            ) -> dict:
    """One benchmark process: ``hunting-env train rllib --benchmark-steps`` as JSON."""
    cmd = [sys.executable, "-m", "hunting_env.train.rllib", "--benchmark-steps", str(steps),
           "--num-env-runners", "0", "--num-envs-per-env-runner", str(worlds),
           "--vector-env", vector_env, "--critic", critic, "--train-batch-size", str(batch),
           "--minibatch-size", str(min(batch, 1024)), "--num-epochs", "1", "--num-cpus", "1"]
    t = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True,
                         env={**os.environ, "RAY_DEDUP_LOGS": "0"})
    line = [x for x in out.stdout.splitlines() if x.startswith("{")][-1]
    result = json.loads(line)
    result["process_seconds"] = time.perf_counter() - t
    result["command"] = " ".join(["hunting-env", "train", "rllib", *cmd[3:]])
    return result


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--worlds", type=int, nargs="+", default=[64, 256],
                   help="worlds per runner (--num-envs-per-env-runner)")
    p.add_argument("--repeats", type=int, default=3, help="processes per setting")
    p.add_argument("--steps-per-world", type=int, default=32,
                   help="env steps per world of each sample call (the rollout fragment: "
                        "--train-batch-size = this × worlds) and of the timed part "
                        "(--benchmark-steps = this × worlds)")
    p.add_argument("--json", type=Path, default=None, help="write the results here")
    p.add_argument("--critic", choices=("local", "central"), default="local",
                   help="the robots' critic of every run (--critic)")
    p.add_argument("--smoke", action="store_true", help="one short run of each, 8 worlds")
    a = p.parse_args(argv)
    if a.smoke:
        a.worlds, a.repeats, a.steps_per_world = [8], 1, 16
    runs: dict[str, list[dict]] = {}
    for worlds in a.worlds:
        # a batch of `steps_per_world` steps of every world: RLlib's rollout fragment (the
        # steps a runner takes per sample call) is train_batch_size / worlds, as in training
        steps = batch = a.steps_per_world * worlds
        for rep in range(a.repeats):
            for vector_env in VECTOR_ENVS:  # alternated within each repeat
                r = one_run(vector_env, worlds, steps, batch, a.critic)
                runs.setdefault(f"{vector_env}_{worlds}", []).append(r)
                print(f"{vector_env:10s} worlds={worlds:4d} run {rep + 1}: "
                      f"{r['env_steps_per_second']:9.0f} env-steps/s "
                      f"(cpu {r['env_steps_per_cpu_second']:9.0f}/s, load "
                      f"{r['load_average_1_5_15'][0]})", flush=True)
    summary = {}
    for worlds in a.worlds:
        row = {}
        for vector_env in VECTOR_ENVS:
            rates = [r["env_steps_per_second"] for r in runs[f"{vector_env}_{worlds}"]]
            cpu = [r["env_steps_per_cpu_second"] for r in runs[f"{vector_env}_{worlds}"]]
            row[vector_env] = {"median_env_steps_per_second": statistics.median(rates),
                               "median_env_steps_per_cpu_second": statistics.median(cpu),
                               "runs": rates}
        row["speedup"] = (row["batched"]["median_env_steps_per_second"]
                          / row["pettingzoo"]["median_env_steps_per_second"])
        summary[str(worlds)] = row
        print(f"worlds={worlds}: pettingzoo {row['pettingzoo']['median_env_steps_per_second']:.0f}"
              f", batched {row['batched']['median_env_steps_per_second']:.0f} env-steps/s "
              f"(median of {a.repeats}): {row['speedup']:.1f}x", flush=True)
    if a.json:
        a.json.write_text(json.dumps({"summary": summary, "runs": runs, "critic": a.critic,
                                      "cpus": os.cpu_count()}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
