"""How one learner sees a :class:`~hunting_env.envs.batch.HuntingBatchEnv`: its spaces, observation
rows, how its actions drive the batch, its reward and its flat infos.

The Gymnasium single envs (a batch of one), the Gymnasium vector envs and the SB3 adapters all
use these views, so they cannot disagree.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from ..core.config import HuntingConfig
from ..core.rewards import PREY_TERMS, ROBOT_TERMS
from .batch import BatchObs, BatchRewards, HuntingBatchEnv
from .checks import check_actions
from .predictors import split_prey


def _action_box(size: int) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)


class View:
    """Rows of one learner: ``rows_per_env`` rows per world."""

    rows_per_env = 1
    name = "env"
    parts: tuple[str, ...] = ("robot", "prey")
    """The observations :meth:`observe` reads (``HuntingBatchEnv._step(parts=...)``)."""

    def __init__(self, batch: HuntingBatchEnv) -> None:
        self.batch = batch
        self.observation_space: spaces.Box
        self.action_space: spaces.Box
        self._mode_keys = tuple(f"mode_{i}" for i in range(batch.n_robots))
        self._last_row: tuple[int, int, dict[str, Any]] | None = None  # (version, row, infos)

    def _last_episode_row(self, row: int) -> dict[str, Any]:
        """World ``row``'s ``last_episode_*`` infos {key: NumPy scalar}, read again only after
        the batch changed them (``HuntingBatchEnv.last_episode_version``)."""
        version = self.batch.last_episode_version
        cached = self._last_row
        if cached is None or cached[0] != version or cached[1] != row:
            cached = self._last_row = (version, row, {k: v[row] for k, v in
                                                      self.batch.last_episode.items()})
        return cached[2]

    @property
    def num_rows(self) -> int:
        return self.batch.num_envs * self.rows_per_env

    def _actions(self, actions: Any) -> np.ndarray:
        shape = (self.num_rows,) + self.action_space.shape
        return check_actions(actions, shape, f"{self.name} actions")

    def observe(self, obs: BatchObs) -> np.ndarray:
        raise NotImplementedError

    def drive(self, actions: Any) -> dict[str, np.ndarray]:
        """The ``HuntingBatchEnv.step`` keywords of the learner's ``actions`` (checked)."""
        return self.drive_checked(self._actions(actions))

    def drive_checked(self, actions: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`drive` on actions already checked (``check_actions``' float64
        (num_rows, …action shape) array): what ``HuntingBatchEnv._step(checked=True)`` takes."""
        raise NotImplementedError

    def reward(self, rewards: BatchRewards) -> np.ndarray:
        raise NotImplementedError

    def terms(self, infos: dict[str, Any]) -> dict[str, np.ndarray]:
        """This step's reward terms as flat info columns {``reward_<term>[_i]``: (B,)}."""
        raise NotImplementedError

    def episode_return(self, final_info: dict[str, Any]) -> np.ndarray:
        """(B, rows_per_env) episode returns from ``final_info``."""
        raise NotImplementedError

    def info_columns(self, infos: dict[str, Any] | None, row: int | None = None
                     ) -> dict[str, Any]:
        """The flat infos of every world as columns {key: (B,) array}: this step's reward
        terms, the robots' ``mode_<i>`` codes and the ``last_episode_*`` metrics. ``infos`` is
        a batch step's; None gives the infos of a reset (terms 0, modes −1). With ``row``: the
        infos of that world alone, {key: NumPy scalar} (the single envs' infos, read without
        copying every column)."""
        batch = self.batch
        cols = self.terms(_zero_terms(batch) if infos is None else infos)
        mode = batch.mode if infos is None else infos["mode"]
        if row is not None:
            out = {k: v[row] for k, v in cols.items()}
            out.update(zip(self._mode_keys, mode[row].astype(np.int64), strict=True))
            out.update(self._last_episode_row(row))
            return out
        for i, key in enumerate(self._mode_keys):
            cols[key] = mode[:, i].astype(np.int64)
        cols.update({k: v.copy() for k, v in batch.last_episode.items()})
        return cols


def _zero_terms(batch: HuntingBatchEnv) -> dict[str, Any]:
    b, n = batch.num_envs, batch.n_robots
    return {"robot_terms": {t: np.zeros((b, n)) for t in ROBOT_TERMS},
            "prey_terms": {t: np.zeros(b) for t in PREY_TERMS}}


def _per_robot_terms(infos: dict[str, Any]) -> dict[str, np.ndarray]:
    return {f"reward_{k}_{i}": np.asarray(v[:, i], dtype=np.float64)
            for k, v in infos["robot_terms"].items() for i in range(v.shape[1])}


class PreyView(View):
    """The prey is the learner: prey observation, prey action (2,), prey reward."""

    name = "PreyEscape"
    parts = ("prey",)

    def __init__(self, batch: HuntingBatchEnv) -> None:
        super().__init__(batch)
        self.observation_space = batch.bounds.prey.box()
        self.action_space = _action_box(2)

    def observe(self, obs: BatchObs) -> np.ndarray:
        return obs.prey

    def drive_checked(self, actions: np.ndarray) -> dict[str, np.ndarray]:
        return {"prey_actions": actions}

    def reward(self, rewards: BatchRewards) -> np.ndarray:
        return rewards.prey

    def terms(self, infos: dict[str, Any]) -> dict[str, np.ndarray]:
        return {f"reward_{k}": np.asarray(v, dtype=np.float64)
                for k, v in infos["prey_terms"].items()}

    def episode_return(self, final_info: dict[str, Any]) -> np.ndarray:
        return final_info["prey_return"][:, None]


class TeamView(View):
    """All robots are one learner: concatenated observations (N·D,), actions (N·2,), the mean
    of the robots' rewards."""

    name = "Predators"
    parts = ("robot",)

    def __init__(self, batch: HuntingBatchEnv) -> None:
        super().__init__(batch)
        n = batch.n_robots
        self.observation_space = batch.bounds.robot.box(n)
        self.action_space = _action_box(2 * n)

    def observe(self, obs: BatchObs) -> np.ndarray:
        return obs.robot.reshape(obs.robot.shape[0], -1)

    def drive_checked(self, actions: np.ndarray) -> dict[str, np.ndarray]:
        return {"robot_actions": actions.reshape(self.batch.num_envs, self.batch.n_robots, 2)}

    def reward(self, rewards: BatchRewards) -> np.ndarray:
        return rewards.robot.mean(axis=1)

    def terms(self, infos: dict[str, Any]) -> dict[str, np.ndarray]:
        return _per_robot_terms(infos)

    def episode_return(self, final_info: dict[str, Any]) -> np.ndarray:
        return final_info["robot_return"].mean(axis=1, keepdims=True)


class RobotRowsView(View):
    """Every robot is a row of one shared-parameter learner: row ``b·N + i`` is robot i of
    world b, with its own observation (D,), action (2,) and reward."""

    name = "Predators (robot rows)"
    parts = ("robot",)

    def __init__(self, batch: HuntingBatchEnv) -> None:
        super().__init__(batch)
        self.rows_per_env = batch.n_robots
        self.observation_space = batch.bounds.robot.box()
        self.action_space = _action_box(2)

    def observe(self, obs: BatchObs) -> np.ndarray:
        return obs.robot.reshape(-1, obs.robot.shape[-1])

    def drive_checked(self, actions: np.ndarray) -> dict[str, np.ndarray]:
        return {"robot_actions": actions.reshape(self.batch.num_envs, self.batch.n_robots, 2)}

    def reward(self, rewards: BatchRewards) -> np.ndarray:
        return rewards.robot.reshape(-1)

    def terms(self, infos: dict[str, Any]) -> dict[str, np.ndarray]:
        return _per_robot_terms(infos)

    def episode_return(self, final_info: dict[str, Any]) -> np.ndarray:
        return final_info["robot_return"]


def limit_config(cfg: HuntingConfig, max_episode_steps: int | None) -> HuntingConfig:
    """``cfg`` with ``max_cycles = min(max_cycles, max_episode_steps)``; None or −1 (Gymnasium's
    "no TimeLimit") leaves it as it is."""
    if max_episode_steps is None or (max_episode_steps == -1
                                     and not isinstance(max_episode_steps, bool)):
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


def predators_prey(prey: Any) -> Any:
    """Check the ``prey`` of the Predators envs: a scripted model or a predictor."""
    kind, _ = split_prey(prey)
    if kind == "agent":
        raise ValueError("prey='agent' is invalid here: the prey of the Predators envs is a "
                         "scripted model name or an object with SB3's predict(); use "
                         "PreyEscape or the PettingZoo env for a learned prey")
    return prey


def prey_escape_overrides(overrides: dict[str, Any]) -> None:
    """Refuse a ``prey`` override in the PreyEscape envs (the prey is the learner)."""
    if "prey" in overrides:
        raise ValueError(f"prey={overrides['prey']!r} is invalid here: in PreyEscape the prey is "
                         "the learner (its actions drive it)")
