"""Batched environments over one :class:`~hunting_env.core.sim.HuntingSim`.

Three layers, all stepping the same B worlds together in one process (no subprocesses, no
copies of the dynamics):

- :class:`HuntingBatchEnv`: the batched multi-agent env. Robot observations (B, N, D), prey
  observations (B, Dp), rewards (B, N) and (B,), partial autoreset in the same step.
- :class:`PreyEscapeVectorEnv`, :class:`PredatorsVectorEnv`: ``gymnasium.vector.VectorEnv``
  views, the vector entry points of ``hunting_env/PreyEscape-v1`` and ``hunting_env/Predators-v1``::

      envs = gym.make_vec("hunting_env/Predators-v1", num_envs=1024,
                          vectorization_mode="vector_entry_point")

- ``PredatorsSB3VecEnv``, ``PreySB3VecEnv``: native Stable-Baselines3 ``VecEnv`` adapters
  (imported from this module on first use, so Gymnasium users never import torch)::

      from hunting_env.vector import PredatorsSB3VecEnv
      venv = PredatorsSB3VecEnv(num_envs=64, prey="apollonius", seed=0)
      PPO("MlpPolicy", venv, seed=0).learn(100_000)

Seeding: environment b of a batch reset with seed s draws from ``np.random.default_rng(s + b)``
and so behaves exactly like a single env reset with seed s + b (tests/test_vector.py steps both
side by side through autoresets).

Time limit: an episode lasts at most ``max_cycles`` steps (``HuntingConfig.max_cycles``); a
``max_episode_steps`` given to a vector entry point (``gym.make_vec`` passes the registry's)
lowers it: the limit is ``min(max_cycles, max_episode_steps)``, which is also what the single
env under ``gym.make``'s ``TimeLimit`` does. The Gymnasium views report ``truncated`` the way
``TimeLimit`` does — True on the step the limit is reached, even if the episode also terminated
on that step — so the single and vector paths agree step for step; :class:`HuntingBatchEnv`
reports the core's flags (``truncated`` only without termination, i.e. SB3's
``TimeLimit.truncated``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from gymnasium import logger, spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .core.config import HuntingConfig, make_config
from .core.observe import obs_size, prey_obs_layout, robot_obs_layout
from .core.rollout import snapshot
from .core.sim import HuntingSim, check_action_array
from .predictors import PolicyRunner, is_predictor, split_prey

RENDER_SIZE = 700
"""Frame width and height (px) of the envs' ``rgb_array`` rendering."""


class BatchObs(NamedTuple):
    """Observations of B worlds (float32)."""

    robot: np.ndarray
    """(B, N, D): every robot's local view (``core.observe.robot_obs_layout``)."""
    prey: np.ndarray
    """(B, Dp): the prey's view (``core.observe.prey_obs_layout``)."""


class BatchRewards(NamedTuple):
    """Rewards of one step of B worlds (float64)."""

    robot: np.ndarray
    """(B, N): each robot's own reward (the sum of its terms)."""
    prey: np.ndarray
    """(B,): the prey's reward."""


def stack_infos(index: np.ndarray, rows: Sequence[dict[str, Any]], num_envs: int
                ) -> dict[str, Any]:
    """Per-environment info dicts of environments ``index`` in Gymnasium's vector layout.

    Every key becomes an array over all ``num_envs`` environments (zeros where absent) with a
    boolean mask ``"_key"``; nested dicts are stacked the same way, as
    ``gymnasium.vector.VectorEnv._add_info`` does. Lists become numeric arrays (not object
    arrays), so ``final_info["metrics"]["time_to_l0"]`` is (B, N).
    """
    index = np.asarray(index, dtype=np.intp)
    mask = np.zeros(num_envs, dtype=bool)
    mask[index] = True
    out: dict[str, Any] = {}
    if not rows:
        return out
    for key in rows[0]:
        values = [r[key] for r in rows]
        if isinstance(values[0], dict):
            out[key] = stack_infos(index, values, num_envs)
        else:
            stacked = np.asarray(values)
            arr = np.zeros((num_envs,) + stacked.shape[1:], dtype=stacked.dtype)
            arr[index] = stacked
            out[key] = arr
        out[f"_{key}"] = mask.copy()
    return out


