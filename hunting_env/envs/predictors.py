"""Anything with Stable-Baselines3's ``predict()`` can drive the prey or the robots.

``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``
is SB3's ``PolicyPredictor`` protocol: trained SB3 models, the ``baselines`` policies and user
objects all fit it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import registry
from ..core.config import HuntingConfig
from ..core.observe import obs_size, observes_walls, robot_obs_layout
from ..core.predictors import PolicyRunner, Predictor, is_predictor

__all__ = ["ObsPrefix", "PolicyRunner", "Predictor", "fit_robot_policy", "is_predictor",
           "open_plane_size", "prey_overrides", "split_prey"]


class ObsPrefix:
    """A predictor fed the first ``size`` features of every observation row: a robot policy
    trained on observations without the ``walls`` field, run where they carry it
    (``observe_walls`` in an arena) — the layout without the field is the exact prefix of the
    one with it (``observe.robot_obs_layout``), so the policy reads what it was trained on.
    ``robot_action`` (what its actions mean) is the policy's."""

    def __init__(self, policy: Any, size: int) -> None:
        self.policy, self.size = policy, int(size)
        self.robot_action = str(getattr(policy, "robot_action", "direct"))

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The policy's ``predict`` on ``observation[..., :size]``."""
        return self.policy.predict(np.asarray(observation)[..., :self.size], state=state,
                                   episode_start=episode_start, deterministic=deterministic)


def open_plane_size(cfg: HuntingConfig) -> int | None:
    """The robot observation size of ``cfg`` without its ``walls`` field (the prefix a policy
    trained without ``observe_walls`` reads), or None when ``cfg``'s observations have none."""
    if not observes_walls(cfg):
        return None
    return obs_size(robot_obs_layout(cfg.n_robots, cfg.obs_obstacles))


def fit_robot_policy(policy: Any, cfg: HuntingConfig) -> Any:
    """``policy`` as it runs on ``cfg``'s robot observations: itself, or — where its
    observation space is the layout without the ``walls`` field that ``cfg``'s observations
    carry (``observe_walls``: a policy trained on the open plane's observations, such as the
    shipped ``residual`` and ``shielded`` ones) — wrapped to be fed that prefix
    (:class:`ObsPrefix`). The one place a model's observations are cut to its size."""
    size = open_plane_size(cfg)
    space = getattr(policy, "observation_space", None)
    if size is None or space is None or tuple(space.shape or ()) != (size,):
        return policy
    return ObsPrefix(policy, size)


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
