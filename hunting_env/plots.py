"""Compatibility re-exports: matplotlib figures of recorded runs moved (2.0) to
:mod:`hunting_env.analysis.plots`; names imported from here keep working, new code should import
from there."""

from .analysis.plots import (
    ROBOT_COLORS,
    compare_paths,
    mode_switches,
    paper_figure5,
    paper_figure6,
    plot_headings,
    plot_paths,
    plot_sweep,
    robot_color,
    save,
    unwrap_degrees,
)

__all__ = ["ROBOT_COLORS", "compare_paths", "mode_switches", "paper_figure5", "paper_figure6",
           "plot_headings", "plot_paths", "plot_sweep", "robot_color", "save", "unwrap_degrees"]