class HuntingBatchEnv:
    """B hunting worlds as one batched multi-agent environment, with partial autoreset.

    Robots act through normalised egocentric velocity commands (B, N, 2) in [−1, 1] (x ahead,
    y left, as a fraction of ``robot_speed``), or — when ``step`` gets ``robot_actions=None`` —
    through ``robot_policy`` if one was given, else the paper's controller built into the core.
    The prey acts through ``prey_actions`` (B, 2) (its own frame, fraction of ``prey_speed``),
    or, when None, through the configured scripted model or a frozen predictor.

    Args:
        config: a :class:`~hunting_env.core.config.HuntingConfig` (default ``HuntingConfig()``).
        num_envs: B, the number of worlds.
        prey: None = ``config.prey``; a scripted model name (``'straight'``, ``'sinusoid'``,
            ``'turn'``, ``'apollonius'``, ``'repulsive'``, ``'gap'``; replaces ``config.prey``);
            ``'agent'`` = the prey is driven only by ``prey_actions`` (required every step);
            or any object with SB3's ``predict()`` over prey observations (B, Dp) → (B, 2).
        robot_policy: None, or an object with SB3's ``predict()`` over robot observation rows
            (B·N, D) → (B·N, 2) (row ``b·N + i`` is robot i of world b). Used when ``step``
            gets no robot actions; None = the paper's controller.
        autoreset: reset worlds that terminated or truncated within the same ``step`` call
            (Gymnasium's ``AutoresetMode.SAME_STEP``). With False, ended worlds must be reset
            with :meth:`reset` before the next step (the single-agent envs use this).
        render_mode: None or ``'rgb_array'`` (:meth:`render` draws world 0).
        **overrides: configuration fields, as in :func:`~hunting_env.core.config.make_config`.

    ``step`` returns ``(obs, rewards, terminated, truncated, infos)``: :class:`BatchObs`,
    :class:`BatchRewards`, (B,) bool arrays and a dict with

    - ``robot_terms`` {term: (B, N)} and ``prey_terms`` {term: (B,)}: this step's reward terms;
    - ``mode`` (B, N) int8: each robot's controller mode this step (−1 = driven by actions);
    - ``elapsed_steps`` (B,) int: steps of the episode this step belongs to;
    - when a world ended: ``final_obs`` (:class:`BatchObs`, the observations before any reset;
      rows of worlds that did not end equal ``obs``), ``_final_obs`` (B,) mask of the ended
      worlds, and ``final_info`` / ``_final_info``: {``metrics``: the episode's metrics
      (``Metrics.summary``), ``robot_return`` (B, N), ``prey_return`` (B,),
      ``episode_length`` (B,)} stacked in Gymnasium's vector layout (:func:`stack_infos`).

    Returned arrays are fresh copies: modifying them never changes the simulation.
    """

    def __init__(self, config: HuntingConfig | None = None, num_envs: int = 1, *,
                 prey: Any = None, robot_policy: Any = None, autoreset: bool = True,
                 render_mode: str | None = None, **overrides: Any) -> None:
        kind, prey_obj = ("scripted", None) if prey is None else split_prey(prey)
        if kind == "scripted" and prey_obj is not None:
            overrides["prey"] = prey_obj
        self.cfg = make_config(config, **overrides)
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) \
                or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r} is invalid: allowed an integer >= 1")
        if robot_policy is not None and not is_predictor(robot_policy):
            raise ValueError(f"robot_policy={robot_policy!r} is invalid: allowed None (the "
                             "paper's controller) or an object with SB3's predict()")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r} is invalid: allowed None or "
                             "'rgb_array'")
        self.num_envs = int(num_envs)
        self.n_robots = self.cfg.n_robots
        self.prey_kind = kind
        """How the prey is driven: 'scripted', 'agent' (actions) or 'policy' (a predictor)."""
        self.autoreset = bool(autoreset)
        self.render_mode = render_mode
        self.sim = HuntingSim(self.cfg, self.num_envs)
        b, n = self.num_envs, self.n_robots
        self.robot_obs_size = obs_size(robot_obs_layout(n, self.cfg.obs_obstacles))
        self.prey_obs_size = obs_size(prey_obs_layout(n, self.cfg.obs_obstacles))
        self._prey_runner = PolicyRunner(prey_obj, b) if kind == "policy" else None
        self._robot_runner = (None if robot_policy is None
                              else PolicyRunner(robot_policy, b * n))
        self.robot_return = np.zeros((b, n))
        """(B, N): each robot's return so far in the current episode."""
        self.prey_return = np.zeros(b)
        """(B,): the prey's return so far."""
        self._needs_reset = True
        self._renderer: Any = None
        self._bounds: tuple[float, float, float, float] | None = None
        self._trail: list[tuple[np.ndarray, np.ndarray]] = []
        """World 0's positions since its episode began (for the rendered trails)."""

    # -- observations ----------------------------------------------------------------------------
    @property
    def obs(self) -> BatchObs:
        """The current observations (copies)."""
        return BatchObs(self.sim.robot_obs.copy(), self.sim.prey_obs.copy())

    # -- reset -----------------------------------------------------------------------------------
    def reset(self, seed: int | Sequence[int] | None = None) -> tuple[BatchObs, dict[str, Any]]:
        """Reset every world. ``seed``: None (continue each world's generator, or fresh entropy
        before the first seeding), an int s (world b gets ``default_rng(s + b)``) or one int per
        world. Returns the observations and an empty info dict."""
        sim = self.sim
        if seed is None or isinstance(seed, (int, np.integer)):
            _check_seed(seed, "seed")
            sim.reset(seed=None if seed is None else int(seed))
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed has {len(seeds)} entries; expected one per world "
                                 f"({self.num_envs}) or a single int")
            for b, s in enumerate(seeds):
                _check_seed(s, f"seed[{b}]")
                # HuntingSim.seed gives world b default_rng(seed + b): offset to get exactly s.
                sim.seed(int(s) - b, index=np.array([b]))
            sim.reset()
        self.robot_return[:] = 0.0
        self.prey_return[:] = 0.0
        for runner in (self._prey_runner, self._robot_runner):
            if runner is not None:
                runner.reset()
        self._needs_reset = False
        self._new_camera()
        return self.obs, {}

    def _reset_rows(self, idx: np.ndarray) -> None:
        self.sim.reset(index=idx)
        self.robot_return[idx] = 0.0
        self.prey_return[idx] = 0.0
        if self._prey_runner is not None:
            self._prey_runner.reset(idx)
        if self._robot_runner is not None:
            n = self.n_robots
            self._robot_runner.reset((idx[:, None] * n + np.arange(n)).ravel())
        if idx[0] == 0:  # flatnonzero order: world 0, the rendered one, is first if present
            self._new_camera()

    # -- step ------------------------------------------------------------------------------------
    def step(self, robot_actions: np.ndarray | None = None,
             prey_actions: np.ndarray | None = None
             ) -> tuple[BatchObs, BatchRewards, np.ndarray, np.ndarray, dict[str, Any]]:
        """Advance every world one control step (``cfg.dt`` s); see the class docstring."""
        if self._needs_reset:
            raise RuntimeError("step() called before reset()")
        sim, b, n = self.sim, self.num_envs, self.n_robots
        if not self.autoreset and sim.done.any():
            ended = np.flatnonzero(sim.done).tolist()
            raise RuntimeError(f"world(s) {ended} ended (terminated or truncated); call reset() "
                               "before stepping again")
        if robot_actions is None and self._robot_runner is not None:
            raw = self._robot_runner(sim.robot_obs.reshape(b * n, -1))
            robot_actions = check_action_array(raw, (b * n, 2), "robot_policy output"
                                               ).reshape(b, n, 2)
        if prey_actions is None:
            if self.prey_kind == "agent":
                raise ValueError(f"prey='agent': step() needs prey_actions of shape ({b}, 2) "
                                 "in [-1, 1]")
            if self._prey_runner is not None:
                prey_actions = check_action_array(self._prey_runner(sim.prey_obs), (b, 2),
                                                  "prey policy output")
        out = sim.step(robot_actions, prey_actions)
        self.robot_return += out.robot_reward
        self.prey_return += out.prey_reward
        assert sim.state is not None
        elapsed = sim.state.steps.copy()
        obs = self.obs
        infos: dict[str, Any] = {
            "robot_terms": out.robot_terms,
            "prey_terms": out.prey_terms,
            "mode": sim.memory.mode.copy(),
            "elapsed_steps": elapsed,
        }
        if self.render_mode is not None:
            self._trail.append((sim.state.robot_pos[0].copy(), sim.state.prey_pos[0].copy()))
        done = out.terminated | out.truncated
        if done.any():
            idx = np.flatnonzero(done)
            rows = [{"metrics": sim.metrics.summary(int(i)),
                     "robot_return": self.robot_return[i].copy(),
                     "prey_return": float(self.prey_return[i]),
                     "episode_length": int(elapsed[i])} for i in idx]
            infos["final_obs"], infos["_final_obs"] = obs, done.copy()
            infos["final_info"], infos["_final_info"] = stack_infos(idx, rows, b), done.copy()
            if self.autoreset:
                self._reset_rows(idx)
                obs = self.obs
        return (obs, BatchRewards(out.robot_reward, out.prey_reward), out.terminated.copy(),
                out.truncated.copy(), infos)

    # -- rendering -------------------------------------------------------------------------------
    def _new_camera(self) -> None:
        """World 0 starts an episode: fix its camera (``camera_bounds`` at reset, kept for the
        whole episode so obstacles never appear to move) and restart its trail."""
        self._renderer = None
        self._trail = []
        if self.render_mode is None:
            return
        from .render import camera_bounds  # optional dependency, loaded only when rendering

        state = self.sim.state
        assert state is not None
        self._bounds = camera_bounds(self.cfg, state, b=0)
        self._trail.append((state.robot_pos[0].copy(), state.prey_pos[0].copy()))

    def render(self) -> np.ndarray | None:
        """World 0 as a (700, 700, 3) uint8 RGB frame with its episode's trails; None (with a
        warning) when ``render_mode`` is None."""
        if self.render_mode is None:
            logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        if self._needs_reset:
            raise RuntimeError("render() called before reset()")
        from .render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(width=RENDER_SIZE, height=RENDER_SIZE, bounds=self._bounds,
                                      arena=self.cfg.arena)
        state = self.sim.state
        assert state is not None
        snap = snapshot(state, self.cfg, 0, mode=self.sim.memory.mode[0],
                        robot_trail=np.stack([r for r, _ in self._trail]),
                        prey_trail=np.stack([p for _, p in self._trail]))
        return self._renderer.render(snap)

    def close(self) -> None:
        """Release the renderer (and its window, if it opened one)."""
        if self._renderer is not None:
            self._renderer.close()
        self._renderer = None


