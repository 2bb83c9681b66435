"""``hunting-env sweep``'s runs: random scenarios batched per prey × rule × obstacle count, and
the cells of a grid (robots × l0 × obstacles × vp/vi × prey × arena) with what a guard-based
capture rule would see.

Each function returns rows of plain numbers (rates are fractions of episodes, times in s,
distances in m) for :mod:`~hunting_env.analysis.sweep_report` to judge and tabulate; episode b
of a batch is always the single world seeded seed + b. What the command does with them is
described in :mod:`hunting_env.analysis.sweep`.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..core.config import PREY_MODELS, HuntingConfig, make_config
from ..core.rollout import run_episodes
from ..core.scenarios import RING
from ..core.sim import HuntingSim

_LISTED_SEEDS = 20  # failing seeds kept per row (for plots.py / run_scripted follow-up)


def run_batch(prey: str, rule: str, n_obstacles: int, episodes: int, seed: int = 0,
              config: HuntingConfig | None = None) -> dict[str, Any]:
    """Run ``episodes`` random scenarios of one prey × rule × obstacle count as one batch.

    Returns a row of plain numbers: rates are fractions of episodes, times in s, distances
    in m; ``*_seeds`` list (up to 20) seeds of episodes that failed that way — rerun one with
    ``run_scripted(cfg, seed=s)``.
    """
    cfg = make_config(config, scenario="random", n_obstacles=n_obstacles, prey=prey,
                      avoidance=rule)
    t0 = time.perf_counter()
    run = run_episodes(cfg, episodes, seed)
    runtime = time.perf_counter() - t0
    rec = run.records
    tte = np.array([r["time_to_enclose"] for r in rec])
    robot_contacts = np.array([r["robot_collisions"] for r in rec])
    obstacle_contacts = np.array([r["obstacle_collisions"] for r in rec])
    min_sep = np.array([r["min_separation"] for r in rec])
    min_clear = np.array([r["min_obstacle_clearance"] for r in rec])
    steps = max(r["steps"] for r in rec)
    enclosed = np.isfinite(tte)
    seeds = seed + np.arange(episodes)

    def listed(mask: np.ndarray) -> list[int]:
        return [int(s) for s in seeds[mask][:_LISTED_SEEDS]]

    return {
        "n_obstacles": n_obstacles,
        "prey": prey,
        "rule": rule,
        "episodes": episodes,
        "enclosure_rate": float(enclosed.mean()),
        "median_time_to_enclose": float(np.median(tte[enclosed])) if enclosed.any() else math.nan,
        "robot_contact_rate": float((robot_contacts > 0).mean()),
        "obstacle_contact_rate": float((obstacle_contacts > 0).mean()),
        "robot_contacts": int(robot_contacts.sum()),
        "obstacle_contacts": int(obstacle_contacts.sum()),
        "min_separation": float(min_sep.min()),
        "median_min_separation": float(np.median(min_sep)),
        "min_obstacle_clearance": float(min_clear.min()) if n_obstacles else math.inf,
        "steps": steps,
        "runtime_s": runtime,
        "not_enclosed_seeds": listed(~enclosed),
        "robot_contact_seeds": listed(robot_contacts > 0),
        "obstacle_contact_seeds": listed(obstacle_contacts > 0),
    }


# -- grids of cells ---------------------------------------------------------------------------
ARENA_HALF = 12.0
"""Half side (m) of the ``arena=on`` cells' walled square, centred on the origin (where the
random scenario starts the prey): 24 m sides (> 4·l0 for every l0 ≤ 5 m of the presets), so
a fleeing prey meets a wall within 6–12 s and the start ring (10–18 m) is shrunk to fit."""
GRID_AXES = ("robots", "l0", "obstacles", "ratio", "prey", "arena")
GRIDS: dict[str, dict[str, tuple]] = {
    "v2": {"robots": tuple(range(3, 17)), "l0": (1.5, 2.0, 3.0, 5.0), "obstacles": (0, 4, 8),
           "ratio": (0.5, 0.7, 0.9, 0.95), "prey": PREY_MODELS, "arena": (False, True)},
    "v2-risk": {"robots": (9, 10, 11, 12, 14, 16), "l0": (1.5, "min"), "obstacles": (8,),
                "ratio": (0.9, 0.95), "prey": ("breakout", "apollonius", "jink"),
                "arena": (True,)},
    "smoke": {"robots": (3, 9), "l0": (1.5,), "obstacles": (0, 2), "ratio": (0.5,),
              "prey": ("straight", "breakout"), "arena": (False, True)},
}
"""Named grids (``--grid``): the values of each axis of GRID_AXES."""
GRID_EPISODES = {"v2": 20, "v2-risk": 5, "smoke": 2}
"""Default ``--episodes`` per cell of each grid."""


def smallest_formation_radius(cfg: HuntingConfig) -> float:
    """The smallest l0 (m, rounded up to the cm) at which ``cfg``'s N robots fit on the ring
    with the avoidance margin: the config's own bound, ``HuntingConfig.min_formation_radius``."""
    return math.ceil(cfg.min_formation_radius * 100 - 1e-9) / 100


