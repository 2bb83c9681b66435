"""``HuntingBatchEnv``: B hunting worlds as one batched multi-agent environment.

All B worlds step together in one process over one :class:`~hunting_env.core.sim.HuntingSim`
(no subprocesses, no copies of the dynamics). The single-learner views over it — the
Gymnasium envs (:mod:`hunting_env.envs.gym`), the Gymnasium vector envs
(:mod:`hunting_env.envs.gym_vector`) and the SB3 ``VecEnv`` adapters
(:mod:`hunting_env.envs.sb3`) — live in their own modules.

Seeding: world b of a batch reset with seed s draws from ``np.random.default_rng(s + b)`` and so
behaves exactly like a single env reset with seed s + b.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
from gymnasium import logger
from gymnasium.vector import AutoresetMode

from ..core.config import HuntingConfig, make_config
from ..core.observe import obs_size, prey_obs_layout, robot_layout
from ..core.sim import HuntingSim, check_seeds
from ..core.starts import StartOptions
from ..core.state import rows_index
from ..core.worker import ControllerWorker
from ..render.trails import WorldCamera
from .bounds import ObservationBounds
from .checks import check_actions, check_kwargs, check_mask
from .infos import MODE_EXTERNAL, EpisodeInfo
from .predictors import PolicyRunner, is_predictor, split_prey

RENDER_SIZE = 700
"""Frame width and height (px) of the envs' ``rgb_array`` rendering."""
AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED)


_ROWWISE = 4  # last_episode: up to this many new rows are written entry by entry (cheaper)


class BatchObs(NamedTuple):
    """Observations of B worlds (float32)."""

    robot: np.ndarray
    """(B, N, D): every robot's local view (``core.observe.robot_layout(cfg)``)."""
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


