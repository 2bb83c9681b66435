"""Running anything with Stable-Baselines3's ``predict()`` on batches of observations.

``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``
is SB3's ``PolicyPredictor`` protocol: trained SB3 models, the ``baselines`` policies, user
objects and registered prey models (``hunting_env.registry.prey``) all fit it.
``PolicyRunner`` is the one place such an object is called: the views run external policies
through it, and the simulator runs a registered prey model through it.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from .. import registry
from .checks import check_action_array


@runtime_checkable
class Predictor(Protocol):
    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]: ...


def is_predictor(obj: Any) -> bool:
    return callable(getattr(obj, "predict", None))


class PolicyRunner:
    """Calls a predictor on a batch of observations, keeping its recurrent/controller state and
    passing ``episode_start`` the way SB3's ``evaluate_policy`` does.

    Its output must be actions of shape (n_rows, 2) (or anything NumPy turns into exactly that:
    never reshaped, so a transposed (2, n_rows) output is refused), numeric and finite; anything
    else raises ``ValueError`` naming ``name`` and the policy's type, and leaves the runner's
    state as it was (so a refused step can be retried).
    """

    def __init__(self, policy: Any, n_rows: int, deterministic: bool = True,
                 name: str = "policy") -> None:
        self.policy, self.n_rows, self.deterministic = policy, n_rows, deterministic
        self.name = f"{name} ({type(policy).__name__})"
        self.state: Any = None
        self.episode_start = np.ones(n_rows, dtype=bool)

    def reset(self, rows: np.ndarray | None = None) -> None:
        if rows is None:
            self.episode_start[:] = True
            self.state = None
        else:
            self.episode_start[rows] = True

    def propose(self, obs: np.ndarray) -> tuple[np.ndarray, Any]:
        """The policy's checked actions (n_rows, 2) float64 on ``obs`` and its new recurrent
        state, without committing it (:meth:`commit`)."""
        out = self.policy.predict(obs, state=self.state, episode_start=self.episode_start.copy(),
                                  deterministic=self.deterministic)
        if not (isinstance(out, tuple) and len(out) == 2):
            raise ValueError(f"{self.name}: predict() must return (actions, state) as SB3's "
                             f"does; got {type(out).__name__}")
        action, state = out
        return check_action_array(action, (self.n_rows, 2), f"{self.name} output"), state

    def commit(self, state: Any) -> None:
        """Accept a proposal: keep the policy's new state; the episodes have started."""
        self.state = state
        self.episode_start = np.zeros(self.n_rows, dtype=bool)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Checked actions (n_rows, 2) float64, committed at once."""
        action, state = self.propose(obs)
        self.commit(state)
        return action


def registered_prey(cfg: Any, batch_size: int) -> PolicyRunner:
    """The runner of ``cfg.prey``, a registered (not built-in) prey model, for ``batch_size``
    worlds: the entry's factory called with ``cfg`` (``factory(cfg) -> predictor``), its
    ``predict()`` run on the prey's observation rows (B, Dp) by a ``PolicyRunner``. A factory
    that returns no predictor raises ``TypeError`` naming the model."""
    factory = registry.prey.get(cfg.prey)
    if not callable(factory):
        raise TypeError(f"prey {cfg.prey!r} is registered as {factory!r}: allowed a factory "
                        "factory(cfg) -> an object with SB3's predict()")
    predictor = factory(cfg)
    if not is_predictor(predictor):
        raise TypeError(f"prey {cfg.prey!r}: its factory returned {type(predictor).__name__}, "
                        "not an object with SB3's predict(observation, state, episode_start, "
                        "deterministic) -> (actions, state)")
    return PolicyRunner(predictor, batch_size, name=f"prey {cfg.prey!r}")
