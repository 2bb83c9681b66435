"""The paper's controller and the scripted prey as SB3-style policies over observations.

Every class here has Stable-Baselines3's ``predict()``::

    action, state = policy.predict(observation, state=None, episode_start=None,
                                   deterministic=True)

so SB3's ``evaluate_policy``, ``hunting_env.envs.predictors.PolicyRunner`` and any loop that
drives a trained model drive them unchanged.

Predators (decentralized: each row is one robot's own observation, nothing else)
---------------------------------------------------------------------------------
``DeviatedPursuit``, ``PurePursuit`` and ``CollisionCourse`` decode each row with
``hunting_env.core.observe.decode_obs``, run ``hunting_env.core.guidance.guidance_step`` — the
very function the built-in scripted robots run — and turn the velocity command into an action
with ``hunting_env.core.sim.velocity_to_action``. Driving an env with them reproduces its
built-in robots bit for bit (``tests/test_baselines.py`` checks it).

Observation shapes: ``(D,)`` one robot, ``(R, D)`` rows, or ``(B, N, D)`` (e.g.
``sim.robot_obs``); actions come back as ``(2,)``, ``(R, 2)`` or ``(B, N, 2)`` float32.

Which robot is a row? The deviation angle α is per robot (Table 1: +15°, −15°, +15°, −15°) and
the robot index is not in the observation. The rule:

- ``(B, N, D)``: axis 1 is the robot.
- ``(R, D)``: rows are robot-major per environment, ``row = env * N + i`` — the order of the SB3
  shared-parameter adapter and of a ``(B, N, D)`` array reshaped to ``(B * N, D)``; robot
  ``i = row % N``. R must then be a multiple of N.
- ``robot_index=i`` (constructor) or ``policy.for_robot(i)``: every row is robot i (use it for
  one PettingZoo agent at a time, e.g. ``policy.for_robot(2).predict(obs["robot_2"])``).
- A single ``(D,)`` observation needs ``robot_index`` unless every robot has the same α.

Controller memory (mode, chosen sides, partner, the prey's last aspect angle and estimated turn
rate; ``GuidanceMemory``) is the ``state`` that ``predict`` returns: pass it back next call.
Rows with ``episode_start`` True start from fresh memory, exactly as SB3 resets a recurrent
policy's state. ``deterministic`` is ignored: the controller is deterministic.

Prey
----
``ScriptedPrey(model)`` drives the ``prey`` agent with one of the scripted models
(``straight``, ``sinusoid``, ``turn``, ``apollonius``, ``repulsive``, ``gap``, ``jink``,
``breakout``) from the prey's observation, by rebuilding a one-prey ``WorldState`` from it and
calling the core's ``prey_heading_command`` (one implementation of each model). See its
docstring for what the observation does not carry and how the policy makes up for it.

``RandomPolicy(seed)``: uniform actions in [−1, 1]² (what ``action_space.sample()`` draws).

Registered controllers (``hunting_env.registry.controllers``)
---------------------------------------------------------------
The names ``hunting-env evaluate --predators`` and ``evaluate(predators=[...])`` take. Importing
this module (``hunting_env.baselines`` does) registers the built-ins: the presets ``deviated``,
``deviated-paper``, ``deviated-none``, ``pure``, ``pure-paper``, ``collision_course``,
``collision_course-paper`` and the seeded ``random``. An entry is one of:

- **a factory** ``cfg -> predictor``: called with each combination's ``HuntingConfig``, it
  returns an object with SB3's ``predict()`` over robot observation rows (robot-major,
  ``row = env * N + i``), run through ``hunting_env.envs.predictors.PolicyRunner``. Its meta:
  ``deterministic`` (default True: same observations ⇒ same actions, so the paper scenario,
  which has no randomness, runs one episode; False for a controller that draws random numbers),
  ``seeded`` (default False; True: called ``factory(cfg, seed)`` with the evaluation's seed,
  as ``random`` is) and ``robot_action`` (default ``'direct'``: what its actions mean,
  ``HuntingConfig.robot_action``).
- **a preset** (:func:`register_preset`; its meta names ``tracking``): the paper's controller
  with other ``GuidanceParams``, run on the compiled controller (``HuntingConfig.controller``);
  its target, :func:`preset_policy`, is the same controller from observations.

A user's controller, registered in an importable module (not ``__main__``)::

    # mypkg/ctl.py
    from hunting_env import registry

    def make_slow(cfg):                       # cfg -> an object with predict()
        return SlowPursuit(cfg)

    registry.register_controller("slow", "mypkg.ctl:make_slow", description="half speed")

    $ hunting-env evaluate --import mypkg.ctl --predators slow deviated --prey straight

A name registered twice raises ``ValueError``; an unknown one lists every registered name.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from functools import partial
from typing import Any

import numpy as np

from hunting_env import registry
from hunting_env.core.config import (
    PAPER_ALPHAS,
    PREY_MODELS,
    GuidanceParams,
    HuntingConfig,
    make_config,
)
from hunting_env.core.geometry import angle_of, norm, rotate, unit, wrap_angle
from hunting_env.core.guidance import guidance_step
from hunting_env.core.observe import (
    OBSTACLE_FEATURES,
    decode_obs,
    obs_size,
    prey_obs_layout,
    robot_layout,
)
from hunting_env.core.prey import prey_heading_command
from hunting_env.core.sim import velocity_to_action
from hunting_env.core.state import GuidanceMemory, WorldState

ACTION_DTYPE = np.float32
_FAR = 1e6  # m: where absent obstacle slots are parked in a rebuilt world (never reached)

__all__ = [
    "CollisionCourse",
    "DeviatedPursuit",
    "GuidancePolicy",
    "PreyMemory",
    "PurePursuit",
    "RandomPolicy",
    "ScriptedPrey",
    "preset_params",
    "preset_policy",
    "random_controller",
    "register_preset",
]


def _resolve_alphas(alphas: Any, cfg: HuntingConfig) -> tuple[float, ...]:
    """``None`` → the config's; ``"paper"`` → Table 1; a number → every robot; a sequence →
    per robot (cycled over the N robots like the config's). Radians."""
    if alphas is None:
        return tuple(cfg.controller.alphas)
    if isinstance(alphas, str):
        if alphas == "paper":
            return PAPER_ALPHAS
        raise ValueError(f"alphas={alphas!r} is invalid: allowed 'paper', None (the config's), "
                         "an angle in rad or a sequence of angles (rad) with |α| < π/2")
    if isinstance(alphas, (int, float)):
        return (float(alphas),)
    if isinstance(alphas, (Sequence, np.ndarray)):
        return tuple(float(a) for a in alphas)
    raise ValueError(f"alphas={alphas!r} is invalid: allowed 'paper', None, an angle (rad) or a "
                     "sequence of angles (rad)")


def as_bool_rows(episode_start: Any, lead: tuple[int, ...]) -> np.ndarray:
    """``episode_start`` broadcast to the observation's leading shape ``lead``."""
    ep = np.asarray(episode_start, dtype=bool)
    if ep.shape == lead:
        return ep
    if ep.size == 1:
        return np.broadcast_to(ep.reshape(()), lead)
    if len(lead) == 2 and ep.shape == lead[:1]:  # (B,) per environment for (B, N, D) rows
        return np.broadcast_to(ep[:, None], lead)
    raise ValueError(f"episode_start has shape {ep.shape}; expected {lead} (one flag per "
                     "observation row), a scalar, or (B,) for (B, N, D) observations")


def split_obs(observation: Any, size: int, who: str) -> tuple[np.ndarray, bool]:
    """(obs with at least one leading axis, whether it was a single observation)."""
    obs = np.asarray(observation)
    if obs.ndim == 0 or obs.shape[-1] != size:
        raise ValueError(f"{who}: observation shape {obs.shape} is wrong; expected (..., {size}) "
                         "for this configuration (n_robots, obs_obstacles)")
    single = obs.ndim == 1
    return (obs[None] if single else obs), single


class GuidancePolicy:
    """The paper's controller as a decentralized policy over robot observations.

    Args:
        config: the env's ``HuntingConfig`` (observation layout, speeds, radii, controller
            parameters). Default ``HuntingConfig()``. It must be the config of the env whose
            observations are fed in (n_robots, obs_obstacles, obs_length_scale, robot_speed).
        tracking: ``'deviated'``, ``'pure'`` or ``'collision_course'``.
        alphas: deviation angles α0i (rad): ``None`` = the config's (Table 1 by default),
            ``'paper'`` = Table 1, a number = every robot, a sequence = per robot.
        avoidance: robot–robot rule ``'robust'``, ``'paper'`` or ``'none'``; ``None`` = the
            config's (``'robust'`` by default).
        robot_index: treat every row as robot ``robot_index`` (for per-agent use); ``None`` =
            rows are robot-major (``row = env * N + i``), see the module docstring.
        **controller: any other ``GuidanceParams`` field (``margin``, ``avoid_range``, …).
    """

    def __init__(self, config: HuntingConfig | None = None, *, tracking: str = "deviated",
                 alphas: Any = None, avoidance: str | None = None,
                 robot_index: int | None = None, **controller: Any) -> None:
        base = config if config is not None else HuntingConfig()
        if not isinstance(base, HuntingConfig):
            raise TypeError(f"config must be a HuntingConfig or None, got {type(base).__name__}")
        allowed = {f.name for f in fields(GuidanceParams)} - {"tracking", "alphas", "avoidance"}
        unknown = set(controller) - allowed
        if unknown:
            raise TypeError(f"unknown controller parameter(s) {sorted(unknown)}; allowed: "
                            f"{sorted(allowed)}")
        params = replace(base.controller, tracking=tracking,
                         alphas=_resolve_alphas(alphas, base),
                         avoidance=base.controller.avoidance if avoidance is None else avoidance,
                         **controller)
        self.config: HuntingConfig = make_config(base, controller=params)
        n = self.config.n_robots
        if robot_index is not None and not (isinstance(robot_index, (int, np.integer))
                                            and 0 <= robot_index < n):
            raise ValueError(f"robot_index={robot_index!r} is invalid: allowed None or an "
                             f"integer in [0, {n - 1}] (n_robots={n})")
        self.robot_index = None if robot_index is None else int(robot_index)
        self.alphas = np.asarray(self.config.alphas, dtype=float)
        """(N,) rad: robot i's deviation angle."""
        self.obs_size = obs_size(robot_layout(self.config))

    @property
    def params(self) -> GuidanceParams:
        """The controller parameters this policy runs."""
        return self.config.controller

    def for_robot(self, index: int) -> GuidancePolicy:
        """A copy whose rows are all robot ``index`` (for one PettingZoo agent)."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        n = self.config.n_robots
        if not (isinstance(index, (int, np.integer)) and 0 <= index < n):
            raise ValueError(f"index={index!r} is invalid: allowed an integer in [0, {n - 1}]")
        new.robot_index = int(index)
        return new

    def row_alphas(self, lead: tuple[int, ...], single: bool = False) -> np.ndarray:
        """Deviation angle (rad) of every observation row, shape ``lead`` (``single``: the
        rows are one (D,) observation, which has no position to tell its robot)."""
        n = self.config.n_robots
        if self.robot_index is not None:
            return np.full(lead, self.alphas[self.robot_index])
        if np.all(self.alphas == self.alphas[0]):
            return np.full(lead, self.alphas[0])
        if len(lead) == 2:
            if lead[1] != n:
                raise ValueError(f"observations of shape {lead + (self.obs_size,)}: axis 1 must "
                                 f"be the {n} robots")
            return np.broadcast_to(self.alphas, lead).copy()
        rows = lead[0]
        if single:
            raise ValueError("a single observation does not say which robot it is and the "
                             f"robots' α differ ({np.degrees(self.alphas).round(1).tolist()}°): "
                             "pass robot_index=i or use policy.for_robot(i)")
        if rows % n:
            raise ValueError(f"{rows} observation rows are not a multiple of n_robots={n}: rows "
                             "must be robot-major per env (row = env * N + i), or set "
                             "robot_index")
        return self.alphas[np.arange(rows) % n]

    def predict(self, observation: Any, state: GuidanceMemory | None = None,
                episode_start: Any = None, deterministic: bool = True
                ) -> tuple[np.ndarray, GuidanceMemory]:
        """Actions (…, 2) float32 in [−1, 1]² (egocentric velocity / robot_speed) for robot
        observations (…, D), and the controller memory to pass back as ``state``."""
        obs, single = split_obs(observation, self.obs_size, type(self).__name__)
        lead = obs.shape[:-1]
        alpha = self.row_alphas(lead, single)
        memory = self._memory(state, lead, episode_start)
        view = decode_obs(obs, self.config)
        cmd, new = guidance_step(view, memory, alpha, self.config)
        action = velocity_to_action(cmd, self.config.robot_speed)
        if single:
            return action[0], new
        return action, new

    def initial_state(self, lead: tuple[int, ...]) -> GuidanceMemory:
        """Fresh controller memory for observations with leading shape ``lead``."""
        return GuidanceMemory.zeros(lead)

    def _memory(self, state: GuidanceMemory | None, lead: tuple[int, ...],
                episode_start: Any) -> GuidanceMemory:
        fresh = self.initial_state(lead)
        if state is None:
            return fresh
        if not isinstance(state, GuidanceMemory):
            raise TypeError(f"state must be the GuidanceMemory a previous predict() returned, or "
                            f"None; got {type(state).__name__}")
        if state.mode.shape != lead:
            raise ValueError(f"state is for observations of leading shape {state.mode.shape}, "
                             f"got {lead}; pass state=None to start fresh")
        if episode_start is None:
            return state
        start = as_bool_rows(episode_start, lead)
        return GuidanceMemory(*(np.where(start, getattr(fresh, f.name), getattr(state, f.name))
                                for f in fields(GuidanceMemory)))


class DeviatedPursuit(GuidancePolicy):
    """Deviated pursuit θ = β + α0i (eq 5) with the paper's obstacle and robot avoidance and
    circle formation. ``alphas``: None = the config's (Table 1, 15°, −15°, 15°, −15°, unless the
    config changes them), ``'paper'`` = Table 1, a number or a per-robot sequence (rad);
    ``avoidance``: None = the config's (``'robust'`` by default), ``'robust'``, ``'paper'`` (the
    rule as written) or ``'none'``. With the env's config and no other argument it is exactly
    the env's built-in scripted controller."""

    def __init__(self, config: HuntingConfig | None = None, *, alphas: Any = None,
                 avoidance: str | None = None, robot_index: int | None = None,
                 **controller: Any) -> None:
        super().__init__(config, tracking="deviated", alphas=alphas, avoidance=avoidance,
                         robot_index=robot_index, **controller)


