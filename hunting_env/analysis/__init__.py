"""Analysis tools built on the simulator: the paper's figures, plots of recorded runs, sweeps.

- :mod:`~hunting_env.analysis.figures`: ``hunting-env figures``, the paper's Fig. 5 and Fig. 6
  and the per-robot events;
- :mod:`~hunting_env.analysis.plots`: matplotlib figures of trajectories and sweep rows
  (matplotlib, the ``[render]`` extra, is imported only when one is drawn);
- :mod:`~hunting_env.analysis.sweep`: ``hunting-env sweep``, the command; its runs are in
  :mod:`~hunting_env.analysis.sweep_run`, its targets and tables in
  :mod:`~hunting_env.analysis.sweep_report`.

Nothing is imported here: each tool loads what it needs when it is imported. The old paths
``hunting_env.figures``, ``hunting_env.plots`` and ``hunting_env.sweep`` are these modules
(``hunting_env._aliases``).
"""
