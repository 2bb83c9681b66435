"""``hunting-env evaluate``: seeded evaluation of predator policies × prey policies × scenarios.

The project's main job: the paper's controller and its variants against every scripted prey,
on the paper's scenario and on random scenarios with obstacles, with 95% confidence intervals::

    hunting-env evaluate                                   # the default cells (below)
    hunting-env evaluate --predators deviated runs/pred/best.zip --prey apollonius \\
        --scenarios random --episodes 200 --out out/eval-apollonius

or from Python::

    from hunting_env.baselines.evaluate import evaluate
    report = evaluate(predators=["deviated", "pure"], prey=["straight"], scenarios=["random"],
                      episodes=50, out="out/evaluate")
    report["results"][0]["enclosure_rate"]

Policies
--------
Predators (``PREDATORS``): ``deviated`` (deviated pursuit, Table 1 α = ±15°, robust avoidance),
``deviated-paper`` (the paper's avoidance rule as written), ``deviated-none`` (no robot–robot
avoidance), ``pure`` / ``pure-paper`` (pure pursuit α = 0), ``collision_course`` /
``collision_course-paper`` (α_cc = asin(vp sin ψ / vi)), ``random`` (uniform actions), the
path of a Stable-Baselines3 ``.zip`` (PPO/A2C, SAC, TD3) trained on robot observations with
shared parameters (one row per robot, ``row = env * N + i``), or an ``.npz`` — an SB3 model in
the code-free format (``hunting_env.policies.sb3_npz``, e.g. from ``train --export PATH.npz``)
or a NumPy export (``hunting_env.policies.mlp``, e.g. from ``hunting-env train rllib``), told
apart by the ``format`` in its ``meta`` —, or a shipped policy by name (``residual``:
``hunting_env.policies``), or a controller a user registers by name
(``hunting_env.registry.register_controller(name, factory)``, ``factory(cfg)`` returning an
object with ``predict()``; from the command line ``--import MODULE`` imports the module that
registers it; see ``baselines.controllers``). The named built-ins are registered controllers
too, presets that run as the core's built-in controller (``HuntingConfig.controller``), which
``baselines.controllers`` reproduces bit for bit from observations.

Policy files run no code: a ``.zip`` is loaded without unpickling anything
(``hunting_env.policies.safe_load``; one that needs a pickle is refused unless ``--trust-pickle`` /
``trust_pickle=True``), an ``.npz`` holds numbers and a JSON string only (either kind).

Prey (``PREY``): the scripted models ``straight``, ``sinusoid``, ``turn``, ``apollonius``,
``repulsive``, ``gap``, ``jink``, ``breakout`` (the core's, ``HuntingConfig.prey``), ``random``,
a shipped policy (``ppo``) or a ``.zip`` / ``.npz`` trained on prey observations. Python
callers may also pass any object with SB3's ``predict()`` (or a ``{label: spec}`` mapping).

Threads: ``--torch-threads N`` (default 1, as training) caps torch's threads for SB3 policies.

Labels: each policy is named in the results by ``LABEL=SPEC`` when given so
(``mine=runs/a/best.zip``), else by its name, or a ``.zip`` by its file name without the
suffix — lengthened by its folders (``a/best``, ``b/best``) when two files share a name.

Checks: :func:`prepare_evaluation` resolves and checks everything (names, ``.zip`` files loaded
with their algorithm and spaces checked, labels, seed, the output folder created and probed,
the packages the figures need) before the first episode, so a bad input never costs a run;
the command prints such a refusal as one line and exits with status 2. It also plans every
cell (:func:`plan_cells`): a cell a policy cannot run (its observations are of another N, as
a policy for 4 robots on ``random-n3-fast``) is skipped with a one-line note on stderr
(``settings.skipped`` in results.json), so a run never stops midway.

Scenarios (``SCENARIOS``): ``paper`` (Table 1; no randomness, so a combination of deterministic
policies runs one episode: every further one would repeat it exactly), ``random`` (seeded
placements with ``n_obstacles=2``), ``random-free`` (no obstacles) and ``chase`` (robots start
6–12 m behind the prey, within 45° of its tail; ``hunting_env.core.scenarios``). Harder
variants: ``random-fast`` and ``chase-fast`` (the prey at FAST_PREY_SPEED = 2.7 m/s,
vp/vi = 0.9) and ``random-n3-fast`` (also N = 3 robots).

Default cells (``DEFAULT_CELLS``): with neither ``--prey`` nor ``--scenarios``, each scenario
runs its own prey against every default predator — every prey on ``paper`` and ``random``, and
the hard cells where the controllers part (see ``DEFAULT_CELLS``).

Episodes
--------
All episodes of a combination run as one batch of the core, ``HuntingSim(cfg, batch_size=E)``,
episode b seeded ``seed + b`` (so every combination meets the same E scenarios: paired
comparisons). Each episode ends at termination (enclosure held) or truncation (``max_cycles``);
its metrics are taken at that step (finished worlds keep stepping with the batch but are no
longer read). No autoreset.

Metrics (keys of each row of ``results.json`` / ``results.csv``)
----------------------------------------------------------------
Identity: ``predator``, ``prey``, ``scenario``, ``episodes``, ``deterministic`` (one exact
episode: no intervals), ``seed`` (episodes use seed … seed + episodes − 1).

Rates (fraction of episodes, Wilson 95% interval ``*_ci_low`` / ``*_ci_high``):
``enclosure_rate`` (enclosed and held before max_cycles), ``capture_rate`` (any robot touched
the prey), ``robot_collision_episode_rate``, ``obstacle_collision_episode_rate`` (episodes with
at least one contact).

Means (percentile-bootstrap 95% interval ``*_ci_low`` / ``*_ci_high``, 2000 seeded resamples):
``time_to_enclose_mean`` (s, over enclosed episodes; with ``time_to_enclose_median`` and
``enclosed_episodes``), ``min_separation_mean`` (m, each episode's smallest robot–robot centre
distance; ``min_separation_worst`` the smallest over episodes; contact below 2d),
``robot_collisions_mean``, ``obstacle_collisions_mean`` (contact onsets per episode),
``min_obstacle_clearance_mean`` (m, robot centre to obstacle surface; contact below d;
``min_obstacle_clearance_worst``; empty without obstacles), ``path_length_mean`` (m, mean robot
path), ``episode_time_mean`` (s). Empty values (no enclosed episode, no obstacle, one episode) are
``null`` in JSON and empty in CSV.

Output folder (default ``out/evaluate/``): ``results.json`` (``settings``, ``timing``,
``results``, ``files``), ``results.csv`` (the rows), ``episodes.csv`` (one row per episode),
``comparison.png`` (enclosure rate, time to enclose over the enclosed episodes, episodes with
robot–robot and with robot–obstacle contact per combination, with intervals),
``trajectories.png`` (paths of prey and robots in episode 0 of every predator × scenario
against the first prey) and ``episode.gif`` (episode 0 of the first combination). The
markdown table goes to stdout.

Layout
------
One module per job, this package re-exporting every public name:

- ``specs``: names, labels, policy files (``.zip`` / ``.npz`` loading, space checks) → ``Side``
- ``settings``: the scenario settings (``SCENARIOS``) and the default cells
- ``stats``: Wilson and bootstrap intervals
- ``run``: planning, running and summarizing (``evaluate``, ``run_episodes``, ``summarize``)
- ``report``: the output folder, JSON / CSV, the markdown table
- ``figures``: comparison.png, trajectories.png, episode.gif (matplotlib, imageio: optional)
- ``cli``: the argparse front (``main``); ``python -m hunting_env.baselines.evaluate`` runs it
"""

