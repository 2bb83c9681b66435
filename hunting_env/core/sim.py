"""The batched simulator every view (PettingZoo, vector, Gymnasium, evaluation) runs on.

``HuntingSim`` owns B worlds, their controller memory, metrics and generators. Robots are driven
either by actions (normalised egocentric velocity commands) or by the paper's controller, which
acts on the very float32 observations an external policy would receive — so a policy that calls
the same guidance function reproduces the built-in robots exactly. The configuration's realism
options (``core.realism``: sensing range, observation noise, control delay) act here, on those
observations and on the commands the world steps with, whoever chose them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .checks import check_action_array, check_seed, check_seeds  # noqa: F401 (also here)
from .config import HuntingConfig
from .events import StepEvents, update_formation, update_metrics
from .geometry import angle_of
from .guidance import guidance_actions, obs_controller, state_walls_read, wall_vectors
from .kernels.guidance_rows import prey_command_rows, unit_disc_rows
from .observe import observe_all
from .predictors import registered_prey
from .prey import prey_headings
from .realism import Realism, realism_on
from .rewards import PREY_TERMS, ROBOT_TERMS, prey_weights, robot_weights, split_terms
from .scenarios import draws_per_reset, initial_state
from .starts import StartOptions
from .state import GuidanceMemory, Metrics, WorldState, rows_index
from .world import StepPaths, step_world_actions

if TYPE_CHECKING:
    from .worker import ControllerWorker

OBS_DTYPE = np.float32


@dataclass
class StepOutput:
    robot_terms: dict[str, np.ndarray]
    """Reward terms (B, N) per robot."""
    robot_reward: np.ndarray
    """(B, N) sum of the terms."""
    prey_terms: dict[str, np.ndarray]
    prey_reward: np.ndarray
    """(B,)"""
    terminated: np.ndarray
    """(B,) bool: enclosure held (capture='enclosure') or first contact (capture='contact')."""
    truncated: np.ndarray
    """(B,) bool: max_cycles reached without termination."""
    events: StepEvents


def clip_unit_disc(a: np.ndarray) -> np.ndarray:
    """Scale actions (..., 2) longer than 1 back onto the unit disc (direction kept).

    Any finite vector keeps its direction, also one whose length overflows float64
    (e.g. (1e300, 1e300)): it is scaled by its largest component first, so it becomes a unit
    vector at full speed rather than a zero one.
    """
    a = np.asarray(a, dtype=np.float64)
    out = np.empty(a.shape)
    unit_disc_rows(np.ascontiguousarray(a).reshape(-1, 2), out.reshape(-1, 2))
    return out


def prey_command(actions: np.ndarray, heading: np.ndarray, prey_speed: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(heading rad (B,), speed m/s (B,)) the prey is commanded by ``actions`` (B, 2) in its own
    frame, scaled onto the unit disc (``clip_unit_disc``): their direction turns the current
    ``heading`` (B,) rad (an action of length ≤ 1e-9 keeps it), their length is the fraction of
    ``prey_speed``. The direction is NumPy's ``arctan2`` (``geometry.angle_of``), whose values
    the C library's differ from by an ulp: learned prey keep their trajectories bit for bit."""
    unit = clip_unit_disc(actions)
    out_heading, out_speed = np.empty(heading.shape), np.empty(heading.shape)
    prey_command_rows(heading, unit, angle_of(unit), prey_speed, out_heading, out_speed)
    return out_heading, out_speed


def velocity_to_action(cmd_ego: np.ndarray, max_speed: float) -> np.ndarray:
    """Egocentric velocity command (m/s) → normalised action in [−1, 1]² (float32)."""
    return clip_unit_disc(cmd_ego / max_speed).astype(np.float32)


