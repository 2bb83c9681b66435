"""Running an evaluation: plan the cells, run each combination's episodes as one batch of the
core, summarize them.

:func:`prepare_evaluation` resolves and checks every input into a :class:`Plan` before the
first episode (a bad input never costs a run); :func:`run_evaluation` runs it, combination by
combination (:func:`run_episodes`, :func:`summarize`) and hands the rows to ``report`` to
write. :func:`evaluate` is both in one call.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hunting_env.core._kernel_cache import compile_seconds
from hunting_env.core.config import HuntingConfig
from hunting_env.core.rollout import Trajectory
from hunting_env.core.rollout import run_episodes as run_batch
from hunting_env.core.sim import check_seed
from hunting_env.envs.predictors import PolicyRunner, fit_robot_policy

from .figures import check_figure_extras
from .report import check_out, markdown_table, write_json, write_report
from .settings import (
    DEFAULT_CELLS,
    DEFAULT_EPISODES,
    DEFAULT_OUT,
    DEFAULT_PREDATORS,
    DEFAULT_PREY,
    DEFAULT_SCENARIOS,
    _check_scenario,
    scenario_config,
)
from .specs import (
    Side,
    _fits,
    _labelled,
    _obs_shape,
    _obs_sizes,
    default_labels,
    resolve_predator,
    resolve_prey,
)
from .stats import CONFIDENCE, _z, bootstrap_mean_interval, wilson_interval

__all__ = ["DEFAULT_TORCH_THREADS", "Batch", "Plan", "cap_torch_threads", "evaluate",
           "plan_cells", "prepare_evaluation", "run_episodes", "run_evaluation", "summarize"]


def plan_cells(preds: Sequence[Side], preys: Sequence[Side], scenarios: Sequence[str],
               cfgs: Mapping[str, HuntingConfig], cells: Mapping[str, Sequence[str]] | None
               ) -> tuple[list[tuple[Side, Side, str]], list[str]]:
    """The combinations (predator, prey, scenario) that will run, and one note per policy and
    scenario it cannot run (its observations are of another size: a policy trained for N = 4
    robots on the N = 3 ``random-n3-fast`` cell), found before the first episode — so a run
    never stops midway. ``cells``: the default cells (scenario → prey labels) or None."""
    combos: list[tuple[Side, Side, str]] = []
    notes: dict[tuple[str, str, str], str] = {}
    for s in scenarios:
        cfg = cfgs[s]
        for p in preds:
            for q in preys:
                if cells is not None and q.label not in cells[s]:
                    continue
                misfits = [(who, side) for who, side in (("predator", p), ("prey", q))
                           if not _fits(side, cfg, "robot" if who == "predator" else "prey")]
                for who, side in misfits:
                    size = _obs_sizes("robot" if who == "predator" else "prey", [cfg])[0]
                    notes[(who, side.label, s)] = (
                        f"skipped {who} {side.label!r} on scenario {s!r}: it takes observations "
                        f"of shape {_obs_shape(side)}, the scenario's (N = {cfg.n_robots} "
                        f"robots) have shape ({size},)")
                if not misfits:
                    combos.append((p, q, s))
    return combos, list(notes.values())


@dataclass
class Batch:
    """The episodes of one combination."""

    records: list[dict[str, Any]]
    """Per episode: the core's ``Metrics.summary`` at its last step, plus ``seed``, ``steps``
    and ``terminated``."""
    trajectory: Trajectory
    """Episode 0, recorded up to its last step (metrics = its record)."""
    env_steps: int
    """World-steps simulated (batch size × batched steps), for throughput figures."""


def run_episodes(cfg: HuntingConfig, episodes: int, seed: int = 0, robot_policy: Any = None,
                 prey_policy: Any = None, deterministic: bool = True) -> Batch:
    """Run ``episodes`` seeded episodes (episode b seeded ``seed + b``) as one core batch.

    ``robot_policy``: a predictor over robot observation rows (B·N, D), ``row = env * N + i``;
    None = the built-in controller ``cfg.controller``. ``prey_policy``: a predictor over prey
    observations (B, Dp); None = the scripted model ``cfg.prey``. Each episode's metrics are
    read at its own termination or truncation step (``hunting_env.core.rollout.run_episodes``).
    """
    if not (isinstance(episodes, (int, np.integer)) and episodes >= 1):
        raise ValueError(f"episodes={episodes!r} is invalid: allowed an integer >= 1")
    b, n = int(episodes), cfg.n_robots
    robot_fn = prey_fn = None
    if robot_policy is not None:
        robots = PolicyRunner(robot_policy, b * n, deterministic)

        def robot_fn(obs: np.ndarray) -> np.ndarray:
            return robots(obs.reshape(b * n, -1)).reshape(b, n, 2)

    if prey_policy is not None:
        prey_fn = PolicyRunner(prey_policy, b, deterministic)
    run = run_batch(cfg, b, seed, robot_fn, prey_fn, record_first=True)
    return Batch(run.records, run.trajectory, run.env_steps)


def _finite(values: Sequence[float]) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    return x[np.isfinite(x)]


def summarize(records: Sequence[Mapping[str, Any]], cfg: HuntingConfig, exact: bool = False,
              confidence: float = CONFIDENCE) -> dict[str, Any]:
    """The metrics of a combination (keys in the module docstring) from per-episode records.

    ``exact``: the episodes are one deterministic run; no intervals are given.
    """
    n = len(records)
    if n == 0:
        raise ValueError("records is empty: allowed at least one episode record")
    out: dict[str, Any] = {}

    def rate(key: str, hits: np.ndarray) -> None:
        k = int(hits.sum())
        out[key] = k / n
        lo, hi = (math.nan, math.nan) if exact else wilson_interval(k, n, confidence)
        out[key + "_ci_low"], out[key + "_ci_high"] = lo, hi

    def mean(key: str, values: np.ndarray) -> None:
        out[key + "_mean"] = float(values.mean()) if values.size else math.nan
        lo, hi = (math.nan, math.nan) if exact else bootstrap_mean_interval(values, confidence)
        out[key + "_mean_ci_low"], out[key + "_mean_ci_high"] = lo, hi

    col = {k: np.array([r[k] for r in records], dtype=float) for k in
           ("time_to_enclose", "min_separation", "min_obstacle_clearance", "robot_collisions",
            "obstacle_collisions", "path_length", "steps")}
    rate("enclosure_rate", np.array([r["enclosed"] for r in records], dtype=bool))
    rate("capture_rate", np.array([r["captured"] for r in records], dtype=bool))
    tte = _finite(col["time_to_enclose"])
    mean("time_to_enclose", tte)
    out["time_to_enclose_median"] = float(np.median(tte)) if tte.size else math.nan
    out["enclosed_episodes"] = int(tte.size)
    sep = _finite(col["min_separation"])
    mean("min_separation", sep)
    out["min_separation_worst"] = float(sep.min()) if sep.size else math.nan
    mean("robot_collisions", col["robot_collisions"])
    rate("robot_collision_episode_rate", col["robot_collisions"] > 0)
    mean("obstacle_collisions", col["obstacle_collisions"])
    rate("obstacle_collision_episode_rate", col["obstacle_collisions"] > 0)
    clear = _finite(col["min_obstacle_clearance"])
    mean("min_obstacle_clearance", clear)
    out["min_obstacle_clearance_worst"] = float(clear.min()) if clear.size else math.nan
    mean("path_length", col["path_length"])
    out["episode_time_mean"] = float(col["steps"].mean() * cfg.dt)
    return out


@dataclass
class Plan:
    """An evaluation resolved and checked, ready to run (:func:`prepare_evaluation`)."""

    predators: list[Side]
    prey: list[Side]
    scenarios: list[str]
    configs: dict[str, HuntingConfig]
    """Scenario name → its HuntingConfig (before the predator/prey of a combination)."""
    episodes: int
    seed: int
    out: Path | None
    gif: bool
    plots: bool
    confidence: float
    cells: dict[str, tuple[str, ...]] | None = None
    """The default cells (scenario → prey labels it runs), or None: every combination."""
    combos: list[tuple[Side, Side, str]] | None = None
    """The combinations that run (:func:`plan_cells`); None: computed by ``run_evaluation``."""
    notes: list[str] = field(default_factory=list)
    """One line per policy and scenario skipped (:func:`plan_cells`)."""


def _check_seed(seed: Any) -> int:
    """The core's seed check (``core.sim.check_seed``), without None: episode b is seeded
    seed + b, so an evaluation needs an integer."""
    if seed is None:
        raise TypeError("seed=None is invalid: allowed an integer >= 0 (episode b is seeded "
                        "seed + b)")
    return int(check_seed(seed))


def prepare_evaluation(predators: Any = DEFAULT_PREDATORS, prey: Any = None,
                       scenarios: Sequence[str] | None = None,
                       episodes: int = DEFAULT_EPISODES, seed: int = 0,
                       out: str | Path | None = DEFAULT_OUT, max_cycles: int | None = None,
                       gif: bool = True, plots: bool = True, config: HuntingConfig | None = None,
                       confidence: float = CONFIDENCE, trust_pickle: bool = False) -> Plan:
    """Resolve and check everything :func:`evaluate` needs before any episode runs: names,
    ``.zip`` policies (loaded without unpickling unless ``trust_pickle``, their spaces
    checked), labels, configs, the cells that run (:func:`plan_cells`: those a policy cannot
    run are skipped, with ``Plan.notes``), the output folder (created and probed) and the
    optional packages the figures and the GIF need. Raises
    ``ValueError`` / ``TypeError`` (bad input) or ``MissingExtraError`` (an extra to install).
    Arguments as for :func:`evaluate`."""
    if not isinstance(trust_pickle, bool):
        raise TypeError(f"trust_pickle={trust_pickle!r} is invalid: allowed True or False")
    base = config if config is not None else HuntingConfig()
    if not isinstance(base, HuntingConfig):
        raise TypeError(f"config must be a HuntingConfig or None, got {type(base).__name__}")
    if isinstance(episodes, bool) or not (isinstance(episodes, (int, np.integer))
                                          and episodes >= 1):
        raise ValueError(f"episodes={episodes!r} is invalid: allowed an integer >= 1")
    seed = _check_seed(seed)
    _z(confidence)
    cells = DEFAULT_CELLS if prey is None and scenarios is None else None
    prey = list(dict.fromkeys(q for qs in DEFAULT_CELLS.values() for q in qs)
                if cells else DEFAULT_PREY) if prey is None else prey
    scenarios = DEFAULT_SCENARIOS if scenarios is None else scenarios
    if isinstance(scenarios, str):
        scenarios = [scenarios]
    scenarios = [_check_scenario(s) for s in scenarios]
    cfgs = {s: scenario_config(s, base, max_cycles) for s in scenarios}
    any_cfg = cfgs[scenarios[0]] if scenarios else base
    configs = list(cfgs.values()) or [base]
    sides: dict[str, list[Side]] = {}
    for who, specs, resolve in (("predator", predators, resolve_predator),
                                ("prey", prey, resolve_prey)):
        items = _labelled(specs)
        labels = default_labels(items)
        if len(set(labels)) != len(labels):
            raise ValueError(f"{who} labels {labels} repeat: pass each once, or name them apart "
                             "with LABEL=PATH (a {label: spec} mapping from Python)")
        sides[who] = [resolve(s, any_cfg, lab, trust_pickle, configs)
                      for lab, (_, s) in zip(labels, items, strict=True)]
    if not (sides["predator"] and sides["prey"] and scenarios):
        raise ValueError("nothing to evaluate: give at least one predator, prey and scenario")
    combos, notes = plan_cells(sides["predator"], sides["prey"], scenarios, cfgs, cells)
    if not combos:
        raise ValueError("nothing to evaluate: no combination of these policies runs on these "
                         "scenarios (" + "; ".join(notes) + ")")
    path = None
    if out is not None:
        check_figure_extras(plots, gif)
        path = check_out(out)
    return Plan(sides["predator"], sides["prey"], scenarios, cfgs, int(episodes), seed, path,
                bool(gif), bool(plots), float(confidence), cells, combos, notes)


def _progress(items: Sequence[Any], enabled: bool | None) -> Any:
    """A tqdm bar over ``items`` when tqdm is installed (None = only on a terminal), else the
    items themselves: the bar is a convenience, not a dependency."""
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return items
    return tqdm(items, desc="evaluate", unit="combo", file=sys.stderr,
                disable=None if enabled is None else not enabled)


def evaluate(predators: Any = DEFAULT_PREDATORS, prey: Any = None,
             scenarios: Sequence[str] | None = None, episodes: int = DEFAULT_EPISODES,
             seed: int = 0, out: str | Path | None = DEFAULT_OUT, max_cycles: int | None = None,
             gif: bool = True, plots: bool = True, progress: bool | None = None,
             config: HuntingConfig | None = None, confidence: float = CONFIDENCE,
             echo: bool = False, trust_pickle: bool = False,
             torch_threads: int | None = None) -> dict[str, Any]:
    """Evaluate every predator × prey × scenario combination; write the report to ``out``.

    ``predators`` / ``prey``: names (a predator's: a registered controller,
    ``hunting_env.registry.controllers``), ``.zip`` / ``.npz`` paths or predictors, each optionally
    ``"LABEL=SPEC"`` (or a ``{label: spec}`` mapping); two ``.zip`` files with one file name get
    labels from their folders (:func:`default_labels`); with neither ``prey`` nor
    ``scenarios`` the cells of ``DEFAULT_CELLS`` run (each scenario with its own prey; a cell
    whose N a policy was not trained for is skipped), with one of them the other defaults to
    ``DEFAULT_PREY`` / ``DEFAULT_SCENARIOS`` (every combination); ``episodes`` per combination (a
    deterministic combination on the paper scenario runs one); ``seed``: episode b is seeded
    ``seed + b``; ``config``: the base HuntingConfig the scenarios override; ``out=None``
    writes nothing; ``progress``: a tqdm bar if tqdm is installed (None = only on a terminal);
    ``echo``: print the table; ``trust_pickle``: load ``.zip`` policies with their pickles (code
    from the file runs: only for files you trust; by default a ``.zip`` is loaded without
    unpickling anything, ``hunting_env.policies.safe_load``); ``torch_threads``: cap torch's
    intra-op threads for the SB3 policies (:func:`cap_torch_threads`; None leaves them). Every
    input is checked before the first episode (:func:`prepare_evaluation`). Returns the content
    of ``results.json`` (``settings``, ``timing``, ``results``, ``files``; NaN where the file
    has null).
    """
    plan = prepare_evaluation(predators, prey, scenarios, episodes, seed, out, max_cycles, gif,
                              plots, config, confidence, trust_pickle)
    if torch_threads is not None:
        cap_torch_threads(torch_threads)
    return run_evaluation(plan, progress, echo)


DEFAULT_TORCH_THREADS = 1
"""``--torch-threads`` default: training's (``TrainArgs.torch_threads``). An SB3 policy's
forward pass on a few hundred rows gains nothing from more threads: uncapped, an evaluation of
SB3 policies was measured 4-10x slower than with ``OMP_NUM_THREADS=1`` (issue 25)."""


def cap_torch_threads(n: int) -> None:
    """``torch.set_num_threads(n)`` when torch is in use (an SB3 policy was loaded); 0 leaves
    torch's default. ``ValueError`` for a negative or non-integer ``n``."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"torch_threads={n!r} is invalid: allowed an integer >= 0 (0 = torch's "
                         "default)")
    torch = sys.modules.get("torch")
    if n > 0 and torch is not None:
        torch.set_num_threads(int(n))


