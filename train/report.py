"""What a trainer prints when it is done: readable tables (rich) of the run and its evaluations."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

METRICS = {
    "enclosure_rate": ("enclosure rate", "{:.2f}"),
    "time_to_enclose": ("time to enclose (s)", "{:.1f}"),
    "censored_time_to_enclose": ("survival (s)", "{:.1f}"),
    "capture_rate": ("robot–prey contact rate", "{:.2f}"),
    "collisions": ("robot–robot contacts / ep.", "{:.2f}"),
    "robot_contact_rate": ("episodes with robot–robot contact", "{:.2f}"),
    "obstacle_contact_rate": ("episodes with obstacle contact", "{:.2f}"),
    "episodes": ("episodes", "{:.0f}"),
}
"""Evaluation keys shown, with their labels and formats (others are shown as they are)."""


def _fmt(value: Any, spec: str = "{:.3g}") -> str:
    if value in ("nan", "inf", "-inf"):  # how the JSON files hold them
        value = float(value)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return "–" if isinstance(value, float) and math.isnan(value) else spec.format(value)
    return str(value)


def _console() -> Any:
    from rich.console import Console

    return Console(highlight=False)


def run_table(out: Mapping[str, Any], title: str) -> Any:
    """A rich Table of one run: its progress and timing, the last and the best evaluation."""
    from rich.table import Table

    timing = out["timing"]
    last, best = out.get("evaluation"), out.get("best")
    table = Table(title=title, title_justify="left", show_header=True,
                  caption="time to enclose: mean over enclosed episodes; survival: mean time to "
                  "enclosure, never enclosed = the episode length", caption_justify="left")
    table.add_column("")
    heads = [("last", last), ("best", best)]
    heads = [(h, e) for h, e in heads if e is not None]
    for head, ev in heads:
        table.add_column(f"{head} (step {ev['timesteps']:,})", justify="right")
    if not heads:
        table.add_column("value", justify="right")
    present = {k for _, e in heads for k in e} - {"timesteps", "score", "best"}
    for prefix, where in (("", ""), ("paper_", "Table 1: ")):
        keys = [prefix + k for k in METRICS if prefix + k in present]
        if prefix == "":
            keys += sorted(k for k in present if not k.startswith("paper_")
                           and k not in METRICS)
        for key in keys:
            label, spec = METRICS.get(key[len(prefix):], (key.replace("_", " "), "{:.3g}"))
            table.add_row(where + label, *[_fmt(e.get(key, float("nan")), spec)
                                           for _, e in heads])
    steps = f"{timing['timesteps']:,} of {timing['target_timesteps']:,}"
    rows = [("timesteps", steps),
            ("wall time (s)", f"{timing['wall_seconds']:.1f}"),
            ("steps / s", f"{timing['steps_per_second']:,.0f}")]
    if "env_share" in timing:
        rows.append(("env share of wall time", f"{timing['env_share']:.0%}"))
    if timing.get("interrupted"):
        rows.append(("interrupted (Ctrl-C)", "yes"))
    table.add_section()
    for label, value in rows:
        table.add_row(label, value, *[""] * (max(len(heads), 1) - 1))
    return table


def print_run(out: Mapping[str, Any], title: str) -> None:
    """Print :func:`run_table` and where the run is, with the command that resumes it when it
    was interrupted."""
    console = _console()
    console.print(run_table(out, title))
    console.print(f"run folder: {out['run_dir']}")
    if out["timing"].get("interrupted"):
        console.print(f"resume with: hunting-env train {out.get('mode', 'MODE')} --resume "
                      f"{out['run_dir']}")


def rounds_table(history: Sequence[Mapping[str, Any]], matchups: Mapping[str, str]) -> Any:
    """A rich Table of self-play rounds: enclosure rate and survival per match-up."""
    from rich.table import Table

    table = Table(title="self-play rounds (enclosure rate / survival s)", title_justify="left")
    table.add_column("round", justify="right")
    for label in matchups.values():
        table.add_column(label, justify="right")
    for row in history:
        cells = [f"{row[k]['enclosure_rate']:.2f} / {row[k]['censored_time_to_enclose']:.1f}"
                 for k in matchups]
        table.add_row(str(row["round"]), *cells)
    return table


def print_rounds(history: Sequence[Mapping[str, Any]], matchups: Mapping[str, str],
                 run_dir: str) -> None:
    console = _console()
    console.print(rounds_table(history, matchups))
    console.print(f"run folder: {run_dir}")


__all__ = ["print_rounds", "print_run", "rounds_table", "run_table"]
