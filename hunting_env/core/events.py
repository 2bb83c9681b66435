"""Events and metrics: formation mode, time to l0, containment and enclosure, the formation test,
contact capture, collisions, separation, obstacle clearance and path length.

Every event is found on the paths the bodies swept during the step (``world.StepPaths``: within
each sub-step segment every body moves at constant velocity) and carries its exact time within
the step, not the step's end: entering l0, robot–prey contact, robot–robot, robot–obstacle and
robot–wall contact onsets (a pass that touches and leaves within one step counts), the start
and end of a containment and of a formation run. Distances to a threshold are quadratics in
time, and so are the angular gaps crossing a threshold (two robots' directions from the prey at
angle φ: cross(R(φ) a_i, a_j) = 0); the tests are evaluated once between consecutive
closed-form roots, which gives their exact switching times (``kernels/events.update_events``).

**Capture by enclosure** (``capture="enclosure"``, v2: *trapped and held*). With vi, vp the
robots' and the prey's top speeds, λ = vi / vp, r_c = robot_radius + prey_radius and the band
R_b = ``enclose_band`` × l0:

- *guards*: the robots within R_b of the prey (a robot farther away is ignored: no veto);
- *barriers*: arena walls and obstacles block the escape bearings whose ray meets them (the
  prey's disc touching them) within R_b;
- *closed*: the guards' bearings and the blocked intervals leave no uncovered angular gap
  ≥ π − ``enclose_gap_margin`` (with robots only: the prey inside the guards' convex hull);
- *guarded*: for every escape heading u (``enclose_escape_headings`` evenly spaced, plus every
  gap's bisector) that no barrier blocks, some guard reaches a point of the prey's straight
  run at vp no later than the prey, before the run crosses the fence between the two elements
  that bracket u: min over s ∈ [0, s_exit] of |p + s u − p_k| − r_c − λ s ≤ 0 — the
  dominance-region (Apollonius-circle) condition of the faster-evader encirclement literature
  (for vp > vi: neighbouring Apollonius discs overlap across every gap), made local to the ring;
- *trapped* = closed and guarded; the *hold* starts when trapped becomes true, its *founders*
  are the guards then; it breaks when trapped fails or a founder leaves the band (joining robots
  are welcome). Held for H = max(``enclose_hold_time``, 2 R_b / vp)
  (``HuntingConfig.hold_time_required``) = enclosed: the episode terminates on the step the
  hold completes, ``time_to_enclose`` is the hold's start. A founder that does not move stays
  within R_b of a prey running straight at vp for at most 2 R_b / vp < H, so no motionless ring
  holds a straight prey.

The trap is tested at every sub-step boundary of the swept paths (the resolved end replacing the
last) and a switch within a segment is timed by bisection to 1e-12 of the segment; a trap that
starts and ends within one segment is missed. The metric names stay v1's (``contained_now``,
``contained_since``, ``longest_contained``: now "held"). The paper's geometric goal — every robot
on the l0 circle, uniform spacing (ε_r, ε_g) — is the *formation test*, with exact switching
times, reported as ``time_to_formation`` and the formation errors, not used for capture.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import threads
from .config import HuntingConfig
from .kernels.contacts import exact_obstacle_onset, surface_contacts
from .kernels.ring import latch_formation, ring_batch
from .kernels.trap import trap_batch
from .rewards import PREY_TERMS, ROBOT_TERMS, prey_weights, robot_weights
from .state import Metrics, WorldState
from .world import StepPaths


@dataclass
class StepEvents:
    """What happened in one step, per world (B,) or per robot (B, N)."""

    range_before: np.ndarray
    """(B, N) m: robot–prey range before the step."""
    range_after: np.ndarray
    """(B, N) m."""
    robot_onsets: np.ndarray
    """(B, N) int: new robot–robot contacts this robot is part of."""
    obstacle_onsets: np.ndarray
    """(B, N) int: new obstacle contacts."""
    enclosed: np.ndarray
    """(B,) bool: the containment became held this step (time_to_enclose just set)."""
    contact_time: np.ndarray
    """(B, N) s: when this robot first touched the prey this step (NaN: it did not)."""
    first_contact: np.ndarray
    """(B,) bool: the first contact capture of the episode happened this step."""
    robot_terms: np.ndarray
    """(B, N, 7) reward terms, rewards.ROBOT_TERMS order."""
    prey_terms: np.ndarray
    """(B, 3) prey reward terms, rewards.PREY_TERMS order."""
    robot_reward: np.ndarray
    """(B, N): each robot's reward, its terms added in their order (``rewards.reward_sum``)."""
    prey_reward: np.ndarray
    """(B,): the prey's reward, likewise."""

    @property
    def contact(self) -> np.ndarray:
        """(B, N) bool: this robot touched the prey this step."""
        return ~np.isnan(self.contact_time)


