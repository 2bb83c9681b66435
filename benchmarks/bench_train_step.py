"""The prey-training env step as training runs it: after the policy's forward pass.

``hunting-env train prey`` spends its env time in ``PreySB3VecEnv.step_wait`` (64 worlds, the
paper's controller for the robots), and between two env steps SB3 runs the policy: the env's
code and data are cold by then, so a step costs more than in a tight loop of steps. This script
rebuilds that loop — the training's own env and model (``hunting_env.train.prey.make_env`` and
``hunting_env.train.models.make_model`` on the default ``PreyArgs``: PPO, ``--net-arch 64 64``,
one torch thread), the policy's forward pass before every step — and times each ``step_wait``
alone, split by how many worlds ended in it (an episode's end adds the record, the world's
reset and its infos)::

    python benchmarks/bench_train_step.py --steps 3072 --json benchmarks/results_train_step.json
    python benchmarks/bench_train_step.py --hot     # the same steps back to back, no policy
    python benchmarks/bench_train_step.py --kernels # also the compiled kernels' share of a step
    python benchmarks/bench_train_step.py --controller-process  # as train prey --controller-process
    python benchmarks/bench_train_step.py --smoke   # a fraction of a second: does it still run?

The figure training itself reports is ``timing.json``'s ``env_step_seconds`` (the same
``step_wait`` time, summed); this one says where in the step it goes.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np


def run(steps: int, warmup: int, hot: bool, seed: int = 0, kernels: bool = False,
        controller_process: bool = False) -> dict:
    """Per-step ``step_wait`` times (µs) of ``steps`` steps after ``warmup`` untimed ones; with
    ``kernels`` also the time of the compiled kernels in each (``bench_env.KernelClock``); with
    ``controller_process`` the robots' controller runs in a second process (``train prey
    --controller-process``; the timing starts once it takes jobs)."""
    import dataclasses

    import torch
    from hunting_env.train.models import make_model
    from hunting_env.train.prey import PreyArgs, make_env

    # The training's own env and model (its defaults: PPO, --net-arch 64 64, one torch thread)
    args = dataclasses.replace(PreyArgs(), seed=seed, tensorboard=False,
                               controller_process=controller_process)
    env = make_env(args, seed, None)
    worker = env.batch.sim.controller_worker
    if worker is not None:
        assert worker.wait_ready(120.0), "the controller process failed to start"
    policy = make_model(args, env, Path(".")).policy  # run_dir: only for TensorBoard (off)
    rng = np.random.default_rng(seed)
    obs = env.reset()
    clock = None
    if kernels:
        from bench_env import KernelClock  # this script's folder is on sys.path

        clock = KernelClock()
    times, ended, in_kernels = [], [], []
    for k in range(warmup + steps):
        if hot:
            actions = rng.uniform(-1.0, 1.0, (env.num_envs, 2)).astype(np.float32)
        else:
            with torch.no_grad():
                actions, _, _ = policy(torch.as_tensor(obs))
            actions = np.clip(actions.numpy(), -1.0, 1.0)
        k0 = clock.seconds if clock else 0.0
        t0 = time.perf_counter()
        env.step_async(actions)
        obs, _, dones, _ = env.step_wait()
        dt = time.perf_counter() - t0
        if k >= warmup:
            times.append(dt * 1e6)
            ended.append(int(np.count_nonzero(dones)))
            if clock:
                in_kernels.append((clock.seconds - k0) * 1e6)
    if worker is not None:
        assert not worker.failed, "the controller process failed"
    env.close()
    t, e = np.array(times), np.array(ended)
    out = {"steps": steps, "num_envs": env.num_envs, "hot": hot,
           "controller_process": controller_process, "mean_us": float(t.mean()),
           "median_us": float(np.median(t)), "ended_per_step": float(e.mean()), "by_ended": {}}
    if clock:
        out["kernels_mean_us"] = float(np.mean(in_kernels))
    for n in range(3):
        sel = t[e == n] if n < 2 else t[e >= n]
        if sel.size:
            out["by_ended"][f"{n}+" if n == 2 else str(n)] = {
                "steps": int(sel.size), "median_us": float(np.median(sel))}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=3072, help="timed steps (3072: 196,608 "
                    "samples of 64 worlds, a default `train prey` run)")
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--hot", action="store_true", help="no policy between steps (warm caches)")
    ap.add_argument("--kernels", action="store_true",
                    help="also time the compiled kernels inside each step")
    ap.add_argument("--controller-process", action="store_true",
                    help="the robots' controller in a second process (train prey's flag)")
    ap.add_argument("--smoke", action="store_true", help="a few steps, to check it runs")
    ap.add_argument("--json", default="", help="also write the figures to this file")
    args = ap.parse_args()
    steps, warmup = (20, 5) if args.smoke else (args.steps, args.warmup)
    out = run(steps, warmup, args.hot, kernels=args.kernels,
              controller_process=args.controller_process)
    where = "back to back" if args.hot else "after the policy's forward pass"
    if args.controller_process:
        where += ", the controller in a second process"
    print(f"PreySB3VecEnv ({out['num_envs']} worlds) step_wait, {where}: mean "
          f"{out['mean_us']:.0f} µs, median {out['median_us']:.0f} µs over {steps} steps, "
          f"{out['ended_per_step']:.2f} ended worlds a step")
    for n, row in out["by_ended"].items():
        print(f"  {n} world(s) ended: {row['steps']} steps, median {row['median_us']:.0f} µs")
    if "kernels_mean_us" in out:
        print(f"  the compiled kernels: {out['kernels_mean_us']:.0f} µs of a step on average "
              f"({out['kernels_mean_us'] / out['mean_us']:.0%})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
