"""The benchmark's report: the two tables, the paired comparisons, the leaderboard, the headroom
figures, and the files (JSON, CSV, markdown).

Columns
-------
Predator table (each predator entry against each prey of a cell's prey suite): ``enclosure_rate``
(Wilson interval), ``time_to_enclose_mean`` (s, over the enclosed episodes; bootstrap interval),
``survival_mean`` (s, the prey's survival: the time to enclose, or the episode length
``max_cycles · dt`` when never enclosed; bootstrap interval), the shares of episodes with
robot–robot / robot–obstacle contact, and against the reference predator on the same seeds
``d_survival_*`` (entry − reference, s: negative = the entry encloses sooner) and
``d_enclosed_*`` (rate difference), each with a paired-bootstrap interval, and the shares of
seeds ``won`` / ``tied`` / ``lost`` by survival (a predator wins a seed by enclosing sooner).

Prey table (each prey entry against each predator of a cell's predator suite): ``escape_rate``
(1 − enclosure, Wilson), ``survival_mean`` (bootstrap), and against the reference prey
``d_survival_*`` (positive = the entry lasts longer), ``d_escape_*``, ``won`` / ``tied`` /
``lost`` by survival.

Leaderboard: per entry and tier, the mean over the tier's combinations it ran of its rate
(predators: enclosure; prey: escape) and of the survival time, and the number of those
combinations where its paired survival interval against the reference lies wholly on the better
side (+) or the worse side (−).

Headroom (per tier): the strongest scripted prey — the one whose best scripted predator
encloses it least, pooled over the tier's episodes where they meet, with a Wilson interval —
and the cells where two scripted predators are separated (disjoint enclosure or survival
intervals).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from hunting_env.baselines.evaluate import wilson_interval
from hunting_env.baselines.evaluate.report import json_safe

from hunting_env import outfiles

from . import suites
from .paired import align, paired_difference

OUTPUT_FILES = ("benchmark.json", "predators.csv", "prey.csv", "episodes.csv", "leaderboard.md",
                "report.md")
"""What ``hunting-env benchmark --out DIR`` writes."""


def _kinds(plan: Any) -> dict[tuple[str, str], str]:
    kinds = {(s, e.name): e.kind for s in suites.SIDES for e in suites.ENTRIES[s].values()}
    kinds.update({("predator", c.label): c.kind for c in plan.predators})
    kinds.update({("prey", c.label): c.kind for c in plan.prey})
    return kinds


def _ci(summary: Mapping[str, Any], key: str) -> dict[str, Any]:
    return {key: summary[key], key + "_ci_low": summary[key + "_ci_low"],
            key + "_ci_high": summary[key + "_ci_high"]}


def _paired_fields(entry: Any, ref: Any, side: str) -> dict[str, Any]:
    """Paired survival and rate differences of ``entry`` against ``ref`` (None for the
    reference itself, or when the reference did not run there)."""
    rate = "d_enclosed" if side == "predator" else "d_escape"
    keys = ["d_survival_n"] + [f"{m}_mean{x}" for m in ("d_survival", rate)
                               for x in ("", "_ci_low", "_ci_high")]
    blank = dict.fromkeys([*keys, "won", "tied", "lost", "separated"])
    if ref is None or ref is entry:
        return blank
    a, b = align(entry.per_seed("survival"), ref.per_seed("survival"))
    surv = paired_difference(a, b, "lower" if side == "predator" else "higher")
    ea, eb = align(entry.per_seed("enclosed"), ref.per_seed("enclosed"))
    if side == "prey":
        ea, eb = 1 - ea, 1 - eb
    rd = paired_difference(ea, eb, "higher")
    out = {"d_survival_n": surv.n}
    for m, p in (("d_survival", surv), (rate, rd)):
        out |= {f"{m}_mean": p.mean, f"{m}_mean_ci_low": p.ci_low, f"{m}_mean_ci_high": p.ci_high}
    # +1: the entry is better than the reference (a predator: shorter survival; a prey: longer)
    out |= {"won": surv.won, "tied": surv.tied, "lost": surv.lost,
            "separated": surv.separated * (1 if side == "prey" else -1)}
    return out


def _row(combo: Any, side: str, kind: str) -> dict[str, Any]:
    s = combo.summary
    row = {"tier": combo.tier, "cell": combo.cell, "predator": combo.predator,
           "prey": combo.prey, "kind": kind, "episodes": len(combo.records),
           "exact": combo.exact, "seed": combo.records[0]["seed"]}
    if side == "predator":
        row |= _ci(s, "enclosure_rate") | _ci(s, "time_to_enclose_mean")
        row["time_to_enclose_median"] = s["time_to_enclose_median"]
    else:
        row["escape_rate"] = 1.0 - s["enclosure_rate"]
        row["escape_rate_ci_low"] = 1.0 - s["enclosure_rate_ci_high"]
        row["escape_rate_ci_high"] = 1.0 - s["enclosure_rate_ci_low"]
    row |= _ci(s, "survival_mean")
    row["robot_contact_rate"] = s["robot_collision_episode_rate"]
    row["obstacle_contact_rate"] = s["obstacle_collision_episode_rate"]
    return row


def build_report(plan: Any, combos: Mapping[tuple[str, str, str, str], Any],
                 timing: Mapping[str, Any]) -> dict[str, Any]:
    """The report of a run (:func:`run.run_plan`): settings, timing, the two tables with their
    paired comparisons, leaderboard, headroom, notes, every episode's record."""
    kinds = _kinds(plan)
    ref_p, ref_q = plan.references["predator"], plan.references["prey"]
    pred_rows: list[dict[str, Any]] = []
    prey_rows: list[dict[str, Any]] = []
    for tier in plan.tiers:
        for cell in tier.cells:
            if "predator" in plan.tables:
                for q in cell.prey:
                    ref = combos.get((tier.name, cell.name, ref_p, q))
                    for p in plan.predators:
                        c = combos.get((tier.name, cell.name, p.label, q))
                        if c is not None:
                            pred_rows.append(_row(c, "predator", p.kind) | {"reference": ref_p}
                                             | _paired_fields(c, ref, "predator"))
            if "prey" in plan.tables:
                for p in cell.predators:
                    ref = combos.get((tier.name, cell.name, p, ref_q))
                    for q in plan.prey:
                        c = combos.get((tier.name, cell.name, p, q.label))
                        if c is not None:
                            prey_rows.append(_row(c, "prey", q.kind) | {"reference": ref_q}
                                             | _paired_fields(c, ref, "prey"))
    held = plan.held_out
    settings = {
        "tiers": [t.name for t in plan.tiers], "tables": list(plan.tables),
        "episodes": dict(plan.episodes), "held_out": held,
        "seeds": {t.name: _seed_text(t, plan.episodes[t.name], held) for t in plan.tiers},
        "max_cycles": plan.max_cycles, "quick": plan.quick, "references": dict(plan.references),
        "confidence": plan.confidence, "suite_digest": suites.suite_digest(),
        "predators": [c.label for c in plan.predators], "prey": [c.label for c in plan.prey],
        "commands": {f"{c.side}:{c.label}": c.command for c in (*plan.predators, *plan.prey)},
        "definition": suites.suite_definition(),
    }
    timing = dict(timing)
    timing["episodes_per_s"] = timing["episodes"] / max(timing["wall_s"], 1e-9)
    episodes = [r for c in combos.values() for r in c.records]
    report = {"settings": settings, "timing": timing, "predators": pred_rows, "prey": prey_rows,
              "notes": list(plan.notes.notes), "episodes": episodes, "files": {}}
    report["leaderboard"] = leaderboard(report, plan)
    report["headroom"] = headroom(combos, kinds, plan)
    return report


