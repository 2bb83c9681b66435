"""Wall time of ``hunting-env evaluate``'s default main job (the project's main job).

The default matrix (4 controllers × every scripted prey × paper and random scenarios) with
``--episodes`` per combination, no plots or GIF (those are the same work whatever the speed of
the simulation), in a fresh process. ``--against DIR`` times another checkout of the project in
the same way, alternated with this one (e.g. the commit before the compiled laws), to give the
speed-up on the same machine::

    python benchmarks/bench_evaluate.py --episodes 100 --repeats 3 --against ../main
    python benchmarks/bench_evaluate.py --smoke     # 2 episodes of one combination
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

ROOT = Path(__file__).resolve().parents[1]
_JOB = """
import sys, time
from hunting_env.baselines.evaluate import evaluate
kw = dict(episodes={episodes}, out=None, gif=False, plots=False, progress=False)
if {smoke}:
    kw.update(predators=["deviated"], prey=["apollonius"], scenarios=["random"])
t0 = time.perf_counter()
evaluate(**kw)
print(time.perf_counter() - t0)
"""


def run(root: Path, episodes: int, smoke: bool) -> dict[str, float]:
    """Seconds of one evaluate() call in a fresh process with ``root`` first on the path."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _JOB.format(episodes=episodes, smoke=smoke)],
                         env=env, cwd=root, check=True, capture_output=True, text=True).stdout
    return {"evaluate_s": float(out.split()[-1]), "process_s": time.perf_counter() - t0,
            "load": load}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=100, help="per combination (default 100)")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--against", type=Path, help="another checkout to time the same way")
    ap.add_argument("--smoke", action="store_true", help="one combination, 2 episodes")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    if args.smoke:
        args.episodes, args.repeats = 2, 1
    sides = {"this checkout": ROOT}
    if args.against:
        sides["against " + str(args.against)] = args.against.resolve()
    runs: dict[str, list[dict[str, float]]] = {k: [] for k in sides}
    for _ in range(args.repeats):
        for label, root in sides.items():
            runs[label].append(run(root, args.episodes, args.smoke))
    med = {k: statistics.median(r["evaluate_s"] for r in v) for k, v in runs.items()}
    for label, t in med.items():
        loads = [r["load"] for r in runs[label]]
        print(f"evaluate(), default matrix, {args.episodes} episodes/combination, {label}: "
              f"{t:.1f} s (median of {args.repeats}; load {min(loads):.1f}–{max(loads):.1f})")
    if args.against:
        ours, other = med["this checkout"], med["against " + str(args.against)]
        print(f"speed-up: {other / ours:.1f}×")
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