from __future__ import annotations

from .cli import build_parser, import_modules, main
from .figures import (
    GIF_FRAMES,
    GIF_SIZE,
    check_figure_extras,
    plot_comparison,
    plot_trajectories,
    trajectory_sample,
    write_figures,
    write_gif,
)
from .report import (
    OUTPUT_FILES,
    TABLE_COLUMNS,
    check_out,
    markdown_table,
    table_notes,
    timing_line,
    write_csv,
    write_json,
    write_report,
)
from .run import (
    DEFAULT_TORCH_THREADS,
    Batch,
    Plan,
    cap_torch_threads,
    evaluate,
    plan_cells,
    prepare_evaluation,
    run_episodes,
    run_evaluation,
    summarize,
)
from .settings import (
    DEFAULT_CELLS,
    DEFAULT_EPISODES,
    DEFAULT_OUT,
    DEFAULT_PREDATORS,
    DEFAULT_PREY,
    DEFAULT_SCENARIOS,
    FAST_PREY_SPEED,
    FASTER_PREY_SPEED,
    SCENARIOS,
    scenario_config,
)
from .specs import (
    PREDATORS,
    PREY,
    SB3_ALGORITHMS,
    SHIPPED_PREDATORS,
    SHIPPED_PREY,
    Side,
    default_labels,
    load_exported,
    load_sb3,
    resolve_predator,
    resolve_prey,
    split_label,
)
from .stats import BOOTSTRAP_RESAMPLES, CONFIDENCE, bootstrap_mean_interval, wilson_interval

__all__ = [
    "BOOTSTRAP_RESAMPLES", "CONFIDENCE", "DEFAULT_CELLS", "DEFAULT_EPISODES", "DEFAULT_OUT",
    "DEFAULT_PREDATORS", "DEFAULT_PREY", "DEFAULT_SCENARIOS", "DEFAULT_TORCH_THREADS",
    "FASTER_PREY_SPEED", "FAST_PREY_SPEED", "GIF_FRAMES", "GIF_SIZE", "OUTPUT_FILES",
    "PREDATORS", "PREY", "SB3_ALGORITHMS", "SCENARIOS", "SHIPPED_PREDATORS", "SHIPPED_PREY",
    "TABLE_COLUMNS", "Batch", "Plan", "Side", "bootstrap_mean_interval", "build_parser",
    "cap_torch_threads", "check_figure_extras", "check_out", "default_labels", "evaluate",
    "import_modules", "load_exported", "load_sb3", "main", "markdown_table", "plan_cells",
    "plot_comparison", "plot_trajectories", "prepare_evaluation", "resolve_predator",
    "resolve_prey", "run_episodes", "run_evaluation", "scenario_config", "split_label",
    "summarize", "table_notes", "timing_line", "trajectory_sample", "wilson_interval",
    "write_csv", "write_figures", "write_gif", "write_json", "write_report",
]
