"""The paper's controller, batched and decentralized: a function of each robot's local view.

``guidance_step(view, memory, alpha, cfg)`` returns every robot's commanded velocity in its own
egocentric frame and the updated controller memory. The four navigation modes (sec 4):

- tracking: deviated pursuit θ = β + α (eq 5), pure pursuit (α = 0) or the collision-course
  deviation α_cc = asin(vp sin ψ / vi) (spec §2);
- obstacle avoidance by collision cone (spec §3), for robots in formation too (the formation
  law ignores obstacles, and the prey may pass closer to one than l0);
- cooperative robot–robot avoidance with the priority rule (spec §4): the paper's rule as written
  (orientation command toward the tangent point A, velocity command of eq 12) or the robust
  variant (smallest rotation clearing every relevant robot's and nearby obstacle's cone, with
  hand-back hysteresis, plus a last separation filter that makes a contact impossible within one
  step — it holds even when a neighbour turns sharply, e.g. on entering formation);
- circle formation at l0 with uniform spacing (spec §5), with the prey's turn fed forward:
  each robot estimates the prey's turn rate from its own last two views (``GuidanceMemory``,
  ``estimate_prey_turn_rate``) and moves with the prey's *mean* velocity v̂p over the coming
  step, so the ring holds on a prey turning at its limit:
  u = v̂p + s·c, c = k_r(l* − ρ)ê_r + ρ ω ê_φ, ω = (k_φ/2)(g⁺ − g⁻), l* = l0, s ∈ [0, 1] the
  largest with |u| ≤ vi (the correction keeps its direction and gets the authority left in
  it: vi − vp along the prey's velocity, √(vi² − vp²) across it; v1 capped it at vi − vp in
  every direction). Feeding the current velocity forward instead left a robot a chord behind a
  turning prey every step, a steady ring offset of ≈ vp·ω·dt/(2k_r): 0.09 m at 2 m/s and
  90°/s;
- the ring takes every robot in (v2): a robot within R_join = l0 + 2(2d + δ) of the prey
  (``kernels.guidance_params.join_reach``) is a ring member even before it enters formation mode —
  it runs the formation law (mode 'joining', aiming at 0.8·l0 so that it crosses l0 and
  latches) and never yields, and every member's gaps g⁺, g⁻ are to the nearest members,
  joining robots included, so the ring opens a slot for each robot coming in (v1's gaps
  counted formation robots only: 5–6 robots spread over a 1.5 m ring and the rest waited just
  outside it, held off by the cones of robots that never yield);
- with ``capture='contact'``, a final phase: once the ring holds the prey (every robot in
  formation, every gap < π − 30°, judged from each robot's own view), the formation target
  shrinks from l0 to the prey's centre and the robots close onto it (``closing_robots``).

The command is built in two stages: ``paper_command`` (the laws above) and ``safety_filter``
(the robust rule's separation filter; none under the other rules); ``guidance_step`` is both.

Nothing here reads global state: the same function drives the built-in scripted robots and the
``baselines`` policies over observations.

The laws are compiled (``kernels/guidance*.py``: one robot's view per row, the formulas in the
order of the NumPy implementation they replaced, proven equal — bit for bit with the same C
library — by tests/test_compiled_equivalence.py). ``guidance_actions`` is the fused path the
simulator runs: float32 observations in, actions out, in one compiled call
(``ObsController``, through ``threads``: the chunked kernel when threads are on).

This module is the kernels' Python side: it lays views, memories and observations out as the
kernels' row arrays (``rows_of``, ``VIEW_FIELDS``, ``MEMORY_FIELDS``) and calls them. The
kernels never call back here (``tests/test_layout.py``).
"""

from __future__ import annotations

import math
import operator
from functools import lru_cache

import numpy as np

from . import threads
from .config import HuntingConfig
from .kernels.guidance_params import (
    ACTION_RESIDUAL,
    ACTION_SCRIPTED,
    ACTION_SHIELDED,
    guidance_params,
)
from .kernels.guidance_rows import (
    closing_rows,
    guidance_view_rows,
    separation_view_rows,
    turn_rate_rows,
)
from .kernels.observe import N_WALLS, wall_vector_rows
from .observe import LocalView, observes_walls, robot_layout
from .state import GuidanceMemory

