"""Evaluation settings: the named config presets ``hunting-env evaluate --scenarios`` takes, and
the default cells.

A *setting* here (``random-fast``, ``chase``, ...) is a named set of ``HuntingConfig``
overrides over a base config — not a scenario *family* (``hunting_env.core.scenarios``: the
start samplers ``paper``, ``random``, ``chase``), though each setting names the family it uses.
Results and the command line call them "scenarios", as they always have.
"""

from __future__ import annotations

from typing import Any

from hunting_env.core.config import PREY_MODELS, HuntingConfig

__all__ = ["DEFAULT_CELLS", "DEFAULT_EPISODES", "DEFAULT_OUT", "DEFAULT_PREDATORS",
           "DEFAULT_PREY", "DEFAULT_SCENARIOS", "FASTER_PREY_SPEED", "FAST_PREY_SPEED",
           "SCENARIOS", "scenario_config"]

DEFAULT_OUT = "out/evaluate"
"""The output folder ``evaluate`` writes when none is given."""
SCENARIOS: dict[str, dict[str, Any]] = {
    "paper": {"scenario": "paper", "n_obstacles": None},
    "random": {"scenario": "random", "n_obstacles": 2, "prey_heading": None},
    "random-free": {"scenario": "random", "n_obstacles": 0, "prey_heading": None},
    "chase": {"scenario": "chase", "n_obstacles": None, "prey_heading": None},
}
"""Scenario name → HuntingConfig overrides (each sets the fields its scenario owns, so a base
config made for another scenario does not raise)."""
FAST_PREY_SPEED = 2.7
"""m/s: the prey of the ``*-fast`` scenarios (vp/vi = 0.9 with the default vi = 3 m/s)."""
FASTER_PREY_SPEED = 2.8
"""m/s: the prey of ``random-faster`` (vp/vi ≈ 0.93 with the default vi = 3 m/s)."""
SCENARIOS.update({
    "random-fast": {**SCENARIOS["random"], "prey_speed": FAST_PREY_SPEED},
    "random-faster": {**SCENARIOS["random"], "prey_speed": FASTER_PREY_SPEED},
    "random-n3-fast": {**SCENARIOS["random"], "n_robots": 3, "prey_speed": FAST_PREY_SPEED},
    "chase-fast": {**SCENARIOS["chase"], "prey_speed": FAST_PREY_SPEED},
})

DEFAULT_PREDATORS = ("deviated", "deviated-paper", "pure", "collision_course")
_DEFAULT_CELLS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("paper", PREY_MODELS),
    ("random", PREY_MODELS),
    ("chase", ("straight", "jink", "breakout")),
    ("random-fast", ("gap", "breakout")),
    ("chase-fast", ("straight", "breakout")),
    ("random-n3-fast", ("breakout",)),
    ("random-faster", ("breakout",)),
)
DEFAULT_CELLS: dict[str, tuple[str, ...]] = dict(_DEFAULT_CELLS)
"""The default evaluation: scenario → the prey it runs, each against every default predator.
Every prey on the paper and random scenarios; the hard cells where the controllers part: a
tail chase, a prey at vp/vi = 0.9 (pure pursuit loses the gap prey and the straight tail chase,
the paper's α = ±15° the breakout prey), N = 3 (the paper's avoidance rule loses robots
at the ring), and the breakout prey at vp/vi ≈ 0.93 (``random-faster``: under v1's containment
rule the one cell where the paper's controller, robust rule, stays below 90 %: the breakout
prey keeps the last robot in a tail chase closing at 0.2 m/s past max_cycles). ``evaluate``
runs these cells when neither prey nor scenarios are given."""
DEFAULT_PREY = PREY_MODELS
DEFAULT_SCENARIOS = tuple(DEFAULT_CELLS)
DEFAULT_EPISODES = 100
"""Episodes per combination on random scenarios (paper scenario: 1 when deterministic)."""


def _check_scenario(name: Any) -> str:
    """``name`` if it is a setting of :data:`SCENARIOS`, else ``ValueError`` listing them."""
    if name not in SCENARIOS:
        raise ValueError(f"scenario {name!r} is invalid: allowed one of {list(SCENARIOS)}")
    return name


def scenario_config(scenario: str, base: HuntingConfig | None = None,
                    max_cycles: int | None = None) -> HuntingConfig:
    """The HuntingConfig of a named scenario (over ``base``, default ``HuntingConfig()``)."""
    base = base if base is not None else HuntingConfig()
    extra = {} if max_cycles is None else {"max_cycles": max_cycles}
    return base.replace(**SCENARIOS[_check_scenario(scenario)], **extra)

