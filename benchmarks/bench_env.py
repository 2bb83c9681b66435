"""hunting_env against its anchors, measured side by side in one run.

The same work on both sides: 4 robots/adversaries, 1 prey, 2 obstacles, random continuous
actions for every agent (the prey is an agent here, as in ``simple_tag``), pre-drawn outside
the timed loops.

1. PettingZoo parallel step, one env: ``hunting_v1.parallel_env`` vs MPE2 ``simple_tag_v3``.
2. Vectorized step at B = 4096: ``hunting_env.vector.HuntingBatchEnv`` (and the registered
   ``Predators-v1`` vector entry point with a straight scripted prey) vs VMAS ``simple_tag`` on
   the CPU.
3. ``render_mode="rgb_array"`` step + render at 700 × 700: ours vs MPE2.

Needs the anchors (``pip install -e ".[bench]"``; torch first, ``pip install torch==2.13.0``)::

    python benchmarks/bench_env.py --seconds 5 --json benchmarks/results_env.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import anchors  # noqa: E402  (benchmarks/anchors.py: the MPE2 and VMAS measurements)

from hunting_env import hunting_v1  # noqa: E402
from hunting_env.vector import HuntingBatchEnv  # noqa: E402

WORK = dict(scenario="random", n_obstacles=2, n_robots=4, max_cycles=10**9)


def _timed(step, seconds: float, check_every: int = 64) -> float:
    """Iterations/s of ``step(k)`` over at least ``seconds`` of wall time."""
    for k in range(20):
        step(k)
    n, t0 = 0, time.perf_counter()
    while True:
        for _ in range(check_every):
            step(n)
            n += 1
        if time.perf_counter() - t0 >= seconds:
            return n / (time.perf_counter() - t0)


def ours_parallel(seconds: float, render: bool = False) -> float:
    """Env-steps/s (or step+render frames/s) of one PettingZoo parallel env."""
    env = hunting_v1.parallel_env(prey="agent", render_mode="rgb_array" if render else None,
                                  **WORK)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    pool = [{a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.possible_agents}
            for _ in range(1024)]

    def step(k: int) -> None:
        if not env.agents:
            env.reset()
        env.step(pool[k % 1024])
        if render:
            env.render()

    return _timed(step, seconds)


def ours_batch(seconds: float, num_envs: int) -> float:
    """Env-steps/s of the batched env (robots and prey driven by random actions)."""
    env = HuntingBatchEnv(num_envs=num_envs, prey="agent", **WORK)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    robots = rng.uniform(-1, 1, (8, num_envs, 4, 2)).astype(np.float32)
    prey = rng.uniform(-1, 1, (8, num_envs, 2)).astype(np.float32)
    return num_envs * _timed(lambda k: env.step(robots[k % 8], prey[k % 8]), seconds, 4)


def ours_gym_vector(seconds: float, num_envs: int) -> float:
    """Env-steps/s of ``gym.make_vec('hunting_env/Predators-v1', vector_entry_point)``."""
    import gymnasium as gym

    env = gym.make_vec("hunting_env/Predators-v1", num_envs=num_envs,
                       vectorization_mode="vector_entry_point", prey="straight",
                       scenario="random", n_obstacles=2)
    env.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (8,) + env.action_space.shape)
    acts = acts.astype(np.float32)
    return num_envs * _timed(lambda k: env.step(acts[k % 8]), seconds, 4)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="timing per measurement (s)")
    ap.add_argument("--num-envs", type=int, default=4096)
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    s, b = args.seconds, args.num_envs
    rows: list[tuple[str, float, float, str]] = []

    def add(name: str, ours: float, anchor: float, target: str) -> None:
        rows.append((name, ours, anchor, target))
        print(f"| {name} | {ours:,.0f} | {anchor:,.0f} | {ours / anchor:.1f}× | {target} |",
              flush=True)

    print("| measurement | hunting_env | anchor | ratio | target |\n|---|---:|---:|---:|---|")
    add("PettingZoo parallel step, 1 env (steps/s) vs MPE2 simple_tag_v3",
        ours_parallel(s), anchors.mpe2_parallel_steps_per_s(s), "≥ 5×")
    vmas = anchors.vmas_steps_per_s(num_envs=b, seconds=s)
    add(f"batched step, B={b} (env-steps/s) vs VMAS simple_tag CPU", ours_batch(s, b), vmas,
        "≥ 10×")
    add(f"Predators-v1 make_vec, B={b}, straight prey (env-steps/s) vs VMAS",
        ours_gym_vector(s, b), vmas, "—")
    add("rgb_array step+render 700×700 (frames/s) vs MPE2", ours_parallel(s, render=True),
        anchors.mpe2_step_render_per_s(s), "≥ 2×")
    if args.json:
        Path(args.json).write_text(json.dumps(
            [{"measurement": n, "hunting_env": o, "anchor": a, "ratio": o / a, "target": t}
             for n, o, a, t in rows], indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
