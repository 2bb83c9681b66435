"""Running a benchmark: entries resolved, every combination of every cell run once, the two
tables and the paired comparisons built.

``run_benchmark(tier, predators=[...], prey=[...])`` is the Python API of ``hunting-env
benchmark``. Each combination (a predator, a prey, a cell) runs as one seeded batch of the core
through ``baselines.evaluate.run_episodes`` — the evaluation's own runner, so a benchmark cell
and ``hunting-env evaluate`` on the same config and seeds give the same episodes — and a
combination both tables need (a suite predator against a suite prey) runs once.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from hunting_env.baselines.evaluate import (
    CONFIDENCE,
    Side,
    bootstrap_mean_interval,
    cap_torch_threads,
    check_out,
    plan_cells,
    resolve_predator,
    resolve_prey,
    run_episodes,
    split_label,
    summarize,
    wilson_interval,
)
from hunting_env.baselines.evaluate.run import combo_config, side_robot_policy

from hunting_env.core._kernel_cache import compile_seconds
from hunting_env.core.config import HuntingConfig
from hunting_env.envs.predictors import is_predictor

from . import suites
from .suites import Cell, Entry, EntryUnavailable, Skips, Tier

QUICK_EPISODES = 4
QUICK_MAX_CYCLES = 150
"""``--quick``: 4 episodes of at most 15 s per combination — a smoke run, not a result."""
_FAST_PREY_WARNING = r"prey_speed=.*the robots cannot"
"""The config's warning for vp >= vi: the expert tier means it (walls and obstacles can still
trap a faster prey under the v2 rule), so the benchmark does not repeat it per combination."""
_HOLD_WARNING = r"enclose_hold_time=.*no episode can end by enclosure"
"""The config's warning for a hold longer than the episode (a faster prey in a --quick run):
said once per cell as a note instead."""


def survival_time(record: Mapping[str, Any], cfg: HuntingConfig) -> float:
    """How long the prey lasted (s): the time it was trapped for good (``time_to_enclose``, the
    start of the hold that enclosed it) or, never enclosed, the whole episode
    ``max_cycles · dt`` — so an escape counts as the longest survival, never as missing."""
    return float(record["time_to_enclose"]) if record["enclosed"] else cfg.max_cycles * cfg.dt


@dataclass
class Contender:
    """An entry being benchmarked (or an opponent of a suite), with how to resolve it."""

    label: str
    side: str
    kind: str
    entry: Entry
    command: str | None
    """How ``--predator`` / ``--prey`` names it (None for a Python object)."""
    resolved: dict[Any, Side] = field(default_factory=dict)


def _contender(side: str, item: Any) -> Contender:
    """A registered name, ``LABEL=SPEC``, a policy file or a predictor object → a Contender."""
    if isinstance(item, Contender):
        return item
    if isinstance(item, Entry):
        return Contender(item.name, side, item.kind, item, item.name)
    label, spec = split_label(item) if isinstance(item, str) else (None, item)
    table = suites.ENTRIES[side]
    if label is None and isinstance(spec, str) and spec in table:
        e = table[spec]
        return Contender(e.name, side, e.kind, e, e.name)
    if isinstance(spec, (str, Path)):
        if not (str(spec).endswith((".zip", ".npz")) or Path(spec).exists()):
            suites.entry(side, str(spec))  # raises, naming the registered names
        label = label or Path(spec).stem
        command = str(item)
    elif is_predictor(spec):
        label, command = label or type(spec).__name__, None
    elif callable(spec):
        raise TypeError(f"{side} {spec!r} is a callable without predict(): register it as a "
                        "factory (register_entry(..., factory=fn)) or pass a predictor")
    else:
        raise TypeError(f"{side} {spec!r} is invalid: allowed a registered name "
                        f"{list(table)}, a policy file, LABEL=SPEC or an object with predict()")
    if label in table:
        raise ValueError(f"{side} label {label!r} is a registered entry's name: name yours "
                         f"apart with LABEL=SPEC (taken: {list(table)})")
    return Contender(label, side, "user", Entry(label, side, "user", spec=spec), command)


def _contenders(side: str, items: Any, reference: str) -> list[Contender]:
    if items is None:
        items = list(suites.ENTRIES[side].values())
    elif isinstance(items, (str, Path)) or is_predictor(items):
        items = [items]
    out = [_contender(side, x) for x in items]
    labels = [c.label for c in out]
    if len(set(labels)) != len(labels):
        raise ValueError(f"{side} labels {labels} repeat: pass each once, or name them apart "
                         "with LABEL=SPEC")
    if reference not in labels:  # the paired comparisons need it
        out.insert(0, _contender(side, suites.entry(side, reference)))
    return out


def _resolve(c: Contender, cell_key: Any, cfg: HuntingConfig, configs: Sequence[HuntingConfig],
             trust: bool) -> Side:
    """The evaluation's Side of ``c`` for a cell: a spec entry once (its observations checked
    against every cell's), a factory entry per cell (it reads the cell's config)."""
    key = cell_key if c.entry.factory is not None else None
    if key not in c.resolved:
        spec = c.entry.make(cfg)
        resolve = resolve_predator if c.side == "predator" else resolve_prey
        c.resolved[key] = resolve(spec, cfg, c.label, trust,
                                  [cfg] if key is not None else configs)
    return c.resolved[key]


@dataclass
class Combo:
    """The episodes of one predator × prey × cell."""

    tier: str
    cell: str
    predator: str
    prey: str
    cfg: HuntingConfig
    exact: bool
    records: list[dict[str, Any]]
    summary: dict[str, Any]

    def per_seed(self, key: str) -> dict[int, float]:
        return {int(r["seed"]): float(r[key]) for r in self.records}


def _run_combo(tier: Tier, cell: Cell, cfg: HuntingConfig, pred: Side, prey: Side,
               seeds: range, confidence: float) -> Combo:
    """One combination as one batch (the config assembled as ``hunting-env evaluate`` does:
    the predator's controller and action mode, the prey's model)."""
    cfg, exact = combo_config(cfg, pred, prey)
    n = 1 if exact else len(seeds)
    batch = run_episodes(
        cfg, n, seeds.start,
        robot_policy=side_robot_policy(pred, cfg, seeds.start),
        prey_policy=None if prey.make_policy is None else prey.make_policy(seeds.start + 1))
    records = []
    for r in batch.records:
        records.append({"tier": tier.name, "cell": cell.name, "predator": pred.label,
                        "prey": prey.label, "seed": int(r["seed"]), "enclosed": bool(r["enclosed"]),
                        "time_to_enclose": float(r["time_to_enclose"]),
                        "survival": survival_time(r, cfg), "captured": bool(r["captured"]),
                        "robot_collisions": int(r["robot_collisions"]),
                        "obstacle_collisions": int(r["obstacle_collisions"]),
                        "min_separation": float(r["min_separation"]), "steps": int(r["steps"])})
    s = summarize(batch.records, cfg, exact, confidence)
    surv = np.array([r["survival"] for r in records])
    lo, hi = (math.nan, math.nan) if exact else bootstrap_mean_interval(surv, confidence)
    s.update(survival_mean=float(surv.mean()), survival_mean_ci_low=lo, survival_mean_ci_high=hi)
    return Combo(tier.name, cell.name, pred.label, prey.label, cfg, exact, records, s)


@dataclass
class Plan:
    """A benchmark resolved and checked (:func:`prepare_benchmark`), ready to run."""

    tiers: list[Tier]
    predators: list[Contender]
    prey: list[Contender]
    tables: tuple[str, ...]
    episodes: dict[str, int]
    held_out: bool
    max_cycles: int | None
    references: dict[str, str]
    confidence: float
    out: Path | None
    trust_pickle: bool
    quick: bool
    notes: Skips = field(default_factory=Skips)

    def copy_for_workers(self) -> Plan:
        """This plan with fresh contenders (nothing resolved yet) and its own notes: what a
        forked worker resolves on its own."""
        fresh = [Contender(c.label, c.side, c.kind, c.entry, c.command)
                 for c in (*self.predators, *self.prey)]
        n = len(self.predators)
        return dataclasses.replace(self, predators=fresh[:n], prey=fresh[n:], notes=Skips())


def prepare_benchmark(tier: str = "all", predators: Any = None, prey: Any = None,
                      episodes: int | None = None, held_out: bool = False, quick: bool = False,
                      max_cycles: int | None = None, reference_predator: str | None = None,
                      reference_prey: str | None = None, out: str | Path | None = None,
                      confidence: float = CONFIDENCE, trust_pickle: bool = False) -> Plan:
    """Check every input before any episode: tier, entries (names, files, objects), episode
    counts against the seed ranges, references, the output folder. Arguments as for
    :func:`run_benchmark`."""
    chosen = suites.tiers(tier)
    wilson_interval(0, 1, confidence)  # raises for a confidence outside (0, 1), naming it
    for flag, value in (("held_out", held_out), ("quick", quick), ("trust_pickle", trust_pickle)):
        if not isinstance(value, bool):
            raise TypeError(f"{flag}={value!r} is invalid: allowed True or False")
    if max_cycles is not None and (isinstance(max_cycles, bool) or not isinstance(max_cycles, int)
                                   or max_cycles < 1):
        raise ValueError(f"max_cycles={max_cycles!r} is invalid: allowed an integer >= 1 or None")
    if quick:
        episodes = QUICK_EPISODES if episodes is None else episodes
        max_cycles = QUICK_MAX_CYCLES if max_cycles is None else max_cycles
    counts = {t.name: (t.episodes if episodes is None else episodes) for t in chosen}
    if held_out:
        counts = {k: min(v, suites.HELD_OUT_EPISODES) if episodes is None else v
                  for k, v in counts.items()}
    for t in chosen:
        suites.seed_range(t, counts[t.name], held_out)  # raises past the range
    tables = ("predator", "prey") if (predators is None) == (prey is None) else \
        ("predator",) if prey is None else ("prey",)
    refs = {"predator": reference_predator or suites.REFERENCE["predator"],
            "prey": reference_prey or suites.REFERENCE["prey"]}
    for side, name in refs.items():
        suites.entry(side, name)  # a reference is a registered entry (runs on every cell)
    preds = _contenders("predator", predators, refs["predator"]) if "predator" in tables else []
    preys = _contenders("prey", prey, refs["prey"]) if "prey" in tables else []
    path = check_out(out) if out is not None else None
    return Plan(chosen, preds, preys, tables, counts, held_out, max_cycles, refs,
                float(confidence), path, trust_pickle, quick)


def _opponents(side: str, names: Sequence[str]) -> list[Contender]:
    return [_contender(side, suites.entry(side, n)) for n in names]


@dataclass
class _Task:
    """One combination to run: resolved, checked, independent of every other."""

    key: tuple[str, str, str, str]
    tier: Tier
    cell: Cell
    cfg: HuntingConfig
    predator: Side
    prey: Side
    seeds: range


_TASKS: list[_Task] = []
"""The tasks this process runs (a worker plans its own: see :func:`run_plan`)."""
_PLAN: Plan | None = None
"""The plan of a ``jobs > 1`` run, set before the workers fork; each worker resolves its own
tasks from it (a copy of the parent's, nothing pickled) on its first task."""


def _run_task(index: int, confidence: float) -> Combo:
    global _TASKS
    if not _TASKS and _PLAN is not None:  # a worker's first task: resolve the plan here
        _TASKS = plan_tasks(_PLAN)
    t = _TASKS[index]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=_FAST_PREY_WARNING, category=UserWarning)
        warnings.filterwarnings("ignore", message=_HOLD_WARNING, category=UserWarning)
        return _run_combo(t.tier, t.cell, t.cfg, t.predator, t.prey, t.seeds, confidence)