def combo_config(cfg: HuntingConfig, pred: Side, prey: Side) -> tuple[HuntingConfig, bool]:
    """The config one predator × prey combination runs on (the predator's compiled controller
    and action mode, the prey's model over ``cfg``) and whether it is exact (deterministic
    sides on the paper scenario: one episode stands for every seed). ``hunting-env benchmark``
    assembles its combinations through this too."""
    if pred.controller is not None:
        cfg = cfg.replace(controller=pred.controller)
    if pred.robot_action != cfg.robot_action:
        cfg = cfg.replace(robot_action=pred.robot_action)
    if prey.prey_model is not None:
        cfg = cfg.replace(prey=prey.prey_model)
    return cfg, cfg.scenario == "paper" and pred.deterministic and prey.deterministic


def side_robot_policy(pred: Side, cfg: HuntingConfig, seed: int) -> Any:
    """The predictor of a predator side on the combination's ``cfg`` (None: the compiled
    controller ``cfg.controller``): a policy file's, or a registered controller's factory
    built on ``cfg`` (``hunting-env benchmark`` runs its sides through this too). A policy
    trained without the ``walls`` field runs on the prefix of ``cfg``'s observations when they
    carry it (``observe_walls``: ``envs.predictors.fit_robot_policy``)."""
    if pred.make_policy is not None:
        return fit_robot_policy(pred.make_policy(seed), cfg)
    if pred.make_controller is not None:
        return fit_robot_policy(pred.make_controller(cfg, seed), cfg)
    return None


