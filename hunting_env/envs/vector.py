"""Compatibility re-exports: this module was split (1.0) into one module per client.

- :mod:`hunting_env.envs.batch`: ``HuntingBatchEnv``, ``BatchObs``, ``BatchRewards``,
  ``stack_infos``;
- :mod:`hunting_env.envs.gym_vector`: ``PreyEscapeVectorEnv``, ``PredatorsVectorEnv`` (Gymnasium);
- :mod:`hunting_env.envs.sb3`: ``PredatorsSB3VecEnv``, ``PreySB3VecEnv`` (Stable-Baselines3;
  imported on first use here, so importing this module never imports torch);
- :mod:`hunting_env.envs.views`: how each learner sees the batch (shared by the three above).

New code should import from those modules; names imported from here keep working.
"""

from __future__ import annotations

from typing import Any

from .batch import RENDER_SIZE, BatchObs, BatchRewards, HuntingBatchEnv, stack_infos
from .gym_vector import PredatorsVectorEnv, PreyEscapeVectorEnv
from .views import limit_config, time_limit_truncated

_SB3_NAMES = ("PredatorsSB3VecEnv", "PreySB3VecEnv")

__all__ = ["RENDER_SIZE", "BatchObs", "BatchRewards", "HuntingBatchEnv", "PredatorsVectorEnv",
           "PreyEscapeVectorEnv", "limit_config", "stack_infos", "time_limit_truncated"]


def __getattr__(name: str) -> Any:
    if name in _SB3_NAMES:
        from . import sb3

        return getattr(sb3, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