def _seed_text(tier: Any, episodes: int, held_out: bool) -> str:
    r = suites.seed_range(tier, episodes, held_out)
    return f"{r.start}–{r.stop - 1}"


def leaderboard(report: Mapping[str, Any], plan: Any) -> dict[str, list[dict[str, Any]]]:
    """Per side, per entry: for each tier, its mean rate, mean survival and the combinations
    where it is better (+) / worse (−) than the reference (paired survival interval), and the
    command that reproduces the row."""
    out: dict[str, list[dict[str, Any]]] = {}
    held = " --held-out" if plan.held_out else ""
    for side, rows, contenders, rate in (("predator", report["predators"], plan.predators,
                                          "enclosure_rate"),
                                         ("prey", report["prey"], plan.prey, "escape_rate")):
        board = []
        for c in contenders:
            tiers: dict[str, Any] = {}
            for t in plan.tiers:
                mine = [r for r in rows if r["tier"] == t.name and r[side] == c.label]
                if not mine:
                    tiers[t.name] = None
                    continue
                sep = [r.get("separated", 0) or 0 for r in mine]
                tiers[t.name] = {"rate": float(np.mean([r[rate] for r in mine])),
                                 "survival": float(np.mean([r["survival_mean"] for r in mine])),
                                 "better": sum(1 for x in sep if x > 0),
                                 "worse": sum(1 for x in sep if x < 0), "combinations": len(mine)}
            flag = "--predator" if side == "predator" else "--prey"
            tier_arg = "all" if len(plan.tiers) > 1 else plan.tiers[0].name
            command = None if c.command is None else \
                f"hunting-env benchmark --tier {tier_arg} {flag} {c.command}{held}"
            board.append({side: c.label, "kind": c.kind, "tiers": tiers, "command": command})
        out[side] = board
    return out


