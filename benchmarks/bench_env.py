"""hunting_env against its anchors (MPE2 and VMAS ``simple_tag``), side by side.

The same work on both sides: 4 robots/adversaries, 1 prey, 2 obstacles. What a user runs:

- ``pz_actions``: PettingZoo ``hunting_v2.parallel_env``, 1 env, given random actions for
  every agent (the prey is an agent) — vs MPE2 ``simple_tag`` parallel env;
- ``batch_actions``: ``HuntingBatchEnv``, B envs, given random actions — vs VMAS
  ``simple_tag`` on the CPU, B envs;
- ``predators_vec``: ``gym.make_vec("hunting_env/Predators-v2")``, B envs, its default smart
  prey (Apollonius) in the step — vs VMAS;
- ``prey_escape_single``: ``gym.make("hunting_env/PreyEscape-v2")``, the paper's controller
  driving 4 robots in the step — vs MPE2;
- ``prey_escape_vec``: ``gym.make_vec("hunting_env/PreyEscape-v2")``, B envs — vs VMAS;
- ``render``: ``rgb_array`` step + render at 700 × 700, 1 env — vs MPE2 step + render.

Every figure is measured in its own process (torch's worker threads keep spinning after VMAS
returns and slow whatever runs next in the same process), the two sides alternated, each
``--repeats`` times; the table gives medians and the 1-minute load average seen by the runs
(this machine is shared: compare ratios from quiet runs). Episodes reset when they end.

Needs the anchors (``pip install torch==2.13.0 && pip install -e ".[bench]"``)::

    python benchmarks/bench_env.py --seconds 5 --repeats 3 --json benchmarks/results_env.json
    python benchmarks/bench_env.py --smoke    # every measurement, a fraction of a second each
    python benchmarks/bench_env.py --threads 2 --only batch_actions predators_vec prey_escape_vec \
        --json benchmarks/results_env_threads2.json   # ours on 2 threads (set_num_threads)

``--kernels`` also times the compiled kernels inside our batched rows' steps (physics, events,
observations, the controller, the scripted prey: ``hunting_env.core.threads.run_*``) and prints
the rate those kernels alone would allow — the ceiling of a row with no Python around its
kernels::

    python benchmarks/bench_env.py --kernels --only batch_actions predators_vec prey_escape_vec

Without the anchors installed, our side still runs and the anchor side is skipped with a
message. ``--one NAME`` runs one measurement in this process and prints its rate as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
HERE = Path(__file__).resolve().parent
WORK = dict(scenario="random", n_obstacles=2, n_robots=4)

PAIRS = (
    ("pz_actions", "mpe2", "PettingZoo env, given actions (steps/s) vs MPE2 simple_tag", "≥ 5×"),
    ("batch_actions", "vmas", "batch B={b}, given actions (env-steps/s) vs VMAS simple_tag CPU",
     "≥ 10×"),
    ("predators_vec", "vmas", "Predators-v2 vector B={b}, default Apollonius prey vs VMAS",
     "≥ 5×"),
    ("prey_escape_single", "mpe2", "PreyEscape-v2 single env (paper controller in the step) vs "
     "MPE2", "≥ 5×"),
    ("prey_escape_vec", "vmas", "PreyEscape-v2 vector B={b} vs VMAS", "≥ 10×"),
    ("render", "mpe2_render", "rgb_array step+render 700×700 (frames/s) vs MPE2", "≥ 2×"),
)
ANCHORS = ("mpe2", "mpe2_render", "vmas")


class KernelClock:
    """Adds up the wall time spent in the compiled kernels of a step — physics, events,
    observations, the paper's controller, the scripted prey: every dispatcher the simulator
    calls them through (``hunting_env.core.threads.run_*``, looked up at each call; installed
    after ``set_num_threads``, which rebinds them)."""

    def __init__(self) -> None:
        from hunting_env.core import threads

        self.seconds = 0.0
        self.per_iteration: float | None = None  # of the last ``_timed`` run (s)
        for name in threads._RUNNERS:  # every run_* the simulator calls
            setattr(threads, name, self._timed(getattr(threads, name)))

    def _timed(self, kernel: Callable) -> Callable:
        def run(*args: object) -> None:
            t0 = time.perf_counter()
            kernel(*args)
            self.seconds += time.perf_counter() - t0

        return run


_CLOCK: KernelClock | None = None  # --kernels: installed by the measurement's process


def _timed(step: Callable[[int], object], seconds: float, check_every: int = 64) -> float:
    """Iterations/s of ``step(k)`` over at least ``seconds`` of wall time (after a warm-up)."""
    for k in range(20):
        step(k)
    n, t0 = 0, time.perf_counter()
    k0 = _CLOCK.seconds if _CLOCK else 0.0
    while True:
        for _ in range(check_every):
            step(n)
            n += 1
        if time.perf_counter() - t0 >= seconds:
            if _CLOCK:
                _CLOCK.per_iteration = (_CLOCK.seconds - k0) / n
            return n / (time.perf_counter() - t0)


# -- our side -----------------------------------------------------------------------------------
def pz_actions(seconds: float, num_envs: int, render: bool = False) -> float:
    from hunting_env import hunting_v2

    env = hunting_v2.parallel_env(prey="agent", render_mode="rgb_array" if render else None,
                                  max_cycles=10**9, **WORK)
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

    return _timed(step, seconds, 16 if render else 64)


def render(seconds: float, num_envs: int) -> float:
    return pz_actions(seconds, num_envs, render=True)


def batch_actions(seconds: float, num_envs: int) -> float:
    from hunting_env.envs.batch import HuntingBatchEnv

    env = HuntingBatchEnv(num_envs=num_envs, prey="agent", max_cycles=10**9, **WORK)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    robots = rng.uniform(-1, 1, (8, num_envs, 4, 2)).astype(np.float32)
    prey = rng.uniform(-1, 1, (8, num_envs, 2)).astype(np.float32)
    return num_envs * _timed(lambda k: env.step(robots[k % 8], prey[k % 8]), seconds, 4)


def _gym_vec(env_id: str, seconds: float, num_envs: int) -> float:
    import gymnasium as gym

    import hunting_env  # noqa: F401  (registers the ids)

    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                       **WORK)
    env.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (8,) + env.action_space.shape)
    acts = acts.astype(np.float32)
    return num_envs * _timed(lambda k: env.step(acts[k % 8]), seconds, 4)


def predators_vec(seconds: float, num_envs: int) -> float:
    return _gym_vec("hunting_env/Predators-v2", seconds, num_envs)


def prey_escape_vec(seconds: float, num_envs: int) -> float:
    return _gym_vec("hunting_env/PreyEscape-v2", seconds, num_envs)


def prey_escape_single(seconds: float, num_envs: int) -> float:
    import gymnasium as gym

    import hunting_env  # noqa: F401

    env = gym.make("hunting_env/PreyEscape-v2", **WORK)
    env.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (1024, 2)).astype(np.float32)

    def step(k: int) -> None:
        _, _, terminated, truncated, _ = env.step(acts[k % 1024])
        if terminated or truncated:
            env.reset()

    return _timed(step, seconds)


# -- anchors (benchmarks/anchors.py) ------------------------------------------------------------
def mpe2(seconds: float, num_envs: int) -> float:
    import anchors

    return anchors.mpe2_parallel_steps_per_s(seconds)


def mpe2_render(seconds: float, num_envs: int) -> float:
    import anchors

    return anchors.mpe2_step_render_per_s(seconds)


def vmas(seconds: float, num_envs: int) -> float:
    import anchors

    return anchors.vmas_steps_per_s(num_envs=num_envs, seconds=seconds)


MEASUREMENTS: dict[str, Callable[[float, int], float]] = {
    f.__name__: f for f in (pz_actions, batch_actions, predators_vec, prey_escape_single,
                            prey_escape_vec, render, mpe2, mpe2_render, vmas)}


def anchors_missing() -> str | None:
    """Why the anchors cannot run here (None when mpe2 and vmas import)."""
    sys.path.insert(0, str(HERE))
    try:
        import anchors

        anchors.simple_tag_module()
        import vmas  # noqa: F401
    except ImportError as e:
        return f"{e} (install the anchors: pip install -e \".[bench]\")"
    return None


KERNEL_ROWS = ("batch_actions", "predators_vec", "prey_escape_vec")
"""Our batched rows, whose kernels ``--kernels`` times (each kernel runs once a step over every
world; the wrappers add well under 1 µs a step)."""


def run_one(name: str, seconds: float, num_envs: int, threads: int = 1,
            kernels: bool = False) -> dict[str, float]:
    """One measurement in a fresh process: {rate, load (1-min average at its start)}, and with
    ``kernels`` (our vector rows) ``kernel_rate``: the rate of the step's kernels alone."""
    load = os.getloadavg()[0]
    cmd = [sys.executable, str(Path(__file__).resolve()), "--one", name, "--seconds",
           str(seconds), "--num-envs", str(num_envs), "--threads", str(threads)]
    if kernels and name in KERNEL_ROWS:
        cmd.append("--kernels")
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return {**json.loads(out.strip().splitlines()[-1]), "load": load}


