"""Soak: 10⁷ batched env-steps with autoreset, rendering off and on; memory and counters.

A script, not a test. It steps ``HuntingBatchEnv`` (same-step partial autoreset) with given
random actions (a pre-drawn pool, so the timing is the env's) for ``--steps`` env-steps in
total (B × iterations), and records:

- resident memory (RSS, MiB, from /proc/self/statm) every ``--sample-every`` iterations: it
  must stay flat once warm (no per-step or per-episode growth);
- counters that must add up exactly: per world, the episode lengths reported in
  ``final_info["episode_length"]`` equal the steps counted since that world's last reset; the
  ended episodes' lengths plus the running episode's ``elapsed_steps`` equal the iterations;
  the sum over worlds equals the total env-steps; the episode returns in ``final_info`` equal
  the rewards summed here.

With ``--render`` the env has ``render_mode="rgb_array"`` (world 0's trail is accumulated at
every step) and a frame is drawn every ``--frame-every`` iterations (fewer frames than steps:
a frame costs ≈ 1 ms, a batched step ≈ 2 ms for 1024 worlds).

    python benchmarks/soak.py --json benchmarks/results_soak.json --plot docs/soak_rss.png
    python benchmarks/soak.py --smoke          # a fraction of a second (CI)
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

from hunting_env.envs.batch import HuntingBatchEnv  # noqa: E402

WORK = dict(scenario="random", n_robots=4, n_obstacles=2, prey="straight")
"""The soaked world: the README's given-actions benchmark setting, default max_cycles (600)."""
_PAGE_MIB = os.sysconf("SC_PAGE_SIZE") / 2**20


