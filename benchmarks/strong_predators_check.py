"""The strong scripted predator against the paper's controller in the hard cells (run by hand).

    python benchmarks/strong_predators_check.py            # 200 paired seeds per cell, 2-4 min
    python benchmarks/strong_predators_check.py --smoke    # 20 seeds, 3 cells, ~15 s
    python benchmarks/strong_predators_check.py --episodes 300 --arena --json out.json

Cells: vp/vi = 0.9 (``random-fast``, ``chase-fast``, ``random-n3-fast``), vp > vi
(``random`` with prey_speed 3.3 m/s, robots 3 m/s; ``--arena`` adds the same in a 30 m × 30 m
arena, where walls can close a gap) and the nominal speed (``random``, ``chase``), each against
the hard built-in prey (breakout, gap, jink, straight). Predators: the paper's controller
(``deviated``, robust rule — the reference), ``collision_course`` (robust rule) and ``strong``
(``hunting_env.baselines.strong_predators.SlotEncirclement``). Every predator runs the same seeds
(``--seed`` …, default 7000: held out from the project's tuning seeds), so differences are
paired: per cell the table gives each entry's enclosure rate (Wilson 95 %), its mean time to
enclose over the episodes it enclosed, its mean *survival* (time to enclose, a never-enclosed
episode counted as its whole length), and against the reference the paired difference in
enclosure and in survival with a bootstrap 95 % interval over seeds and the share of seeds it
wins (strictly shorter survival), plus its contacts (robot–robot, robot–obstacle onsets and
robot–prey contact episodes).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from hunting_env.baselines.controllers import CollisionCourse, DeviatedPursuit
from hunting_env.baselines.evaluate import (
    bootstrap_mean_interval,
    run_episodes,
    scenario_config,
    summarize,
)
from hunting_env.baselines.strong_predators import SlotEncirclement

from hunting_env.core.config import HuntingConfig

PREY = ("breakout", "gap", "jink", "straight")
FASTER_PREY = 3.3  # m/s, robots 3 m/s
ARENA = (-15.0, -15.0, 15.0, 15.0)  # m
PREDATORS = {"deviated": DeviatedPursuit, "collision_course": CollisionCourse,
             "strong": SlotEncirclement}
REFERENCE = "deviated"


def cells(arena: bool, smoke: bool) -> list[tuple[str, str, HuntingConfig]]:
    """(cell label, prey, config) of every cell run."""
    with warnings.catch_warnings():  # vp > vi: the config warns that capture needs vi > vp
        warnings.simplefilter("ignore", UserWarning)
        scen: list[tuple[str, HuntingConfig]] = [
            ("random-fast", scenario_config("random-fast")),
            ("chase-fast", scenario_config("chase-fast")),
            ("random-n3-fast", scenario_config("random-n3-fast")),
            ("random vp=3.3", scenario_config("random").replace(prey_speed=FASTER_PREY)),
        ]
        if arena:
            scen.append(("random vp=3.3 arena 30 m", scenario_config("random").replace(
                prey_speed=FASTER_PREY, arena=ARENA)))
        scen += [("random", scenario_config("random")), ("chase", scenario_config("chase"))]
        out = [(label, prey, cfg.replace(prey=prey)) for label, cfg in scen for prey in PREY]
    if smoke:
        keep = {("random-fast", "breakout"), ("random-n3-fast", "breakout"),
                ("random", "gap")}
        out = [c for c in out if (c[0], c[1]) in keep]
    return out


def survival(records: list[dict[str, Any]], cfg: HuntingConfig) -> np.ndarray:
    """(E,) s: time to enclose, or the episode's whole length where it was never enclosed."""
    return np.array([r["time_to_enclose"] if r["enclosed"] else r["steps"] * cfg.dt
                     for r in records], dtype=float)


