"""Native Stable-Baselines3 ``VecEnv`` adapters over a
:class:`~hunting_env.envs.batch.HuntingBatchEnv` (this module imports SB3, hence torch: import
it only to train with SB3)::

    from hunting_env.envs.sb3 import PredatorsSB3VecEnv  # or its old path, hunting_env.sb3
    venv = PredatorsSB3VecEnv(num_envs=64, prey="apollonius", seed=0)
    PPO("MlpPolicy", venv, seed=0).learn(100_000)

They follow SB3's own ``VecEnv`` contract (not Gymnasium's): same-step autoreset, per-row info
dicts with ``"TimeLimit.truncated"``, and on done rows ``"terminal_observation"`` and Monitor's
``"episode" = {"r", "l", "t"}`` — keys SB3 reserves for exactly this — plus the flat
``last_episode_*`` metrics of :mod:`hunting_env.envs.infos`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from gymnasium import logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv

from ..core.config import HuntingConfig
from ..core.starts import StartOptions
from .batch import HuntingBatchEnv
from .checks import check_kwargs, check_seed
from .views import PreyView, RobotRowsView, View, predators_prey, prey_escape_overrides

_OWN = ("num_envs", "config", "seed", "render_mode")



def vec_rows(vec: Any, indices: Any) -> list[int]:
    """The rows of SB3 VecEnv ``vec`` that ``indices`` names, as SB3's own VecEnvs read them
    (None = every row, an int = that row, else an iterable of ints; negative ints count from
    the end), each checked: one outside the ``num_envs`` rows raises ``IndexError`` as
    ``DummyVecEnv`` and ``SubprocVecEnv`` do. For VecEnvs whose rows share objects (this
    module's, ``train.predators.MixedPreyVecEnv``), which would otherwise answer for any row."""
    rows = []
    for i in vec._get_indices(indices):
        try:
            rows.append(range(vec.num_envs)[i])
        except IndexError:
            raise IndexError(f"indices: row {i!r} is out of range: this "
                             f"{type(vec).__name__} has {vec.num_envs} rows "
                             f"(0 to {vec.num_envs - 1})") from None
        except TypeError:
            raise TypeError(f"indices: {i!r} is not a row index: allowed None, an int or "
                            f"an iterable of ints (got {type(i).__name__})") from None
    return rows

class _HuntingSB3VecEnv(VecEnv):
    _view_cls: type[View] = View

    def __init__(self, num_envs: int, config: HuntingConfig | None, seed: int | None,
                 render_mode: str | None, batch_kwargs: dict[str, Any],
                 overrides: dict[str, Any], own: tuple[str, ...]) -> None:
        check_kwargs(type(self).__name__, overrides, own)
        check_seed(seed, "seed")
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
        check_seed(seed, "seed")
        self._next_seed = int(seed)
        return [self._next_seed + row // self._k for row in range(self.num_envs)]

    def reset(self) -> np.ndarray:
        """Reset every world, seeded by ``seed()`` if it was called, with the starts
        ``set_options`` gave (``hunting_env.core.starts``; used once, as SB3 does). Everything
        is checked before anything changes: a refused reset keeps the seed and options."""
        start = self._start()
        obs, _ = self.batch.reset(seed=self._next_seed, options=start)
        self._next_seed = None
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self._view.observe(obs)

    def _start(self) -> StartOptions | None:
        """The worlds' start from SB3's per-row options (``set_options``: one dict per row, or
        one for all): a world's rows must carry the same options."""
        opts, k = self._options, self._k
        if not isinstance(opts, list) or len(opts) != self.num_envs:
            raise TypeError(f"options={opts!r} (set_options) are invalid: allowed None, one "
                            f"dict for every env, or a list of {self.num_envs} dicts")
        start = StartOptions.per_world(opts[::k], self.cfg,
                                       [f"options[{row}]" for row in range(0, self.num_envs, k)])
        for row in range(self.num_envs):
            first = row - row % k
            if row != first:
                other = StartOptions.per_world([opts[row]], self.cfg, [f"options[{row}]"])
                if not _same_start(other, None if start is None else start.take([first // k])):
                    raise ValueError(
                        f"options[{row}] differs from options[{first}]: the {k} rows of a "
                        f"world (robots of world {first // k}) share its start; allowed the "
                        "same options on every row of a world")
        return start

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async(actions)")
        view, k = self._view, self._k
        actions, self._actions = self._actions, None  # consumed even if rejected below
        drive = view.drive(actions)  # checked here, once
        obs, rewards, terminated, truncated, binfo = self.batch._step(**drive, checked=True,
                                                                      final_metrics=False,
                                                                      parts=view.parts)
        dones = terminated | truncated
        if k > 1:
            dones = np.repeat(dones, k)
        infos: list[dict[str, Any]] = [{"TimeLimit.truncated": False}
                                       for _ in range(self.num_envs)]
        if "_final_obs" in binfo:
            last = view.observe(binfo["final_obs"])
            fi = binfo["final_info"]
            returns = view.episode_return(fi)
            t = round(time.time() - self._t_start, 6)
            for b in np.flatnonzero(binfo["_final_obs"]):
                metrics = self.batch.last_episode_rows[b]  # Python numbers, copied below
                length = int(fi["episode_length"][b])
                # SB3's flag: cut by the time limit, not ended by the MDP (bootstrap).
                cut = bool(truncated[b] and not terminated[b])
                for j in range(k):
                    row = b * k + j
                    infos[row] = {"TimeLimit.truncated": cut,
                                  "terminal_observation": last[row],
                                  "episode": {"r": round(float(returns[b, j]), 6),
                                              "l": length, "t": t},
                                  **metrics}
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
    def _rows(self, indices: Any) -> list[int]:
        """The rows ``indices`` names, checked (``vec_rows``): the shared batched env would
        otherwise answer for any row."""
        return vec_rows(self, indices)

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        """``getattr(self.batch, attr_name)`` for each requested row (shared by all rows)."""
        rows = self._rows(indices)
        if not rows:
            return []
        value = getattr(self.batch, attr_name)
        return [value for _ in rows]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        """Set an attribute of the shared batched env; only for all rows at once (no rows:
        nothing is set)."""
        rows = set(self._rows(indices))
        if not rows:
            return
        if rows != set(range(self.num_envs)):
            raise ValueError("set_attr applies to all rows at once (indices=None): the "
                             "worlds share one batched environment")
        setattr(self.batch, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list[Any]:
        """Call a method of the shared batched env once (it acts on every world) and
        return its result for each requested row (no rows: it is not called)."""
        rows = self._rows(indices)
        if not rows:
            return []
        result = getattr(self.batch, method_name)(*method_args, **method_kwargs)
        return [result for _ in rows]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        """True for SB3's ``Monitor`` only: the adapter writes Monitor's
        ``info["episode"] = {"r", "l", "t"}`` itself."""
        return [wrapper_class is Monitor for _ in self._rows(indices)]


def _same_start(a: StartOptions | None, b: StartOptions | None) -> bool:
    """Whether two one-world starts give the same fields and values."""
    a, b = (None if x is None or not x.given_rows(0) else x for x in (a, b))
    if a is None or b is None:
        return a is None and b is None
    return all(np.array_equal(a.given[k], b.given[k])
               and (not a.given[k].any() or np.array_equal(a.values[k], b.values[k]))
               for k in a.given)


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
    (Monitor's: return, length in steps, wall time s since creation) and the flat
    ``last_episode_*`` metrics of the episode (:mod:`hunting_env.envs.infos`). ``seed(s)`` (SB3
    calls it for ``PPO(..., seed=s)``) seeds the next ``reset()``: world b gets s + b.
    ``set_options(...)`` (SB3's: one dict for every row, or one per row; the rows of a world
    must agree) gives the next ``reset()`` a start (``hunting_env.core.starts``: robot and
    prey positions, headings, speeds, obstacles), e.g.
    ``venv.set_options({"prey_pos": [0, 0], "robot_pos": [[-6, 0], [6, 0], [0, 6], [0, -6]]})``.
    ``render()`` (with ``render_mode='rgb_array'``) returns world 0's frame.
    ``get_attr``/``set_attr``/``env_method`` act on the shared :class:`HuntingBatchEnv`
    (``.batch``); their ``indices`` are checked as SB3's VecEnvs check them (``IndexError``
    for a row outside the ``num_envs × n_robots`` rows).

    Args:
        num_envs: B, the number of worlds (rows = B × n_robots).
        config: a ``HuntingConfig`` (default ``HuntingConfig()``).
        prey: a scripted model name (replaces ``config.prey``) or a predictor.
        seed: seed of the first ``reset()`` (None: fresh entropy unless ``seed()`` is
            called).
        render_mode: None or ``'rgb_array'``.
        **overrides: configuration fields (``make_config``).
    """

    _view_cls = RobotRowsView

    def __init__(self, num_envs: int = 1, config: HuntingConfig | None = None, *,
                 prey: Any = "apollonius", seed: int | None = None,
                 render_mode: str | None = None, **overrides: Any) -> None:
        super().__init__(num_envs, config, seed, render_mode,
                         {"prey": predators_prey(prey)}, overrides, (*_OWN, "prey"))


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
        controller_process: True = the paper's controller for the next step runs in a second
            process while SB3's policy picks the prey's actions (the same results;
            ``HuntingBatchEnv``'s argument, :mod:`hunting_env.core.worker`). ``close()``
            stops it.
        **overrides: configuration fields (``make_config``); not ``prey``.
    """

    _view_cls = PreyView

    def __init__(self, num_envs: int = 1, config: HuntingConfig | None = None, *,
                 robot_policy: Any = None, seed: int | None = None,
                 render_mode: str | None = None, controller_process: bool = False,
                 **overrides: Any) -> None:
        prey_escape_overrides(overrides)
        super().__init__(num_envs, config, seed, render_mode,
                         {"prey": "agent", "robot_policy": robot_policy,
                          "controller_process": controller_process}, overrides,
                         (*_OWN, "robot_policy", "controller_process"))