def strongest_prey(records: Sequence[Mapping[str, Any]], confidence: float
                   ) -> dict[str, Any] | None:
    """The strongest prey of one tier's episode records (scripted against scripted): for each
    prey, the best predator among those that meet it in every cell where it runs (a predator
    of a suite met in fewer cells is not compared on a different set of worlds), by its
    enclosure rate pooled over those cells; the strongest prey is the one whose best predator
    encloses it least. Returns prey, best_predator, enclosure_rate with a Wilson interval and
    the episodes, or None without records."""
    hits: dict[tuple[str, str], list[int]] = {}
    cells: dict[tuple[str, str], set[str]] = {}
    prey_cells: dict[str, set[str]] = {}
    for r in records:
        k = (r["predator"], r["prey"])
        h = hits.setdefault(k, [0, 0])
        h[0] += bool(r["enclosed"])
        h[1] += 1
        cells.setdefault(k, set()).add(r["cell"])
        prey_cells.setdefault(r["prey"], set()).add(r["cell"])
    best: dict[str, tuple[str, int, int]] = {}
    for (p, q), (k, n) in hits.items():
        if cells[(p, q)] != prey_cells[q]:
            continue
        if q not in best or k / n > best[q][1] / best[q][2]:
            best[q] = (p, k, n)
    if not best:
        return None
    q = min(best, key=lambda x: best[x][1] / best[x][2])
    p, k, n = best[q]
    lo, hi = wilson_interval(k, n, confidence)
    return {"prey": q, "best_predator": p, "enclosure_rate": k / n, "ci_low": lo,
            "ci_high": hi, "episodes": n, "cells": sorted(prey_cells[q])}


def headroom(combos: Mapping[tuple[str, str, str, str], Any], kinds: Mapping[tuple[str, str], str],
             plan: Any) -> dict[str, Any]:
    """Per tier: the strongest scripted prey (:func:`strongest_prey`) and the cells where two
    scripted predators are separated (disjoint enclosure-rate or survival intervals)."""
    out: dict[str, Any] = {}
    for tier in plan.tiers:
        mine = {k: c for k, c in combos.items() if k[0] == tier.name
                and kinds.get(("predator", k[2])) == "scripted"
                and kinds.get(("prey", k[3])) == "scripted"}
        strongest = strongest_prey([r for c in mine.values() for r in c.records],
                                   plan.confidence)
        separated = []
        by_cell: dict[tuple[str, str], list[Any]] = {}
        for (_, cell, _, q), c in mine.items():
            by_cell.setdefault((cell, q), []).append(c)
        for (cell, q), cs in by_cell.items():
            for i, a in enumerate(cs):
                for b in cs[i + 1:]:
                    for key, lab in (("enclosure_rate", "enclosure"), ("survival_mean",
                                                                      "survival")):
                        lo_a, hi_a = a.summary[key + "_ci_low"], a.summary[key + "_ci_high"]
                        lo_b, hi_b = b.summary[key + "_ci_low"], b.summary[key + "_ci_high"]
                        if all(map(math.isfinite, (lo_a, hi_a, lo_b, hi_b))) and (
                                hi_a < lo_b or hi_b < lo_a):
                            separated.append({"cell": cell, "prey": q, "measure": lab,
                                              "a": a.predator, "a_value": a.summary[key],
                                              "b": b.predator, "b_value": b.summary[key]})
        out[tier.name] = {"strongest": strongest, "separated": separated,
                          "goal_met": None if strongest is None or tier.name != "expert"
                          else strongest["enclosure_rate"] <= 0.5}
    return out


