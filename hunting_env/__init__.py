"""hunting_env: multi-robot hunting (Belkhouche, Belkhouche & Rastgoufard) as an RL environment.

- ``hunting_env.hunting_v0``: the PettingZoo env (``parallel_env()``, ``env()``, ``raw_env``).
- Gymnasium ids registered on import: ``hunting_env/PreyEscape-v0`` (learner = prey) and
  ``hunting_env/Predators-v0`` (learner = all robots), each with a vector entry point.
- ``hunting_env.core``: the pure-NumPy batched simulator and the paper's controller.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from .core.config import GuidanceParams, HuntingConfig, make_config

__version__ = "0.1.0"

DEFAULT_MAX_EPISODE_STEPS = HuntingConfig().max_cycles

_IDS = {
    "hunting_env/PreyEscape-v0": ("PreyEscapeEnv", "PreyEscapeVectorEnv"),
    "hunting_env/Predators-v0": ("PredatorsEnv", "PredatorsVectorEnv"),
}
for _id, (_env, _vec) in _IDS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point=f"hunting_env.gym_envs:{_env}",
            vector_entry_point=f"hunting_env.vector:{_vec}",
            max_episode_steps=DEFAULT_MAX_EPISODE_STEPS,
        )


def __getattr__(name: str):
    # hunting_v0 imports PettingZoo; load it on first use so `import hunting_env` stays light.
    if name == "hunting_v0":
        import importlib

        return importlib.import_module(".hunting_v0", __name__)
    raise AttributeError(f"module 'hunting_env' has no attribute {name!r}")


__all__ = ["GuidanceParams", "HuntingConfig", "hunting_v0", "make_config", "__version__"]