def _check_seed(seed: Any, name: str) -> None:
    if seed is None:
        return
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"{name}={seed!r} is invalid: allowed None or an integer >= 0")


# -- single-agent views ---------------------------------------------------------------------------
# A view says how one learner sees a HuntingBatchEnv: its spaces, its observation rows, how its
# actions drive the batch and what its reward is. The Gymnasium single env (batch of 1), the
# Gymnasium vector env and the SB3 adapters all use the same views, so they cannot disagree.

def _box(size: int) -> spaces.Box:
    # Positions are relative and unbounded (the plane has no walls by default).
    return spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)


def _action_box(size: int) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)


class _View:
    """Rows of one learner: ``rows_per_env`` rows per world."""

    rows_per_env = 1
    name = "env"

    def __init__(self, batch: HuntingBatchEnv) -> None:
        self.batch = batch
        self.observation_space: spaces.Box
        self.action_space: spaces.Box

    @property
    def num_rows(self) -> int:
        return self.batch.num_envs * self.rows_per_env

    def _actions(self, actions: Any) -> np.ndarray:
        shape = (self.num_rows,) + self.action_space.shape
        return check_action_array(actions, shape, f"{self.name} actions")

    def observe(self, obs: BatchObs) -> np.ndarray:
        raise NotImplementedError

    def drive(self, actions: Any) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def reward(self, rewards: BatchRewards) -> np.ndarray:
        raise NotImplementedError

    def terms(self, infos: dict[str, Any]) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def episode_return(self, final_info: dict[str, Any]) -> np.ndarray:
        """(B, rows_per_env) episode returns from ``final_info``."""
        raise NotImplementedError