class PurePursuit(GuidancePolicy):
    """Pure pursuit θ = β (α = 0, sec 5.1), with the same avoidance and formation modes."""

    def __init__(self, config: HuntingConfig | None = None, *, avoidance: str | None = None,
                 robot_index: int | None = None, **controller: Any) -> None:
        super().__init__(config, tracking="pure", alphas=0.0, avoidance=avoidance,
                         robot_index=robot_index, **controller)


class CollisionCourse(GuidancePolicy):
    """Collision-course deviation α_cc = asin(vp sin ψ / vi), recomputed every step (spec §2:
    the fastest interception of a constant-velocity prey), with the same other modes."""

    def __init__(self, config: HuntingConfig | None = None, *, avoidance: str | None = None,
                 robot_index: int | None = None, **controller: Any) -> None:
        super().__init__(config, tracking="collision_course", alphas=0.0, avoidance=avoidance,
                         robot_index=robot_index, **controller)


class RandomPolicy:
    """Uniformly random actions in [−1, 1]² (what ``action_space.sample()`` draws), seeded.

    ``predict`` returns (2,) for a (D,) observation, (…, 2) for (…, D); the state is passed
    through. ``deterministic`` is ignored: a uniform distribution has no mode to pick.
    """

    def __init__(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        obs = np.asarray(observation)
        if obs.ndim == 0:
            raise ValueError(f"RandomPolicy: observation shape {obs.shape} is wrong; expected "
                             "(D,) or (..., D)")
        action = self.rng.uniform(-1.0, 1.0, size=obs.shape[:-1] + (2,)).astype(ACTION_DTYPE)
        return action, state


@dataclass
class PreyMemory:
    """What a ``ScriptedPrey`` tracks per row because the prey observation does not carry it."""

    heading: np.ndarray
    """(R,) rad: the prey's heading turned since reset (dead-reckoned from its own actions)."""
    time: np.ndarray
    """(R,) s since reset (accumulated by dt per call, as the simulator does)."""

    @classmethod
    def zeros(cls, rows: int) -> PreyMemory:
        return cls(np.zeros(rows), np.zeros(rows))


class ScriptedPrey:
    """A scripted prey model as a policy over the prey's observation.

    It rebuilds a one-prey ``WorldState`` per row from the observation (robots' relative
    positions and velocities, obstacles, walls) and calls the core's ``prey_heading_command`` —
    the same code the built-in scripted prey runs — then commands that heading (relative to its
    own) at full speed.

    What the observation lacks, and how it is made up:

    - Time (``sinusoid``, ``turn``, ``jink``): counted in the policy state, ``dt`` per call since
      ``episode_start``; call ``predict`` once per env step.
    - The prey's absolute heading (``straight``, ``sinusoid``, ``turn`` are defined from the
      initial heading θ0): the observation is prey-egocentric, so the policy dead-reckons the
      heading it has turned since reset from its own actions and the world's turn-rate limit
      (``prey_turn_rate · dt`` per step). This is exact as long as only this policy steers the
      prey and ``episode_start`` marks each reset.
    - The world frame: the rebuilt world assumes θ0 = ``config.prey_heading`` and puts the prey
      at the origin (or, with an arena, where the wall distances say). Every model is invariant
      to rotating the whole world except the wall-aware Apollonius run lengths and the
      surface-avoidance layer's walls (``prey_avoid_surfaces``), so with an arena and a random
      scenario (θ0 drawn, unknown to the prey) those see the walls rotated.
    - Obstacles: the observation holds only the ``obs_obstacles`` nearest; the built-in prey's
      collision-cone deflection steers around all of them (its surface-avoidance layer uses
      the observed ones only). Identical when there are no more obstacles than that (default:
      2 and 2).

    The remaining difference is float32 rounding of the observation (≈1e-6 m): the headings of
    continuous models agree to ≈1e-6 rad; argmax models (``apollonius``, ``gap``) can pick a
    neighbouring candidate at an exact tie, after which the paths part slowly.
    """

    def __init__(self, model: str, config: HuntingConfig | None = None) -> None:
        if model not in PREY_MODELS:
            raise ValueError(f"model={model!r} is invalid: allowed one of {PREY_MODELS}")
        base = config if config is not None else HuntingConfig()
        if not isinstance(base, HuntingConfig):
            raise TypeError(f"config must be a HuntingConfig or None, got {type(base).__name__}")
        self.model = model
        self.config = make_config(base, prey=model)
        self.layout = prey_obs_layout(self.config.n_robots, self.config.obs_obstacles)
        self.obs_size = obs_size(self.layout)

    def world_from_obs(self, obs: np.ndarray, memory: PreyMemory) -> WorldState:
        """The one-prey worlds (R,) that observations ``obs`` (R, Dp) describe (see above)."""
        cfg, lay = self.config, self.layout
        obs = np.asarray(obs, dtype=np.float64)
        rows, n, k = obs.shape[0], cfg.n_robots, cfg.obs_obstacles
        scale, v_robot = cfg.obs_length_scale, cfg.robot_speed
        theta0 = np.full(rows, cfg.paper_heading)  # drawn headings: an arbitrary frame
        heading = wrap_angle(theta0 + memory.heading)
        if cfg.arena is None:
            prey_pos = np.zeros((rows, 2))
        else:
            walls = obs[:, lay["walls"]] * scale  # x−x_min, x_max−x, y−y_min, y_max−y (m)
            prey_pos = np.stack((cfg.arena[0] + walls[:, 0], cfg.arena[1] + walls[:, 2]), axis=1)
        robots = obs[:, lay["robots"]].reshape(rows, n, 5)
        robot_pos = prey_pos[:, None, :] + rotate(robots[..., 0:2] * scale, heading[:, None])
        robot_vel = rotate(robots[..., 2:4] * v_robot, heading[:, None])
        ob = obs[:, lay["obstacles"]].reshape(rows, k, OBSTACLE_FEATURES)
        present = ob[..., 3] > 0.5
        obstacle_pos = prey_pos[:, None, :] + rotate(ob[..., 0:2] * scale, heading[:, None])
        obstacle_pos = np.where(present[..., None], obstacle_pos, _FAR)
        obstacle_radius = np.where(present, ob[..., 2] * scale, 0.0)
        return WorldState(
            robot_pos=robot_pos, robot_heading=angle_of(robot_vel), robot_speed=norm(robot_vel),
            prey_pos=prey_pos, prey_heading=heading,
            prey_speed=obs[:, lay["self_speed"]][:, 0] * cfg.prey_speed,
            prey_heading0=theta0, obstacle_pos=obstacle_pos, obstacle_radius=obstacle_radius,
            in_formation=robots[..., 4] > 0.5, time=memory.time.copy(),
            steps=np.rint(memory.time / cfg.dt).astype(np.int64),
        )

    def predict(self, observation: Any, state: PreyMemory | None = None,
                episode_start: Any = None, deterministic: bool = True
                ) -> tuple[np.ndarray, PreyMemory]:
        """Actions (…, 2) float32 (desired velocity in the prey's frame / prey_speed) for prey
        observations (…, Dp), and the memory to pass back as ``state``."""
        obs, single = split_obs(observation, self.obs_size, f"ScriptedPrey({self.model!r})")
        lead = obs.shape[:-1]
        flat = obs.reshape(-1, self.obs_size)
        rows = flat.shape[0]
        memory = self._memory(state, rows, lead, episode_start)
        world = self.world_from_obs(flat, memory)
        turn_cmd = wrap_angle(prey_heading_command(world, self.config) - world.prey_heading)
        action = unit(turn_cmd).astype(ACTION_DTYPE)
        # What the world will do with this action (sim.step + move_prey): turn toward it, at
        # most prey_turn_rate·dt. Dead-reckon it from the float32 action actually sent.
        max_turn = self.config.prey_turn_rate * self.config.dt
        turned = np.clip(wrap_angle(angle_of(action.astype(np.float64))), -max_turn, max_turn)
        new = PreyMemory(heading=wrap_angle(memory.heading + turned),
                         time=memory.time + self.config.dt)
        action = action.reshape(lead + (2,))
        return (action[0] if single else action), new

    def _memory(self, state: PreyMemory | None, rows: int, lead: tuple[int, ...],
                episode_start: Any) -> PreyMemory:
        fresh = PreyMemory.zeros(rows)
        if state is None:
            return fresh
        if not isinstance(state, PreyMemory):
            raise TypeError(f"state must be the PreyMemory a previous predict() returned, or "
                            f"None; got {type(state).__name__}")
        if state.time.shape != (rows,):
            raise ValueError(f"state holds {state.time.shape[0]} rows, the observation {rows}; "
                             "pass state=None to start fresh")
        if episode_start is None:
            return state
        start = as_bool_rows(episode_start, lead).reshape(rows)
        return PreyMemory(np.where(start, 0.0, state.heading), np.where(start, 0.0, state.time))



# -- the registered controllers: the names ``hunting-env evaluate --predators`` takes ---------
def preset_params(**meta: Any) -> GuidanceParams:
    """The compiled controller's parameters of a preset entry: ``GuidanceParams`` with Table 1's
    α and every ``GuidanceParams`` field named in ``meta`` (``tracking``, ``avoidance``,
    ``margin``, ...); other keys (``deterministic``, ...) are ignored. Checked as the config
    checks them (``ValueError`` / ``TypeError`` naming the field)."""
    names = {f.name for f in fields(GuidanceParams)}
    return GuidanceParams(**{"alphas": PAPER_ALPHAS,
                             **{k: v for k, v in meta.items() if k in names}})


def preset_policy(cfg: HuntingConfig | None = None, **params: Any) -> GuidancePolicy:
    """A preset as a policy over robot observations (the ``cfg -> predictor`` factory of a
    preset entry): ``GuidancePolicy`` with the config's controller replaced by
    :func:`preset_params` — bit for bit what the compiled controller runs."""
    base = cfg if cfg is not None else HuntingConfig()
    p = preset_params(**params)
    return GuidancePolicy(base.replace(controller=p), tracking=p.tracking)


def random_controller(cfg: HuntingConfig | None = None, seed: int | None = None) -> RandomPolicy:
    """The ``random`` controller (a ``seeded`` entry: ``factory(cfg, seed)``): uniform actions."""
    return RandomPolicy(seed)


def register_preset(name: str, *, description: str = "", builtin: bool = False,
                    **params: Any) -> Any:
    """Register the paper's controller with other parameters under ``name``
    (``registry.controllers``): ``params`` are ``GuidanceParams`` fields (``tracking`` at
    least; α defaults to Table 1), checked now. ``hunting-env evaluate`` runs a preset on the
    compiled controller (``HuntingConfig.controller``), not through ``predict()``."""
    if "tracking" not in params:
        raise TypeError(f"register_preset({name!r}): tracking= is required: allowed "
                        "'deviated', 'pure' or 'collision_course'")
    preset_params(**params)  # refuse a bad value now, not at the first episode
    return registry.controllers.register(name, partial(preset_policy, **params),
                                         description=description, builtin=builtin, **params)


_PRESETS = (
    ("deviated", "deviated", "robust", "deviated pursuit α=±15° (Table 1), robust avoidance"),
    ("deviated-paper", "deviated", "paper", "deviated pursuit α=±15°, the paper's avoidance rule"),
    ("deviated-none", "deviated", "none", "deviated pursuit α=±15°, no robot–robot avoidance"),
    ("pure", "pure", "robust", "pure pursuit (α=0), robust avoidance"),
    ("pure-paper", "pure", "paper", "pure pursuit (α=0), the paper's avoidance rule"),
    ("collision_course", "collision_course", "robust",
     "collision-course deviation α_cc, robust avoidance"),
    ("collision_course-paper", "collision_course", "paper",
     "collision-course deviation α_cc, the paper's avoidance rule"),
)


def _register_builtins() -> None:
    """Register the built-in controllers (once per process: a second import of this module,
    e.g. as top-level ``baselines.controllers`` from the source tree, finds them there)."""
    if "deviated" in registry.controllers and registry.controllers.entry("deviated").builtin:
        return
    for name, tracking, avoidance, description in _PRESETS:
        register_preset(name, description=description, builtin=True, tracking=tracking,
                        avoidance=avoidance)
    registry.controllers.register("random", random_controller, builtin=True,
                                  description="uniformly random actions", seeded=True,
                                  deterministic=False)
    # The strong scripted predator (a predict() policy over each robot's own row; lazy: the
    # module imports this one).
    registry.controllers.register(
        "encircle", "hunting_env.baselines.strong_predators:make_strong_predator", builtin=True,
        description="SlotEncirclement: interception slots on an Apollonius-guarded ring, "
                    "robust avoidance with the prey in it (baselines.strong_predators)")


_register_builtins()
