"""Baselines: the paper's controller and the scripted prey as SB3-style policies, and the
evaluation harness behind ``hunting-env evaluate``.

- ``baselines.controllers``: ``DeviatedPursuit``, ``PurePursuit``, ``CollisionCourse`` (robots,
  from each robot's own observation; bit-identical to the core's built-in controller),
  ``ScriptedPrey`` (the prey models from the prey's observation) and ``RandomPolicy`` — all with
  ``predict(observation, state, episode_start, deterministic)``.
  Importing them registers the built-in controllers by name (``deviated``, ``pure``, ...,
  ``random``) in ``hunting_env.registry.controllers``, where a user registers their own
  (``registry.register_controller(name, factory)``: see ``baselines.controllers``).
- ``baselines.evaluate`` (a package, one module per job: ``specs``, ``settings``, ``stats``,
  ``run``, ``report``, ``figures``, ``cli``): ``evaluate(predators, prey, scenarios,
  episodes, ...)`` and the command's ``main(argv)``; Wilson / bootstrap confidence intervals.

The evaluation package (matplotlib, tqdm, optional SB3) is imported on first use only.
"""

from __future__ import annotations

from .controllers import (
    CollisionCourse,
    DeviatedPursuit,
    GuidancePolicy,
    PurePursuit,
    RandomPolicy,
    ScriptedPrey,
)

__all__ = [
    "CollisionCourse",
    "DeviatedPursuit",
    "GuidancePolicy",
    "PurePursuit",
    "RandomPolicy",
    "ScriptedPrey",
]
