"""Gymnasium ``VectorEnv`` views of a :class:`~hunting_env.envs.batch.HuntingBatchEnv`: the vector
entry points of ``hunting_env/PreyEscape-v2`` and ``hunting_env/Predators-v2``::

    envs = gym.make_vec("hunting_env/Predators-v2", num_envs=1024,
                        vectorization_mode="vector_entry_point")

All worlds step together in one process. Env b of a vector env seeded s equals a single env
seeded s + b, step for step, in every autoreset mode (tests/test_vector.py compares them with
Gymnasium's ``SyncVectorEnv``).

Autoreset: Gymnasium's default ``AutoresetMode.NEXT_STEP`` unless ``autoreset_mode=`` says
otherwise (``gym.make_vec(id, num_envs=…, autoreset_mode="SameStep")`` passes it through);
``SAME_STEP`` and ``DISABLED`` are supported too. The mode is the ``autoreset_mode`` attribute
and ``metadata["autoreset_mode"]``, as Gymnasium documents, so its vector wrappers
(``NormalizeObservation``, ``NormalizeReward``, ``RecordEpisodeStatistics``, …) accept the
default, and TorchRL's ``GymWrapper`` accepts ``SAME_STEP`` or ``DISABLED``.

Time limit: an episode lasts at most ``max_cycles`` steps (``HuntingConfig.max_cycles``); a
``max_episode_steps`` given to a vector entry point (``gym.make_vec`` passes the registry's)
lowers it: the limit is ``min(max_cycles, max_episode_steps)``, which is also what the single
env under ``gym.make``'s ``TimeLimit`` does. ``truncated`` is reported as ``TimeLimit`` does —
True on the step the limit is reached, even if the episode also terminated on that step.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..core.config import HuntingConfig, make_config
from ..core.starts import check_options_type
from .batch import HuntingBatchEnv, autoreset_mode
from .checks import check_kwargs, check_mask
from .predictors import prey_overrides
from .views import (
    PreyView,
    TeamView,
    View,
    limit_config,
    predators_prey,
    prey_escape_overrides,
    time_limit_truncated,
)

_OWN = ("num_envs", "config", "render_mode", "max_episode_steps", "autoreset_mode")


def _vector_infos(cols: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, Any]:
    """Flat info columns in Gymnasium's vector layout: ``key`` (B,) and its mask ``_key``."""
    out: dict[str, Any] = {}
    everyone = bool(mask.all())
    for k, v in cols.items():
        out[k] = v if everyone else np.where(mask, v, np.zeros_like(v))
        out[f"_{k}"] = mask.copy()
    return out