# -- arrays in the kernels' layout ---------------------------------------------------------------
VIEW_FIELDS = (("speed", 0, np.float64), ("in_formation", 0, np.bool_),
               ("prey_rel", 1, np.float64), ("prey_vel", 1, np.float64),
               ("obstacle_rel", 2, np.float64), ("obstacle_radius", 1, np.float64),
               ("other_rel", 2, np.float64), ("other_vel", 2, np.float64),
               ("other_in_formation", 1, np.bool_), ("other_lower", 1, np.bool_),
               ("gaps", 1, np.float64), ("walls", 2, np.float64))
"""LocalView fields in the kernels' order: (name, trailing axes, dtype)."""
MEMORY_FIELDS = (("obstacle_side", np.int8), ("avoid_side", np.int8),
                 ("avoid_partner", np.int8), ("prey_aspect", np.float64),
                 ("prey_turn_rate", np.float64), ("prey_seen", np.int8))
"""The GuidanceMemory fields the kernels read, in their order (``mode`` is only written)."""
_memory_fields = operator.attrgetter(*(name for name, _ in MEMORY_FIELDS))


def rows_of(x, rows: int, tail: int, dtype) -> np.ndarray:
    """``x`` as a C-contiguous (rows, *trailing ``tail`` axes) array of ``dtype`` (no copy when
    it already is one)."""
    x = np.asarray(x)
    shape = (rows,) + x.shape[x.ndim - tail:] if tail else (rows,)
    return np.ascontiguousarray(x.reshape(shape), dtype=dtype)


def memory_rows(memory, rows: int) -> list[np.ndarray]:
    """The memory arrays the kernels read (MEMORY_FIELDS), flattened to ``rows``."""
    out = []
    for name, dt in MEMORY_FIELDS:
        x = getattr(memory, name)
        # The simulator's own memory is already in the kernels' layout: a reshape suffices.
        if type(x) is np.ndarray and x.dtype == dt and x.flags.c_contiguous and x.size == rows:
            out.append(x.reshape(rows))
        else:
            out.append(rows_of(x, rows, 0, dt))
    return out


def new_memory_rows(lead: tuple[int, ...]) -> list[np.ndarray]:
    """Empty output arrays of a GuidanceMemory with leading shape ``lead``, in field order."""
    i8, f8 = np.int8, np.float64
    return [np.empty(lead, i8), np.empty(lead, i8), np.empty(lead, i8), np.empty(lead, i8),
            np.empty(lead, f8), np.empty(lead, f8), np.empty(lead, i8)]


def view_rows(view, rows: int) -> list[np.ndarray]:
    """The LocalView fields (VIEW_FIELDS) flattened to ``rows``."""
    return [rows_of(getattr(view, name), rows, tail, dt) for name, tail, dt in VIEW_FIELDS]


def _view_walls(view, rows: int, cfg) -> np.ndarray:
    """The walls (rows, W, 2) m the controller's view path reads: the view's own
    (``LocalView.walls``, from the observation's ``walls`` field) under
    ``controller.sense_walls``, else none (rows, 0, 2) — the rule ``ObsController`` follows
    for the scripted controller."""
    walls = view.walls
    if np.shape(walls)[-2] == 0 or not cfg.controller.sense_walls:
        return np.zeros((rows, 0, 2))
    return rows_of(walls, rows, 2, np.float64)


@lru_cache(maxsize=64)
def obs_layout_offsets(cfg) -> np.ndarray:
    """Start offsets (int64) of the robot observation fields the kernels decode, in the order
    ``guidance_obs_rows`` reads them (from ``observe.robot_layout``: no magic numbers)."""
    lay = robot_layout(cfg)
    names = ("self_speed", "self_in_formation", "prey_pos", "prey_vel", "formation_gaps",
             "obstacles", "others")
    return np.array([lay[k].start for k in names], dtype=np.int64)


_NO_LEARNER = np.zeros((1, 2))


