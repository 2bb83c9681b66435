"""hunting_env: multi-robot hunting (Belkhouche, Belkhouche & Rastgoufard) as an RL environment.

- ``hunting_env.hunting_v2``: the PettingZoo env (``parallel_env()``, ``env()``, ``raw_env``).
- Gymnasium ids registered on import: ``hunting_env/PreyEscape-v2`` (learner = prey) and
  ``hunting_env/Predators-v2`` (learner = all robots), each with a vector entry point.
- ``hunting_env.core``: the batched simulator (NumPy + numba) and the paper's controller.
- ``hunting_env.set_num_threads(n)``: opt-in, the compiled kernels over chunks of worlds on n
  threads (same results bit for bit; pays for large batches).

The package by job: ``core/`` (the simulator), ``envs/`` (the views a user imports: PettingZoo,
batch, Gymnasium, vector, SB3), ``render/``, ``analysis/`` (figures, sweep, plots),
``policies/`` (shipped policies, the ``.npz`` format, safe loading); ``registry``, ``cli``,
``extras`` and ``outfiles`` at the top. The modules that moved there in 2.0 keep their old
import paths (``hunting_env.batch`` is ``hunting_env.envs.batch``, the same module object):
``hunting_env._aliases``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register as _gym_register
from gymnasium.envs.registration import registry as _gym_registry

from . import _aliases
from .core.config import GuidanceParams, HuntingConfig, make_config

_aliases.install()  # before anything can import an old path

__version__ = "2.0.0"
"""The package version, written only here (pyproject.toml reads it: ``dynamic = ["version"]``);
it follows CHANGELOG.md's latest entry."""

DEFAULT_MAX_EPISODE_STEPS = HuntingConfig().max_cycles

_IDS = {
    "hunting_env/PreyEscape-v2": ("PreyEscapeEnv", "PreyEscapeVectorEnv"),
    "hunting_env/Predators-v2": ("PredatorsEnv", "PredatorsVectorEnv"),
}
for _id, (_env, _vec) in _IDS.items():
    if _id not in _gym_registry:  # (not ``registry``: that name is hunting_env.registry)
        _gym_register(
            id=_id,
            entry_point=f"hunting_env.envs.gym:{_env}",
            vector_entry_point=f"hunting_env.envs.gym_vector:{_vec}",
            max_episode_steps=DEFAULT_MAX_EPISODE_STEPS,
        )


def set_num_threads(n: int) -> None:
    """Step the compiled kernels on ``n`` threads (default 1: serial); results are bit for bit
    the serial ones. See ``hunting_env.core.threads`` for when it pays and its caveats."""
    from .core.threads import set_num_threads as _set

    _set(n)


def get_num_threads() -> int:
    """The number of threads the compiled kernels step on (``set_num_threads``)."""
    from .core.threads import get_num_threads as _get

    return _get()


def __getattr__(name: str):
    # The versioned env module imports PettingZoo: load it on first use so `import hunting_env`
    # stays light. An old version (``hunting_v0``) resolves, as in PettingZoo, to a module whose
    # constructors raise ``DeprecatedEnv`` naming the current version.
    import importlib.util

    if importlib.util.find_spec(f"{__name__}.{name}") is not None:
        return importlib.import_module(f".{name}", __name__)  # cached in sys.modules
    from pettingzoo.utils.deprecated_module import deprecated_handler

    return deprecated_handler(name, __path__, __name__)


__all__ = ["GuidanceParams", "HuntingConfig", "get_num_threads", "hunting_v2", "make_config",
           "set_num_threads", "__version__"]