def cell_config(n: int, l0: float | str, n_obstacles: int, ratio: float, prey: str,
                arena: bool, rule: str = "robust", base: HuntingConfig | None = None,
                max_cycles: int | None = None) -> HuntingConfig:
    """The configuration of one grid cell (``ValueError`` if the config refuses it).

    vp = ratio × vi; ``l0='min'``: ``smallest_formation_radius``; the episode limit is
    ``max_cycles`` or else the longer of the base config's and 2 × (the start ring's far edge
    / (vi − vp)) / dt, so a tail chase from the far edge fits twice."""
    base = HuntingConfig() if base is None else base
    vi = base.robot_speed
    if l0 == "min":
        l0 = smallest_formation_radius(make_config(base, n_robots=n, capture="contact"))
    if max_cycles is None:
        chase = 2 * RING[1] / max(vi * (1 - ratio), 1e-9) / base.dt
        max_cycles = max(base.max_cycles, int(math.ceil(chase)))
    return make_config(base, scenario="random", n_robots=n, formation_radius=float(l0),
                       n_obstacles=n_obstacles, prey_speed=ratio * vi, prey=prey,
                       avoidance=rule, max_cycles=max_cycles,
                       arena=(-ARENA_HALF, -ARENA_HALF, ARENA_HALF, ARENA_HALF) if arena
                       else None)


def guards_enclose(rel: np.ndarray, guard: np.ndarray) -> np.ndarray:
    """(B,) bool: at least 3 guards and every angular gap between the guards' bearings around
    the prey below π (the prey strictly inside their convex hull). ``rel`` (B, N, 2) robots
    relative to the prey (m), ``guard`` (B, N) bool."""
    far = 4 * np.pi  # past every bearing: non-guards sort last and are masked out
    b = np.sort(np.where(guard, np.arctan2(rel[..., 1], rel[..., 0]), far), axis=1)
    k = guard.sum(axis=1)
    valid = np.arange(rel.shape[1] - 1)[None, :] < (k - 1)[:, None]
    widest = np.where(valid, np.diff(b, axis=1), -np.inf).max(axis=1, initial=-np.inf)
    last = np.take_along_axis(b, np.maximum(k - 1, 0)[:, None], axis=1)[:, 0]
    wrap = b[:, 0] + 2 * np.pi - last
    return (k >= 3) & (np.maximum(widest, wrap) < np.pi)


