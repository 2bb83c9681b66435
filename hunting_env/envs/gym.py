"""Single-agent Gymnasium views of the hunting world, registered as Gymnasium ids.

- ``hunting_env/PreyEscape-v2`` (:class:`PreyEscapeEnv`): the learner is the prey; the robots
  run the paper's controller.
- ``hunting_env/Predators-v2`` (:class:`PredatorsEnv`): the learner is the whole robot team; the
  prey is a scripted model (default ``'apollonius'``).

Each is a batch of one :class:`~hunting_env.envs.batch.HuntingBatchEnv` seen through the same view
(:mod:`hunting_env.envs.views`) as its vector entry point (:mod:`hunting_env.envs.gym_vector`), so
``gym.make`` and ``gym.make_vec`` run the same code: env b of a vector env seeded s equals a
single env seeded s + b, step for step.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ..core.config import HuntingConfig, make_config
from ..core.starts import StartOptions
from .batch import HuntingBatchEnv
from .checks import check_actions, check_kwargs, check_seed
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

_OWN = ("config", "render_mode", "max_episode_steps")


class _HuntingGymEnv(gym.Env):
    """A ``gymnasium.Env`` over a batch-of-one :class:`HuntingBatchEnv` through a view."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}
    _view_cls: type[View] = View

    def __init__(self, config: HuntingConfig | None, render_mode: str | None,
                 max_episode_steps: int | None, batch_kwargs: dict[str, Any],
                 overrides: dict[str, Any], own: tuple[str, ...]) -> None:
        check_kwargs(type(self).__name__, overrides, own)
        cfg = limit_config(make_config(config, **prey_overrides(batch_kwargs.get("prey")),
                                      **overrides), max_episode_steps)
        self.batch = HuntingBatchEnv(cfg, 1, autoreset=False, render_mode=render_mode,
                                     **batch_kwargs)
        """The batch-of-one env underneath (simulator, metrics, controller memory)."""
        self.cfg = self.batch.cfg
        self._view = self._view_cls(self.batch)
        self.observation_space = self._view.observation_space
        self.action_space = self._view.action_space
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.cfg.dt}
        self._ended = False

    def episode_metrics(self) -> dict[str, Any]:
        """The running metrics of the current episode (or of the one that just ended, until
        ``reset``): ``Metrics.summary()`` unflattened, NaN = did not happen."""
        return self.batch.episode_metrics(0)

    def _info(self, binfo: dict[str, Any] | None) -> dict[str, np.number]:
        # NumPy scalars (np.int64, np.float64): what Gymnasium's vector envs stack them into
        # and what TorchRL's info reader expects (it reads their dtype).
        return self._view.info_columns(binfo, row=0)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``seed`` re-seeds the world, None continues it; ``options``: None
        or a start (see "Starting State"). Everything is checked before anything changes."""
        seed = check_seed(seed)
        start = StartOptions.single(options, self.cfg)
        obs, _ = self.batch.reset(seed=seed, options=start)  # checks the start against the draw
        super().reset(seed=seed)
        # The env's generator is the world's own: np_random is what draws the scenarios.
        self._np_random = self.batch.sim.rngs[0]
        if seed is None and self._np_random_seed is None:
            self._np_random_seed = -1  # Gymnasium's "seed unknown"
        self._ended = False
        return self._view.observe(obs)[0], self._info(None)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._ended:
            raise RuntimeError(f"{type(self).__name__}: the episode has ended (terminated or "
                               "truncated); call reset() before step()")
        view = self._view
        a = check_actions(action, self.action_space.shape, f"{type(self).__name__} action")
        # Checked once, here, before anything changes: the batch and the simulator take it as
        # it is (a refused action leaves the env exactly as it was).
        obs, rewards, terminated, truncated, binfo = self.batch._step(
            **view.drive_checked(a[None]), checked=True, final_metrics=False, parts=view.parts)
        truncated = time_limit_truncated(terminated, truncated, binfo, self.cfg.max_cycles)
        self._ended = bool(terminated[0] or truncated[0])
        return (view.observe(obs)[0], float(view.reward(rewards)[0]), bool(terminated[0]),
                bool(truncated[0]), self._info(binfo))

    def render(self) -> np.ndarray | None:
        return self.batch.render()

    def close(self) -> None:
        self.batch.close()


class PreyEscapeEnv(_HuntingGymEnv):
    """The prey learns to escape a team of robots hunting it with the paper's guidance laws.

    ``gym.make("hunting_env/PreyEscape-v2")``. N robots (default 4, Table 1 of Belkhouche et al.)
    track the prey with the deviated pursuit law, avoid obstacles and each other, and close into
    a circle of radius l0 (``formation_radius``) around it. The learner steers the prey; it is
    caught when the robots hold the enclosure (or, with ``capture='contact'``, on first touch).

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: the prey's desired velocity in its own frame (x ahead, y to
    its left) as a fraction of ``prey_speed`` (m/s). A vector longer than 1 is scaled back onto
    the unit disc; the prey turns at most ``prey_turn_rate`` rad/s; a zero vector stops it and
    keeps its heading.

    ## Observation Space
    ``Box(low, high, (1 + 5N + 4K + 4,), float32)``, egocentric in the prey's frame (x ahead),
    lengths divided by ``obs_length_scale`` (10 m), velocities by ``robot_speed``; K =
    ``obs_obstacles``. Every bound is finite: speeds and flags [0, 1], robot velocities
    [−1, 1], positions, radii and wall distances ±100 (clipped there, bearings kept; see
    ``hunting_env.envs.bounds`` and the PettingZoo env's table). With the defaults (N = 4,
    K = 2) the shape is (33,):

    | Index          | Observation                                                     |
    |----------------|-----------------------------------------------------------------|
    | 0              | prey speed / ``prey_speed``                                     |
    | 1 + 5j … 5 + 5j| robot j: x, y, vx, vy, in formation mode (0/1), j = 0 … N−1     |
    | 1 + 5N …       | K nearest obstacles: x, y, radius, present (0/1); zeros if none |
    | last 4         | distances to the x_min, x_max, y_min, y_max walls (0: no arena) |

    Slices by name: ``hunting_env.core.observe.prey_obs_layout(N, K)``.

    ## Rewards
    Per step (weights from the config): ``+reward_time`` (0.01) for surviving,
    ``−reward_enclose`` (10) on the step the enclosure becomes held, ``−reward_capture`` (10)
    on the first robot contact. ``info["reward_<term>"]`` has each term.

    ## Starting State
    ``scenario='random'`` (default): robots on a ring 10–18 m around the prey, 2 random
    obstacles; ``'chase'``: robots 6–12 m behind the prey, within 45° of its tail; both drawn
    from the env's generator (``reset(seed=s)`` is reproducible, other seeds give other starts).
    ``scenario='paper'``: Table 1 (prey at (12, 12) m heading ``prey_heading``, robots at the
    corners), the same for every seed. Geometry: ``hunting_env.core.scenarios``.

    A start you set: ``reset(seed=s, options={...})`` with any of ``robot_pos`` (N, 2) m,
    ``robot_heading`` (N,) rad, ``robot_speed`` (N,) m/s, ``prey_pos`` (2,) m,
    ``prey_heading`` rad, ``prey_speed`` m/s, ``obstacles`` (K, 3) x, y, radius m (K ≤ the
    config's obstacle slots; they replace the scenario's): given fields replace the draw, the
    seed decides the rest (``hunting_env.core.starts``)::

        env.reset(seed=0, options={"robot_pos": [[-6, 0], [6, 0], [0, 6], [0, -6]],
                                   "prey_pos": [0.5, 0.0], "prey_heading": 1.0})

    ``options`` not a dict or an unknown key raises ``TypeError``; a wrong shape, NaN, a speed
    out of range, overlapping bodies, a body in an obstacle or outside the arena raise
    ``ValueError`` naming the entry (``options['robot_pos'][2]: robot 2 overlaps robot 0 …``),
    before anything changes.

    ## Episode End
    - Termination: the prey *enclosed* (``capture='enclosure'``, the default: trapped and held
      for ``hold_time_required``) or first touched (``capture='contact'``), exactly as in the
      PettingZoo env (``hunting_env.envs.pettingzoo.HuntingEnv``, section *Episode End*, where
      the rule is written out; docs: *The capture rule*).
    - Truncation: after ``min(max_cycles, max_episode_steps)`` steps (600 by default). The core
      counts ``max_cycles``; ``gym.make``'s ``TimeLimit`` (the registry's 600, or
      ``max_episode_steps=``) counts the same steps, so only the smaller one can end an episode
      and truncation is reported once. To lengthen episodes pass both,
      e.g. ``gym.make(id, max_cycles=1000, max_episode_steps=1000)``. As with ``TimeLimit``,
      ``truncated`` is also True when the limit falls on the terminating step.

    Event times are exact within the step (swept paths). The paper's geometric goal (ε_r =
    ``enclose_radius_tol``, ε_g = ``enclose_gap_tol``) is reported as ``time_to_formation``
    and the formation errors; it does not end episodes.

    ## Infos
    Flat, with the same keys from ``reset()`` on, every value a NumPy scalar (``np.int64`` or
    ``np.float64``, never NaN or inf; what the vector envs stack and TorchRL's info reader
    expects), no reserved key (``episode``, ``final_info``, …; see ``hunting_env.envs.infos``):

    - ``reward_<term>``: this step's reward terms (0 at reset);
    - ``mode_<i>``: robot i's controller mode code (−1 driven by actions or no step yet,
      0 tracking, 1 obstacle, 2 avoidance, 3 formation, 4 joining:
      ``hunting_env.envs.infos.MODE_CODES``);
    - ``last_episode_<metric>``: the latest ended episode's metrics (enclosed, time to enclose,
      captured, time to contact, min separation, obstacle clearance, collisions, path lengths,
      ``time_to_l0_<i>`` per robot, …; bools 0/1; a metric that may not happen has a
      ``<key>_valid`` flag and −1.0 when it did not; ``last_episode_length`` in steps, 0 before
      any episode ended). They change on the step an episode ends and are repeated by the next
      ``reset()`` (what a next-step autoreset returns). A ``TimeLimit`` shorter than
      ``max_cycles`` (``gym.make(id, max_episode_steps=n)``: the env never sees ``n``) ends
      episodes the env does not see end, without their metrics: prefer ``max_cycles=n`` (the
      vector entry point does get ``max_episode_steps`` and lowers ``max_cycles`` itself).

    ``episode_metrics()`` (on ``env.unwrapped``) gives the current episode's metrics unflattened
    (NaN = not happened).

    ## Arguments
    ```python
    gym.make("hunting_env/PreyEscape-v2", config=None, render_mode=None, robot_policy=None,
             **overrides)
    ```
    - ``config``: a ``HuntingConfig`` (default ``HuntingConfig()``); ``overrides`` replace its
      fields (``n_robots=``, ``scenario='paper'``, ``capture='contact'``, ``prey_speed=``, …);
      an unknown name raises ``TypeError`` worded as Python does (``PreyEscapeEnv() got an
      unexpected keyword argument 'x'``, so clients probing optional keywords such as TorchRL's
      ``frameskip`` recognise it), a bad value ``ValueError``. ``prey`` is not allowed (the prey
      is the learner).
    - ``render_mode``: None or ``'rgb_array'`` (700 × 700 × 3 uint8 frames, fixed camera per
      episode, trails).
    - ``robot_policy``: None (the paper's controller) or any object with SB3's ``predict()`` over
      robot observation rows (N, D) → (N, 2), e.g. a model trained on Predators rows.
    - ``max_episode_steps``: lowers the time limit (see Episode End); None or −1 = none.

    Bad actions (NaN/inf, non-numeric, wrongly shaped), seeds (``1.5``, ``True``, ``-1``) and
    ``robot_policy`` outputs raise before anything changes; ``step()`` after the end raises
    until ``reset()``.

    ## Version History
    - v2: the world of ``hunting_v2``: capture by trapped and held (guards, barriers, every
      escape interceptable, ``hold_time_required``), bodies swept against obstacles and walls,
      the formation law taking latecomers in (mode 4), starts through ``reset(options=…)``;
      observations and actions unchanged.
    - v1: flat numeric infos with the same keys from reset on (``reward_<term>``, ``mode_<i>``,
      ``last_episode_*`` replace the nested ``reward_terms``, the (N,) ``mode`` and the last
      step's ``metrics``); finite observation bounds (the layout is unchanged); Python-worded
      unknown keywords; bad input refused before it changes anything; capture by containment
      held (band, gap margin, hold) instead of v0's formation test (now ``time_to_formation``);
      contact capture and event times exact within the step; random start from the seed by
      default.
    - v0: initial release.
    """

    _view_cls = PreyView

    def __init__(self, config: HuntingConfig | None = None, render_mode: str | None = None, *,
                 robot_policy: Any = None, max_episode_steps: int | None = None,
                 **overrides: Any) -> None:
        prey_escape_overrides(overrides)
        super().__init__(config, render_mode, max_episode_steps,
                         {"prey": "agent", "robot_policy": robot_policy}, overrides,
                         (*_OWN, "robot_policy"))


class PredatorsEnv(_HuntingGymEnv):
    """The robot team learns to hunt and enclose a prey (one agent controlling all robots).

    ``gym.make("hunting_env/Predators-v2")``. N robots (default 4) must close into a circle of
    radius l0 (``formation_radius``) around a prey that flees with a scripted strategy (default
    ``'apollonius'``: it heads where it gets farthest before any robot can reach it). For one
    shared policy per robot (decentralised, like the paper's controller) train on
    ``hunting_env.envs.sb3.PredatorsSB3VecEnv`` or the PettingZoo env instead.

    ## Action Space
    ``Box(-1, 1, (2N,), float32)``: robot i's desired velocity at ``[2i, 2i + 2)``, in its own
    frame (x ahead, y to its left), as a fraction of ``robot_speed`` (m/s). A vector longer
    than 1 is scaled back onto the unit disc. ``robot_action='residual'`` adds it to the paper
    controller's command, ``'shielded'`` passes it through the controller's separation filter
    first (the PettingZoo env's Action Space).

    ## Observation Space
    ``Box(low, high, (N·D,), float32)``: the N robots' local views concatenated (robot 0
    first), each D = 9 + 4K + 6(N−1) values, egocentric (x along the robot's heading), lengths
    divided by ``obs_length_scale`` (10 m), speeds by ``robot_speed``; K = ``obs_obstacles``.
    Every bound is finite (speeds, flags, gaps [0, 1]; velocities [−1, 1] and the prey's
    ±``prey_speed``/``robot_speed``; positions, ranges and radii ±100, clipped there keeping
    bearings: ``hunting_env.envs.bounds``). With the defaults (N = 4, K = 2), D = 35 and the shape
    is (140,). Robot i's view at ``[i·D, (i + 1)·D)``:

    | Offset      | Observation                                                          |
    |-------------|----------------------------------------------------------------------|
    | 0           | own speed                                                            |
    | 1           | own formation mode (0/1)                                             |
    | 2, 3        | prey position x, y                                                   |
    | 4           | prey range                                                           |
    | 5, 6        | prey velocity x, y                                                   |
    | 7, 8        | angular gaps around the prey to the nearest robots in formation, ccw |
    |             | and cw, / 2π (1 when none)                                           |
    | 9 … 8 + 4K  | K nearest obstacles: x, y, radius, present (0/1)                     |
    | then        | each other robot (index order): x, y, vx, vy, in formation, has the  |
    |             | lower index (0/1)                                                    |

    These are exactly the senses of the paper's controller (slices by name:
    ``hunting_env.core.observe.robot_obs_layout(N, K)``).

    ## Rewards
    The mean over robots of each robot's reward (the mean, not the sum, keeps the scale of one
    robot's reward whatever N, so hyperparameters carry over between team sizes; the sum is N ×
    the mean). Robot i's terms (``info["reward_<term>_<i>"]``): ``progress`` (about +1 per
    step at full speed toward the l0 circle), ``formation`` (+0.05 per step in formation mode),
    ``enclose`` (+10 to every robot when the enclosure is held), ``capture`` (+10 to the robot
    that touches the prey first), ``collision`` (−1 per robot–robot contact onset), ``obstacle``
    (−1 per obstacle contact onset), ``time`` (−0.01 per step). Weights: ``reward_*`` fields.

    ## Starting State
    As for ``PreyEscapeEnv``: seeded random placements with obstacles (``scenario='random'``,
    the default), a seeded tail chase (``'chase'``) or Table 1 (``'paper'``); a start of your
    own with ``reset(seed=s, options={...})`` (the same keys).

    ## Episode End
    As for ``PreyEscapeEnv``: termination once the prey has been trapped (the robots within
    ``enclose_band``·l0, walls and obstacles close every gap, every escape interceptable) for
    ``hold_time_required`` s, or with ``capture='contact'`` on the step of the first robot–prey
    contact; truncation after ``min(max_cycles, max_episode_steps)`` steps. Event times exact
    within the step; ``time_to_formation`` (the paper's goal) does not end episodes.

    ## Infos
    As for ``PreyEscapeEnv``, with ``reward_<term>_<i>`` per robot i; every ``mode_<i>`` is −1
    (driven by actions).

    ## Arguments
    ```python
    gym.make("hunting_env/Predators-v2", config=None, render_mode=None, prey="apollonius",
             **overrides)
    ```
    - ``config``, ``overrides``, ``render_mode``, ``max_episode_steps``: as for
      ``PreyEscapeEnv``.
    - ``prey``: a scripted model (``'straight'``, ``'sinusoid'``, ``'turn'``, ``'apollonius'``,
      ``'repulsive'``, ``'gap'``; it replaces ``config.prey``) or any object with SB3's
      ``predict()`` over prey observations (1, Dp) → (1, 2), e.g. a model trained on PreyEscape.

    ## Version History
    - v2: as for ``PreyEscapeEnv``.
    - v1: as for ``PreyEscapeEnv`` (``reward_<term>_<i>`` replaces the (N,) ``reward_terms``).
    - v0: initial release.
    """

    _view_cls = TeamView

    def __init__(self, config: HuntingConfig | None = None, render_mode: str | None = None, *,
                 prey: Any = "apollonius", max_episode_steps: int | None = None,
                 **overrides: Any) -> None:
        super().__init__(config, render_mode, max_episode_steps,
                         {"prey": predators_prey(prey)}, overrides, (*_OWN, "prey"))