def run_evaluation(plan: Plan, progress: bool | None = None, echo: bool = False
                   ) -> dict[str, Any]:
    """Run a :class:`Plan` (:func:`evaluate` without the checks, which the plan has passed)."""
    preds, preys, scenarios, cfgs = plan.predators, plan.prey, plan.scenarios, plan.configs
    episodes, seed, confidence = plan.episodes, plan.seed, plan.confidence
    any_cfg = cfgs[scenarios[0]]
    cells = plan.cells
    combos = plan.combos if plan.combos is not None else plan_cells(preds, preys, scenarios,
                                                                     cfgs, cells)[0]

    rows: list[dict[str, Any]] = []
    episode_rows: list[dict[str, Any]] = []
    trajs: dict[tuple[str, str, str], Trajectory] = {}
    env_steps = 0
    t0, compiling0 = time.perf_counter(), compile_seconds()
    bar = _progress(combos, progress)
    for pred, pr, scen in bar:
        if hasattr(bar, "set_postfix_str"):
            bar.set_postfix_str(f"{pred.label} × {pr.label} × {scen}", refresh=False)
        cfg, exact = combo_config(cfgs[scen], pred, pr)
        e = 1 if exact else int(episodes)
        batch = run_episodes(cfg, e, seed, robot_policy=side_robot_policy(pred, cfg, seed),
                             prey_policy=None if pr.make_policy is None else
                             pr.make_policy(seed + 1))
        env_steps += batch.env_steps
        key = (pred.label, pr.label, scen)
        trajs[key] = batch.trajectory
        rows.append({"predator": pred.label, "prey": pr.label, "scenario": scen, "episodes": e,
                     "deterministic": exact, "seed": int(seed),
                     **summarize(batch.records, cfg, exact, confidence)})
        episode_rows += [{"predator": pred.label, "prey": pr.label, "scenario": scen, **r,
                          "time_to_l0": ";".join(f"{t:.2f}" for t in r["time_to_l0"])}
                         for r in batch.records]
    if hasattr(bar, "close"):
        bar.close()
    wall = time.perf_counter() - t0
    n_eps = sum(r["episodes"] for r in rows)
    report: dict[str, Any] = {
        "settings": {"predators": [p.label for p in preds], "prey": [q.label for q in preys],
                     "scenarios": list(scenarios), "episodes": int(episodes), "seed": int(seed),
                     "max_cycles": any_cfg.max_cycles, "dt": any_cfg.dt,
                     "confidence": confidence, "skipped": list(plan.notes)},
        "timing": {"wall_s": wall, "episodes": n_eps, "episodes_per_s": n_eps / wall,
                   "env_steps": env_steps, "env_steps_per_s": env_steps / wall,
                   "compile_s": compile_seconds() - compiling0},
        "results": rows,
        "files": {},
    }
    if echo:
        print(markdown_table(rows))
    if plan.out is not None:
        report["files"] = write_report(report, episode_rows, trajs, plan.out, plan.gif,
                                       plan.plots)
        report["timing"]["total_wall_s"] = time.perf_counter() - t0
        write_json(report, plan.out / "results.json")
    return report