def _ring_args(cfg: HuntingConfig) -> tuple[float, float, float, float, float]:
    """(l0, band radius m, gap limit rad, ε_r, ε_g) as the kernels take them."""
    l0 = cfg.formation_radius
    return (l0, cfg.enclose_band * l0, np.pi - cfg.enclose_gap_margin, cfg.enclose_radius_tol,
            cfg.enclose_gap_tol)


def _arena(cfg: HuntingConfig) -> np.ndarray:
    """The arena walls (x_min, y_min, x_max, y_max) m as the kernels take them (zeros: none)."""
    return np.zeros(4) if cfg.arena is None else np.asarray(cfg.arena, dtype=float)


def ring_tests(state: WorldState, cfg: HuntingConfig) -> dict[str, np.ndarray]:
    """The ring around the prey now, per world (B,): ``contained`` (trapped: the capture test's
    instantaneous part, see the module docstring), ``guards`` (robots within the band),
    ``formed`` (the formation test), ``formation_radius_error`` (m) and
    ``formation_gap_error`` (rad)."""
    b = state.batch_size
    out = {"contained": np.empty(b, bool), "guards": np.empty(b, np.int64),
           "formed": np.empty(b, bool), "formation_radius_error": np.empty(b),
           "formation_gap_error": np.empty(b)}
    l0, band_r, gap_lim, eps_r, eps_g = _ring_args(cfg)
    trap_batch(state.robot_pos, state.prey_pos, state.obstacle_pos, state.obstacle_radius,
               _arena(cfg), cfg.arena is not None, cfg.prey_radius, band_r, gap_lim,
               cfg.robot_speed / cfg.prey_speed, cfg.robot_radius + cfg.prey_radius,
               cfg.enclose_escape_headings, out["contained"], out["guards"])
    ring_batch(state.robot_pos, state.prey_pos, l0, eps_r, eps_g, out["formed"],
               out["formation_radius_error"], out["formation_gap_error"])
    return out


