"""Self-play's cross-play matrix: every learned and reference side against every other.

``train.selfplay`` brings it up to date after each round (only new cells are played), reads
it back on ``--resume`` (``crossplay.json``), draws it (``selfplay.png``) and judges from it
whether the last round's sides are not worse than the references (:func:`not_worse`).
``args`` is always a ``train.selfplay.SelfPlayArgs`` (typed ``Any`` here: this module must not
import the one that runs it).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hunting_env import outfiles
from hunting_env.core.config import PREY_MODELS

from .evaluation import evaluate_matchup, robots_config
from .models import load_policy

PAPER = "paper"
"""The robots' fixed reference in pools and the matrix: the config's controller (the paper's)."""
START = "start"
"""Matrix label of --robots-start / --prey-start."""
CROSSPLAY = "crossplay.json"


def cell_key(robots: str, prey: str) -> str:
    return f"{robots} vs {prey}"


def load_matrix(run_dir: Path) -> dict[str, Any] | None:
    path = run_dir / CROSSPLAY
    return json.loads(path.read_text()) if path.is_file() else None


def matrix_sides(args: Any, history: Sequence[dict[str, Any]]
                 ) -> tuple[dict[str, str], dict[str, str]]:
    """({robot label: spec}, {prey label: spec}) of the matrix: the references, start, rounds."""
    robots: dict[str, str] = {PAPER: PAPER}
    prey: dict[str, str] = {ref: ref for ref in args.references()}
    if args.robots_start:
        robots[START] = args.robots_start
    if args.prey_start:
        prey[START] = args.prey_start
    for h in history:
        robots[f"round{h['round']}"] = h["robots"]
        prey[f"round{h['round']}"] = h["prey"]
    return robots, prey


def play_cell(args: Any, robots: str, prey: str) -> dict[str, float]:
    """One cell: robot side ``robots`` ('paper' or a .zip) vs prey side ``prey`` (a scripted
    model or a .zip), ``eval_episodes`` episodes from ``eval_seed``."""
    cfg = args.hunting_config()
    robot_policy = None if robots == PAPER else load_policy(robots, args.device, args.trust_pickle)
    prey_policy = None
    if prey in PREY_MODELS:
        cfg = cfg.replace(prey=prey)
    else:
        prey_policy = load_policy(prey, args.device, args.trust_pickle)
    return evaluate_matchup(robots_config(cfg, robot_policy), args.eval_episodes, args.eval_seed,
                            robot_policy=robot_policy, prey_policy=prey_policy)


def update_matrix(args: Any, history: Sequence[dict[str, Any]],
                  matrix: dict[str, Any] | None) -> dict[str, Any]:
    """The matrix for ``history`` (robots × prey), playing only the cells ``matrix`` lacks; with
    the enclosure rate and the survival (censored time to enclose, s) as grids and the check
    that each side's last round is no worse against the fixed references than its start."""
    robots, prey = matrix_sides(args, history)
    cells: dict[str, Any] = dict(matrix["cells"]) if matrix else {}
    for r_label, r_spec in robots.items():
        for p_label, p_spec in prey.items():
            key = cell_key(r_label, p_label)
            if key not in cells:
                cells[key] = play_cell(args, r_spec, p_spec)
    out: dict[str, Any] = {"robots": list(robots), "prey": list(prey),
                           "paths": {"robots": robots, "prey": prey},
                           "episodes": args.eval_episodes, "eval_seed": args.eval_seed,
                           "cells": cells}
    for metric in ("enclosure_rate", "censored_time_to_enclose"):
        out[metric] = [[float(cells[cell_key(r, p)][metric]) for p in prey] for r in robots]
    out["not_worse"] = not_worse(out, args.references())
    return out


def not_worse(matrix: dict[str, Any], references: Sequence[str]) -> dict[str, Any]:
    """Each side's last round against the fixed references vs where it started (``start``,
    else round 0): the robots must enclose each reference prey at least as often and as fast
    (survival, s, no longer); the prey must survive the paper's controller at least as long."""
    cells = matrix["cells"]
    rounds = [r for r in matrix["robots"] if r.startswith("round")]
    if not rounds:
        return {}
    last = rounds[-1]
    first_r = START if START in matrix["robots"] else rounds[0]
    first_p = START if START in matrix["prey"] else rounds[0]
    robots = {}
    for ref in references:
        a, b = cells[cell_key(first_r, ref)], cells[cell_key(last, ref)]
        robots[ref] = {"from": first_r, "to": last,
                       "enclosure_rate": [a["enclosure_rate"], b["enclosure_rate"]],
                       "survival_s": [a["censored_time_to_enclose"],
                                      b["censored_time_to_enclose"]],
                       "ok": b["enclosure_rate"] >= a["enclosure_rate"]
                       and b["censored_time_to_enclose"] <= a["censored_time_to_enclose"]}
    a, b = cells[cell_key(PAPER, first_p)], cells[cell_key(PAPER, last)]
    prey = {PAPER: {"from": first_p, "to": last,
                    "enclosure_rate": [a["enclosure_rate"], b["enclosure_rate"]],
                    "survival_s": [a["censored_time_to_enclose"], b["censored_time_to_enclose"]],
                    "ok": b["censored_time_to_enclose"] >= a["censored_time_to_enclose"]}}
    return {"robots": robots, "prey": prey,
            "ok": all(v["ok"] for v in robots.values()) and prey[PAPER]["ok"]}


def matchup_labels(prey_name: str) -> dict[str, str]:
    return {"learned_vs_learned": "learned robots vs learned prey",
            "robots_vs_scripted": f"learned robots vs {prey_name} prey",
            "paper_vs_prey": "paper controller vs learned prey"}


def plot_selfplay(matrix: dict[str, Any], path: Path) -> None:
    """Left: the cross-play matrix (prey survival, s; enclosure rate in each cell). Right: each
    round's robots against the scripted references and each round's prey against the paper's
    controller (survival, s), with start (if any) at x = −1."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robots, prey = matrix["robots"], matrix["prey"]
    surv = np.array(matrix["censored_time_to_enclose"], dtype=float)
    rate = np.array(matrix["enclosure_rate"], dtype=float)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True,
                                   gridspec_kw={"width_ratios": [1.2, 1]})
    im = ax1.imshow(surv, cmap="viridis", vmin=0, aspect="auto")
    for i in range(len(robots)):
        for j in range(len(prey)):
            ax1.text(j, i, f"{surv[i, j]:.1f}\n{rate[i, j]:.2f}", ha="center", va="center",
                     fontsize=7, color="w" if surv[i, j] < 0.6 * np.nanmax(surv) else "k")
    ax1.set_xticks(range(len(prey)), prey, rotation=30, ha="right")
    ax1.set_yticks(range(len(robots)), robots)
    ax1.set(xlabel="prey", ylabel="robots",
            title=f"Cross-play: prey survival (s) / enclosure rate, {matrix['episodes']} ep.")
    fig.colorbar(im, ax=ax1, label="survival (s; never enclosed = episode length)")
    rounds = [r for r in robots if r.startswith("round")]
    xs = {r: int(r[5:]) for r in rounds}
    if START in robots or START in prey:
        xs[START] = -1
    refs = [p for p in prey if p != START and not p.startswith("round")]
    for ref in refs:
        labels = [r for r in robots if r in xs]
        ax2.plot([xs[r] for r in labels], [surv[robots.index(r), prey.index(ref)]
                                           for r in labels], "o-",
                 label=f"learned robots vs {ref} (lower = better)")
    labels = [p for p in prey if p in xs]
    ax2.plot([xs[p] for p in labels], [surv[robots.index(PAPER), prey.index(p)]
                                       for p in labels], "s--",
             label="paper controller vs learned prey (higher = better)")
    ticks = sorted(set(xs.values()))
    ax2.set_xticks(ticks, [START if t < 0 else str(t) for t in ticks])
    ax2.set(xlabel="round", ylabel="prey survival (s)", title="Against the fixed references")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    with outfiles.replacing(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
