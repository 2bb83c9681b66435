"""``hunting_v2``: the multi-robot hunting environment, PettingZoo's versioned-module convention.

```python
from hunting_env import hunting_v2
par = hunting_v2.parallel_env(n_robots=4, prey="apollonius")   # ParallelEnv (native)
aec = hunting_v2.env(max_cycles=300)                             # AEC API, order-enforced
```

As in PettingZoo's own parallel-native environments (its ``parallel_rps`` example):
``parallel_env`` is the ``ParallelEnv`` class, ``raw_env()`` its AEC conversion without
wrappers, and ``env()`` the AEC conversion with the ``OrderEnforcingWrapper``. Every argument,
space, reward and ending is documented on ``parallel_env`` (``help(hunting_v2.parallel_env)``).

``ClipOutOfBoundsWrapper`` is deliberately not applied: it would clip each component to the box,
turning (3, 1) into (1, 1), whereas the environment scales over-long vectors back onto the unit
disc keeping their direction. Both APIs must see the same motion for the same action.
"""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from .core.config import HuntingConfig
from .envs.checks import check_actions
from .envs.pettingzoo import HuntingEnv

parallel_env = HuntingEnv
"""``parallel_env(config=None, *, render_mode=None, prey=None, **overrides)``: the ParallelEnv."""
metadata = HuntingEnv.metadata


class _CheckedAEC(parallel_to_aec_wrapper):
    """PettingZoo's AEC conversion, checking each agent's action when it is given: a bad one
    raises naming that agent and is not stored, so the same ``step`` can be retried (the
    conversion itself would only find it when the last agent acts)."""

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if not (self.terminations[agent] or self.truncations[agent]):
            action = check_actions(action, (2,), f"agent {agent!r}")
        super().step(action)


class _OrderEnforcing(OrderEnforcingWrapper):
    """PettingZoo's ``OrderEnforcingWrapper``, except that a refused ``reset`` (bad seed or
    start) leaves it as it was: PettingZoo's marks the env reset before the call, so a first
    reset that raised let ``step`` fail with an ``AttributeError`` instead of its own
    "reset() needs to be called before step"."""

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        flags = (self._has_reset, self._has_updated)
        try:
            super().reset(seed=seed, options=options)
        except BaseException:
            self._has_reset, self._has_updated = flags
            raise


def raw_env(config: HuntingConfig | None = None, **kwargs: Any) -> AECEnv:
    """The AEC view of ``parallel_env(config, **kwargs)``, without wrappers."""
    return _CheckedAEC(HuntingEnv(config, **kwargs))


def env(config: HuntingConfig | None = None, **kwargs: Any) -> AECEnv:
    """The AEC view of ``parallel_env(config, **kwargs)`` with PettingZoo's
    ``OrderEnforcingWrapper`` (clear errors for step before reset and the like)."""
    return _OrderEnforcing(raw_env(config, **kwargs))


__all__ = ["HuntingEnv", "env", "metadata", "parallel_env", "raw_env"]