# -- markdown ----------------------------------------------------------------------------------
def _f(x: Any, spec: str = ".2f") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return format(x, spec)


def _ci_text(r: Mapping[str, Any], key: str, spec: str = ".2f", lo: str | None = None,
             hi: str | None = None) -> str:
    text = _f(r[key], spec)
    lo_v, hi_v = r[lo or key + "_ci_low"], r[hi or key + "_ci_high"]
    if text != "—" and lo_v is not None and math.isfinite(lo_v):
        text += f" [{_f(lo_v, spec)}, {_f(hi_v, spec)}]"
    return text


def _wtl(r: Mapping[str, Any], side: str) -> str:
    if r.get("won") is None:
        return "reference" if r[side] == r["reference"] else "—"
    return f"{100 * r['won']:.0f}/{100 * r['tied']:.0f}/{100 * r['lost']:.0f}"


def leaderboard_markdown(report: Mapping[str, Any]) -> str:
    """The leaderboard as markdown: one table per side, a column per tier, the command per
    row (for the README and docs/benchmark.md)."""
    s = report["settings"]
    tiers = s["tiers"]
    parts = []
    for side, rate, title in (("predator", "enclosed", "Predators (against each tier's prey "
                                                       "suite)"),
                              ("prey", "escaped", "Prey (against each tier's predator suite)")):
        board = report["leaderboard"].get(side) or []
        if not board:
            continue
        parts.append(f"**{title}** — per tier: {rate} rate · mean survival s · "
                     f"(+better / −worse than `{s['references'][side]}`, of the combinations)")
        parts.append("")
        parts.append(f"| {side} | kind | " + " | ".join(tiers) + " | reproduce |")
        parts.append("|---|---|" + "---|" * len(tiers) + "---|")
        for e in board:
            cells = []
            for t in tiers:
                v = e["tiers"].get(t)
                cells.append("—" if v is None else
                             f"{v['rate']:.2f} · {v['survival']:.1f} s · "
                             f"+{v['better']}/−{v['worse']} of {v['combinations']}")
            cmd = "(Python object)" if e["command"] is None else f"`{e['command']}`"
            kind = e["kind"] + (" (did not run: see the notes)"
                                if all(v is None for v in e["tiers"].values()) else "")
            parts.append(f"| {e[side]} | {kind} | " + " | ".join(cells) + f" | {cmd} |")
        parts.append("")
    return "\n".join(parts).rstrip() + "\n"


def headroom_markdown(report: Mapping[str, Any]) -> str:
    lines = ["| tier | strongest scripted prey | best scripted predator on it | enclosed "
             "[Wilson 95 %] | cells × prey separating scripted predators |",
             "|---|---|---|---|---|"]
    for t, h in report["headroom"].items():
        st = h["strongest"]
        seps = sorted({f"{x['cell']} × {x['prey']}" for x in h["separated"]})
        sep_text = f"{len(seps)}: " + ", ".join(seps[:4]) + (" …" if len(seps) > 4 else "") \
            if seps else "none"
        if st is None:
            lines.append(f"| {t} | — | — | — | {sep_text} |")
            continue
        lines.append(f"| {t} | {st['prey']} | {st['best_predator']} | "
                     f"{st['enclosure_rate']:.2f} [{st['ci_low']:.2f}, {st['ci_high']:.2f}] "
                     f"(n = {st['episodes']}) | {sep_text} |")
    return "\n".join(lines) + "\n"