def plan_tasks(plan: Plan) -> list[_Task]:
    """Every combination the plan runs, each once (a suite predator against a suite prey serves
    both tables), resolved and checked; what cannot run goes to ``plan.notes``."""
    tasks: dict[tuple[str, str, str, str], _Task] = {}
    suite_cache: dict[tuple[str, str], Contender] = {}
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=_FAST_PREY_WARNING, category=UserWarning)
        warnings.filterwarnings("ignore", message=_HOLD_WARNING, category=UserWarning)
        for tier in plan.tiers:
            seeds = suites.seed_range(tier, plan.episodes[tier.name], plan.held_out)
            cfgs = {c.name: c.config(plan.max_cycles) for c in tier.cells
                    if not c.missing_fields()}
            configs = list(cfgs.values())
            for cell in tier.cells:
                if cell.missing_fields():
                    plan.notes.add(f"skipped cell {tier.name}/{cell.name}: this HuntingConfig "
                                   f"has no field {cell.missing_fields()} (a later version's "
                                   "option)")
                    continue
                cfg, key = cfgs[cell.name], f"{tier.name}/{cell.name}"
                if cfg.hold_time_required >= cfg.max_cycles * cfg.dt:
                    plan.notes.add(f"cell {key}: no episode can end by enclosure (the hold "
                                   f"needs {cfg.hold_time_required:g} s, the episode lasts "
                                   f"{cfg.max_cycles * cfg.dt:g} s)")
                pairs: list[tuple[Contender, Contender]] = []
                if "predator" in plan.tables:
                    opp = [suite_cache.setdefault(("prey", n), o) for n, o in
                           zip(cell.prey, _opponents("prey", cell.prey), strict=True)]
                    pairs += [(p, q) for q in opp for p in plan.predators]
                if "prey" in plan.tables:
                    opp = [suite_cache.setdefault(("predator", n), o) for n, o in
                           zip(cell.predators, _opponents("predator", cell.predators),
                               strict=True)]
                    pairs += [(p, q) for p in opp for q in plan.prey]
                for p, q in pairs:
                    k = (tier.name, cell.name, p.label, q.label)
                    if k in tasks:
                        continue
                    sides = []
                    for c in (p, q):
                        try:
                            sides.append(_resolve(c, key, cfg, configs, plan.trust_pickle))
                        except EntryUnavailable as exc:
                            plan.notes.add(str(exc))
                    if len(sides) < 2:
                        continue
                    fits, notes = plan_cells([sides[0]], [sides[1]], [key], {key: cfg}, None)
                    for note in notes:
                        plan.notes.add(note)
                    if fits:
                        tasks[k] = _Task(k, tier, cell, cfg, sides[0], sides[1], seeds)
    return list(tasks.values())


