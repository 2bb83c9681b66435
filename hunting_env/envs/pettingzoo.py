"""The PettingZoo ``ParallelEnv``: one world of the batched core (``HuntingSim`` with B = 1).

Nothing here moves robots, observes or scores: every number comes from ``hunting_env.core``.
This module only turns the core's arrays into PettingZoo's per-agent dicts, validates what
users pass in, and keeps the short position trails the renderer draws.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium.spaces import Box
from pettingzoo import ParallelEnv

from ..core.config import HuntingConfig, make_config
from ..core.rewards import PREY_TERMS, ROBOT_TERMS
from ..core.sim import HuntingSim
from ..core.starts import StartOptions
from ..render.trails import TRAIL_LENGTH, WorldCamera
from .bounds import ObservationBounds
from .checks import check_actions, check_kwargs, check_seed
from .infos import MODE_EXTERNAL, EpisodeInfo
from .predictors import PolicyRunner, split_prey

PREY_AGENT = "prey"
"""The prey's agent name when ``prey="agent"``."""
RENDER_SIZE = (700, 700)
"""(width, height) of rendered frames (pixels)."""
__all__ = ["PREY_AGENT", "RENDER_SIZE", "TRAIL_LENGTH", "HuntingEnv", "robot_agent"]


def robot_agent(i: int) -> str:
    """The agent name of robot ``i``."""
    return f"robot_{i}"