class _HuntingVectorEnv(VectorEnv):
    """A ``gymnasium.vector.VectorEnv`` over a :class:`HuntingBatchEnv` through a view."""

    metadata: dict[str, Any] = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    _view_cls: type[View] = View

    def __init__(self, num_envs: int, config: HuntingConfig | None, render_mode: str | None,
                 max_episode_steps: int | None, autoreset: Any, batch_kwargs: dict[str, Any],
                 overrides: dict[str, Any], own: tuple[str, ...]) -> None:
        check_kwargs(type(self).__name__, overrides, own)
        mode = autoreset_mode(autoreset)
        cfg = limit_config(make_config(config, **prey_overrides(batch_kwargs.get("prey")),
                                      **overrides), max_episode_steps)
        self.batch = HuntingBatchEnv(cfg, num_envs, render_mode=render_mode, autoreset=mode,
                                     **batch_kwargs)
        """The batched multi-agent env underneath (robots, prey, metrics, simulator)."""
        self.cfg = self.batch.cfg
        self._view = self._view_cls(self.batch)
        self.num_envs = self.batch.num_envs
        self.render_mode = render_mode
        self.autoreset_mode = mode
        """How ended envs restart (``gymnasium.vector.AutoresetMode``)."""
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.cfg.dt, "autoreset_mode": mode}
        self.single_observation_space = self._view.observation_space
        self.single_action_space = self._view.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def episode_metrics(self, b: int = 0) -> dict[str, Any]:
        """Env ``b``'s running episode metrics (``Metrics.summary()``, NaN = not happened)."""
        return self.batch.episode_metrics(b)

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env, or those where ``options["reset_mask"]`` (a (B,) bool array) is
        True (as Gymnasium's ``SyncVectorEnv``; what ``AutoresetMode.DISABLED`` needs).
        ``seed`` s: env b is seeded s + b (or one seed per env, None = continue that env's
        generator). The other ``options`` are a start (``hunting_env.core.starts``), each
        value with a leading (B,) axis: one row per env, only the reset envs' rows read::

            envs.reset(seed=0, options={"prey_pos": np.zeros((B, 2)),
                                        "robot_pos": robot_pos,  # (B, N, 2) m
                                        "reset_mask": mask})     # optional

        Everything (seeds, mask, every row of the start against its drawn world) is checked
        before any env changes."""
        options = check_options_type(options, extra=("reset_mask",))
        mask = options.get("reset_mask")
        if mask is not None:
            check_mask(mask, self.num_envs, "options['reset_mask']")
        obs, _ = self.batch.reset(seed=seed, mask=mask, options={
            k: v for k, v in options.items() if k != "reset_mask"})  # checks seed and start
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        reset = np.ones(self.num_envs, dtype=bool) if mask is None else np.asarray(mask)
        return self._view.observe(obs), _vector_infos(self._view.info_columns(None), reset)

    def step(self, actions: Any
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env. Ended envs restart as ``autoreset_mode`` says: ``NEXT_STEP``: this
        step returns their last observation and infos, the next one their reset (actions
        ignored, reward 0); ``SAME_STEP``: reset at once, their last observations in
        ``infos["final_obs"]`` (an object array, None for the others, mask ``"_final_obs"``)
        and their last infos in ``infos["final_info"]``; ``DISABLED``: reset with
        ``reset(options={"reset_mask": …})``."""
        view = self._view
        # drive() checks the actions, once: the batch takes them as they are
        obs, rewards, terminated, truncated, binfo = self.batch._step(
            **view.drive(actions), checked=True, final_metrics=False, parts=view.parts)
        truncated = time_limit_truncated(terminated, truncated, binfo, self.cfg.max_cycles)
        cols = view.info_columns(binfo)
        everyone = np.ones(self.num_envs, dtype=bool)
        if self.autoreset_mode is AutoresetMode.SAME_STEP and "_final_obs" in binfo:
            done = binfo["_final_obs"]
            last = view.observe(binfo["final_obs"])
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                final_obs[i] = last[i]
            # The reset envs' infos are their reset's; their last ones go to final_info.
            fresh, reset = view.info_columns(None), binfo["autoreset"]
            infos = _vector_infos({k: np.where(reset, fresh[k], v) for k, v in cols.items()},
                                  everyone)
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"], infos["_final_info"] = _vector_infos(cols, done), done.copy()
        else:
            infos = _vector_infos(cols, everyone)
        return view.observe(obs), view.reward(rewards), terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """A one-frame tuple: env 0 (rendering every env of a large batch would cost far more
        than stepping it). None when ``render_mode`` is None."""
        frame = self.batch.render()
        return None if frame is None else (frame,)

    def close_extras(self, **kwargs: Any) -> None:
        self.batch.close()


class PreyEscapeVectorEnv(_HuntingVectorEnv):
    """``hunting_env/PreyEscape-v2`` as a batched ``VectorEnv``: B prey learners, one per world,
    against the paper's controller (or ``robot_policy``). See
    :class:`hunting_env.envs.gym.PreyEscapeEnv` for the spaces, rewards, infos and episode end;
    here every array has a leading (B,) axis and each info key has its mask ``_key``.

    Args:
        num_envs: B, the number of worlds stepped together.
        config, render_mode, robot_policy, **overrides: as for ``PreyEscapeEnv``.
        max_episode_steps: lowers the episode limit to ``min(max_cycles, max_episode_steps)``
            (``gym.make_vec`` passes the registry's, 600). None or −1: ``max_cycles`` alone.
        autoreset_mode: ``AutoresetMode`` or its value: ``"NextStep"`` (default, Gymnasium's),
            ``"SameStep"`` or ``"Disabled"``.

    Version History: v1 — Gymnasium's next-step autoreset by default (v0 reset within the same
    step only), ``SAME_STEP`` and ``DISABLED`` on request; flat infos with masks; finite
    observation bounds; ``reset(options={"reset_mask": …})``; starts you set with
    ``reset(options={"robot_pos": (B, N, 2), …})`` (see :meth:`reset`).
    """

    _view_cls = PreyView

    def __init__(self, num_envs: int = 1, config: HuntingConfig | None = None,
                 render_mode: str | None = None, *, robot_policy: Any = None,
                 max_episode_steps: int | None = None,
                 autoreset_mode: Any = AutoresetMode.NEXT_STEP, **overrides: Any) -> None:
        prey_escape_overrides(overrides)
        super().__init__(num_envs, config, render_mode, max_episode_steps, autoreset_mode,
                         {"prey": "agent", "robot_policy": robot_policy}, overrides,
                         (*_OWN, "robot_policy"))


class PredatorsVectorEnv(_HuntingVectorEnv):
    """``hunting_env/Predators-v2`` as a batched ``VectorEnv``: B team learners (all robots of a
    world as one agent) against a scripted prey (default ``'apollonius'``) or ``prey=`` a
    predictor. See :class:`hunting_env.envs.gym.PredatorsEnv` for the spaces, rewards, infos
    and episode end; here every array has a leading (B,) axis and each info key has its mask
    ``_key``.

    Args: ``num_envs``, ``max_episode_steps``, ``autoreset_mode`` as for
    ``PreyEscapeVectorEnv``; ``config``, ``render_mode``, ``prey``, ``**overrides`` as for
    ``PredatorsEnv``. Version History: v1 — as for ``PreyEscapeVectorEnv``.
    """

    _view_cls = TeamView

    def __init__(self, num_envs: int = 1, config: HuntingConfig | None = None,
                 render_mode: str | None = None, *, prey: Any = "apollonius",
                 max_episode_steps: int | None = None,
                 autoreset_mode: Any = AutoresetMode.NEXT_STEP, **overrides: Any) -> None:
        super().__init__(num_envs, config, render_mode, max_episode_steps, autoreset_mode,
                         {"prey": predators_prey(prey)}, overrides, (*_OWN, "prey"))