class _PreyView(_View):
    """The prey is the learner: prey observation, prey action (2,), prey reward."""

    name = "PreyEscape"

    def __init__(self, batch: HuntingBatchEnv) -> None:
        super().__init__(batch)
        self.observation_space = _box(batch.prey_obs_size)
        self.action_space = _action_box(2)

    def observe(self, obs: BatchObs) -> np.ndarray:
        return obs.prey

    def drive(self, actions: Any) -> dict[str, np.ndarray]:
        return {"prey_actions": self._actions(actions)}

    def reward(self, rewards: BatchRewards) -> np.ndarray:
        return rewards.prey

    def terms(self, infos: dict[str, Any]) -> dict[str, np.ndarray]:
        return infos["prey_terms"]

    def episode_return(self, final_info: dict[str, Any]) -> np.ndarray:
        return final_info["prey_return"][:, None]


class _TeamView(_View):
    """All robots are one learner: concatenated observations (N·D,), actions (N·2,), the mean
    of the robots' rewards."""

    name = "Predators"

    def __init__(self, batch: HuntingBatchEnv) -> None:
        super().__init__(batch)
        n = batch.n_robots
        self.observation_space = _box(n * batch.robot_obs_size)
        self.action_space = _action_box(2 * n)

    def observe(self, obs: BatchObs) -> np.ndarray:
        return obs.robot.reshape(obs.robot.shape[0], -1)

    def drive(self, actions: Any) -> dict[str, np.ndarray]:
        a = self._actions(actions)
        return {"robot_actions": a.reshape(self.batch.num_envs, self.batch.n_robots, 2)}

    def reward(self, rewards: BatchRewards) -> np.ndarray:
        return rewards.robot.mean(axis=1)

    def terms(self, infos: dict[str, Any]) -> dict[str, np.ndarray]:
        return infos["robot_terms"]

    def episode_return(self, final_info: dict[str, Any]) -> np.ndarray:
        return final_info["robot_return"].mean(axis=1, keepdims=True)


