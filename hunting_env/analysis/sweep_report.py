"""``hunting-env sweep``'s verdicts and tables: the targets a sweep or a grid must meet, and
its rows (from :mod:`~hunting_env.analysis.sweep_run`) as markdown.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

TARGET_PREY = ("straight", "sinusoid", "turn")
"""Prey models the robust rule must enclose in at least TARGET_ENCLOSURE of the episodes."""
TARGET_ENCLOSURE = 0.95
TARGET_CELL_ENCLOSURE = 0.95
"""A grid cell meets its target with no contact and at least this enclosure rate."""
_WORST = 10


def check_targets(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The robust rule's missed targets (empty = all met), as sentences."""
    missed = []
    for r in rows:
        if r["rule"] != "robust":
            continue
        where = f"{r['prey']} prey, {r['n_obstacles']} obstacles"
        if r["robot_contacts"]:
            missed.append(f"{where}: {r['robot_contacts']} robot–robot contacts "
                          f"(seeds {r['robot_contact_seeds']})")
        if r["obstacle_contacts"]:
            missed.append(f"{where}: {r['obstacle_contacts']} robot–obstacle contacts "
                          f"(seeds {r['obstacle_contact_seeds']})")
        if r["prey"] in TARGET_PREY and r["enclosure_rate"] < TARGET_ENCLOSURE:
            missed.append(f"{where}: enclosure rate {r['enclosure_rate']:.3f} < "
                          f"{TARGET_ENCLOSURE} (seeds {r['not_enclosed_seeds']})")
    return missed


