"""Compatibility re-exports: the paper's figures (``hunting-env figures``) moved (2.0) to
:mod:`hunting_env.analysis.figures`; names imported from here keep working, new code should
import from there."""

from .analysis.figures import (
    events_table,
    main,
    paper_trajectory,
    save_figure,
)

__all__ = ["events_table", "main", "paper_trajectory", "save_figure"]

if __name__ == "__main__":  # python -m hunting_env.figures, as before the move
    raise SystemExit(main())