def run_cell(cfg: HuntingConfig, episodes: int, seed: int) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for name, cls in PREDATORS.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            policy = cls(cfg)
        t0 = time.perf_counter()
        recs = run_episodes(cfg, episodes, seed, robot_policy=policy).records
        s = summarize(recs, cfg)
        out[name] = {
            "enclosure_rate": s["enclosure_rate"],
            "enclosure_ci": (s["enclosure_rate_ci_low"], s["enclosure_rate_ci_high"]),
            "time_to_enclose_mean": s["time_to_enclose_mean"],
            "robot_collisions": int(sum(r["robot_collisions"] for r in recs)),
            "obstacle_collisions": int(sum(r["obstacle_collisions"] for r in recs)),
            "prey_contact_episodes": int(sum(bool(r["captured"]) for r in recs)),
            "enclosed": np.array([bool(r["enclosed"]) for r in recs]),
            "survival": survival(recs, cfg),
            "seconds": time.perf_counter() - t0,
        }
    ref = out[REFERENCE]
    for m in out.values():
        d_enc = m["enclosed"].astype(float) - ref["enclosed"].astype(float)
        d_surv = m["survival"] - ref["survival"]
        m["survival_mean"] = float(m["survival"].mean())
        m["d_enclosure"] = float(d_enc.mean())
        m["d_enclosure_ci"] = bootstrap_mean_interval(d_enc)
        m["d_survival"] = float(d_surv.mean())
        m["d_survival_ci"] = bootstrap_mean_interval(d_surv)
        m["wins"] = float(np.mean(d_surv < 0))
    return out


def _f(x: float, spec: str = ".2f") -> str:
    return "—" if not np.isfinite(x) else format(x, spec)


def table(results: list[tuple[str, str, dict[str, dict[str, Any]]]]) -> str:
    head = ("| cell | prey | predator | enclosed [95 %] | time to enclose (s) | survival (s) | "
            "Δ enclosed vs deviated [95 %] | Δ survival (s) [95 %] | seeds won | contacts "
            "r–r / r–obs / r–prey |")
    lines = [head, "|" + "---|" * 10]
    for label, prey, res in results:
        for name, m in res.items():
            lo, hi = m["enclosure_ci"]
            dlo, dhi = m["d_enclosure_ci"]
            slo, shi = m["d_survival_ci"]
            ref = name == REFERENCE
            lines.append(
                f"| {label} | {prey} | {name} | {m['enclosure_rate']:.2f} [{lo:.2f}, {hi:.2f}] "
                f"| {_f(m['time_to_enclose_mean'], '.1f')} | {m['survival_mean']:.1f} | "
                + ("(reference) | (reference) | — | " if ref else
                   f"{m['d_enclosure']:+.2f} [{dlo:+.2f}, {dhi:+.2f}] | "
                   f"{m['d_survival']:+.1f} [{_f(slo, '+.1f')}, {_f(shi, '+.1f')}] | "
                   f"{m['wins']:.2f} | ")
                + f"{m['robot_collisions']} / {m['obstacle_collisions']} / "
                  f"{m['prey_contact_episodes']} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=200, help="paired seeds per cell")
    ap.add_argument("--seed", type=int, default=7000, help="first seed (held out: 7000)")
    ap.add_argument("--smoke", action="store_true", help="20 seeds, 3 cells (a quick check)")
    ap.add_argument("--arena", action="store_true", help="add vp > vi in a 30 m arena")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error(f"--episodes={args.episodes} is invalid: allowed an integer >= 1")
    episodes = 20 if args.smoke else args.episodes
    t0 = time.perf_counter()
    results = []
    for label, prey, cfg in cells(args.arena, args.smoke):
        results.append((label, prey, run_cell(cfg, episodes, args.seed)))
        print(f"  {label} / {prey}: " + ", ".join(
            f"{n} {m['enclosure_rate']:.2f}" for n, m in results[-1][2].items()),
            file=sys.stderr, flush=True)
    print(f"{episodes} paired seeds per cell from {args.seed}; "
          f"{time.perf_counter() - t0:.0f} s\n")
    print(table(results))
    if args.json is not None:
        plain = [{"cell": label, "prey": prey, "predators": {
            n: {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in m.items()}
            for n, m in res.items()}} for label, prey, res in results]
        args.json.write_text(json.dumps(plain, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