class ObsController:
    """The fused controller (``guidance_obs_rows``) of one configuration, with everything that
    depends only on the configuration prepared once: what ``guidance.guidance_actions`` runs,
    and what the simulator keeps (no per-step parameter look-up)."""

    def __init__(self, cfg) -> None:
        self.prm, self.tracking, self.avoidance, self.offsets, self.grid = guidance_params(cfg)
        self.layout = obs_layout_offsets(cfg)
        self.k_obs, self.n_others = cfg.obs_obstacles, cfg.n_robots - 1
        self.length_scale = cfg.obs_length_scale
        walls = robot_layout(cfg).get("walls")
        self.obs_walls: slice | None = walls
        """The observation's ``walls`` field (``observe_walls`` in an arena), None without."""
        self.sense_walls = bool(cfg.controller.sense_walls)
        self._last: tuple = ()  # (the last new memory, its fields, its kernel rows)

    def _memory_rows(self, memory, rows: int) -> list[np.ndarray]:
        """``memory_rows(memory, rows)``; for the memory this controller returned last (what
        the simulator passes back every step, fields unchanged) its kernel rows as they are."""
        last = self._last
        if (last and memory is last[0] and last[2][0].shape[0] == rows
                and all(map(operator.is_, _memory_fields(memory), last[1]))):
            return last[2]
        return memory_rows(memory, rows)

    def __call__(self, obs: np.ndarray, memory, alpha_rows: np.ndarray,
                 residual: np.ndarray | None = None, command: np.ndarray | None = None,
                 walls: np.ndarray | None = None):
        """(actions float32 (..., 2), actions float64 on the unit disc (..., 2), new
        GuidanceMemory (...)) for observations ``obs`` (..., D) and ``alpha_rows`` (R,) rad
        float64, C-contiguous (R = the rows of the leading shape); a learner's action (..., 2),
        at most one of: ``residual`` (``robot_action='residual'``) or ``command``
        (``robot_action='shielded'``); the arena's ``walls`` (..., W, 2) m, which the shielded
        filter and the controller (``controller.sense_walls``) read: see
        ``guidance_obs_rows``. ``walls`` None: the observations' own ``walls`` field where they
        have one (``observe_walls`` in an arena; ``obs_walls``) — for the shielded filter, and
        for the controller under ``sense_walls`` — else none."""
        if residual is not None and command is not None:
            raise ValueError("give a residual or a command (robot_action='residual' or "
                             "'shielded'), not both")
        learner = residual if command is None else command
        action_mode = (ACTION_SCRIPTED if learner is None
                       else ACTION_RESIDUAL if command is None else ACTION_SHIELDED)
        lead = obs.shape[:-1]
        rows = alpha_rows.shape[0]
        flat = obs.reshape(rows, obs.shape[-1])
        if flat.dtype not in (np.float32, np.float64) or not flat.flags.c_contiguous:
            flat = np.ascontiguousarray(flat, dtype=np.float64)
        act, act64 = np.empty((rows, 2), np.float32), np.empty((rows, 2))
        out = new_memory_rows((rows,))
        res = (_NO_LEARNER if learner is None
               else np.ascontiguousarray(learner, dtype=np.float64).reshape(rows, 2))
        if walls is not None:
            wall_rows = np.ascontiguousarray(walls, dtype=np.float64).reshape(rows, -1, 2)
        elif self.obs_walls is not None and (self.sense_walls or command is not None):
            wall_rows = self.decode_walls(flat)
        else:
            wall_rows = np.empty((rows, 0, 2))
        threads.run_guidance_obs_rows(
            flat, self.layout, self.k_obs, self.n_others, self.length_scale,
            *self._memory_rows(memory, rows), alpha_rows, self.prm, self.tracking,
            self.avoidance, self.offsets, self.grid, res, action_mode, wall_rows, act, act64,
            *out)
        fields = [o.reshape(lead) for o in out]
        new = GuidanceMemory(*fields)
        self._last = (new, fields[1:], out[1:])  # MEMORY_FIELDS: every field but ``mode``
        return act.reshape(lead + (2,)), act64.reshape(lead + (2,)), new

    def decode_walls(self, flat: np.ndarray) -> np.ndarray:
        """(R, 4, 2) m float64: the ``walls`` field of observation rows ``flat`` (R, D) × L, as
        ``decode_obs`` and the kernel decode every length (float64(value) × L)."""
        assert self.obs_walls is not None
        return np.multiply(flat[:, self.obs_walls], self.length_scale,
                           dtype=np.float64).reshape(flat.shape[0], N_WALLS, 2)


@lru_cache(maxsize=64)
def obs_controller(cfg) -> ObsController:
    """The ``ObsController`` of ``cfg`` (cached: configurations are frozen)."""
    return ObsController(cfg)


