"""Initial states: scenario families, registered by name and sampled in batches.

``HuntingConfig.scenario`` names an entry of ``hunting_env.registry.scenarios``; the entry is an
object with the ``base.Scenario`` protocol (``draws``, ``sample``, ``check``,
``default_obstacles``, ``params``). The built-ins are registered the same way a user's family
is (``docs/extending.md``):

- ``'random'`` (the default) and ``'chase'``: seeded rings around the prey (``ring``; compiled
  placement, ``_start_kernels``);
- ``'paper'``: Table 1 (``paper``).

``base`` holds the protocol, the placement rules every start is checked by, and
``initial_state``, which runs the configured family and applies a given start. Every name
other modules import from ``hunting_env.core.scenarios`` is re-exported here.
"""

from __future__ import annotations

from .base import (
    _FAR,
    START_CLEARANCE,
    Placement,
    Scenario,
    _body_gaps,
    _clear_of,
    _describe,
    _fixed_obstacles,
    _inside,
    _obstacle_gaps,
    _xy,
    check_given_start,
    check_sampled_start,
    check_scenario,
    check_start,
    draws_per_reset,
    initial_state,
    n_random_obstacles,
    scenario_of,
)
from .paper import PAPER, PAPER_PREY, PAPER_ROBOTS, PaperScenario
from .ring import (
    CHASE,
    CHASE_HALF_ANGLE,
    CHASE_RANGE,
    JITTER,
    OBSTACLE_RADIUS,
    OBSTACLE_TRIES,
    PLACEMENT_TRIES,
    RANDOM,
    RING,
    RingScenario,
    StartRegion,
    _blocked_message,
    _every_window_has_room,
    _free_arcs,
    _random,
    _search_windows,
    _start_params,
    _uncovered,
    start_region,
)

__all__ = [
    "CHASE", "CHASE_HALF_ANGLE", "CHASE_RANGE", "JITTER", "OBSTACLE_RADIUS", "OBSTACLE_TRIES",
    "PAPER", "PAPER_PREY", "PAPER_ROBOTS", "PLACEMENT_TRIES", "RANDOM", "RING",
    "START_CLEARANCE", "PaperScenario", "Placement", "RingScenario", "Scenario", "StartRegion",
    "check_given_start", "check_sampled_start", "check_scenario", "check_start", "draws_per_reset",
    "initial_state", "n_random_obstacles", "scenario_of", "start_region",
]
# Private helpers tests and tools import from the old path.
_PRIVATE = (_FAR, _blocked_message, _body_gaps, _clear_of, _describe, _every_window_has_room,
            _fixed_obstacles, _free_arcs, _inside, _obstacle_gaps, _random, _search_windows,
            _start_params, _uncovered, _xy)