def enclosure_condition(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """(B,) bool: the prey is trapped now (closed and guarded, see the module docstring) — the
    condition a hold needs; enclosure needs it held for ``cfg.hold_time_required``."""
    return ring_tests(state, cfg)["contained"]


def formation_condition(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """(B,) bool: the paper's geometric goal holds now: every |ρ_i − l0| ≤ ε_r and every gap
    within ε_g of 2π/N (N ≥ 3)."""
    return ring_tests(state, cfg)["formed"]


def update_formation(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Latch formation mode at r ≤ l0; release it beyond formation_exit_factor·l0. Returns the
    ranges (B, N) m."""
    r = np.empty(state.robot_pos.shape[:2])
    latch_formation(state.robot_pos, state.prey_pos, state.in_formation, cfg.formation_radius,
                    cfg.formation_exit_factor, r)
    return r


def update_metrics(state: WorldState, metrics: Metrics, paths: StepPaths,
                   range_before: np.ndarray, cfg: HuntingConfig,
                   weights: tuple[np.ndarray, np.ndarray] | None = None) -> StepEvents:
    """Fold one step (``paths``, then the resolved ``state``) into ``metrics`` (in place) and
    return its events.

    Formation latch (also when r ≤ l0 only within the step) and time to l0; minimum separation
    (centre distance on the paths, contact below 2d) and contact onsets; minimum obstacle
    clearance (centre to surface, contact below d) and onsets; path lengths; first robot–prey
    contact (≤ d + prey_radius); robot–wall, prey–obstacle and prey–wall contact onsets (the
    sweep's exact times); the capture hold (trapped, held for hold_time_required: the
    enclosure), its streaks; the formation test; the reward terms (``weights`` =
    (robot_weights(cfg), prey_weights(cfg)), computed if None). All times exact.
    """
    if weights is None:
        weights = (robot_weights(cfg), prey_weights(cfg))
    b, n = state.robot_pos.shape[:2]
    ev = StepEvents(range_before, np.empty((b, n)), np.empty((b, n), np.int64),
                    np.empty((b, n), np.int64), np.empty(b, bool), np.empty((b, n)),
                    np.empty(b, bool), np.empty((b, n, len(ROBOT_TERMS))),
                    np.empty((b, len(PREY_TERMS))), np.empty((b, n)), np.empty(b))
    mt = metrics
    l0, band_r, gap_lim, eps_r, eps_g = _ring_args(cfg)
    first_onset, t_before = _surface_contacts(state, mt, paths, cfg)
    threads.run_update_events(
        paths.robot_path, paths.prey_path, state.robot_pos, state.prey_pos,
        state.obstacle_pos, state.obstacle_radius, state.in_formation, state.time,
        paths.robot_step_length, paths.prey_step_length, cfg.dt,
        l0, cfg.formation_exit_factor, cfg.robot_radius, cfg.prey_radius, band_r, gap_lim,
        eps_r, eps_g, cfg.enclose_hold_time, cfg.hold_time_required,
        cfg.robot_speed / cfg.prey_speed, cfg.enclose_escape_headings, _arena(cfg),
        cfg.arena is not None, mt.min_separation, mt.min_obstacle_clearance, mt.robot_collisions,
        mt.obstacle_collisions, mt.path_length, mt.prey_path_length, mt.time_to_l0,
        mt.contained_now, mt.contained_since, mt.longest_contained, mt.time_to_enclose,
        mt.hold_founders, mt.formed_now, mt.formed_since, mt.time_to_formation,
        mt.formation_radius_error,
        mt.formation_gap_error, mt.time_to_contact, mt.time_to_robot_collision,
        mt.time_to_obstacle_collision, mt.robot_contact, mt.obstacle_contact,
        range_before, weights[0], weights[1],
        ev.range_after, ev.robot_onsets, ev.obstacle_onsets, ev.enclosed, ev.contact_time,
        ev.first_contact, ev.robot_terms, ev.prey_terms, ev.robot_reward, ev.prey_reward)
    exact_obstacle_onset(t_before, mt.time_to_obstacle_collision, first_onset, state.time,
                         cfg.dt)
    return ev


def _surface_contacts(state: WorldState, mt: Metrics, paths: StepPaths, cfg: HuntingConfig
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Fold the sweep's contact log (``paths.robot_touch``, ``paths.prey_touch``: exact
    times) into ``mt`` before the event pass: prey–obstacle, prey–wall and robot–wall onsets
    and their first times. Returns (the exact time of this step's first robot–obstacle onset,
    s after the step's start, inf if none; ``time_to_obstacle_collision`` before the step),
    both (B,), for ``kernels.contacts.exact_obstacle_onset`` after the event pass."""
    b = state.batch_size
    first, before = np.empty(b), np.empty(b)
    arena = np.zeros(4) if cfg.arena is None else np.asarray(cfg.arena, dtype=float)
    surface_contacts(state.prey_pos, state.obstacle_pos, state.obstacle_radius,
                     cfg.prey_radius, arena, cfg.arena is not None, state.time, cfg.dt,
                     paths.prey_touch, mt.prey_surface_contact, mt.prey_obstacle_collisions,
                     mt.time_to_prey_obstacle_collision, mt.prey_wall_collisions,
                     mt.time_to_prey_wall_collision, state.robot_pos, cfg.robot_radius,
                     paths.robot_touch, mt.obstacle_contact, mt.time_to_obstacle_collision,
                     mt.wall_contact, mt.wall_collisions, mt.time_to_wall_collision, first,
                     before)
    return first, before
