"""The report of an evaluation: the output folder, results.json / results.csv / episodes.csv,
and the markdown table with its column notes.

The figures and the GIF are ``figures``' job; :func:`write_report` calls it when asked.
"""

from __future__ import annotations

import csv
import json
import math
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hunting_env import outfiles
from hunting_env.core.rollout import Trajectory

from .figures import write_figures, write_gif

__all__ = ["OUTPUT_FILES", "TABLE_COLUMNS", "check_out", "markdown_table", "table_notes",
           "timing_line", "write_csv", "write_json", "write_report"]

OUTPUT_FILES = ("results.json", "results.csv", "episodes.csv", "comparison.png",
                "trajectories.png", "episode.gif")
"""What ``evaluate`` writes into its output folder (the figures and the GIF unless skipped)."""


def check_out(out: str | Path) -> Path:
    """The output folder, created if missing and proven writable (a probe file is created and
    removed), else ``ValueError`` saying why — so a bad ``out`` fails before any episode."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ValueError(f"output folder {str(path)!r} is a file: allowed a folder (created if "
                         "missing)")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise ValueError(f"output folder {str(path)!r} cannot be written "
                         f"({exc.strerror or exc}): allowed a writable folder") from None
    for name in OUTPUT_FILES:
        if (path / name).is_dir():
            raise ValueError(f"output folder {str(path)!r} holds a folder {name!r} where the "
                             "file goes: allowed another folder, or remove it")
    return path


# -- files --------------------------------------------------------------------------------------
def json_safe(x: Any) -> Any:
    """JSON-safe: NaN / ±inf → None, NumPy scalars → Python, tuples → lists, keys → str
    (``evaluate``'s and ``benchmark``'s files)."""
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def write_json(report: Mapping[str, Any], path: Path) -> None:
    """``report`` as indented JSON (NaN → null), written atomically (``outfiles``)."""
    outfiles.write_text(path, json.dumps(json_safe(report), indent=2, allow_nan=False) + "\n")


def write_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    """``rows`` as CSV, the first row's keys the header (None / NaN → empty)."""
    keys = list(rows[0]) if rows else []
    with outfiles.open_text(path, newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in json_safe(dict(r)).items()})


def write_report(report: Mapping[str, Any], episode_rows: Sequence[Mapping[str, Any]],
                 trajs: Mapping[tuple[str, str, str], Trajectory], out: Path, gif: bool = True,
                 plots: bool = True) -> dict[str, str]:
    """Write results.csv, episodes.csv, the figures and the GIF into ``out``; return the paths
    by kind (results.json is written by ``evaluate`` last, with these paths in it)."""
    out.mkdir(parents=True, exist_ok=True)
    files = {"json": str(out / "results.json"), "csv": str(out / "results.csv"),
             "episodes_csv": str(out / "episodes.csv")}
    rows = report["results"]
    write_csv(rows, out / "results.csv")
    write_csv(episode_rows, out / "episodes.csv")
    if plots:
        files.update(write_figures(rows, trajs, out, report["settings"]["confidence"],
                                   report["settings"]["seed"]))
    if gif and trajs:
        files.update(write_gif(trajs, out))
    return files


def _fmt(x: Any, spec: str = ".2f") -> str:
    """``x`` formatted, or "—" for a missing or non-finite value."""
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def _with_ci(r: Mapping[str, Any], key: str, spec: str, lo: str | None = None,
             hi: str | None = None) -> str:
    """``r[key]`` with its interval in brackets when it has one."""
    v = r[key]
    lo_v, hi_v = r[lo or key + "_ci_low"], r[hi or key + "_ci_high"]
    s = _fmt(v, spec)
    if s != "—" and isinstance(lo_v, float) and math.isfinite(lo_v):
        s += f" [{_fmt(lo_v, spec)}, {_fmt(hi_v, spec)}]"
    return s


TABLE_COLUMNS: dict[str, str] = {
    "n": "episodes run (1 for a deterministic combination on the paper scenario)",
    "enclosed": "fraction of episodes enclosed (and held) before max_cycles [Wilson 95% CI]",
    "touched prey": "fraction of episodes in which a robot touched the prey (capture by "
                    "contact; not robot–robot contact) [Wilson 95% CI]",
    "time to enclose s": "mean over the enclosed episodes only [bootstrap 95% CI] "
                         "(median in parentheses)",
    "min sep m": "each episode's smallest robot–robot centre distance: mean (worst); contact "
                 "below 2d = 0.6 m",
    "robot–robot contacts": "contact onsets per episode, mean (% of episodes with any)",
    "obstacle contacts": "robot–obstacle contact onsets per episode, mean (% of episodes with "
                         "any)",
    "obstacle clearance m": "each episode's smallest robot-centre to obstacle-surface distance: "
                            "mean (worst); contact below d = 0.3 m; — without obstacles",
    "path m": "mean path length of a robot",
}
"""Header of each column of :func:`markdown_table` → what it means (printed under the table)."""


def markdown_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The results as a GitHub-flavoured markdown table (95% intervals in brackets; the
    columns are explained in :data:`TABLE_COLUMNS`)."""
    head = "| predator | prey | scenario | " + " | ".join(TABLE_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (3 + len(TABLE_COLUMNS))]
    for r in rows:
        tte = _with_ci(r, "time_to_enclose_mean", ".1f")
        if tte != "—":
            tte += f" ({_fmt(r['time_to_enclose_median'], '.1f')})"
        sep = f"{_fmt(r['min_separation_mean'])} ({_fmt(r['min_separation_worst'])})"
        rc = (f"{_fmt(r['robot_collisions_mean'])} "
              f"({_fmt(100 * r['robot_collision_episode_rate'], '.0f')}%)")
        oc = (f"{_fmt(r['obstacle_collisions_mean'])} "
              f"({_fmt(100 * r['obstacle_collision_episode_rate'], '.0f')}%)")
        clr = (f"{_fmt(r['min_obstacle_clearance_mean'])} "
               f"({_fmt(r['min_obstacle_clearance_worst'])})")
        if clr.startswith("—"):
            clr = "—"
        lines.append(
            f"| {r['predator']} | {r['prey']} | {r['scenario']} | {r['episodes']} | "
            f"{_with_ci(r, 'enclosure_rate', '.2f')} | {_with_ci(r, 'capture_rate', '.2f')} | "
            f"{tte} | {sep} | {rc} | {oc} | {clr} | {_fmt(r['path_length_mean'], '.1f')} |")
    return "\n".join(lines)


def table_notes() -> str:
    """What each column of :func:`markdown_table` means, one line each."""
    return "\n".join(f"- {head}: {meaning}" for head, meaning in TABLE_COLUMNS.items())


def timing_line(t: Mapping[str, float]) -> str:
    """The run's timing (``report["timing"]``) as the command prints it; the time numba spent
    compiling the kernels (a first run: they are cached afterwards) named when it matters."""
    wall = f"{t['wall_s']:.1f} s"
    if t.get("compile_s", 0.0) >= 0.1:
        wall += (f" ({t['compile_s']:.1f} s of it compiling the kernels: a first run, they are "
                 "cached now)")
    line = (f"{t['episodes']} episodes in {wall}: {t['episodes_per_s']:.1f} episodes/s, "
            f"{t['env_steps_per_s']:.0f} world-steps/s")
    if "total_wall_s" in t:  # the output folder was written (figures or not: --no-plots)
        line += f" (with writing the output files: {t['total_wall_s']:.1f} s)"
    return line