def _alpha_rows(alpha: np.ndarray, lead: tuple[int, ...], rows: int) -> np.ndarray:
    return rows_of(np.broadcast_to(np.asarray(alpha, dtype=np.float64), lead), rows, 0,
                   np.float64)


def _run(view: LocalView, memory: GuidanceMemory, alpha: np.ndarray, cfg: HuntingConfig,
         apply_filter: bool) -> tuple[np.ndarray, GuidanceMemory]:
    lead = np.shape(view.speed)
    rows = math.prod(lead)
    prm, tracking, avoidance, offsets, grid = guidance_params(cfg)
    cmd = np.empty(lead + (2,))
    out = new_memory_rows(lead)
    fields = view_rows(view, rows)
    fields[-1] = _view_walls(view, rows, cfg)  # the walls the controller reads (sense_walls)
    guidance_view_rows(*fields, *memory_rows(memory, rows),
                       _alpha_rows(alpha, lead, rows), prm, tracking, avoidance, offsets,
                       grid, apply_filter, cmd.reshape(rows, 2),
                       *(o.reshape(rows) for o in out))
    return cmd, GuidanceMemory(*out)


def guidance_step(view: LocalView, memory: GuidanceMemory, alpha: np.ndarray,
                  cfg: HuntingConfig) -> tuple[np.ndarray, GuidanceMemory]:
    """One control step of the paper's controller for every robot in ``view``.

    ``alpha`` has the view's leading shape (deviation angle per robot, rad; it broadcasts).
    Returns the commanded velocity (..., 2) m/s in each robot's egocentric frame and the new
    memory: :func:`paper_command` passed through :func:`safety_filter`, in one pass. A view
    with walls (``LocalView.walls``: ``observe_walls`` in an arena) is read as the fused path
    reads the observation's: under ``controller.sense_walls``, by the formation law and as
    discs after the obstacles in the filter.
    """
    return _run(view, memory, alpha, cfg, True)


def paper_command(view: LocalView, memory: GuidanceMemory, alpha: np.ndarray,
                  cfg: HuntingConfig) -> tuple[np.ndarray, GuidanceMemory]:
    """The paper controller's velocity command (..., 2) m/s and new memory for every robot in
    ``view``, before its last safety layer (:func:`safety_filter`); the view's walls as
    :func:`guidance_step` reads them."""
    return _run(view, memory, alpha, cfg, False)


def safety_filter(view: LocalView, cmd: np.ndarray, cfg: HuntingConfig) -> np.ndarray:
    """The controller's last safety layer on velocity commands ``cmd`` (..., 2) m/s (egocentric,
    the view's leading shape): under the robust rule, the separation filter, which makes a
    contact impossible within one step. Each robot takes half of the remaining gap to each
    nearby robot as its budget — its velocity toward robot j may close at most
    (|Δp_j| − 2d − ε)/(2·dt), toward an obstacle at most (gap − d − ε)/dt, and toward the prey
    (``controller.keep_off_prey`` under enclosure capture) at most (gap − |v_p|·dt − ε)/dt —
    so a pair that both obey stays ≥ 2d apart whatever each one chose, and no robot reaches
    the prey within the step whatever the prey does. A command that obeys passes unchanged;
    others are projected onto the violated half-planes (cyclic projections, capped at vi,
    accepted within 1e-9 m/s), else the feasible candidate (headings every robust_step, 7
    speeds up to vi) nearest the command, or the least violating one. Where no command keeps
    off the prey as well as the robots and obstacles, the prey's bound is relaxed only as far
    as those rows force (the robot closes on the prey as little as they let it). The view's walls
    (``LocalView.walls``, under ``controller.sense_walls``) are discs after the obstacles: the
    velocity toward each wall closes at most (distance − d − ε)/dt. The other rules have no
    filter: ``cmd`` comes back as it is."""
    if cfg.controller.avoidance != "robust":
        return cmd
    lead = np.shape(view.speed)
    rows = math.prod(lead)
    prm, _, _, _, grid = guidance_params(cfg)
    out = np.empty(lead + (2,))
    separation_view_rows(rows_of(view.other_rel, rows, 2, np.float64),
                         rows_of(view.obstacle_rel, rows, 2, np.float64),
                         rows_of(view.obstacle_radius, rows, 1, np.float64),
                         _view_walls(view, rows, cfg),
                         rows_of(view.prey_rel, rows, 1, np.float64),
                         rows_of(view.prey_vel, rows, 1, np.float64),
                         rows_of(cmd, rows, 1, np.float64), prm, grid,
                         out.reshape(rows, 2))
    return out