def markdown(rows: Sequence[dict[str, Any]], d: float) -> str:
    """The sweep as markdown tables, one per obstacle count."""
    out = []
    for m in dict.fromkeys(r["n_obstacles"] for r in rows):
        sub = [r for r in rows if r["n_obstacles"] == m]
        out += [
            f"### {sub[0]['episodes']} random scenarios, {m} obstacles",
            "",
            "| prey | rule | enclosed | median time to enclose (s) | episodes with robot–robot "
            "contact | episodes with robot–obstacle contact | min separation (m) "
            "| min obstacle clearance (m) |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in sub:
            clear = r["min_obstacle_clearance"]
            clear_txt = f"{clear:.2f}" if math.isfinite(clear) else "—"
            obst_txt = f"{100 * r['obstacle_contact_rate']:.1f} %" if m else "—"
            out.append(
                f"| {r['prey']} | {r['rule']} | {100 * r['enclosure_rate']:.1f} % "
                f"| {r['median_time_to_enclose']:.1f} | {100 * r['robot_contact_rate']:.1f} % "
                f"| {obst_txt} | {r['min_separation']:.2f} | {clear_txt} |")
        out.append("")
    out.append(f"Contact: robot centres closer than 2d = {2 * d:g} m; a robot centre closer "
               f"than d = {d:g} m to an obstacle's surface.")
    out.append("")
    return "\n".join(out)


def _badness(row: dict[str, Any]) -> tuple:
    return (row["enclosure_rate"], -row["contacts_total"],
            np.nan_to_num(row["stay_in_band_rate"], nan=1.0))


def worst_cells(rows: Sequence[dict[str, Any]], k: int = _WORST) -> list[dict[str, Any]]:
    """The ``k`` worst accepted cells: lowest enclosure rate, then most contacts, then the
    lowest rate of staying in the band after enclosure."""
    return sorted((r for r in rows if "refused" not in r), key=_badness)[:k]


def check_grid(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Accepted cells missing the targets (a contact of any kind, or enclosure below 95 %)."""
    missed = []
    for r in rows:
        if "refused" in r:
            continue
        if r["contacts_total"] or r["enclosure_rate"] < TARGET_CELL_ENCLOSURE:
            missed.append(f"{_cell_name(r)}: enclosed {100 * r['enclosure_rate']:.0f} %, "
                          f"{r['contacts_total']} contacts")
    return missed


def _cell_name(r: dict[str, Any]) -> str:
    return (f"N={r['n_robots']} l0={r['l0']:g} obstacles={r['n_obstacles']} "
            f"vp/vi={r['ratio']:g} {r['prey']} arena={'on' if r['arena'] else 'off'} "
            f"{r['rule']}")


def _contact_text(c: dict[str, int]) -> str:
    """A cell's contact counts, ``kind count`` pairs: rr robot–robot, ro robot–obstacle, rw
    robot–wall, prey robot–prey touches; other kinds by their key (``prey_wall``, …)."""
    short = {"robot_collisions": "rr", "obstacle_collisions": "ro", "wall_collisions": "rw",
             "prey_touches": "prey"}
    return " ".join(f"{short.get(k, k.removesuffix('_collisions'))} {v}" for k, v in c.items())


_GRID_HEADER = ("| N | l0 (m) | obstacles | vp/vi | prey | arena | rule | enclosed | median time "
                "(s) | contacts to end | contacts in hold | guards at end (mean, min) | "
                "guards enclose at end | all stay in band (hold) | guards hold |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def _grid_line(r: dict[str, Any]) -> str:
    def pct(x: float) -> str:
        return "—" if math.isnan(x) else f"{100 * x:.0f} %"
    return (f"| {r['n_robots']} | {r['l0']:g} | {r['n_obstacles']} | {r['ratio']:g} "
            f"| {r['prey']} | {'on' if r['arena'] else 'off'} | {r['rule']} "
            f"| {pct(r['enclosure_rate'])} | {r['median_time_to_enclose']:.1f} "
            f"| {_contact_text(r['contacts'])} | {_contact_text(r['contacts_in_hold'])} "
            f"| {r['guards_at_end_mean']:.1f}, {r['guards_at_end_min']} "
            f"| {pct(r['guards_enclose_at_end_rate'])} | {pct(r['stay_in_band_rate'])} "
            f"| {pct(r['guards_hold_rate'])} |")


def grid_markdown(rows: Sequence[dict[str, Any]], full_limit: int = 300) -> str:
    """The grid as markdown: a summary, the worst ten cells, every cell (up to
    ``full_limit``) and the refused cells with their reasons."""
    ok = [r for r in rows if "refused" not in r]
    refused = [r for r in rows if "refused" in r]
    out = [f"{len(ok)} cells run, {len(refused)} refused by the config."]
    if ok:
        meets = sum(1 for r in ok if not r["contacts_total"]
                    and r["enclosure_rate"] >= TARGET_CELL_ENCLOSURE)
        out += [f"Cells with 0 contacts and ≥ {100 * TARGET_CELL_ENCLOSURE:.0f} % enclosed: "
                f"{meets} of {len(ok)}; episodes {sum(r['episodes'] for r in ok)}, "
                f"contacts {sum(r['contacts_total'] for r in ok)}.", "",
                f"### The {min(_WORST, len(ok))} worst cells", "", _GRID_HEADER]
        out += [_grid_line(r) for r in worst_cells(ok)]
        if len(ok) <= full_limit:
            out += ["", "### Every cell", "", _GRID_HEADER] + [_grid_line(r) for r in ok]
    if refused:
        out += ["", "### Refused cells", ""]
        out += [f"- N={r['n_robots']} l0={r['l0']}: {r['refused']}" for r in refused[:50]]
        if len(refused) > 50:
            out.append(f"- … and {len(refused) - 50} more (sweep.json)")
    out += ["", "Contacts: rr = robot–robot, ro = robot–obstacle, rw = robot–wall, prey_obstacle "
            "and prey_wall = the prey's (onsets), prey = episodes with a robot–prey touch; "
            "guards = robots within enclose_band × l0 of the prey; hold = H (the capture rule's "
            "hold, hold_time_required) after the enclosure.", ""]
    return "\n".join(out)