def run_cell(cfg: HuntingConfig, episodes: int, seed: int = 0) -> dict[str, Any]:
    """Run ``episodes`` random scenarios of one configuration as one batch (episode b seeded
    seed + b) and return the cell's row: rates are fractions of episodes, times in s.

    Each episode's metrics are read when it ends (enclosure, or its step limit); an enclosed
    episode then runs on for the hold window H (``hold_time_required``), over which the row
    records whether every robot stays within the band, whether the guards (robots within the
    band) enclose the prey at every step, and the contacts that happen in it."""
    band = cfg.enclose_band * cfg.formation_radius
    hold = cfg.hold_time_required  # the capture rule's own hold (core.config)
    hold_steps = int(math.ceil(hold / cfg.dt - 1e-9))
    t0 = time.perf_counter()
    sim = HuntingSim(cfg, episodes)
    sim.reset(seed=seed)
    b = episodes
    end_rec: list[dict[str, Any] | None] = [None] * b
    end_step = np.full(b, -1)
    guards_end = np.zeros(b, int)
    guards_ring_end = np.zeros(b, bool)
    stays = np.ones(b, bool)
    holds = np.ones(b, bool)
    final_rec: list[dict[str, Any] | None] = [None] * b
    finished = np.zeros(b, bool)
    steps = 0
    while not finished.all():
        out = sim.step()
        steps += 1
        s = sim.state
        rel = s.robot_pos - s.prey_pos[:, None, :]
        guard = np.hypot(rel[..., 0], rel[..., 1]) <= band
        ring = guards_enclose(rel, guard)
        ended = (out.terminated | out.truncated) & (end_step < 0)
        for k in np.flatnonzero(ended):
            end_rec[k] = sim.metrics.summary(int(k))
            end_step[k] = steps
            guards_end[k], guards_ring_end[k] = int(guard[k].sum()), bool(ring[k])
        window = (end_step >= 0) & (steps > end_step) & ~finished
        stays &= ~window | guard.all(axis=1)
        holds &= ~window | ring
        done_now = (end_step >= 0) & ~finished & (
            ~np.array([bool(r and r["enclosed"]) for r in end_rec])
            | (steps >= end_step + hold_steps))
        for k in np.flatnonzero(done_now):
            final_rec[k] = sim.metrics.summary(int(k))
        finished |= done_now
    runtime = time.perf_counter() - t0
    end = [r for r in end_rec if r is not None]
    fin = [r for r in final_rec if r is not None]
    enclosed = np.array([r["enclosed"] for r in end])
    tte = np.array([r["time_to_enclose"] for r in end])

    def total(key: str, recs: list[dict[str, Any]]) -> int:
        return int(sum(int(r.get(key, 0)) for r in recs))

    kinds = sorted({k for r in fin for k in r if k.endswith("_collisions")})
    contacts = {k: total(k, end) for k in kinds}
    contacts["prey_touches"] = int(sum(bool(r["captured"]) for r in end))
    after = {k: total(k, fin) - total(k, end) for k in kinds}
    after["prey_touches"] = int(sum(bool(r["captured"]) for r in fin)) - contacts["prey_touches"]
    seeds = seed + np.arange(b)
    return {
        "episodes": b,
        "enclosure_rate": float(enclosed.mean()),
        "median_time_to_enclose": float(np.median(tte[enclosed])) if enclosed.any() else math.nan,
        "contacts": contacts,
        "contacts_in_hold": after,
        "contacts_total": int(sum(contacts.values()) + sum(after.values())),
        "min_separation": float(min(r["min_separation"] for r in fin)),
        "guards_at_end_mean": float(guards_end.mean()),
        "guards_at_end_min": int(guards_end.min()),
        "guards_enclose_at_end_rate": float(guards_ring_end.mean()),
        "hold_time": hold,
        "stay_in_band_rate": float(stays[enclosed].mean()) if enclosed.any() else math.nan,
        "guards_hold_rate": float(holds[enclosed].mean()) if enclosed.any() else math.nan,
        "steps": int(end_step.max()),
        "max_cycles": cfg.max_cycles,
        "runtime_s": runtime,
        "not_enclosed_seeds": [int(x) for x in seeds[~enclosed][:_LISTED_SEEDS]],
    }


def grid_cells(axes: dict[str, tuple]) -> list[tuple]:
    """Every cell of a grid: tuples in GRID_AXES order."""
    return list(itertools.product(*(axes[a] for a in GRID_AXES)))


def run_grid(axes: dict[str, tuple], episodes: int, seed: int = 0, rules: Sequence[str] = (
        "robust",), base: HuntingConfig | None = None, max_cycles: int | None = None,
        log: Any = None) -> list[dict[str, Any]]:
    """Run every cell of ``axes`` (GRID_AXES → values) × ``rules``; one row per cell (a
    refused cell: ``refused`` = the config's message)."""
    rows = []
    for (n, l0, m, ratio, prey, arena), rule in itertools.product(grid_cells(axes), rules):
        row: dict[str, Any] = {"n_robots": n, "l0": l0, "n_obstacles": m, "ratio": ratio,
                               "prey": prey, "arena": bool(arena), "rule": rule}
        try:
            cfg = cell_config(n, l0, m, ratio, prey, arena, rule, base, max_cycles)
        except ValueError as e:
            rows.append({**row, "refused": str(e)})
            continue
        row["l0"] = cfg.formation_radius
        row.update(run_cell(cfg, episodes, seed))
        rows.append(row)
        if log is not None:
            print(f"[sweep] N={n} l0={cfg.formation_radius:g} obstacles={m} vp/vi={ratio:g} "
                  f"{prey} arena={'on' if arena else 'off'} {rule}: enclosed "
                  f"{100 * row['enclosure_rate']:.0f} %, contacts {row['contacts_total']} "
                  f"({row['runtime_s']:.1f} s)", file=log, flush=True)
    return rows