def guidance_actions(obs: np.ndarray, memory: GuidanceMemory, alpha: np.ndarray,
                     cfg: HuntingConfig, residual: np.ndarray | None = None,
                     command: np.ndarray | None = None, walls: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray, GuidanceMemory]:
    """``guidance_step`` on robot observations ``obs`` (..., D) (float32 or float64, the layout
    of ``observe.robot_obs_layout``), fused with ``decode_obs`` and ``sim.velocity_to_action``:
    (actions float32 (..., 2), the same actions in float64 on the unit disc as the simulator
    steps them (..., 2), the new memory (...)).

    ``residual`` (..., 2), fractions of robot_speed (``robot_action='residual'``): added to
    :func:`paper_command` before :func:`safety_filter` — scaled back onto the unit disc,
    × robot_speed, the sum capped at robot_speed; a robot whose residual is exactly zero gets
    the controller's own action, bit for bit.

    ``command`` (..., 2), fractions of robot_speed (``robot_action='shielded'``; not with
    ``residual``): replaces :func:`paper_command` — scaled back onto the unit disc,
    × robot_speed — and goes through the robust rule's separation filter whatever
    ``cfg.controller.avoidance`` is (:func:`safety_filter` under the robust rule); an action
    the filter passes is returned as it was given (on the unit disc: the float64 actions are
    then bit for bit ``sim.clip_unit_disc`` of it, what a 'direct' action steps with). The paper
    controller is not run: the memory comes back unchanged with ``mode`` −1 (not driven by
    the controller). ``walls`` (..., W, 2) m (None = no walls): each robot's vector to the
    nearest point of each arena wall, egocentric (:func:`wall_vectors`), which the shielded
    filter keeps the robot off as it does obstacles, and which the controller reads as
    ``controller.sense_walls`` says (``guidance_obs_rows``). None: the observations' own
    ``walls`` field when they carry one (``observe_walls`` in an arena: what a policy over
    observations gets, so ``baselines.controllers.GuidancePolicy`` equals the built-in
    controller bit for bit), else none. The simulator gives the state-sensed ones only where
    the observation has no walls (``state_walls_read``)."""
    obs = np.asarray(obs)
    lead = obs.shape[:-1]
    return obs_controller(cfg)(obs, memory, _alpha_rows(alpha, lead, math.prod(lead)),
                               residual, command, walls)


def wall_vectors(robot_pos: np.ndarray, robot_heading: np.ndarray,
                 arena: tuple[float, float, float, float] | None) -> np.ndarray | None:
    """(..., 4, 2) m: each robot's vector from its centre to the nearest point of each wall of
    ``arena`` (x_min, y_min, x_max, y_max; the order x_min, x_max, y_min, y_max), in its
    egocentric frame, for ``robot_pos`` (..., 2) m and ``robot_heading`` (...) rad; None when
    there is no arena. The same compiled formula (``kernels.observe.wall_vector``) as the
    observation's ``walls`` field (``observe_walls``), which is this / obs_length_scale
    rounded once to float32. Where the observation has no walls, the shielded filter and the
    wall-sensing controller (``controller.sense_walls``) read them here, from the robot's own
    pose — what a range sensor gives a real robot."""
    if arena is None:
        return None
    lead = np.shape(robot_heading)
    rows = math.prod(lead)
    out = np.empty(lead + (N_WALLS, 2))
    wall_vector_rows(rows_of(robot_pos, rows, 1, np.float64),
                     rows_of(robot_heading, rows, 0, np.float64),
                     np.asarray(arena, dtype=np.float64), out.reshape(rows, N_WALLS, 2))
    return out


def state_walls_read(cfg: HuntingConfig, shielded: bool = False) -> bool:
    """Whether the simulator's controller reads the walls from the robots' poses
    (``wall_vectors``): in an arena whose robot observations have no ``walls`` field
    (``observe_walls`` off), by the shielded filter (``shielded``) or by the controller
    (``controller.sense_walls``). With the field the controller reads the observation's (the
    same vectors, float32-rounded: what a policy over observations gets)."""
    return (cfg.arena is not None and not observes_walls(cfg)
            and (shielded or bool(cfg.controller.sense_walls)))