def tables_markdown(report: Mapping[str, Any]) -> str:
    """The predator and prey tables, per cell, with the paired columns."""
    out = []
    refs = report["settings"]["references"]
    if report["predators"]:
        out += [f"### Predators against the prey suites (reference `{refs['predator']}`)", "",
                "| tier | cell | prey | predator | n | enclosed | time to enclose s | survival s "
                "| robot contact | Δ survival s vs ref | won/tied/lost % |",
                "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in report["predators"]:
            out.append(f"| {r['tier']} | {r['cell']} | {r['prey']} | {r['predator']} | "
                       f"{r['episodes']} | {_ci_text(r, 'enclosure_rate')} | "
                       f"{_ci_text(r, 'time_to_enclose_mean', '.1f')} | "
                       f"{_ci_text(r, 'survival_mean', '.1f')} | "
                       f"{_f(r['robot_contact_rate'])} | "
                       f"{_ci_text(r, 'd_survival_mean', '.1f')} | {_wtl(r, 'predator')} |")
        out.append("")
    if report["prey"]:
        out += [f"### Prey against the predator suites (reference `{refs['prey']}`)", "",
                "| tier | cell | predator | prey | n | escaped | survival s | Δ survival s vs ref "
                "| won/tied/lost % |", "|---|---|---|---|---|---|---|---|---|"]
        for r in report["prey"]:
            out.append(f"| {r['tier']} | {r['cell']} | {r['predator']} | {r['prey']} | "
                       f"{r['episodes']} | {_ci_text(r, 'escape_rate')} | "
                       f"{_ci_text(r, 'survival_mean', '.1f')} | "
                       f"{_ci_text(r, 'd_survival_mean', '.1f')} | {_wtl(r, 'prey')} |")
        out.append("")
    return "\n".join(out)


def timing_line(report: Mapping[str, Any]) -> str:
    t = report["timing"]
    line = (f"{t['episodes']} episodes ({t['combinations']} combinations) in {t['wall_s']:.1f} s "
            f"wall, {t['cpu_s']:.1f} s CPU ({t.get('jobs', 1)} "
            f"process{'es' if t.get('jobs', 1) > 1 else ''})")
    if t.get("compile_s", 0.0) >= 0.1:
        line += f" ({t['compile_s']:.1f} s of it compiling the kernels: a first run)"
    return line


def report_markdown(report: Mapping[str, Any]) -> str:
    """Everything as one markdown page: settings, leaderboard, headroom, tables, notes."""
    s = report["settings"]
    head = [f"# hunting-env benchmark — {', '.join(s['tiers'])}", "",
            f"Suite digest `{s['suite_digest']}`; seeds: "
            + "; ".join(f"{t} {r}" for t, r in s["seeds"].items())
            + (" (held out)" if s["held_out"] else "")
            + (f"; max_cycles = {s['max_cycles']}" if s["max_cycles"] else "")
            + (" — a --quick smoke run, not a result" if s["quick"] else "") + ".", "",
            timing_line(report) + ".", "", "## Leaderboard", "", leaderboard_markdown(report),
            "## Headroom", "", headroom_markdown(report), "## Tables", "",
            tables_markdown(report)]
    if report["notes"]:
        head += ["## Skipped", ""] + [f"- {n}" for n in report["notes"]] + [""]
    return "\n".join(head)


# -- files -------------------------------------------------------------------------------------
def _write_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with outfiles.open_text(path, newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in json_safe(dict(r)).items()})


def write_outputs(report: dict[str, Any], out: Path) -> dict[str, str]:
    """Write :data:`OUTPUT_FILES` into ``out`` (through ``hunting_env.outfiles``: a link planted
    at a name is replaced, never written through); returns their paths by name."""
    for name in OUTPUT_FILES:
        if (out / name).is_dir():
            raise ValueError(f"output folder {str(out)!r} holds a folder {name!r} where the file "
                             "goes: allowed another folder, or remove it")
    files = {name: str(out / name) for name in OUTPUT_FILES}
    report["files"] = files
    _write_csv(report["predators"], out / "predators.csv")
    _write_csv(report["prey"], out / "prey.csv")
    _write_csv(report["episodes"], out / "episodes.csv")
    outfiles.write_text(out / "leaderboard.md", leaderboard_markdown(report) + "\n"
                        + headroom_markdown(report))
    outfiles.write_text(out / "report.md", report_markdown(report))
    outfiles.write_text(out / "benchmark.json",
                        json.dumps(json_safe(report), indent=1, allow_nan=False) + "\n")
    return files
