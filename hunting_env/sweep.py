"""Compatibility re-exports: the seeded sweep (``hunting-env sweep``) moved (2.0) to
:mod:`hunting_env.analysis.sweep`; names imported from here keep working, new code should import
from there."""

from .analysis.sweep import (
    ARENA_HALF,
    GRID_AXES,
    GRID_EPISODES,
    GRIDS,
    TARGET_CELL_ENCLOSURE,
    TARGET_ENCLOSURE,
    TARGET_PREY,
    cell_config,
    check_grid,
    check_targets,
    grid_cells,
    grid_markdown,
    guards_enclose,
    main,
    markdown,
    run_batch,
    run_cell,
    run_grid,
    smallest_formation_radius,
    worst_cells,
)

__all__ = ["ARENA_HALF", "GRID_AXES", "GRID_EPISODES", "GRIDS", "TARGET_CELL_ENCLOSURE",
           "TARGET_ENCLOSURE", "TARGET_PREY", "cell_config", "check_grid", "check_targets",
           "grid_cells", "grid_markdown", "guards_enclose", "main", "markdown", "run_batch",
           "run_cell", "run_grid", "smallest_formation_radius", "worst_cells"]

if __name__ == "__main__":  # python -m hunting_env.sweep, as before the move
    raise SystemExit(main())