class _RobotRowsView(_View):
    """Every robot is a row of one shared-parameter learner: row ``b·N + i`` is robot i of
    world b, with its own observation (D,), action (2,) and reward."""

    name = "Predators (robot rows)"

    def __init__(self, batch: HuntingBatchEnv) -> None:
        super().__init__(batch)
        self.rows_per_env = batch.n_robots
        self.observation_space = _box(batch.robot_obs_size)
        self.action_space = _action_box(2)

    def observe(self, obs: BatchObs) -> np.ndarray:
        return obs.robot.reshape(-1, obs.robot.shape[-1])

    def drive(self, actions: Any) -> dict[str, np.ndarray]:
        a = self._actions(actions)
        return {"robot_actions": a.reshape(self.batch.num_envs, self.batch.n_robots, 2)}

    def reward(self, rewards: BatchRewards) -> np.ndarray:
        return rewards.robot.reshape(-1)

    def terms(self, infos: dict[str, Any]) -> dict[str, np.ndarray]:
        return infos["robot_terms"]

    def episode_return(self, final_info: dict[str, Any]) -> np.ndarray:
        return final_info["robot_return"]


def limit_config(cfg: HuntingConfig, max_episode_steps: int | None) -> HuntingConfig:
    """``cfg`` with ``max_cycles = min(max_cycles, max_episode_steps)``; None or −1 (Gymnasium's
    "no TimeLimit") leaves it as it is."""
    if max_episode_steps is None or max_episode_steps == -1:
        return cfg
    if (isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer))
            or max_episode_steps < 1):
        raise ValueError(f"max_episode_steps={max_episode_steps!r} is invalid: allowed None, -1 "
                         "or an integer >= 1 (steps)")
    return cfg.replace(max_cycles=min(cfg.max_cycles, int(max_episode_steps)))


def time_limit_truncated(terminated: np.ndarray, truncated: np.ndarray,
                         infos: dict[str, Any], max_cycles: int) -> np.ndarray:
    """Truncation as Gymnasium's ``TimeLimit`` reports it: also True when the limit is reached
    on the very step the episode terminates (the core reports only one of the two)."""
    return truncated | (terminated & (infos["elapsed_steps"] >= max_cycles))


def _predators_prey(prey: Any) -> Any:
    kind, _ = split_prey(prey)
    if kind == "agent":
        raise ValueError("prey='agent' is invalid here: the prey of the Predators envs is a "
                         "scripted model name or an object with SB3's predict(); use "
                         "PreyEscape or the PettingZoo env for a learned prey")
    return prey


def _prey_escape_overrides(overrides: dict[str, Any]) -> None:
    if "prey" in overrides:
        raise ValueError(f"prey={overrides['prey']!r} is invalid here: in PreyEscape the prey is "
                         "the learner (its actions drive it)")