def run_plan(plan: Plan, progress: bool = True, log: Callable[[str], None] | None = None,
             jobs: int = 1) -> dict[str, Any]:
    """Run a :class:`Plan`; returns the report (``report.build_report``'s content, without the
    files: :func:`run_benchmark` writes them). ``jobs`` > 1 runs the combinations in that many
    forked worker processes (the results are the same: every combination is its own seeded
    batch); ``progress`` logs a line per tier."""
    import multiprocessing
    import resource

    from . import report as rep

    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs={jobs!r} is invalid: allowed an integer >= 1")
    log = log or (lambda line: print(line, file=sys.stderr, flush=True))
    t0, cpu0, compiling0 = time.perf_counter(), time.process_time(), compile_seconds()
    child0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    global _TASKS, _PLAN
    pool = None
    if jobs > 1 and "torch" in sys.modules:
        # torch used before a fork can hang the children: this process already loaded it
        plan.notes.add(f"jobs={jobs}: ran in one process (torch was loaded before the workers "
                       "could fork; a fresh process, as the command is, runs them in parallel)")
        jobs = 1
    if jobs > 1:
        # fork the workers first, before any policy (torch) loads here: each resolves the plan
        # itself on its first task (the same tasks in the same order: plan_tasks is
        # deterministic)
        _PLAN = plan.copy_for_workers()
        pool = multiprocessing.get_context("fork").Pool(jobs)
    tasks = plan_tasks(plan)
    last = {t.tier.name: i for i, t in enumerate(tasks)}
    combos: dict[tuple[str, str, str, str], Combo] = {}
    t_tier = time.perf_counter()

    def done(i: int, combo: Combo) -> None:
        nonlocal t_tier
        combos[tasks[i].key] = combo
        name = tasks[i].tier.name
        if progress and last[name] == i:
            log(f"hunting-env benchmark: tier {name}: "
                f"{sum(1 for k in combos if k[0] == name)} combinations in "
                f"{time.perf_counter() - t_tier:.1f} s")
            t_tier = time.perf_counter()

    try:
        if pool is None:
            _TASKS = tasks
            for i in range(len(tasks)):
                done(i, _run_task(i, plan.confidence))
        else:
            with pool:
                results = pool.imap(_run_one, [(i, plan.confidence) for i in range(len(tasks))])
                for i, combo in enumerate(results):
                    done(i, combo)
    finally:
        _TASKS, _PLAN = [], None
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    child = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu += (child.ru_utime - child0.ru_utime) + (child.ru_stime - child0.ru_stime)
    n_eps = sum(len(c.records) for c in combos.values())
    timing = {"wall_s": wall, "cpu_s": cpu, "compile_s": compile_seconds() - compiling0,
              "episodes": n_eps, "combinations": len(combos), "jobs": jobs,
              "episode_steps": sum(r["steps"] for c in combos.values() for r in c.records)}
    return rep.build_report(plan, combos, timing)


