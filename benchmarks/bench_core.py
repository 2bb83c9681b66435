"""Core throughput: environment-steps/s and robot-steps/s of ``HuntingSim``.

N = 4 robots, 2 obstacles (random scenario), B = 1, 64, 1024, 4096 environments:

- ``actions``: given robot actions (random, pre-drawn) and the straight prey;
- ``controller``: the paper's controller (robust avoidance) against the Apollonius prey.

Also the resident memory of a B = 65536 simulator, (``--profile``) where the time of the
controller step goes at B = 1 and B = 4096, and (``--cold-start``) the time of the first
``reset()`` and ``step()`` of a fresh process with an empty numba cache and again with the cache
filled (each in its own process). Episodes never end during timing (max_cycles is huge, capture
by contact only) so resets are not measured. Run by hand::

    python benchmarks/bench_core.py --seconds 3 --profile --cold-start
    python benchmarks/bench_core.py --smoke      # a fraction of a second: does it still run?
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

from hunting_env.core import HuntingSim, make_config


def _cfg(mode: str):
    prey = "straight" if mode == "actions" else "apollonius"
    return make_config(scenario="random", n_obstacles=2, n_robots=4, prey=prey,
                       max_cycles=10**9, capture="contact")


def steps_per_s(batch: int, mode: str, seconds: float) -> float:
    """Environment-steps/s of one configuration (B × steps / wall time)."""
    sim = HuntingSim(_cfg(mode), batch)
    sim.reset(seed=0)
    rng = np.random.default_rng(0)
    pool = rng.uniform(-1, 1, (8, batch, 4, 2))
    act = (lambda k: pool[k % 8]) if mode == "actions" else (lambda k: None)
    for k in range(3):
        sim.step(act(k))
    n, t0 = 0, time.perf_counter()
    while True:
        sim.step(act(n))
        n += 1
        if n % 8 == 0 and time.perf_counter() - t0 >= seconds:
            break
    return batch * n / (time.perf_counter() - t0)


def memory_mib(batch: int) -> float:
    """Peak resident memory (MiB) after building and stepping a B-env simulator once."""
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    sim = HuntingSim(_cfg("controller"), batch)
    sim.reset(seed=0)
    sim.step()
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return max(after - before, 0) / 1024.0


def profile(batch: int, steps: int = 50) -> str:
    """The 12 functions with the most own time over ``steps`` controller steps at ``batch``,
    and each one's share of the profiled time (cProfile's own overhead inflates the many small
    calls of B = 1)."""
    sim = HuntingSim(_cfg("controller"), batch)
    sim.reset(seed=0)
    sim.step()
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(steps):
        sim.step()
    prof.disable()
    out = io.StringIO()
    stats = pstats.Stats(prof, stream=out).sort_stats("tottime")
    stats.print_stats(12)
    own = stats.stats  # type: ignore[attr-defined]  # {(file, line, name): (.., .., tottime, ..)}
    total = stats.total_tt  # type: ignore[attr-defined]

    def label(func: tuple) -> str:
        return func[2] if func[0] == "~" else f"{func[2]} ({os.path.basename(func[0])})"

    top = sorted(own.items(), key=lambda kv: -kv[1][2])[:8]
    shares = ", ".join(f"{label(f)} {100 * v[2] / total:.0f} %" for f, v in top)
    return out.getvalue() + f"own-time shares: {shares}\n"


_COLD = """
import time
t0 = time.perf_counter()
from hunting_env.core import HuntingSim, make_config
t1 = time.perf_counter()
sim = HuntingSim(make_config(scenario="random", n_obstacles=2, prey="apollonius"), 1)
sim.reset(seed=0)
t2 = time.perf_counter()
sim.step()
t3 = time.perf_counter()
import numba
import hunting_env
threaded = float("nan")
if numba.config.NUMBA_NUM_THREADS >= 2:  # the first step on 2 threads: its wrappers compile
    hunting_env.set_num_threads(2)
    big = HuntingSim(sim.cfg, 64)
    big.reset(seed=0)
    t4 = time.perf_counter()
    big.step()
    threaded = time.perf_counter() - t4
print(t1 - t0, t2 - t1, t3 - t2, threaded)
"""


def cold_start() -> dict[str, dict[str, float]]:
    """Seconds of import, first reset() and first step() in fresh processes: with an empty
    numba cache (everything compiles) and then with the cache that run filled."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("no cache", "cached"):
            res = subprocess.run([sys.executable, "-c", _COLD], env=env, check=True,
                                 capture_output=True, text=True).stdout.split()
            out[label] = dict(zip(("import", "reset", "step", "threaded_step"),
                                  map(float, res), strict=True))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="timing per measurement (s)")
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 64, 1024, 4096])
    ap.add_argument("--memory-batch", type=int, default=65536)
    ap.add_argument("--profile", action="store_true", help="print profiles at B=1 and B=4096")
    ap.add_argument("--cold-start", action="store_true",
                    help="time the first reset()/step() without and with the numba cache")
    ap.add_argument("--smoke", action="store_true", help="everything once, tiny and short")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    if args.smoke:
        args.seconds, args.batches, args.memory_batch = 0.02, [1, 64], 256
    rows = []
    print("| mode | B | env-steps/s | robot-steps/s |\n|---|---:|---:|---:|")
    for mode in ("actions", "controller"):
        for b in args.batches:
            r = steps_per_s(b, mode, args.seconds)
            rows.append({"mode": mode, "batch": b, "env_steps_per_s": r,
                         "robot_steps_per_s": 4 * r})
            print(f"| {mode} | {b} | {r:,.0f} | {4 * r:,.0f} |", flush=True)
    mem = memory_mib(args.memory_batch)
    print(f"\nmemory at B={args.memory_batch}: {mem:,.0f} MiB (peak RSS increase)")
    if args.profile or args.smoke:
        for b in (1, 64) if args.smoke else (1, 4096):
            print(f"\nprofile, controller + Apollonius prey, B={b}:")
            print(profile(b, 2 if args.smoke else (2000 if b == 1 else 50)))
    cold = None
    if args.cold_start:
        cold = cold_start()
        for label, t in cold.items():
            print(f"cold start, {label}: import {t['import']:.2f} s, first reset "
                  f"{t['reset']:.2f} s, first step {t['step']:.2f} s, then the first step on 2 "
                  f"threads (B=64) {t['threaded_step']:.2f} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows, "memory_mib": mem, "memory_batch": args.memory_batch,
                       "cold_start_s": cold, "load_1min": os.getloadavg()[0]}, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