def main(argv: list[str] | None = None) -> int:
    global _CLOCK
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="timing per measurement (s)")
    ap.add_argument("--num-envs", type=int, default=4096)
    ap.add_argument("--repeats", type=int, default=3, help="runs of each side (medians)")
    ap.add_argument("--smoke", action="store_true",
                    help="every measurement once, 0.05 s, B=64: checks that they all run")
    ap.add_argument("--only", nargs="+", choices=[p[0] for p in PAIRS],
                    help="run only these rows")
    ap.add_argument("--threads", type=int, default=1,
                    help="our side on this many threads (hunting_env.set_num_threads; the "
                         "anchors keep their own: torch uses every core)")
    ap.add_argument("--kernels", action="store_true",
                    help="also time the compiled kernels in our vector rows' steps and print "
                         "the rate they alone allow (the ceiling with no Python around them)")
    ap.add_argument("--one", choices=sorted(MEASUREMENTS), help=argparse.SUPPRESS)
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    if args.one:
        sys.path.insert(0, str(HERE))
        if args.one not in ANCHORS:
            import hunting_env

            hunting_env.set_num_threads(args.threads)
        if args.kernels:
            _CLOCK = KernelClock()
        out = {"rate": MEASUREMENTS[args.one](args.seconds, args.num_envs)}
        if _CLOCK and _CLOCK.per_iteration:
            out["kernel_rate"] = args.num_envs / _CLOCK.per_iteration
        print(json.dumps(out))
        return 0
    if args.smoke:
        args.seconds, args.num_envs, args.repeats = 0.05, 64, 1
    pairs = [p for p in PAIRS if not args.only or p[0] in args.only]
    missing = anchors_missing()
    if missing:
        print(f"anchor side skipped: {missing}", flush=True)
    runs: dict[str, list[dict[str, float]]] = {}
    for _ in range(args.repeats):  # alternate: ours, its anchor, ours, its anchor, ...
        for ours, anchor, _, _ in pairs:
            for name in (ours, None if missing else anchor):
                if name is not None and not (args.smoke and name in runs):
                    runs.setdefault(name, []).append(run_one(name, args.seconds,
                                                             args.num_envs, args.threads,
                                                             args.kernels))
    rows = []
    print("\n| what a user runs | hunting_env | anchor | ratio | goal | load |\n"
          "|---|---:|---:|---:|---|---|")
    for ours, anchor, label, goal in pairs:
        o = statistics.median(r["rate"] for r in runs[ours])
        a = statistics.median(r["rate"] for r in runs[anchor]) if anchor in runs else None
        loads = [r["load"] for r in runs[ours] + runs.get(anchor, [])]
        load = f"{min(loads):.1f}–{max(loads):.1f}"
        text = label.format(b=args.num_envs)
        if args.threads > 1:
            text = f"{text} (ours on {args.threads} threads)"
        ratio = f"{o / a:.1f}×" if a else "—"
        print(f"| {text} | {o:,.0f} | {'skipped' if a is None else f'{a:,.0f}'} | {ratio} | "
              f"{goal} | {load} |", flush=True)
        rows.append({"measurement": text, "name": ours, "hunting_env": o, "anchor_name": anchor,
                     "anchor": a, "ratio": None if a is None else o / a, "goal": goal,
                     "threads": args.threads,
                     "load_1min": loads, "runs": runs[ours], "anchor_runs": runs.get(anchor)})
    print(f"\n{args.repeats} run(s) of {args.seconds:g} s per side, medians; load = 1-minute "
          f"load average on {os.cpu_count()} cores at the start of the runs.")
    ceilings = [r for r in rows if r["runs"] and "kernel_rate" in r["runs"][0]]
    if ceilings:
        print("\nThe same steps' compiled kernels alone (timed inside the runs above, medians): "
              "the rate with no Python around them")
        for r in ceilings:
            k = statistics.median(x["kernel_rate"] for x in r["runs"])
            r["kernel_rate"] = k
            share = r["hunting_env"] / k
            vs = f", {k / r['anchor']:.1f}× the anchor" if r["anchor"] else ""
            print(f"- {r['measurement']}: {k:,.0f}{vs} (the kernels take {share:.0%} of the "
                  "step)", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