def _run_one(args: tuple[int, float]) -> Combo:
    return _run_task(*args)


def run_benchmark(tier: str = "all", predators: Any = None, prey: Any = None,
                  episodes: int | None = None, held_out: bool = False, quick: bool = False,
                  max_cycles: int | None = None, reference_predator: str | None = None,
                  reference_prey: str | None = None, out: str | Path | None = None,
                  confidence: float = CONFIDENCE, trust_pickle: bool = False,
                  torch_threads: int | None = 1, progress: bool = False, jobs: int = 1
                  ) -> dict[str, Any]:
    """Run the benchmark: ``tier`` ('easy', 'medium', 'hard', 'expert' or 'all').

    ``predators`` / ``prey``: lists of registered names (``suites.PREDATOR_ENTRIES`` /
    ``PREY_ENTRIES``, or :func:`suites.register_entry`'s), policy files (``.zip`` / ``.npz``),
    ``"LABEL=SPEC"`` strings or objects with ``predict()``. Neither given: every registered
    entry on both tables. One given: that side's table only (each entry against the tier's
    opponent suites), with the reference (``reference_predator``, default ``deviated``;
    ``reference_prey``, default ``breakout``) added for the paired comparisons.
    ``episodes``: per combination (default: each tier's; at most 1000 on a tier's seeds, 300
    with ``held_out``: the seeds 7000–7299); ``quick``: 4 episodes of 150 steps (a smoke run);
    ``max_cycles``: another episode length (the results then differ from the published
    ones); ``jobs``: worker processes (one per core: the same results, sooner); ``out``: a
    folder for ``benchmark.json``, the CSV tables, every episode's record and the markdown
    (None writes nothing). Every input is checked before the first episode.

    Returns the report: ``settings``, ``timing``, ``predators`` and ``prey`` (the table rows,
    each with its paired comparison against the reference), ``leaderboard``, ``headroom``,
    ``notes`` (what was skipped and why), ``files``.
    """
    from . import report as rep

    plan = prepare_benchmark(tier, predators, prey, episodes, held_out, quick, max_cycles,
                             reference_predator, reference_prey, out, confidence, trust_pickle)
    if torch_threads is not None:
        cap_torch_threads(torch_threads)
    report = run_plan(plan, progress, jobs=jobs)
    if plan.out is not None:
        report["files"] = rep.write_outputs(report, plan.out)
    return report


__all__ = ["Plan", "prepare_benchmark", "run_benchmark", "run_plan",
           "survival_time"]