def rss_mib() -> float:
    """Resident set size of this process (MiB)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * _PAGE_MIB


def soak(total_steps: int, batch: int, render: bool, frame_every: int, sample_every: int,
         seed: int = 0, **overrides: Any) -> dict[str, Any]:
    """Run one soak; returns its RSS samples, counters and throughput."""
    env = HuntingBatchEnv(num_envs=batch, render_mode="rgb_array" if render else None,
                          **{**WORK, **overrides})
    n = env.n_robots
    iterations = max(1, total_steps // batch)
    pool = np.random.default_rng(seed).uniform(-1, 1, (16, batch, n, 2))
    env.reset(seed=seed)
    since_reset = np.zeros(batch, dtype=np.int64)  # our own count of each world's steps
    episodes = np.zeros(batch, dtype=np.int64)
    ended_length = np.zeros(batch, dtype=np.int64)  # sum of the ended episodes' lengths
    returns = np.zeros((batch, n))
    mismatches = {"episode_length": 0, "robot_return": 0}
    frames = 0
    samples: list[tuple[int, float, float]] = []
    t0 = time.perf_counter()
    for it in range(iterations):
        _, rew, term, trunc, infos = env.step(pool[it % len(pool)])
        since_reset += 1
        returns += rew.robot
        done = term | trunc
        if done.any():
            idx = np.flatnonzero(done)
            fin = infos["final_info"]
            mismatches["episode_length"] += int(
                (fin["episode_length"][idx] != since_reset[idx]).sum())
            mismatches["robot_return"] += int(
                (~np.isclose(fin["robot_return"][idx], returns[idx], rtol=1e-9, atol=1e-9)
                 ).any(axis=-1).sum())
            episodes[idx] += 1
            ended_length[idx] += since_reset[idx]
            since_reset[idx] = 0
            returns[idx] = 0.0
        if render and it % frame_every == 0:
            frame = env.render()
            assert frame is not None and frame.dtype == np.uint8
            frames += 1
        if it % sample_every == 0 or it == iterations - 1:
            samples.append(((it + 1) * batch, time.perf_counter() - t0, rss_mib()))
    seconds = time.perf_counter() - t0
    elapsed = np.asarray(env.sim.state.steps)
    env.close()
    counters = {
        "iterations": iterations,
        "env_steps": iterations * batch,
        "episodes_ended": int(episodes.sum()),
        "steps_in_ended_episodes": int(ended_length.sum()),
        "steps_in_running_episodes": int(elapsed.sum()),
        "running_matches_own_count": bool((elapsed == since_reset).all()),
        "per_world_sum_exact": bool((ended_length + elapsed == iterations).all()),
        "total_exact": int(ended_length.sum() + elapsed.sum()) == iterations * batch,
        "final_info_mismatches": mismatches,
        "frames": frames,
    }
    warm = [r for s, _, r in samples if s >= 0.1 * iterations * batch] or [samples[-1][2]]
    return {
        "batch": batch, "render": render, "frame_every": frame_every if render else None,
        "overrides": overrides, "seconds": round(seconds, 2),
        "env_steps_per_s": round(iterations * batch / seconds),
        "rss_mib": {"first": round(samples[0][2], 1), "warm_min": round(min(warm), 1),
                    "warm_max": round(max(warm), 1), "last": round(samples[-1][2], 1)},
        "counters": counters,
        "samples": [(s, round(t, 3), round(r, 2)) for s, t, r in samples],
    }


def _ok(run: dict[str, Any]) -> bool:
    c = run["counters"]
    return (c["per_world_sum_exact"] and c["total_exact"] and c["running_matches_own_count"]
            and not any(c["final_info_mismatches"].values()))


def _plot(runs: list[dict[str, Any]], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=130)
    for run in runs:
        s = np.array(run["samples"])
        label = (f"render on (a frame every {run['frame_every']} iterations)" if run["render"]
                 else "render off")
        ax.plot(s[:, 0] / 1e6, s[:, 2], label=f"{label}, B = {run['batch']}")
    ax.set_xlabel("env-steps (millions)")
    ax.set_ylabel("resident memory (MiB)")
    ax.set_ylim(bottom=0)
    ax.set_title("Soak: HuntingBatchEnv with autoreset, given random actions")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=float, default=1e7, help="env-steps per run (B × iterations)")
    p.add_argument("--batch", type=int, default=1024, help="worlds stepped together (B)")
    p.add_argument("--frame-every", type=int, default=100,
                   help="iterations between rendered frames when rendering")
    p.add_argument("--samples", type=int, default=100, help="RSS samples per run")
    p.add_argument("--mode", choices=("both", "off", "on"), default="both",
                   help="rendering off, on, or both runs")
    p.add_argument("--max-cycles", type=int, default=None, help="episode length limit (steps)")
    p.add_argument("--smoke", action="store_true", help="a tiny run (CI): checks, no figures")
    p.add_argument("--json", default=None, help="write the results here")
    p.add_argument("--plot", default=None, help="write the RSS figure here (PNG)")
    a = p.parse_args(argv)
    if a.smoke:
        a.steps, a.batch, a.frame_every, a.samples = 2000, 16, 10, 5
        a.max_cycles = a.max_cycles or 25  # several autoresets per world
    overrides = {} if a.max_cycles is None else {"max_cycles": a.max_cycles}
    iterations = max(1, int(a.steps) // a.batch)
    sample_every = max(1, iterations // a.samples)
    modes = {"both": (False, True), "off": (False,), "on": (True,)}[a.mode]
    runs = []
    for render in modes:
        run = soak(int(a.steps), a.batch, render, a.frame_every, sample_every, **overrides)
        runs.append(run)
        c, r = run["counters"], run["rss_mib"]
        print(f"render {'on ' if render else 'off'}: {c['env_steps']:,} env-steps in "
              f"{run['seconds']} s ({run['env_steps_per_s']:,}/s), {c['episodes_ended']:,} "
              f"episodes ended, {c['frames']} frames; RSS first {r['first']} MiB, warm "
              f"{r['warm_min']}–{r['warm_max']} MiB, last {r['last']} MiB; counters "
              f"{'exact' if _ok(run) else 'WRONG: ' + json.dumps(c)}")
    if a.json:
        meta = {"command": "python benchmarks/soak.py " + " ".join(argv or sys.argv[1:]),
                "python": platform.python_version(), "cpus": os.cpu_count(), "world": WORK}
        Path(a.json).write_text(json.dumps({"meta": meta, "runs": runs}, indent=1) + "\n")
    if a.plot and not a.smoke:
        _plot(runs, a.plot)
    return 0 if all(_ok(r) for r in runs) else 1


if __name__ == "__main__":
    raise SystemExit(main())