class HuntingEnv(ParallelEnv):
    """Multi-robot hunting after Belkhouche, Belkhouche & Rastgoufard, "Multi-robot Hunting
    Behavior": N robots chase a prey on the plane, reach a circle of radius l0 around it and
    hold an evenly spaced enclosure, avoiding obstacles and each other.

    ## Description

    A thin PettingZoo view of the batched NumPy core (``hunting_env.core.HuntingSim`` with one
    world): the kinematics, observations, rewards and events are the core's, so this env, the
    vectorised env and the Gymnasium envs cannot drift apart. All robots are agents; the prey is
    a scripted model, a frozen policy with Stable-Baselines3's ``predict()``, or an agent itself
    (``prey="agent"``, the learned opponent). Lengths are in m, speeds in m/s, angles in rad,
    time in s; one step lasts ``dt`` s (0.1 by default).

    ```python
    from hunting_env import hunting_v2
    env = hunting_v2.parallel_env(n_robots=4, prey="apollonius", render_mode="rgb_array")
    obs, infos = env.reset(seed=0)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, terminations, truncations, infos = env.step(actions)
    ```

    ## Agents

    ``robot_0 … robot_{N-1}``, plus ``prey`` when ``prey="agent"``. Every agent acts every step
    and all leave together: after the step that ends the episode ``env.agents`` is empty.

    ## Action Space

    ``Box(-1, 1, (2,), float32)`` for every agent: the desired velocity in the agent's own
    egocentric frame (x ahead along its heading, y to its left) as a fraction of its top speed
    (``robot_speed`` for robots, ``prey_speed`` for the prey). A vector longer than 1 is scaled
    back onto the unit disc, direction kept (so ``(1, 1)`` means full speed at 45°, and finite
    values outside the box are accepted and scaled the same way). Robots then turn and speed up
    according to ``heading_gain`` and ``speed_gain`` (instantly by default); the prey turns at
    most ``prey_turn_rate`` rad/s. A zero vector stops the body and keeps its heading.

    What a robot's action means is ``robot_action`` (``HuntingConfig.robot_action``):
    ``'direct'`` (the default) is the desired velocity above, as it is; ``'residual'`` adds it
    (same units) to the paper controller's command before the controller's last safety layer
    (a zero action is the built-in controller); ``'shielded'`` is the desired velocity above
    passed through that safety layer — the robust rule's separation filter, under every
    ``avoidance`` rule — before the robot moves: a command that cannot bring the robot into
    contact with another robot or an observed obstacle within the step passes unchanged,
    another becomes the nearest velocity that cannot (safe-RL shielding: a learner's own
    commands with no robot–robot or robot–obstacle contact, read from its own observation).

    ``step(actions)`` needs an action for every agent in ``env.agents``: a missing or unknown
    agent, an action that is not numeric (strings, complex and object arrays included), ragged,
    not of shape ``(2,)``, or contains NaN/inf raises ``ValueError`` naming the agent — before
    anything changes, so the same step can be retried (the AEC view checks each agent's action
    at its own turn).

    ## Observation Space

    ``Box(float32)`` per agent, egocentric (x ahead, y left). L = ``obs_length_scale`` (10 m by
    default), V = ``robot_speed``, K = ``obs_obstacles``, N = ``n_robots``. Slices are named in
    ``hunting_env.core.observe.robot_obs_layout(N, K)`` / ``prey_obs_layout(N, K)``; use those
    names, not offsets. Every bound is finite (``hunting_env.envs.bounds``): where physics bounds a
    value the box says so; relative positions, ranges, radii and wall distances, unbounded on
    the open plane, are clipped to ±P with P = ``OBS_POSITION_LIMIT`` = 100 (in units of L: 1 km
    by default, beyond any default episode), an (x, y) pair by scaling so its bearing is kept.

    Robot observation (size 9 + 4K + 6(N−1)) — what the paper's controller senses:

    | Slice               | Size   | Content (units / normalisation)                 | Bounds   |
    |---------------------|--------|-------------------------------------------------|----------|
    | `self_speed`        | 1      | own speed (m/s / V)                             | [0, 1]   |
    | `self_in_formation` | 1      | 1 in circle-formation mode (a)                  | [0, 1]   |
    | `prey_pos`          | 2      | prey x, y relative to the robot (m / L)         | ±P       |
    | `prey_range`        | 1      | distance to the prey (m / L)                    | [0, P]   |
    | `prey_vel`          | 2      | prey vx, vy (m/s / V)                           | ±s (b)   |
    | `formation_gaps`    | 2      | angular gaps ccw, cw (rad / 2π) (c)             | [0, 1]   |
    | `obstacles`         | 4K     | per obstacle: x, y, radius (m / L), present (d) | (e)      |
    | `others`            | 6(N−1) | per robot: x, y (m / L), vx, vy (m/s / V),      | (f)      |
    |                     |        | in_formation, lower_index (flags)               |          |

    (a) latched when the range to the prey is ≤ l0 (``formation_radius``), released beyond
    ``formation_exit_factor``·l0. (b) s = ``prey_speed``/V, which may exceed 1.
    (c) around the prey, from this robot to the nearest robots in formation mode; 1 = none.
    (d) the K obstacles with the nearest surface, nearest first; ``present`` is 1 for a real
    obstacle and the record is all zeros otherwise. (e) x, y: ±P; radius: [0, P]; present:
    [0, 1]. (f) the other robots in ascending index order; x, y: ±P; vx, vy: [−1, 1]; flags
    [0, 1]; ``lower_index`` is 1 when the other robot has the lower index (the priority
    tie-break of the avoidance rule).

    Prey observation (size 5 + 5N + 4K), in the prey's frame:

    | Slice        | Size | Content (units / normalisation)                           | Bounds |
    |--------------|------|-----------------------------------------------------------|--------|
    | `self_speed` | 1    | own speed (m/s / ``prey_speed``)                          | [0, 1] |
    | `robots`     | 5N   | per robot in index order: x, y (m / L), vx, vy (m/s / V), | (g)    |
    |              |      | in_formation (flag)                                       |        |
    | `obstacles`  | 4K   | as for robots, seen from the prey                         | (e)    |
    | `walls`      | 4    | distance to the x_min, x_max, y_min, y_max walls (m / L); | ±P     |
    |              |      | zeros without an ``arena``                                |        |

    (g) x, y: ±P; vx, vy: [−1, 1]; in_formation: [0, 1].

    ``state()`` (``state_space``): every robot observation in index order, then the prey's,
    concatenated (size N·D_robot + D_prey) — a global view for centralised critics.

    ## Rewards

    Per robot (each term also in ``infos[robot]["reward_<term>"]``; weights are config fields):

    - ``progress``: ``reward_progress`` × reduction of max(range − l0, 0) / (robot_speed·dt):
      about +1 per step at full speed straight at the prey.
    - ``formation``: ``reward_formation`` per step in formation mode.
    - ``enclose``: ``reward_enclose`` to every robot on the step the enclosure becomes held.
    - ``capture``: ``reward_capture`` to the robot(s) touching the prey first.
    - ``collision``: −``reward_collision`` per robot–robot contact onset it is part of.
    - ``obstacle``: −``reward_obstacle`` per obstacle contact onset.
    - ``time``: −``reward_time`` per step.

    Prey (``prey="agent"``; terms in ``infos["prey"]["reward_<term>"]``): ``survive``
    +``reward_time`` per step, ``enclosed`` −``reward_enclose`` and ``captured``
    −``reward_capture`` on those events.

    ## Episode End

    - Termination (all agents), ``capture="enclosure"`` (default): the prey is enclosed once it
      has been *trapped* without a break for ``hold_time_required`` = max(``enclose_hold_time``,
      2·R_b / vp) s (3 s with the defaults; 2·R_b / (vp − vi) for a prey faster than the
      robots), R_b = ``enclose_band``·l0, with the same founding robots in the band. Trapped =
      the guards (robots within R_b of the prey; any three or more, the rest ignored) with the
      arena walls and obstacles leave no angular gap ≥ π − ``enclose_gap_margin`` around it,
      and every straight escape is interceptable by a guard before it leaves the ring (the
      Apollonius dominance condition, valid for any vp/vi). No motionless ring holds a straight
      prey, and no ring holds a straight prey that outruns it (docs: *The capture rule*;
      ``hunting_env.core.events``). The episode ends on the step in which the hold completes;
      ``time_to_enclose`` is the hold's start.
    - Termination (all agents), ``capture="contact"``: the step in which a robot first touches
      the prey (centres ≤ ``robot_radius + prey_radius``), also when it touches and leaves
      within the step.
    - Truncation (all agents): after ``max_cycles`` steps without termination.

    Event times (contacts, entering l0, the hold's start) are exact within the step:
    found on the swept paths, not at the step's end. The paper's geometric goal (every robot
    within ``enclose_radius_tol`` ε_r of l0, every gap within ``enclose_gap_tol`` ε_g of 2π/N)
    is reported as ``time_to_formation`` and the formation errors; it does not end episodes.

    After the step that ends the episode ``env.agents`` is empty and ``step()`` raises
    ``RuntimeError`` until ``reset()``.

    ## Infos

    Flat and numeric (Python ``int``/``float``, never NaN or inf), with the same keys from
    ``reset()`` on, and no key another library reserves (``episode``,
    ``terminal_observation``, ``final_info``, …) — see ``hunting_env.envs.infos``:

    - every robot: ``mode`` (int code: −1 driven by actions — always the case here — or no step
      yet; 0 tracking, 1 obstacle, 2 avoidance, 3 formation, 4 joining the ring:
      ``hunting_env.envs.infos.MODE_CODES``),
      ``in_formation`` (0/1) and ``reward_<term>`` for each reward term of this step (0 at
      reset);
    - the prey (``prey="agent"``): ``reward_<term>``;
    - every agent: ``last_episode_<metric>``, the metrics of the latest episode that ended
      (``Metrics.summary()`` flattened: ``enclosed``, ``time_to_enclose``, ``captured``,
      ``time_to_contact``, ``min_separation``, ``min_obstacle_clearance``,
      ``robot_collisions``, ``obstacle_collisions``, ``wall_collisions``,
      ``prey_obstacle_collisions``, ``prey_wall_collisions``, ``path_length``,
      ``prey_path_length``,
      ``time_to_l0_<i>``, … in s, m and counts; bools 0/1). A metric that may not happen has a
      ``<key>_valid`` flag and the value −1.0 when it did not; ``last_episode_length`` is the
      episode's length in steps (0 before any episode has ended). They change on the step an
      episode ends and are repeated by the next ``reset()``, so wrappers that replace the last
      step's infos with the reset's (SuperSuit's vector env) keep them.

    ``episode_metrics()`` returns the current episode's metrics unflattened (NaN = not
    happened), live during the episode and until the next ``reset()``.

    ## Arguments

    ```python
    hunting_v2.parallel_env(config=None, *, render_mode=None, prey=None, **overrides)
    ```

    - ``config``: a ``HuntingConfig`` (default ``HuntingConfig()``: a random start drawn from
      the seed; ``scenario='paper'`` is Table 1, ``'chase'`` a tail chase).
    - ``render_mode``: ``None``, ``"rgb_array"`` (``render()`` returns an (H, W, 3) uint8 frame
      from a fixed camera chosen at reset) or ``"human"`` (a window, updated every step).
    - ``prey``: ``None`` (the config's scripted model), a model name (a built-in:
      ``straight``, ``sinusoid``, ``turn``, ``apollonius``, ``repulsive``, ``gap``, ``jink``,
      ``breakout``; or one registered with ``hunting_env.registry.register_prey``, see
      ``docs/extending.md``), ``"agent"``, or an object with SB3's ``predict()`` called on the
      prey's observation (batch of one) every step.
    - ``**overrides``: any ``HuntingConfig`` field (``n_robots``, ``robot_speed``,
      ``prey_speed``, ``scenario``, ``n_obstacles``, ``obstacles``, ``robot_radius``,
      ``formation_radius``, ``dt``, ``max_cycles``, ``capture``, reward weights, …) or
      controller field. An unknown name raises ``TypeError`` worded as Python words it
      (``HuntingEnv() got an unexpected keyword argument 'x'``, so clients probing optional
      keywords recognise it) and listing the allowed names; a bad value raises ``ValueError``
      naming the field and the allowed range.

    ``reset(seed=s)`` seeds the world's generator (same seed ⇒ identical rollouts, step for
    step); ``reset()`` continues it; a seed other than None or an integer >= 0 (``1.5``,
    ``True``, ``-1``) raises before anything is reset.

    ## Starts you can set

    ``reset(seed=s, options={...})`` places bodies (the keys of ``hunting_env.core.starts``):
    ``robot_pos`` (N, 2) m, ``robot_heading`` (N,) rad, ``robot_speed`` (N,) m/s in
    [0, ``robot_speed``], ``prey_pos`` (2,) m, ``prey_heading`` rad, ``prey_speed`` m/s in
    [0, ``prey_speed``], ``obstacles`` (K, 3) x, y, radius m (K ≤ the config's obstacle slots;
    they replace the scenario's). Given fields replace the scenario's draw; the seed decides
    the rest (deterministic); robot headings not given face the prey.

    ```python
    env = hunting_v2.parallel_env(n_robots=3, n_obstacles=1)
    obs, infos = env.reset(seed=0, options={
        "robot_pos": [[-6.0, 0.0], [3.0, 5.0], [3.0, -5.0]], "prey_pos": [0.0, 0.0],
        "prey_heading": 0.5, "obstacles": [[2.0, 2.0, 0.5]]})
    ```

    ``options`` not a dict raises ``TypeError``; an unknown key warns (``UserWarning`` naming
    it and the allowed keys) and is ignored — PettingZoo's own API test resets with
    ``options={"options": 1}``; a wrong shape or type, NaN/inf, a speed out of range, a body
    outside the arena, two overlapping bodies or a body in an obstacle raise ``ValueError``
    naming the entry (``options['robot_pos'][2]: robot 2 overlaps robot 0 …``) — before
    anything changes. The AEC view (``hunting_v2.env()``) passes ``options`` through.

    ## Version History

    - v2: capture by *trapped and held* (guards within the band, walls and obstacles closing
      gaps, every escape interceptable, held ``hold_time_required`` by the same founders)
      instead of v1's containment, which a motionless ring or a faster prey fooled and walls
      or a lagging robot vetoed; ``capture="enclosure"`` needs ``n_robots`` ≥ 3 and a ring
      the robots fit on (``min_formation_radius``); every body's path is swept against
      obstacles and walls (stopped and slid along them; prey–obstacle and prey–wall contacts
      are metrics); the formation law takes latecomers in (mode 4, *joining*) and has more
      authority; ``reset(options=…)`` sets starts; the built-in controller senses arena walls
      from each robot's pose (``controller.sense_walls``: its safety layer keeps robots off
      them, the ring spreads over the arc a wall leaves free) and keeps robots off the prey
      under enclosure capture (``controller.keep_off_prey``); robot–wall contacts are metrics
      (``wall_collisions``). Observations and actions unchanged.
    - v1: infos flat and numeric with the same keys from reset on (``last_episode_*`` replaces
      the final step's nested ``"episode"`` dict; ``mode`` is an int code, not a name; reward
      terms are ``reward_<term>`` keys); finite observation bounds with clipping beyond
      ``OBS_POSITION_LIMIT`` (the layout is unchanged); every bad input refused before anything
      changes; capture by containment held (band, gap margin, hold: the prey inside the ring is
      caught whatever it does there) instead of v0's formation test, which is now the metric
      ``time_to_formation``; contact capture exact within the step; event times exact on the
      swept paths; the default scenario draws a random start from the seed.
    - v0: initial release.
    """

    metadata = {
        "name": "hunting_v2",
        "render_modes": ["human", "rgb_array"],
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(self, config: HuntingConfig | None = None, *, render_mode: str | None = None,
                 prey: Any = None, **overrides: Any) -> None:
        check_kwargs("HuntingEnv", overrides, ("config", "render_mode", "prey"))
        if prey is None:
            kind, prey_policy = "scripted", None
        else:
            kind, arg = split_prey(prey)
            prey_policy = arg if kind == "policy" else None
            if kind == "scripted":
                overrides["prey"] = arg
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r} is invalid: allowed None or one of "
                             f"{self.metadata['render_modes']}")
        cfg = make_config(config, **overrides)
        self.config = cfg
        self.render_mode = render_mode
        self.prey_control = kind
        """'scripted' (a model from the config), 'policy' (a frozen predictor) or 'agent'."""
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / cfg.dt))}
        self.sim = HuntingSim(cfg, 1)
        self._prey_runner = (PolicyRunner(prey_policy, 1, name="prey policy")
                             if prey_policy is not None else None)

        n = cfg.n_robots
        self._robot_names = [robot_agent(i) for i in range(n)]
        self.possible_agents = self._robot_names + ([PREY_AGENT] if kind == "agent" else [])
        self.agents: list[str] = []
        self.bounds = ObservationBounds(cfg)
        """The finite observation bounds the observations are clipped into."""
        self.observation_spaces = {a: self.bounds.robot.box() for a in self._robot_names}
        self.action_spaces = {a: Box(-1.0, 1.0, (2,), dtype=np.float32)
                              for a in self.possible_agents}
        if kind == "agent":
            self.observation_spaces[PREY_AGENT] = self.bounds.prey.box()
        r, p = self.bounds.robot, self.bounds.prey
        self.state_space = Box(np.concatenate([np.tile(r.low, n), p.low]),
                               np.concatenate([np.tile(r.high, n), p.high]), dtype=np.float32)

        self._steps = 0
        self._episode_info = EpisodeInfo(cfg)
        self._last_episode = dict(self._episode_info.initial)
        self._robot_obs = np.zeros(0, dtype=np.float32)
        self._prey_obs = np.zeros(0, dtype=np.float32)
        self._camera = WorldCamera(cfg, *RENDER_SIZE)

    # -- spaces --------------------------------------------------------------------------------
    def observation_space(self, agent: str) -> Box:
        """The observation space of ``agent`` (the same object on every call)."""
        return self._lookup(self.observation_spaces, agent)

    def action_space(self, agent: str) -> Box:
        """The action space of ``agent`` (the same object on every call)."""
        return self._lookup(self.action_spaces, agent)

    def _lookup(self, table: dict[str, Box], agent: str) -> Box:
        try:
            return table[agent]
        except KeyError:
            raise KeyError(f"unknown agent {agent!r}; agents are {self.possible_agents}") from None

    @property
    def max_cycles(self) -> int:
        """Truncation limit (steps), ``config.max_cycles``. Assigning validates it like the
        config field and applies from the next step."""
        return self.config.max_cycles

    @max_cycles.setter
    def max_cycles(self, value: int) -> None:
        self.config = make_config(self.config, max_cycles=value)
        self.sim.cfg = self.config  # only the truncation limit differs; nothing is cached on it

    @property
    def np_random(self) -> np.random.Generator:
        """The world's generator (the core's): seeded by ``reset(seed=…)``, continued by
        ``reset()``."""
        return self.sim.rngs[0]

    def episode_metrics(self) -> dict[str, Any]:
        """The running metrics of the current episode (or of the one that just ended, until
        ``reset``): ``Metrics.summary()`` unflattened, NaN = did not happen."""
        if self.sim.state is None:
            raise RuntimeError("episode_metrics() called before reset(); call reset() first")
        return self.sim.metrics.summary(0)

    # -- episode -------------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Start an episode; ``seed`` (an integer >= 0) re-seeds the world's generator, None
        continues it. ``options``: None or a start (``hunting_env.core.starts``: robot and
        prey positions, headings, speeds, obstacles) replacing the scenario's draw; checked
        completely, with the seed, before anything changes (see the class docstring)."""
        seed = check_seed(seed)
        start = StartOptions.single(options, self.config, warn_unknown=True)
        self.sim.reset(seed=seed, options=start)
        self._steps = 0
        self.agents = self.possible_agents[:]
        if self._prey_runner is not None:
            self._prey_runner.reset()
        self._observe()
        infos = self._infos(None)
        if self.render_mode is not None:
            self._camera.start(self.sim.state)
            if self.render_mode == "human":
                self.render()
        return self._observations(), infos

    def step(self, actions: Mapping[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, float],
                                                         dict[str, bool], dict[str, bool],
                                                         dict[str, dict[str, Any]]]:
        """Advance one step with an action for every agent in ``env.agents``. Bad actions (or a
        bad prey-policy output) raise before anything changes, so the step can be retried."""
        if self.sim.state is None:
            raise RuntimeError("step() called before reset(); call reset() first")
        if not self.agents:
            raise RuntimeError("the episode has ended (all agents terminated or truncated); "
                               "call reset() before step()")
        robot_actions, prey_actions = self._parse_actions(actions)
        if self._prey_runner is not None:
            prey_actions, state = self._prey_runner.propose(self._prey_obs[None])
            self._prey_runner.commit(state)
        out = self.sim._step_checked(robot_actions, prey_actions)  # checked above, once
        self._steps += 1
        self._observe()

        terminated, truncated = bool(out.terminated[0]), bool(out.truncated[0])
        agents = self.agents
        if terminated or truncated:
            self._last_episode = self._episode_info.flat(self.sim.metrics.summary(0),
                                                         self._steps)
            self.agents = []
        rewards = {a: float(out.robot_reward[0, i]) for i, a in enumerate(self._robot_names)}
        if self.prey_control == "agent":
            rewards[PREY_AGENT] = float(out.prey_reward[0])
        infos = self._infos(out)
        terminations = dict.fromkeys(agents, terminated)
        truncations = dict.fromkeys(agents, truncated)
        if self.render_mode is not None:
            self._camera.record(self.sim.state)
            if self.render_mode == "human":
                self.render()
        return self._observations(), rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """Global state (float32): every robot observation in index order, then the prey's."""
        if self.sim.state is None:
            raise RuntimeError("state() called before reset(); call reset() first")
        return np.concatenate((self._robot_obs.reshape(-1), self._prey_obs))

    def _observe(self) -> None:
        """Clip the core's observations into the spaces (kept for the next call)."""
        self._robot_obs = self.bounds.robot.clipped(self.sim.robot_obs[0])
        self._prey_obs = self.bounds.prey.clipped(self.sim.prey_obs[0])

    def _observations(self) -> dict[str, np.ndarray]:
        robot = self._robot_obs.copy()  # users may write into what they receive
        obs = {a: robot[i] for i, a in enumerate(self._robot_names)}
        if self.prey_control == "agent":
            obs[PREY_AGENT] = self._prey_obs.copy()
        return obs

    def _infos(self, out: Any) -> dict[str, dict[str, Any]]:
        """Flat numeric infos with the same keys from reset on (``out``: a step's output, None
        at reset: terms 0)."""
        n = self.config.n_robots
        modes = self._mode_codes().tolist()
        in_form = self.sim.state.in_formation[0].astype(int).tolist()
        if out is None:
            robot_terms = {f"reward_{k}": [0.0] * n for k in ROBOT_TERMS}
            prey_terms = {f"reward_{k}": 0.0 for k in PREY_TERMS}
        else:
            robot_terms = {f"reward_{k}": v[0].tolist() for k, v in out.robot_terms.items()}
            prey_terms = {f"reward_{k}": float(v[0]) for k, v in out.prey_terms.items()}
        infos: dict[str, dict[str, Any]] = {}
        for i, a in enumerate(self._robot_names):
            infos[a] = {"mode": modes[i], "in_formation": in_form[i],
                        **{k: v[i] for k, v in robot_terms.items()}, **self._last_episode}
        if self.prey_control == "agent":
            infos[PREY_AGENT] = {**prey_terms, **self._last_episode}
        return infos

    def _parse_actions(self, actions: Mapping[str, Any]
                       ) -> tuple[np.ndarray, np.ndarray | None]:
        if not isinstance(actions, Mapping):
            raise TypeError(f"actions must be a dict {{agent: action}}, got "
                            f"{type(actions).__name__}")
        unknown = [a for a in actions if a not in self.agents]
        if unknown:
            raise ValueError(f"actions for unknown agent(s) {unknown}; the live agents are "
                             f"{self.agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for agent(s) {missing}: every live agent must act every "
                             f"step (agents: {self.agents})")
        try:  # the fast path: one array, checked once; on failure, name the agent
            robot = check_actions([actions[a] for a in self._robot_names],
                                  (self.config.n_robots, 2), "robot actions")
        except ValueError:  # name the first bad agent (or, if each is fine alone, stack them)
            robot = np.stack([check_actions(actions[a], (2,), f"agent {a!r}")
                              for a in self._robot_names])
        prey = None
        if self.prey_control == "agent":
            prey = check_actions(actions[PREY_AGENT], (2,), f"agent {PREY_AGENT!r}")[None]
        return robot[None], prey

    def _mode_codes(self) -> np.ndarray:
        """(N,) mode codes of the last step (``hunting_env.envs.infos.MODE_CODES``): −1 = driven by
        actions (always the case here), or no step yet."""
        if self._steps == 0:  # the core's memory holds its zero (tracking) default
            return np.full(self.config.n_robots, MODE_EXTERNAL, dtype=np.int8)
        return self.sim.memory.mode[0].copy()

    # -- rendering -----------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """``"rgb_array"``: the current frame (H, W, 3) uint8. ``"human"``: show it in a window.
        Without a render mode: warn and return None."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass "
                                  "render_mode='rgb_array' or 'human' to the env")
            return None
        if self.sim.state is None:
            raise RuntimeError("render() called before reset(); call reset() first")
        frame = self._camera.frame(self.sim.state, self._mode_codes())
        if self.render_mode == "human":
            self._camera.renderer.show(frame, fps=self.metadata["render_fps"])
            return None
        return frame

    def close(self) -> None:
        """Close the render window, if any."""
        self._camera.close()