# -- Gymnasium vector envs ------------------------------------------------------------------------
class _HuntingVectorEnv(VectorEnv):
    """A ``gymnasium.vector.VectorEnv`` over a :class:`HuntingBatchEnv` through a view."""

    metadata: dict[str, Any] = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.SAME_STEP,
    }
    _view_cls: type[_View] = _View

    def __init__(self, num_envs: int, config: HuntingConfig | None, render_mode: str | None,
                 max_episode_steps: int | None, batch_kwargs: dict[str, Any],
                 overrides: dict[str, Any]) -> None:
        cfg = limit_config(make_config(config, **overrides), max_episode_steps)
        self.batch = HuntingBatchEnv(cfg, num_envs, render_mode=render_mode, **batch_kwargs)
        """The batched multi-agent env underneath (robots, prey, metrics, simulator)."""
        self.cfg = self.batch.cfg
        self._view = self._view_cls(self.batch)
        self.num_envs = self.batch.num_envs
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.cfg.dt}
        self.single_observation_space = self._view.observation_space
        self.single_action_space = self._view.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def reset(self, *, seed: int | Sequence[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env. ``seed`` s: env b is seeded s + b (or one seed per env)."""
        if options:
            raise ValueError(f"options={options!r} is invalid: these envs take no reset options "
                             "(configure them through the constructor)")
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        obs, _ = self.batch.reset(seed=seed)
        return self._view.observe(obs), {}

    def step(self, actions: Any
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env; ended envs are reset in the same call (``AutoresetMode.SAME_STEP``):
        their last observations are in ``infos["final_obs"]`` (an object array, None for the
        others, mask ``infos["_final_obs"]``) and their last infos in ``infos["final_info"]``."""
        view = self._view
        obs, rewards, terminated, truncated, binfo = self.batch.step(**view.drive(actions))
        truncated = time_limit_truncated(terminated, truncated, binfo, self.cfg.max_cycles)
        infos: dict[str, Any] = {"reward_terms": view.terms(binfo), "mode": binfo["mode"]}
        if "_final_obs" in binfo:
            done = binfo["_final_obs"]
            last = view.observe(binfo["final_obs"])
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                final_obs[i] = last[i]
            infos["final_obs"], infos["_final_obs"] = final_obs, done
            # The ended envs' last infos: what the single env returns on its last step.
            final_info = {"reward_terms": infos["reward_terms"], "_reward_terms": done,
                          "mode": infos["mode"], "_mode": done,
                          "metrics": binfo["final_info"]["metrics"], "_metrics": done}
            infos["final_info"], infos["_final_info"] = final_info, done
        return view.observe(obs), view.reward(rewards), terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """A one-frame tuple: env 0 (rendering every env of a large batch would cost far more
        than stepping it). None when ``render_mode`` is None."""
        frame = self.batch.render()
        return None if frame is None else (frame,)

    def close_extras(self, **kwargs: Any) -> None:
        self.batch.close()


class PreyEscapeVectorEnv(_HuntingVectorEnv):
    """``hunting_env/PreyEscape-v1`` as a batched ``VectorEnv``: B prey learners, one per world,
    against the paper's controller (or ``robot_policy``). See
    :class:`hunting_env.gym_envs.PreyEscapeEnv` for the spaces, rewards and episode end; here
    every array has a leading (B,) axis and ended envs reset within the same ``step``
    (``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``).

    Args:
        num_envs: B, the number of worlds stepped together.
        config, render_mode, robot_policy, **overrides: as for ``PreyEscapeEnv``.
        max_episode_steps: lowers the episode limit to ``min(max_cycles, max_episode_steps)``
            (``gym.make_vec`` passes the registry's, 600). None or −1: ``max_cycles`` alone.
    """

    _view_cls = _PreyView

    def __init__(self, num_envs: int = 1, config: HuntingConfig | None = None,
                 render_mode: str | None = None, *, robot_policy: Any = None,
                 max_episode_steps: int | None = None, **overrides: Any) -> None:
        _prey_escape_overrides(overrides)
        super().__init__(num_envs, config, render_mode, max_episode_steps,
                         {"prey": "agent", "robot_policy": robot_policy}, overrides)


class PredatorsVectorEnv(_HuntingVectorEnv):
    """``hunting_env/Predators-v1`` as a batched ``VectorEnv``: B team learners (all robots of a
    world as one agent) against a scripted prey (default ``'apollonius'``) or ``prey=`` a
    predictor. See :class:`hunting_env.gym_envs.PredatorsEnv` for the spaces, rewards and
    episode end; here every array has a leading (B,) axis and ended envs reset within the same
    ``step`` (``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``).

    Args:
        num_envs: B, the number of worlds stepped together.
        config, render_mode, prey, **overrides: as for ``PredatorsEnv``.
        max_episode_steps: lowers the episode limit to ``min(max_cycles, max_episode_steps)``
            (``gym.make_vec`` passes the registry's, 600). None or −1: ``max_cycles`` alone.
    """

    _view_cls = _TeamView

    def __init__(self, num_envs: int = 1, config: HuntingConfig | None = None,
                 render_mode: str | None = None, *, prey: Any = "apollonius",
                 max_episode_steps: int | None = None, **overrides: Any) -> None:
        super().__init__(num_envs, config, render_mode, max_episode_steps,
                         {"prey": _predators_prey(prey)}, overrides)


# -- Stable-Baselines3 VecEnv adapters (built on first use: SB3 imports torch) --------------------
_SB3_NAMES = ("PredatorsSB3VecEnv", "PreySB3VecEnv")


def __getattr__(name: str) -> Any:
    if name in _SB3_NAMES:
        classes = _build_sb3_adapters()
        globals().update(classes)
        return classes[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _build_sb3_adapters() -> dict[str, type]:
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import VecEnv

    class _HuntingSB3VecEnv(VecEnv):
        _view_cls: type[_View] = _View

        def __init__(self, num_envs: int, config: HuntingConfig | None, seed: int | None,
                     render_mode: str | None, batch_kwargs: dict[str, Any],
                     overrides: dict[str, Any]) -> None:
            _check_seed(seed, "seed")
            self.batch = HuntingBatchEnv(config, num_envs, render_mode=render_mode,
                                         **batch_kwargs, **overrides)
            self.cfg = self.batch.cfg
            self._view = self._view_cls(self.batch)
            self._k = self._view.rows_per_env
            self._actions: np.ndarray | None = None
            self._t_start = time.time()
            super().__init__(self._view.num_rows, self._view.observation_space,
                             self._view.action_space)
            self._next_seed = seed

        # seeding: one base seed for the batch (world b gets seed + b), used at the next reset
        def seed(self, seed: int | None = None) -> list[int | None]:
            """Seed the next ``reset()``: world b gets ``seed + b`` (rows of one world share its
            seed). None draws a random base seed. Returns the seed of every row."""
            if seed is None:
                seed = int(np.random.default_rng().integers(0, np.iinfo(np.uint32).max))
            _check_seed(seed, "seed")
            self._next_seed = int(seed)
            return [self._next_seed + row // self._k for row in range(self.num_envs)]

        def reset(self) -> np.ndarray:
            if any(self._options):
                raise ValueError(f"options {self._options[0]!r} are invalid: these envs take no "
                                 "reset options")
            obs, _ = self.batch.reset(seed=self._next_seed)
            self._next_seed = None
            self._reset_seeds()
            self.reset_infos = [{} for _ in range(self.num_envs)]
            return self._view.observe(obs)

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.asarray(actions)

        def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
            if self._actions is None:
                raise RuntimeError("step_wait() called without step_async(actions)")
            view, k = self._view, self._k
            actions, self._actions = self._actions, None  # consumed even if rejected below
            drive = view.drive(actions)
            obs, rewards, terminated, truncated, binfo = self.batch.step(**drive)
            dones = np.repeat(terminated | truncated, k)
            infos: list[dict[str, Any]] = [{"TimeLimit.truncated": False}
                                           for _ in range(self.num_envs)]
            if "_final_obs" in binfo:
                last = view.observe(binfo["final_obs"])
                fi = binfo["final_info"]
                returns = view.episode_return(fi)
                t = round(time.time() - self._t_start, 6)
                for b in np.flatnonzero(binfo["_final_obs"]):
                    metrics = {key: _plain(v[b]) for key, v in fi["metrics"].items()
                               if not key.startswith("_")}
                    length = int(fi["episode_length"][b])
                    # SB3's flag: cut by the time limit, not ended by the MDP (bootstrap).
                    cut = bool(truncated[b] and not terminated[b])
                    for j in range(k):
                        row = b * k + j
                        infos[row] = {"TimeLimit.truncated": cut,
                                      "terminal_observation": last[row],
                                      "episode": {"r": round(float(returns[b, j]), 6),
                                                  "l": length, "t": t},
                                      "metrics": metrics}
            return (view.observe(obs), view.reward(rewards).astype(np.float32), dones, infos)

        def close(self) -> None:
            self.batch.close()

        def get_images(self) -> list[np.ndarray | None]:
            """World 0's frame only (one image, so ``render()`` returns it untiled)."""
            if self.render_mode != "rgb_array":
                logger.warn(f"get_images() needs render_mode='rgb_array', not "
                            f"{self.render_mode!r}")
                return [None]
            return [self.batch.render()]

        # The worlds share one batched env object: attributes and methods are those of
        # ``self.batch`` (a HuntingBatchEnv), the same for every row.
        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            """``getattr(self.batch, attr_name)`` for each requested row (shared by all rows)."""
            value = getattr(self.batch, attr_name)
            return [value for _ in self._get_indices(indices)]

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            """Set an attribute of the shared batched env; only for all rows at once."""
            rows = set(self._get_indices(indices))
            if rows != set(range(self.num_envs)):
                raise ValueError("set_attr applies to all rows at once (indices=None): the "
                                 "worlds share one batched environment")
            setattr(self.batch, attr_name, value)

        def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                       **method_kwargs: Any) -> list[Any]:
            """Call a method of the shared batched env once (it acts on every world) and
            return its result for each requested row."""
            result = getattr(self.batch, method_name)(*method_args, **method_kwargs)
            return [result for _ in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
            """True for SB3's ``Monitor`` only: the adapter writes Monitor's
            ``info["episode"] = {"r", "l", "t"}`` itself."""
            return [wrapper_class is Monitor for _ in self._get_indices(indices)]

    class PredatorsSB3VecEnv(_HuntingSB3VecEnv):
        """Stable-Baselines3 ``VecEnv`` for shared-parameter predators: one row per robot per
        world (``num_envs × n_robots`` rows; row ``b·N + i`` is robot i of world b).

        Each row observes its robot's local view (D,) (the paper controller's senses, see
        ``PredatorsEnv``), acts with a normalised egocentric velocity (2,) in [−1, 1] and gets its
        robot's own reward (its terms in ``hunting_env.core.rewards``). All robots of a world
        share ``done``. The prey is a scripted model (default ``'apollonius'``) or ``prey=`` an
        object with SB3's ``predict()`` over prey observations.

        SB3 contract: ``infos[row]["TimeLimit.truncated"]`` is True only when the episode was
        cut by ``max_cycles`` (not when it terminated); on done rows,
        ``infos[row]["terminal_observation"]`` is the row's last observation (the returned one
        is already the next episode's first), ``infos[row]["episode"] = {"r", "l", "t"}``
        (Monitor's: return, length in steps, wall time s since creation) and
        ``infos[row]["metrics"]`` the episode's metrics. ``seed(s)`` (SB3 calls it for
        ``PPO(..., seed=s)``) seeds the next ``reset()``: world b gets s + b.
        ``render()`` (with ``render_mode='rgb_array'``) returns world 0's frame.
        ``get_attr``/``set_attr``/``env_method`` act on the shared :class:`HuntingBatchEnv`
        (``.batch``).

        Args:
            num_envs: B, the number of worlds (rows = B × n_robots).
            config: a ``HuntingConfig`` (default ``HuntingConfig()``).
            prey: a scripted model name (replaces ``config.prey``) or a predictor.
            seed: seed of the first ``reset()`` (None: fresh entropy unless ``seed()`` is
                called).
            render_mode: None or ``'rgb_array'``.
            **overrides: configuration fields (``make_config``).
        """

        _view_cls = _RobotRowsView

        def __init__(self, num_envs: int = 1, config: HuntingConfig | None = None, *,
                     prey: Any = "apollonius", seed: int | None = None,
                     render_mode: str | None = None, **overrides: Any) -> None:
            super().__init__(num_envs, config, seed, render_mode,
                             {"prey": _predators_prey(prey)}, overrides)

    class PreySB3VecEnv(_HuntingSB3VecEnv):
        """Stable-Baselines3 ``VecEnv`` for a learned prey: one row per world.

        Each row observes the prey's view (Dp,), acts with its desired velocity (2,) in [−1, 1]
        (own frame, fraction of ``prey_speed``) and gets the prey's reward (survival per step,
        penalties for enclosure or capture). The robots run the paper's controller or
        ``robot_policy`` (an object with SB3's ``predict()`` over robot observation rows
        (B·N, D), e.g. a ``PredatorsSB3VecEnv``-trained model).

        SB3 contract, seeding, rendering and attributes: as for ``PredatorsSB3VecEnv``.

        Args:
            num_envs: B, the number of worlds (= rows).
            config: a ``HuntingConfig`` (default ``HuntingConfig()``).
            robot_policy: None (the paper's controller) or a predictor over robot rows.
            seed: seed of the first ``reset()``.
            render_mode: None or ``'rgb_array'``.
            **overrides: configuration fields (``make_config``); not ``prey``.
        """

        _view_cls = _PreyView

        def __init__(self, num_envs: int = 1, config: HuntingConfig | None = None, *,
                     robot_policy: Any = None, seed: int | None = None,
                     render_mode: str | None = None, **overrides: Any) -> None:
            _prey_escape_overrides(overrides)
            super().__init__(num_envs, config, seed, render_mode,
                             {"prey": "agent", "robot_policy": robot_policy}, overrides)

    out: dict[str, type] = {}
    for cls in (PredatorsSB3VecEnv, PreySB3VecEnv):
        cls.__module__, cls.__qualname__ = __name__, cls.__name__  # picklable by reference
        out[cls.__name__] = cls
    return out


def _plain(v: Any) -> Any:
    """NumPy scalars/arrays → Python values (for per-row info dicts)."""
    return v.tolist() if isinstance(v, np.ndarray) else v.item() if hasattr(v, "item") else v