def autoreset_mode(value: Any) -> AutoresetMode:
    """``value`` as an ``AutoresetMode``: the enum, its value (``"NextStep"``, ``"SameStep"``,
    ``"Disabled"``), or a bool (True = same step, False = disabled)."""
    if isinstance(value, (bool, np.bool_)):
        return AutoresetMode.SAME_STEP if value else AutoresetMode.DISABLED
    if isinstance(value, AutoresetMode):
        return value
    for mode in AUTORESET_MODES:
        if isinstance(value, str) and value == mode.value:
            return mode
    raise ValueError(f"autoreset_mode={value!r} is invalid: allowed one of "
                     f"{[m.value for m in AUTORESET_MODES]} (or gymnasium.vector.AutoresetMode)")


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
        autoreset: how ended worlds restart (``gymnasium.vector.AutoresetMode``, its value, or a
            bool): ``SAME_STEP`` (True, the default) resets them within the ``step`` call that
            ended them; ``NEXT_STEP`` returns their last observation and resets them in the next
            call, ignoring that call's actions for them (rewards 0, flags False); ``DISABLED``
            (False) leaves them ended until ``reset(mask=…)`` (stepping them raises).
        render_mode: None or ``'rgb_array'`` (:meth:`render` draws world 0).
        controller_process: True = the paper's controller for the next step runs in a second
            process while the caller works between two steps (a prey learner's policy:
            :mod:`hunting_env.core.worker`; the same results, bit for bit); only with the
            paper's controller driving the robots (``robot_policy=None``). :meth:`close` stops
            it. Default False.
        **overrides: configuration fields, as in :func:`~hunting_env.core.config.make_config`.

    ``step`` returns ``(obs, rewards, terminated, truncated, infos)``: :class:`BatchObs`,
    :class:`BatchRewards`, (B,) bool arrays and a dict with

    - ``robot_terms`` {term: (B, N)} and ``prey_terms`` {term: (B,)}: this step's reward terms;
    - ``mode`` (B, N) int8: each robot's controller mode this step (−1 = driven by actions;
      codes in ``hunting_env.envs.infos.MODE_CODES``);
    - ``elapsed_steps`` (B,) int: steps of the episode this step belongs to (its length for a
      world that ended; 0 for a world reset by ``NEXT_STEP``);
    - ``autoreset`` (B,) bool: worlds reset within this call (their ``obs`` is a first one;
      with ``NEXT_STEP`` their actions were ignored, rewards and terms are 0);
    - when a world ended: ``final_obs`` (:class:`BatchObs`, the observations before any reset;
      rows of worlds that did not end equal ``obs``), ``_final_obs`` (B,) mask of the ended
      worlds, and ``final_info`` / ``_final_info``: {``metrics``: the episode's metrics
      (``Metrics.summary``, NaN = did not happen), ``robot_return`` (B, N), ``prey_return``
      (B,), ``episode_length`` (B,), ``mode`` (B, N) of the last step} stacked in Gymnasium's
      vector layout (:func:`stack_infos`).

    :attr:`last_episode` holds every world's latest ended episode as flat numeric arrays (the
    views' ``last_episode_*`` infos, :mod:`hunting_env.envs.infos`). Observations are clipped into
    their finite bounds (:mod:`hunting_env.envs.bounds`). Returned arrays are fresh copies:
    modifying them never changes the simulation. A refused call (bad actions, seeds or start
    options, a bad policy output) raises before anything changes, so it can be retried.

    Starts: ``reset(seed, mask, options={...})`` places bodies in the reset worlds (the keys of
    :mod:`hunting_env.core.starts`, each with a leading (B,) axis); see :meth:`reset`.
    """

    def __init__(self, config: HuntingConfig | None = None, num_envs: int = 1, *,
                 prey: Any = None, robot_policy: Any = None, autoreset: Any = True,
                 render_mode: str | None = None, controller_process: bool = False,
                 **overrides: Any) -> None:
        check_kwargs("HuntingBatchEnv", overrides,
                     ("config", "num_envs", "prey", "robot_policy", "autoreset", "render_mode",
                      "controller_process"))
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
        if not isinstance(controller_process, (bool, np.bool_)):
            raise TypeError(f"controller_process={controller_process!r} is invalid: allowed "
                            f"True or False (got {type(controller_process).__name__})")
        if controller_process and robot_policy is not None:
            raise ValueError("controller_process=True is invalid with a robot_policy: allowed "
                             "only when the paper's controller drives the robots "
                             "(robot_policy=None)")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r} is invalid: allowed None or "
                             "'rgb_array'")
        self.autoreset_mode = autoreset_mode(autoreset)
        """How ended worlds restart (``gymnasium.vector.AutoresetMode``)."""
        self.num_envs = int(num_envs)
        self.n_robots = self.cfg.n_robots
        self.prey_kind = kind
        """How the prey is driven: 'scripted', 'agent' (actions) or 'policy' (a predictor)."""
        self.render_mode = render_mode
        self.sim = HuntingSim(self.cfg, self.num_envs)
        b, n = self.num_envs, self.n_robots
        self.bounds = ObservationBounds(self.cfg)
        """The finite observation bounds the returned observations are clipped into."""
        self.robot_obs_size = obs_size(robot_layout(self.cfg))
        self.prey_obs_size = obs_size(prey_obs_layout(n, self.cfg.obs_obstacles))
        self._prey_runner = (PolicyRunner(prey_obj, b, name="prey policy") if kind == "policy"
                             else None)
        self._robot_runner = (None if robot_policy is None
                              else PolicyRunner(robot_policy, b * n, name="robot_policy"))
        self.robot_return = np.zeros((b, n))
        """(B, N): each robot's return so far in the current episode."""
        self.prey_return = np.zeros(b)
        """(B,): the prey's return so far."""
        self.episode_info = EpisodeInfo(self.cfg)
        """Flattens ``Metrics.summary()`` into the ``last_episode_*`` entries."""
        self._last_episode = {k: np.full(b, v) for k, v in self.episode_info.initial.items()}
        self._last_episode_stale: set[int] = set()  # worlds whose row is not in the columns yet
        self.last_episode_rows = [self.episode_info.initial] * b
        """World b's ``last_episode_*`` entries as one dict of Python numbers (the values of
        ``last_episode[key][b]``; shared, read-only: copy before changing)."""
        self.last_episode_version = 0
        """Counts the steps that changed :attr:`last_episode` (readers may cache its rows)."""
        self.mode = np.full((b, n), MODE_EXTERNAL, dtype=np.int8)
        """(B, N) int8: the ``mode`` codes of the last call (−1 at an episode's start)."""
        self._pending = np.zeros(b, dtype=bool)  # NEXT_STEP: ended, reset at the next step
        self._needs_reset = True
        # The current observations: the simulator's arrays (which it replaces, never writes)
        # and, once needed, each clipped into its bounds ([robot, prey]; None = not yet).
        self._obs_src: BatchObs | None = None
        self._obs_clipped: list[np.ndarray | None] = [None, None]
        self._part_bounds = (self.bounds.robot, self.bounds.prey)  # in BatchObs' order
        self._camera = WorldCamera(self.cfg, RENDER_SIZE, RENDER_SIZE)
        if controller_process:  # last: nothing after it can fail and leave the process behind
            self.sim.controller_worker = ControllerWorker(self.cfg, b, self.robot_obs_size)

    @property
    def last_episode(self) -> dict[str, np.ndarray]:
        """{``last_episode_*`` key: (B,) array}: each world's latest ended episode (flat), the
        columns of :attr:`last_episode_rows` (brought up to date when read; the same dict and
        arrays every time)."""
        stale = self._last_episode_stale
        if stale:
            cols, rows = self._last_episode, self.last_episode_rows
            if len(stale) <= _ROWWISE:
                for i in stale:
                    for k, v in rows[i].items():
                        cols[k][i] = v
            else:  # many worlds: one fancy-index write per column
                idx = sorted(stale)
                ended = [rows[i] for i in idx]
                for k, col in cols.items():
                    col[idx] = [row[k] for row in ended]
            stale.clear()
        return self._last_episode

    @property
    def autoreset(self) -> bool:
        """True when ended worlds restart by themselves (same or next step). Assigning a bool
        sets ``autoreset_mode`` to ``SAME_STEP`` (True) or ``DISABLED`` (False)."""
        return self.autoreset_mode is not AutoresetMode.DISABLED

    @autoreset.setter
    def autoreset(self, value: Any) -> None:
        self.autoreset_mode = autoreset_mode(value)

    # -- observations ----------------------------------------------------------------------------
    @property
    def obs(self) -> BatchObs:
        """The current observations, clipped into their bounds (copies)."""
        if self._obs_src is None:
            raise RuntimeError("no observations before reset(); call reset() first")
        return self._obs_parts(("robot", "prey"))

    def _obs_parts(self, parts: tuple[str, ...]) -> BatchObs:
        """:attr:`obs` with only ``parts`` ('robot', 'prey') made (copies); None for the others
        (the views' steps: a prey learner never reads the robots' observations)."""
        return BatchObs(self._current(0).copy() if "robot" in parts else None,
                        self._current(1).copy() if "prey" in parts else None)

    def _current(self, part: int) -> np.ndarray:
        """The current robot (``part`` 0) or prey (1) observations clipped into their bounds,
        clipped when first needed (this env's own array: hand out copies)."""
        x = self._obs_clipped[part]
        if x is None:
            assert self._obs_src is not None
            x = self._obs_clipped[part] = self._part_bounds[part].clipped(self._obs_src[part])
        return x

    def _observe(self, rows: np.ndarray | int | None = None, in_place: bool = False) -> None:
        """Take the simulator's observations: every world's, or only worlds ``rows``' (the
        others keep theirs). ``in_place``: write the rows into the current clipped arrays
        (only when no one else has seen them: made earlier in the same call)."""
        sim = self.sim
        src = BatchObs(sim.robot_obs, sim.prey_obs)
        if rows is not None and self._obs_src is not None:
            # The simulator's new arrays hold the other worlds' observations unchanged: a part
            # not clipped yet will be clipped from them; a clipped one gets the new rows (into
            # fresh arrays unless in_place: a policy was handed the current ones last step).
            for part, bounds in enumerate(self._part_bounds):
                x = self._obs_clipped[part]
                if x is not None:
                    x = x if in_place else x.copy()
                    x[rows] = bounds.clipped(src[part][rows])
                    self._obs_clipped[part] = x
        else:
            self._obs_clipped = [None, None]
        self._obs_src = src

    def episode_metrics(self, b: int = 0) -> dict[str, Any]:
        """World ``b``'s running episode metrics (``Metrics.summary``: NaN = not happened)."""
        return self.sim.metrics.summary(b)

    # -- reset -----------------------------------------------------------------------------------
    def reset(self, seed: int | Sequence[int | None] | None = None, mask: Any = None,
              options: Mapping[str, Any] | StartOptions | None = None
              ) -> tuple[BatchObs, dict[str, Any]]:
        """Reset every world, or the worlds where ``mask`` (a (B,) bool array) is True.

        ``seed``: None (continue each world's generator, or fresh entropy before the first
        seeding), an int s (world b gets ``default_rng(s + b)``) or one seed per world (each
        None — continue that world's generator — or an int; only the masked worlds' seeds are
        used). ``options``: a start (``hunting_env.core.starts``: ``robot_pos``,
        ``robot_heading``, ``robot_speed``, ``prey_pos``, ``prey_heading``, ``prey_speed``,
        ``obstacles``), each value with a leading (B,) axis, one row per world (only the reset
        worlds' rows are read and checked); or a ``StartOptions`` of the reset worlds. Every
        argument — every seed of the list, every row of the start, the start against the drawn
        rest of its world — is checked before any world changes. Returns the observations and
        an empty info dict."""
        b = self.num_envs
        seeds = check_seeds(seed, b)
        rows = np.arange(b) if mask is None else np.flatnonzero(self._check_mask(mask))
        if options is None or isinstance(options, StartOptions):
            start = options
            if start is not None and start.batch_size != rows.size:
                raise ValueError(f"options hold {start.batch_size} worlds' starts; expected one "
                                 f"per reset world ({rows.size})")
        else:
            start = StartOptions.batched(options, self.cfg, b, rows)
        sim = self.sim
        if isinstance(seeds, list):
            seeds = [seeds[int(i)] for i in rows]  # only the reset worlds' seeds
        if mask is None:
            sim._reset(seeds, rows, partial=False, start=start)
            self._started(rows, everything=True)
        else:
            sim._reset(seeds, rows, partial=True, start=start)
            self._started(rows)
        self._needs_reset = False
        sim.prefetch_controller()
        return self.obs, {}

    def _check_mask(self, mask: Any) -> np.ndarray:
        m = check_mask(mask, self.num_envs)
        if self._needs_reset:
            raise RuntimeError("reset every world once (mask=None) before a masked reset")
        return m

    def _started(self, rows: np.ndarray, everything: bool = False,
                 in_place: bool = False) -> None:
        """Worlds ``rows`` have just been reset: clear their episode bookkeeping
        (``in_place``: see :meth:`_observe`)."""
        where = rows_index(rows)
        self.robot_return[where] = 0.0
        self.prey_return[where] = 0.0
        self.mode[where] = MODE_EXTERNAL
        self._pending[where] = False
        n = self.n_robots
        if self._prey_runner is not None:
            self._prey_runner.reset(None if everything else rows)
        if self._robot_runner is not None:
            self._robot_runner.reset(None if everything else
                                     (rows[:, None] * n + np.arange(n)).ravel())
        self._observe(None if everything else where, in_place)
        if self.render_mode is not None and rows.size and rows[0] == 0:
            self._camera.start(self.sim.state)  # world 0, the rendered one, began an episode

    # -- step ------------------------------------------------------------------------------------
    def _actions(self, robot_actions: Any, prey_actions: Any, checked: bool = False
                 ) -> tuple[np.ndarray | None, np.ndarray | None, list]:
        """Checked actions of every world and the policies' proposals to commit; raises before
        anything is changed. ``checked``: the actions are ``check_actions``' output already."""
        b, n = self.num_envs, self.n_robots
        if checked:
            robot, prey = robot_actions, prey_actions
        else:
            robot = None if robot_actions is None else check_actions(robot_actions, (b, n, 2),
                                                                     "robot actions")
            prey = None if prey_actions is None else check_actions(prey_actions, (b, 2),
                                                                   "prey actions")
        if prey is None and self.prey_kind == "agent":
            raise ValueError(f"prey='agent': step() needs prey_actions of shape ({b}, 2) in "
                             "[-1, 1]")
        assert self._obs_src is not None
        commits = []
        if robot is None and self._robot_runner is not None:
            robot, state = self._robot_runner.propose(self._current(0).reshape(b * n, -1))
            robot = robot.reshape(b, n, 2)
            commits.append((self._robot_runner, state))
        if prey is None and self._prey_runner is not None:
            prey, state = self._prey_runner.propose(self._current(1).copy())
            commits.append((self._prey_runner, state))
        return robot, prey, commits

    def step(self, robot_actions: np.ndarray | None = None,
             prey_actions: np.ndarray | None = None
             ) -> tuple[BatchObs, BatchRewards, np.ndarray, np.ndarray, dict[str, Any]]:
        """Advance every world one control step (``cfg.dt`` s); see the class docstring."""
        return self._step(robot_actions, prey_actions)

    def _step(self, robot_actions: np.ndarray | None = None,
              prey_actions: np.ndarray | None = None, checked: bool = False,
              final_metrics: bool = True, parts: tuple[str, ...] = ("robot", "prey")
              ) -> tuple[BatchObs, BatchRewards, np.ndarray, np.ndarray, dict[str, Any]]:
        """:meth:`step`; ``checked``: the actions are ``check_actions``' output already (the
        views check their input once, at their public entry, and pass it on checked);
        ``final_metrics=False``: ``final_info`` leaves out ``metrics`` (the views read the
        episodes' metrics from :attr:`last_episode` and :attr:`last_episode_rows`); ``parts``:
        the observations returned (and in ``final_obs``), the others None (``View.parts``)."""
        if self._needs_reset:
            raise RuntimeError("step() called before reset(); call reset() first")
        sim, b = self.sim, self.num_envs
        if self.autoreset_mode is AutoresetMode.DISABLED and np.count_nonzero(sim.done):
            ended = np.flatnonzero(sim.done).tolist()
            raise RuntimeError(f"world(s) {ended} ended (terminated or truncated); call reset() "
                               "before stepping again")
        robot, prey, commits = self._actions(robot_actions, prey_actions, checked)
        for runner, state in commits:
            runner.commit(state)
        pending, self._pending = self._pending, np.zeros(b, dtype=bool)
        # count_nonzero: a tiny array's any() costs a ufunc reduction (~1 µs) per call
        any_pending = bool(np.count_nonzero(pending))  # NEXT_STEP only: else no masking

        out = sim._step_checked(robot, prey)  # pending worlds step too; their results are discarded
        state = sim.state
        assert state is not None
        self.robot_return += out.robot_reward
        self.prey_return += out.prey_reward
        if any_pending:
            step_mode = np.where(pending[:, None], MODE_EXTERNAL, sim.memory.mode)
            step_mode = step_mode.astype(np.int8)
            elapsed = np.where(pending, 0, state.steps)
            terminated, truncated = out.terminated & ~pending, out.truncated & ~pending
        else:  # out's arrays are this call's own: no copies needed
            step_mode, elapsed = sim.memory.mode.astype(np.int8), state.steps.copy()
            terminated, truncated = out.terminated, out.truncated
        self.mode = step_mode.copy()
        self._observe()
        obs = self._obs_parts(parts)
        robot_terms, prey_terms = out.robot_terms, out.prey_terms
        if self.render_mode is not None:
            self._camera.record(state)

        infos: dict[str, Any] = {}
        done = terminated | truncated
        any_done = bool(np.count_nonzero(done))
        if any_done:
            self.last_episode_version += 1
            idx = np.flatnonzero(done)
            summaries = []
            for i in idx.tolist():
                summary = sim.metrics.summary(i)
                summaries.append(summary)
                self.last_episode_rows[i] = self.episode_info.flat(summary, int(elapsed[i]))
            self._last_episode_stale.update(idx.tolist())  # the columns: when read
            # Gymnasium's vector layout (what stack_infos gives), the arrays built at once
            cols: dict[str, Any] = {"metrics": stack_infos(idx, summaries, b)} \
                if final_metrics else {}
            cols.update(robot_return=np.where(done[:, None], self.robot_return, 0.0),
                        prey_return=np.where(done, self.prey_return, 0.0),
                        episode_length=np.where(done, elapsed, 0).astype(np.int64),
                        mode=np.where(done[:, None], step_mode, 0))
            final: dict[str, Any] = {}
            for key, value in cols.items():
                final[key], final[f"_{key}"] = value, done.copy()
            infos["final_obs"], infos["_final_obs"] = obs, done.copy()
            infos["final_info"], infos["_final_info"] = final, done.copy()

        reset = pending.copy()
        if self.autoreset_mode is AutoresetMode.SAME_STEP:
            reset |= done
        elif self.autoreset_mode is AutoresetMode.NEXT_STEP:
            self._pending = done.copy()
        if any_pending or (any_done and self.autoreset_mode is AutoresetMode.SAME_STEP):
            idx = np.flatnonzero(reset)
            sim._reset(None, idx, partial=True)  # distinct np.intp indices: no checks needed
            self._started(idx, in_place=True)  # clipped this call, only copies handed out
            obs = self._obs_parts(parts)
        sim.prefetch_controller()  # the next step's, while the caller works (controller_process)
        if any_pending:  # the ignored step of the worlds reset now: nothing happened
            rewards = BatchRewards(np.where(pending[:, None], 0.0, out.robot_reward),
                                   np.where(pending, 0.0, out.prey_reward))
            robot_terms = {k: np.where(pending[:, None], 0.0, v) for k, v in robot_terms.items()}
            prey_terms = {k: np.where(pending, 0.0, v) for k, v in prey_terms.items()}
        else:
            rewards = BatchRewards(out.robot_reward, out.prey_reward)
        infos.update(robot_terms=robot_terms, prey_terms=prey_terms, mode=step_mode,
                     elapsed_steps=elapsed, autoreset=reset)
        # terminated and truncated are this call's own arrays (the simulator's fresh ones, or
        # the masked copies above): returned without another copy.
        return obs, rewards, terminated, truncated, infos

    # -- rendering -------------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """World 0 as a (700, 700, 3) uint8 RGB frame with its last ``TRAIL_LENGTH`` positions
        as trails; None (with a warning) when ``render_mode`` is None."""
        if self.render_mode is None:
            logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        if self._needs_reset:
            raise RuntimeError("render() called before reset(); call reset() first")
        assert self.sim.state is not None
        return self._camera.frame(self.sim.state, self.mode[0])

    def close(self) -> None:
        """Release the renderer (and its window, if it opened one) and stop the controller
        process (``controller_process``)."""
        self._camera.close()
        if self.sim.controller_worker is not None:
            self.sim.controller_worker.close()