def estimate_prey_turn_rate(view: LocalView, memory: GuidanceMemory, cfg: HuntingConfig
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The prey's turn rate over the last step (rad/s), from this view and the last one.

    Only the robot's own views are used (the controller stays decentralized). The aspect angle
    ψ = angle(prey_vel) − angle(prey_rel) does not depend on the robot's frame, so the last
    view's ψ (``memory.prey_aspect``) can be compared with this view. In this view's frame the
    robot moved (v·dt, 0) over the step (it moves along its heading at its speed) and the prey,
    turning at a constant rate (the world spreads its turn φ evenly: an exact arc), moved the
    chord vp·dt·sinc(φ/2) along angle(prey_vel) − φ/2. That gives the previous relative
    position rel' = rel − chord(φ) + (v·dt, 0), hence the LOS rotation over the step (the
    integral of eq 4's β̇), and the prey's heading change

        φ = angle(prey_vel) − angle(rel'(φ)) − ψ_prev,

    solved by fixed-point iteration (3 iterations from the last estimate: the chord is short
    next to the range, it contracts fast). Exact for the world's kinematics with directly set
    speed and heading (the defaults), up to float32 rounding of the observations; clipped to
    ±prey_turn_rate. The formation law then feeds forward the prey's mean velocity over the
    next step at that rate, vp·sinc(ωdt/2)·ê(θp + ωdt/2). Leading shape of ``view`` (memory
    alike). Returns (turn rate rad/s, 0 where there is no previous view of a moving prey; this
    view's ψ rad; seen int8).
    """
    lead = np.shape(view.speed)
    rows = math.prod(lead)
    prm = guidance_params(cfg)[0]
    rate, aspect, seen = np.empty(lead), np.empty(lead), np.empty(lead, np.int8)
    f = rows_of
    turn_rate_rows(f(view.speed, rows, 0, np.float64), f(view.prey_rel, rows, 1, np.float64),
                   f(view.prey_vel, rows, 1, np.float64),
                   f(memory.prey_aspect, rows, 0, np.float64),
                   f(memory.prey_turn_rate, rows, 0, np.float64),
                   f(memory.prey_seen, rows, 0, np.int8), prm, rate.reshape(rows),
                   aspect.reshape(rows), seen.reshape(rows))
    return rate, aspect, seen


def _closing(view: LocalView, cfg: HuntingConfig, ring_only: bool) -> np.ndarray:
    lead = np.shape(view.speed)
    rows = math.prod(lead)
    out = np.empty(lead, np.bool_)
    f = rows_of
    closing_rows(f(view.in_formation, rows, 0, np.bool_),
                 f(view.prey_rel, rows, 1, np.float64),
                 f(view.other_rel, rows, 2, np.float64),
                 f(view.other_in_formation, rows, 1, np.bool_),
                 f(view.other_lower, rows, 1, np.bool_), guidance_params(cfg)[0],
                 ring_only, out.reshape(rows))
    return out


def ring_closed(view: LocalView, cfg: HuntingConfig) -> np.ndarray:
    """Bool (the view's leading shape), from each robot's own view: every robot is in formation
    and every angular gap between the robots' bearings around the prey is below π − 30° — the
    prey is held inside their ring. With N < 3 no ring can hold a prey: true once in
    formation."""
    return _closing(view, cfg, True)


def closing_robots(view: LocalView, cfg: HuntingConfig) -> np.ndarray:
    """Bool (the view's leading shape): robots in the final phase of ``capture='contact'``,
    which close onto the prey (their formation target range l* drops from l0 to 0).

    Once the ring holds the prey (``ring_closed``), every robot closes if N robots fit around
    the prey at contact range (2(d + r_p) sin(π/N) ≥ 2d + δ); otherwise only the robot of
    lowest index closes (it knows it is: no other robot has a lower index) and the others keep
    the ring at l0, so the separation filter never has to stop the closing robots short of
    contact. Under ``capture='enclosure'`` no robot closes.
    """
    return _closing(view, cfg, False)


def _flatten(view: LocalView, rows: int) -> LocalView:
    """``view`` with its leading axes flattened to ``rows``."""
    return LocalView(**{name: rows_of(getattr(view, name), rows, tail, dt)
                        for name, tail, dt in VIEW_FIELDS})