class HuntingSim:
    """B worlds stepping together. Environment b with base seed s draws from
    ``np.random.default_rng(s + b)``, so it behaves exactly like a single world seeded s + b.

    Every public method checks all of its arguments before it changes anything: a call that
    raises leaves the worlds, the controller memory, the metrics and the generators exactly as
    they were, so catching the error and retrying with good arguments equals a clean run.
    """

    def __init__(self, cfg: HuntingConfig, batch_size: int = 1) -> None:
        if not isinstance(cfg, HuntingConfig):
            raise TypeError(f"cfg must be a HuntingConfig, got {type(cfg).__name__}")
        if isinstance(batch_size, (bool, np.bool_)) or not isinstance(batch_size,
                                                                     (int, np.integer)):
            raise TypeError(f"batch_size={batch_size!r} is invalid: allowed an integer >= 1 "
                            f"(got {type(batch_size).__name__})")
        if batch_size < 1:
            raise ValueError(f"batch_size={batch_size!r} is invalid: allowed an integer >= 1")
        self.cfg = cfg
        self.batch_size = int(batch_size)
        self._version = 0  # counts the changes of what the controller reads (see prefetch)
        self.controller_worker: ControllerWorker | None = None
        """A second process computing the next step's controller (``prefetch_controller``);
        None = every step computes its own."""
        self.alpha = np.broadcast_to(np.asarray(cfg.alphas, dtype=float),
                                     (self.batch_size, cfg.n_robots))
        # The compiled controller and prey with their parameters prepared once (the step
        # path does no per-call configuration look-up).
        self._guide = obs_controller(cfg)
        # A built-in prey is compiled; a registered one is a predictor over the prey's
        # observation rows, run here (so every view runs it) by a PolicyRunner.
        self._prey_heading = prey_headings(cfg) if cfg.builtin_prey else None
        self._prey_runner = None if cfg.builtin_prey else registered_prey(cfg, self.batch_size)
        self.rngs: list[np.random.Generator] = [np.random.default_rng() for _ in
                                                range(self.batch_size)]
        self.state: WorldState | None = None
        self.memory = GuidanceMemory.zeros((self.batch_size, cfg.n_robots))
        self.metrics = Metrics.fresh(self.batch_size, cfg.n_robots, cfg.n_obstacles_total)
        self.robot_obs = np.zeros(0, dtype=OBS_DTYPE)
        self.prey_obs = np.zeros(0, dtype=OBS_DTYPE)
        self.done = np.ones(self.batch_size, dtype=bool)
        self._weights = (robot_weights(cfg), prey_weights(cfg))
        self._range = np.zeros((self.batch_size, cfg.n_robots))  # robot–prey ranges (m) now
        # The swept paths of a step, rewritten by every step (only update_metrics reads them).
        self._paths = StepPaths.empty(self.batch_size, cfg.n_robots, cfg.substeps)
        self.realism = Realism(cfg, self.batch_size) if realism_on(cfg) else None
        """The sensing and actuation model (``core.realism``); None when every option is off
        (then nothing of it runs: the original path, bit for bit)."""

    @property
    def prey_visible(self) -> np.ndarray:
        """(B, N) bool: robot i of world b sees the prey in its current observation (all True
        without a ``sensing_range``; see ``core.realism``)."""
        if self.realism is None or self.cfg.sensing_range is None:
            return np.ones((self.batch_size, self.cfg.n_robots), dtype=bool)
        return self.realism.prey_visible.copy()

    @property
    def alpha(self) -> np.ndarray:
        """(B, N) rad: each robot's deviation angle α of the deviated pursuit law."""
        return self._alpha

    @alpha.setter
    def alpha(self, value: np.ndarray) -> None:
        self._alpha = np.broadcast_to(np.asarray(value, dtype=float),
                                      (self.batch_size, self.cfg.n_robots))
        self._alpha_rows = np.ascontiguousarray(self._alpha).reshape(-1)  # the kernel's rows
        self._version += 1

    # -- reset ---------------------------------------------------------------------------------
    def _check_index(self, index: Any) -> np.ndarray:
        """Environments ``index`` (None = all) as distinct indices in [0, B)."""
        if index is None:
            return np.arange(self.batch_size)
        idx = np.asarray(index)
        if idx.dtype.kind not in "iu" or idx.ndim != 1:
            raise TypeError(f"index={index!r} is invalid: allowed None or a 1-D sequence of "
                            "environment indices (integers; for a mask use np.flatnonzero)")
        if idx.size and (idx.min() < 0 or idx.max() >= self.batch_size):
            raise ValueError(f"index={index!r} is invalid: allowed indices in "
                             f"[0, {self.batch_size})")
        if np.unique(idx).size != idx.size:
            raise ValueError(f"index={index!r} is invalid: allowed distinct indices")
        return idx.astype(np.intp)

    def seed(self, seed: int | None, index: np.ndarray | None = None) -> None:
        """Re-create the generators of environments ``index`` (all by default): env b gets
        ``default_rng(seed + b)`` (fresh entropy when seed is None); seed + b must be >= 0."""
        idx = self._check_index(index)
        seed = check_seed(seed, offset=int(idx.min()) if idx.size else 0)
        for b in idx:
            self.rngs[b] = np.random.default_rng(None if seed is None else seed + int(b))

    def reset(self, seed: int | None = None, index: np.ndarray | None = None,
              options: StartOptions | Mapping[str, Any] | None = None) -> None:
        """Reset environments ``index`` (all by default), re-seeding them if ``seed`` is given.

        ``seed``: None or an integer >= 0 (env b gets ``default_rng(seed + b)``); ``index``:
        None or distinct environment indices; ``options``: the start of the reset environments
        (a ``starts.StartOptions``, or a dict of ``starts.START_KEYS`` whose values have one
        row per reset environment, in ``index`` order): given fields replace the scenario's
        draw. Everything is checked — the start against the drawn rest of its world too —
        before anything changes: a refused reset leaves the simulator (generators included)
        exactly as it was.
        """
        idx = self._check_index(index)
        seed = check_seed(seed)
        if index is not None and self.state is None:
            raise RuntimeError("reset all environments once before a partial reset")
        if options is not None and not isinstance(options, StartOptions):
            options = StartOptions.batched(options, self.cfg, idx.size)
        if options is not None and options.batch_size != idx.size:
            raise ValueError(f"options hold {options.batch_size} worlds' starts; expected one "
                             f"per reset environment ({idx.size})")
        self._reset(seed, idx, partial=index is not None, start=options)

    def _reset(self, seed: int | list[int | None] | None, idx: np.ndarray, partial: bool,
               start: StartOptions | None = None) -> None:
        """:meth:`reset` of the checked ``seed`` (None, an int: world b gets seed + b, or
        ``check_seeds``' list of one seed per world of ``idx``, used as they are) and distinct
        indices ``idx`` (np.intp, every world when not ``partial``) with the checked ``start``
        of those worlds (or None); a partial reset needs a state."""
        cfg = self.cfg
        if seed is None or isinstance(seed, int):
            per_world = [None if seed is None else seed + int(b) for b in idx.tolist()]
        else:
            per_world = seed
        gens, saved = [], []
        for b, s in zip(idx.tolist(), per_world, strict=True):
            if s is None:  # continue the world's generator: restore it if the reset fails
                gens.append(self.rngs[b])
                saved.append((self.rngs[b], self.rngs[b].bit_generator.state))
            else:
                gens.append(np.random.default_rng(s))
        k = draws_per_reset(cfg)
        try:
            u = np.empty((len(gens), k))
            for row, g in zip(u, gens, strict=True):
                g.random(out=row)  # the numbers of g.random(k)
            fresh = initial_state(cfg, u) if start is None else initial_state(cfg, u, start)
            ranges = update_formation(fresh, cfg)
        except BaseException:
            for g, st in saved:  # undo the draws: nothing changed
                g.bit_generator.state = st
            raise
        self._version += 1
        for b, g in zip(idx.tolist(), gens, strict=True):
            self.rngs[b] = g
        if self._prey_runner is not None:  # its episodes start (its state is dropped on a full one)
            self._prey_runner.reset(idx if partial else None)
        if self.realism is not None:  # noise generators, prey tracks, command FIFOs
            self.realism.reset(idx, fresh, gens)
        if not partial:
            self.state, self._range = fresh, ranges
            self.memory = GuidanceMemory.zeros((idx.size, cfg.n_robots))
            self.metrics = Metrics.fresh(idx.size, cfg.n_robots, cfg.n_obstacles_total)
        else:
            assert self.state is not None
            where = rows_index(idx)  # one world (the usual case): an int, for ~40 arrays
            self.state.put(where, fresh)
            self.memory.clear(where)
            self.metrics.clear(where)
            robot, prey = self._observe(fresh, idx)  # each world is observed alone
            # (a one-world sub-batch fits an int's row too: NumPy drops its leading axis)
            self._range[where] = ranges
            self.done[where] = False
            # New arrays, not writes into the old ones: a caller may hold the last step's.
            self.robot_obs, self.prey_obs = self.robot_obs.copy(), self.prey_obs.copy()
            self.robot_obs[where], self.prey_obs[where] = robot, prey
            return
        self.done[idx] = False
        self._refresh_obs()

    def _refresh_obs(self) -> None:
        assert self.state is not None
        self.robot_obs, self.prey_obs = self._observe(self.state, None)

    def _observe(self, state: WorldState, idx: np.ndarray | None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """(robot, prey) float32 observations of ``state``, the worlds ``idx`` (None = all):
        with a sensing range or noise (``core.realism``) the robots' are degraded in float64,
        then rounded once (as the kernel rounds its own float32 output)."""
        realism = self.realism
        if realism is None or not realism.senses:
            return observe_all(state, self.cfg, OBS_DTYPE)
        robot, prey = observe_all(state, self.cfg)
        idx = np.arange(self.batch_size) if idx is None else idx
        return (realism.observe(robot, state, idx).astype(OBS_DTYPE),
                prey.astype(OBS_DTYPE))

    # -- control -------------------------------------------------------------------------------
    def scripted_actions(self, obs: np.ndarray | None = None,
                         memory: GuidanceMemory | None = None
                         ) -> tuple[np.ndarray, GuidanceMemory]:
        """The paper controller's actions (B, N, 2) float32 from float32 observations."""
        act, _, new_mem = self._controller(obs, memory)
        return act, new_mem

    def _controller(self, obs: np.ndarray | None, memory: GuidanceMemory | None,
                    residual: np.ndarray | None = None, command: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray, GuidanceMemory]:
        """(actions float32, the same on the unit disc float64, new memory) of the paper's
        controller (plus ``residual``, or a learner's ``command`` in its place, filtered with
        the arena's walls from the robots' current poses: see ``guidance_actions``): decode →
        paper command → residual → safety filter → velocity_to_action fused in one compiled
        call."""
        obs = self.robot_obs if obs is None else np.asarray(obs)
        memory = self.memory if memory is None else memory
        walls = self._sensed_walls(command is not None)
        if obs.shape[:-1] != self.alpha.shape:  # not this simulator's batch: broadcast alpha
            return guidance_actions(obs, memory, self.alpha, self.cfg, residual, command,
                                    walls)
        return self._guide(obs, memory, self._alpha_rows, residual, command, walls)

    def _sensed_walls(self, shielded: bool) -> np.ndarray | None:
        """The arena walls (B, N, 4, 2) m each robot senses from its current pose
        (``guidance.wall_vectors``) when they are read from the state — by the shielded filter
        (``shielded``) or by the controller (``controller.sense_walls``) in an arena whose
        observations have no ``walls`` field (``guidance.state_walls_read``) — else None: no
        arena, not read, or read from the observations (``observe_walls``: the controller
        decodes their float32 ``walls`` field, the bits a policy over observations gets)."""
        if self.state is None or not state_walls_read(self.cfg, shielded):
            return None
        return wall_vectors(self.state.robot_pos, self.state.robot_heading, self.cfg.arena)

    def prefetch_controller(self) -> None:
        """Start the paper's controller for the next step on :attr:`controller_worker` (if
        any; from the current observations, memory and ``alpha``). The next :meth:`step`
        without robot actions takes its answer — the same bits as its own computation —
        unless the simulator changed in between (a reset, a step, new ``alpha``)."""
        worker = self.controller_worker
        if worker is not None and self.state is not None:
            worker.submit(self.robot_obs, self.memory, self._alpha_rows, self._version,
                          self._sensed_walls(False))

    def residual_actions(self, residual: np.ndarray, obs: np.ndarray | None = None,
                         memory: GuidanceMemory | None = None
                         ) -> tuple[np.ndarray, GuidanceMemory]:
        """Actions (B, N, 2) float32 of ``robot_action='residual'``: ``residual`` (B, N, 2)
        (scaled back onto the unit disc, × robot_speed) added to the paper controller's command
        before its last safety layer, the sum capped at robot_speed. A robot whose residual is
        exactly zero gets the controller's own action, bit for bit."""
        act, _, new_mem = self._controller(obs, memory, residual)
        return act, new_mem

    def shielded_actions(self, command: np.ndarray, obs: np.ndarray | None = None
                         ) -> np.ndarray:
        """Actions (B, N, 2) float32 of ``robot_action='shielded'``: each robot's ``command``
        (B, N, 2) (a direct action: fractions of robot_speed, egocentric, scaled back onto the
        unit disc) through the robust rule's separation filter, read from ``obs`` (None = the
        current :attr:`robot_obs`), whatever avoidance rule ``cfg.controller`` names. A command
        the filter passes comes back as given (as float32); one that could bring a robot into
        contact within the step is the nearest that cannot. The filter also keeps each robot
        off the arena's walls: the observation's ``walls`` field with ``observe_walls``, else
        from its current pose (``guidance.wall_vectors``)."""
        if obs is not None and np.shape(obs) != np.shape(self.robot_obs):
            raise ValueError(f"obs has shape {np.shape(obs)}: allowed this simulator's robot "
                             f"observations' {np.shape(self.robot_obs)} (the walls are read "
                             "from its robots' poses)")
        act, _, _ = self._controller(obs, None, command=command)
        return act

    def step(self, robot_actions: np.ndarray | None = None,
             prey_actions: np.ndarray | None = None) -> StepOutput:
        """Advance every world one control step.

        ``robot_actions`` (B, N, 2) in [−1, 1]: each robot's desired velocity in its egocentric
        frame as a fraction of robot_speed (x ahead, y left); vectors longer than 1 are scaled
        back onto the unit disc. With ``robot_action='residual'`` they are added to the paper
        controller's command instead (:meth:`residual_actions`); with ``'shielded'`` they pass
        through the robust rule's separation filter first (:meth:`shielded_actions`). None =
        the paper's controller. ``prey_actions`` (B, 2): the
        prey's desired velocity in its own frame as a fraction of prey_speed; None = the
        configured model ``cfg.prey`` (a built-in runs compiled; a registered one is its
        predictor run on :attr:`prey_obs` through ``core.predictors.PolicyRunner``).
        With ``control_delay_steps`` = k the robots' commands, given or scripted, take effect k
        steps later (``core.realism``).
        """
        if self.state is None:
            raise RuntimeError("step() called before reset()")
        b, n = self.batch_size, self.cfg.n_robots
        # Everything is checked and computed before the first write (controller memory
        # included): a refused call leaves the simulator exactly as it was.
        given = None if robot_actions is None else check_action_array(robot_actions, (b, n, 2),
                                                                       "robot actions")
        pa = None if prey_actions is None else check_action_array(prey_actions, (b, 2),
                                                                  "prey actions")
        return self._step_checked(given, pa)

    def _step_checked(self, given: np.ndarray | None, pa: np.ndarray | None) -> StepOutput:
        """:meth:`step` on actions already checked (``check_action_array``'s float64 arrays of
        shapes (B, N, 2) and (B, 2), or None) after a reset: the views check their input once,
        at their public entry, and come here."""
        cfg, s = self.cfg, self.state
        assert s is not None
        b = self.batch_size
        worker = self.controller_worker
        if given is None:
            got = None if worker is None else worker.take(self._version)
            _, acts, new_memory = self._controller(None, None) if got is None else got
        elif cfg.robot_action == "residual":
            _, acts, new_memory = self._controller(None, None, given)
        elif cfg.robot_action == "shielded":  # the controller does not drive: memory as direct
            _, acts, _ = self._controller(None, None, command=given)
            new_memory = None
        else:
            acts, new_memory = clip_unit_disc(given), None
        prey_state: Any = None
        run_prey = pa is None and self._prey_runner is not None
        if run_prey:  # a registered prey model: its checked actions, like an external prey's
            pa, prey_state = self._prey_runner.propose(self.prey_obs.copy())
        if pa is None:
            prey_heading = self._prey_heading(s)
            prey_speed = np.full(b, cfg.prey_speed)
        else:
            prey_heading, prey_speed = prey_command(pa, s.prey_heading, cfg.prey_speed)
        self._version += 1
        if run_prey:
            self._prey_runner.commit(prey_state)
        if new_memory is None:
            self.memory.mode[...] = -1  # not driven by the controller
        else:
            self.memory = new_memory
        if self.realism is not None and self.realism.delay_steps:
            acts = self.realism.delay(acts, s.robot_heading)  # decided k steps ago
        contacts = step_world_actions(s, acts, prey_heading, prey_speed, cfg, self._paths)
        ev = update_metrics(s, self.metrics, contacts, self._range, cfg, self._weights)
        self._range = ev.range_after
        terminated = ev.enclosed.copy() if cfg.capture == "enclosure" else ev.first_contact.copy()
        truncated = (s.steps >= cfg.max_cycles) & ~terminated
        self.done = self.done | terminated | truncated
        self._refresh_obs()
        return StepOutput(split_terms(ev.robot_terms, ROBOT_TERMS), ev.robot_reward,
                          split_terms(ev.prey_terms, PREY_TERMS), ev.prey_reward,
                          terminated, truncated, ev)
