"""Does the strong prey beat every built-in prey against every scripted controller?

Runs ``hunting_env.baselines.strong_prey.InterceptionPrey`` and every built-in scripted prey
model against every scripted controller preset (the registered controllers with a tracking law:
``hunting_env.registry.controllers``, ``baselines.controllers.preset_params``) on
paired seeds (every prey of a cell meets the same worlds: episode b is seeded ``seed + b``), on
the scenarios ``random``
(vp = 2 m/s, vp/vi ≈ 0.67), ``random-fast``, ``chase-fast`` and ``random-n3-fast``
(vp/vi = 0.9), and prints per cell the enclosure rate and the mean survival time (s; an episode
never enclosed counts as its full length, max_cycles · dt) of the strong prey and of the
strongest built-in prey of that cell (lowest enclosure rate, then longest survival), with the
paired difference of survival (strong − best built-in) and its 95 % bootstrap interval, and
whether the strong prey beats every built-in prey there (enclosure rate ≤ every built-in's and
survival ≥ every built-in's, at least one strictly).

    python benchmarks/strong_prey_check.py              # 100 seeds 7000–7099, ~5 min, 2 cores
    python benchmarks/strong_prey_check.py --smoke      # 20 seeds, 2 controllers
    python benchmarks/strong_prey_check.py --episodes 300 --json out/strong_prey.json

Held-out seeds: 7000 on (the project's held-out range); nothing in the strong prey was chosen
by looking at these runs.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from hunting_env.baselines.controllers import preset_params
from hunting_env.baselines.evaluate import run_episodes, scenario_config
from hunting_env.baselines.strong_prey import make_strong_prey

from hunting_env import registry
from hunting_env.core.config import PREY_MODELS

PRESETS = {name: registry.controllers.entry(name).meta
           for name in registry.controllers.builtin_names()
           if "tracking" in registry.controllers.entry(name).meta}
"""The scripted controller presets by name: their tracking law and avoidance rule."""

SCENARIOS = ("random", "random-fast", "chase-fast", "random-n3-fast")
STRONG = "interception"


def survival(records: list[dict], episode_s: float) -> np.ndarray:
    """Per episode, the time to enclosure (s), or the episode length when never enclosed."""
    t = np.array([r["time_to_enclose"] if r["enclosed"] else np.nan for r in records], float)
    return np.where(np.isfinite(t), t, episode_s)


def compare(strong: dict, builtin: dict[str, dict], best: str) -> str:
    """'yes': no built-in prey has a lower enclosure rate or a longer mean survival than the
    strong prey, and the strongest built-in is strictly worse on one of them; 'tie': no
    built-in is better and the strongest equals it on both; else 'NO (…)' naming the built-in
    prey that do better and on what."""
    enc, surv = strong["enclosed"].mean(), strong["survival"].mean()
    better = [f"{k}: {'enc' if v['enclosed'].mean() < enc else 'surv'}"
              for k, v in builtin.items()
              if v["enclosed"].mean() < enc or v["survival"].mean() > surv]
    if better:
        return "NO (" + ", ".join(better) + ")"
    b = builtin[best]
    return "tie" if b["enclosed"].mean() == enc and b["survival"].mean() == surv else "yes"


def paired_interval(diff: np.ndarray, resamples: int = 2000, seed: int = 0
                    ) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the mean of paired differences ``diff``."""
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, diff.size, size=(resamples, diff.size))
    means = diff[idx].mean(axis=1)
    return float(np.quantile(means, 0.025)), float(np.quantile(means, 0.975))


def run_cell(scenario: str, controller: str, prey: list[str], episodes: int, seed: int
             ) -> dict[str, dict]:
    cfg = scenario_config(scenario).replace(controller=preset_params(**PRESETS[controller]))
    episode_s = cfg.max_cycles * cfg.dt
    out = {}
    for name in prey:
        if name == STRONG:
            batch = run_episodes(cfg, episodes, seed, prey_policy=make_strong_prey(cfg))
        else:
            batch = run_episodes(cfg.replace(prey=name), episodes, seed)
        enclosed = np.array([r["enclosed"] for r in batch.records], bool)
        out[name] = {"enclosed": enclosed, "survival": survival(batch.records, episode_s)}
    return out


def table_row(row: dict) -> str:
    """One markdown row of the printed table (enclosure rates to 3 decimals: 1 in 300 shows)."""
    lo, hi = row["diff_ci"]
    return (f"| {row['scenario']} | {row['controller']} | {row['strong_enclosure']:.3f} | "
            f"{row['strong_survival']:.1f} | {row['best_builtin']} | "
            f"{row['builtin_enclosure']:.3f} | {row['builtin_survival']:.1f} | "
            f"{row['diff_survival']:+.1f} [{lo:+.1f}, {hi:+.1f}] | {row['verdict']} |")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=7000)
    p.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    p.add_argument("--controllers", nargs="+", default=list(PRESETS))
    p.add_argument("--prey", nargs="+", default=list(PREY_MODELS),
                   help="built-in prey to compare with")
    p.add_argument("--smoke", action="store_true",
                   help="20 seeds, controllers deviated and collision_course")
    p.add_argument("--json", type=Path, default=None, help="write the table as JSON here")
    a = p.parse_args(argv)
    if a.smoke:
        a.episodes, a.controllers = 20, ["deviated", "collision_course"]
    t0 = time.perf_counter()
    rows = []
    print(f"seeds {a.seed}–{a.seed + a.episodes - 1}; survival in s (never enclosed = episode "
          "length); diff = paired survival difference strong − best built-in [95 % bootstrap]")
    print("| scenario | controller | strong enc | strong surv | best built-in | its enc | "
          "its surv | diff surv [CI] | beats all |")
    print("|---|---|---|---|---|---|---|---|---|")
    for scen in a.scenarios:
        for ctrl in a.controllers:
            res = run_cell(scen, ctrl, [STRONG, *a.prey], a.episodes, a.seed)
            s = res[STRONG]
            builtin = {k: v for k, v in res.items() if k != STRONG}
            best = min(builtin, key=lambda k: (builtin[k]["enclosed"].mean(),
                                               -builtin[k]["survival"].mean()))
            b = builtin[best]
            diff = s["survival"] - b["survival"]
            lo, hi = paired_interval(diff)
            verdict = compare(s, builtin, best)
            row = {"scenario": scen, "controller": ctrl,
                   "strong_enclosure": float(s["enclosed"].mean()),
                   "strong_survival": float(s["survival"].mean()),
                   "best_builtin": best, "builtin_enclosure": float(b["enclosed"].mean()),
                   "builtin_survival": float(b["survival"].mean()),
                   "diff_survival": float(diff.mean()), "diff_ci": [lo, hi],
                   "verdict": verdict,
                   "all": {k: [float(v["enclosed"].mean()), float(v["survival"].mean())]
                           for k, v in res.items()}}
            rows.append(row)
            print(table_row(row), flush=True)
    wall = time.perf_counter() - t0
    print(f"\n{sum(r['verdict'] == 'yes' for r in rows)}/{len(rows)} cells beaten, "
          f"{sum(r['verdict'] == 'tie' for r in rows)} tied; {wall:.0f} s")
    if a.json is not None:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({"episodes": a.episodes, "seed": a.seed, "wall_s": wall,
                                      "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
