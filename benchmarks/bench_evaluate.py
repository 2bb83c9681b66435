"""Wall time of ``hunting-env evaluate``'s main job, this checkout against another one.

``--matrix v0`` (default) times v0's default main job on both sides: 4 controllers (deviated,
deviated-paper, pure, collision_course) × the 6 scripted prey of v0 × the paper and random
scenarios, ``--episodes`` per combination — the same work on both sides (v1's own default
matrix has other cells). ``--matrix default`` times each checkout's own default job instead.
No plots or GIF (the same work whatever the speed of the simulation), each run in a fresh
process with the checkout first on the path. ``--against DIR`` times another checkout (of
either layout: v0's top-level ``baselines`` or the installed ``hunting_env.baselines``),
alternated with this one, to give the speed-up on the same machine::

    python benchmarks/bench_evaluate.py --episodes 100 --repeats 3 --against ../v0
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
from pathlib import Path
root = Path.cwd()
# an editable install of another checkout must not supply hunting_env.baselines: drop the
# editable finders, import hunting_env from this root, and find its baselines/ and train/ here
sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in type(f).__module__.lower()
                    and "editable" not in getattr(f, "__name__", "").lower()]
evaluate_code = [root / "baselines" / "evaluate.py",  # a package since issue 27:
                 root / "baselines" / "evaluate" / "__init__.py"]
if any(p.exists() for p in evaluate_code) and "hunting_env.baselines" in (
        root / "pyproject.toml").read_text():
    import hunting_env
    hunting_env.__path__.append(str(root))
    from hunting_env.baselines.evaluate import evaluate
else:  # v0's layout: its baselines/ was a top-level package
    import importlib
    evaluate = importlib.import_module("baselines.evaluate").evaluate
assert Path(sys.modules[evaluate.__module__].__file__).resolve().is_relative_to(root)
kw = dict(episodes={episodes}, out=None, gif=False, plots=False, progress=False)
if {v0}:
    kw.update(predators=["deviated", "deviated-paper", "pure", "collision_course"],
              prey=["straight", "sinusoid", "turn", "apollonius", "repulsive", "gap"],
              scenarios=["paper", "random"])
if {smoke}:
    kw.update(predators=["deviated"], prey=["apollonius"], scenarios=["random"])
t0 = time.perf_counter()
evaluate(**kw)
print(time.perf_counter() - t0)
"""

def run(root: Path, episodes: int, smoke: bool, v0: bool = True) -> dict[str, float]:
    """Seconds of one evaluate() call in a fresh process with ``root`` first on the path."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _JOB.format(episodes=episodes, smoke=smoke, v0=v0)],
                         env=env, cwd=root, check=True, capture_output=True, text=True).stdout
    return {"evaluate_s": float(out.split()[-1]), "process_s": time.perf_counter() - t0,
            "load": load}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=100, help="per combination (default 100)")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--against", type=Path, help="another checkout to time the same way")
    ap.add_argument("--matrix", choices=("v0", "default"), default="v0",
                    help="v0: v0's default matrix on both sides (the same work); default: "
                         "each checkout's own default job")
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
            runs[label].append(run(root, args.episodes, args.smoke, args.matrix == "v0"))
    med = {k: statistics.median(r["evaluate_s"] for r in v) for k, v in runs.items()}
    for label, t in med.items():
        loads = [r["load"] for r in runs[label]]
        print(f"evaluate(), {args.matrix} matrix, {args.episodes} episodes/combination, {label}: "
              f"{t:.1f} s (median of {args.repeats}; load {min(loads):.1f}–{max(loads):.1f})")
    if args.against:
        ours, other = med["this checkout"], med["against " + str(args.against)]
        print(f"speed-up: {other / ours:.1f}×")
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
