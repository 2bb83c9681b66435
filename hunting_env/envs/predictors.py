"""Anything with Stable-Baselines3's ``predict()`` can drive the prey or the robots.

``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``
is SB3's ``PolicyPredictor`` protocol: trained SB3 models, the ``baselines`` policies and user
objects all fit it.
"""

from __future__ import annotations

from typing import Any

from .. import registry
from ..core.predictors import PolicyRunner, Predictor, is_predictor

__all__ = ["PolicyRunner", "Predictor", "is_predictor", "prey_overrides", "split_prey"]


def split_prey(prey: Any) -> tuple[str, Any]:
    """Classify the ``prey`` argument of the envs.

    Returns ``("scripted", name)`` for a name in ``hunting_env.registry.prey`` (a built-in or
    a registered model: the simulator runs either from the configuration), ``("agent", None)``
    or ``("policy", predictor)``; anything else raises ``ValueError`` naming what is allowed
    (the names registered at that moment).
    """
    if isinstance(prey, str):
        if prey == "agent":
            return "agent", None
        if prey in registry.prey:
            return "scripted", prey
    elif is_predictor(prey):
        return "policy", prey
    raise ValueError(
        f"prey={prey!r} is invalid: allowed one of {registry.prey.names()} (registered prey "
        "models), 'agent' (a learned opponent inside the env), or an object with SB3's "
        "predict()"
    )


def prey_overrides(prey: Any) -> dict[str, Any]:
    """``{"prey": prey}`` when ``prey`` is a registered model name, else ``{}``: what a view that
    builds its configuration before its ``HuntingBatchEnv`` adds to the overrides, so that the
    configuration is checked with the prey it will run (its ``prey_params`` included)."""
    return {"prey": prey} if isinstance(prey, str) and prey in registry.prey else {}
