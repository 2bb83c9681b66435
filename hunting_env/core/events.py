"""Events and metrics: formation mode, time to l0, enclosure (spec §5), contact capture,
collisions, separation, obstacle clearance and path length."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._kernels import enclosure_batch, latch_formation, update_events
from .config import HuntingConfig
from .rewards import PREY_TERMS, ROBOT_TERMS, prey_weights, robot_weights
from .state import Metrics, WorldState
from .world import Contacts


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
    """(B,) bool: the enclosure became held this step (time_to_enclose just set)."""
    contact: np.ndarray
    """(B, N) bool: this robot touched the prey this step."""
    first_contact: np.ndarray
    """(B,) bool: the first contact capture of the episode happened this step."""
    robot_terms: np.ndarray
    """(B, N, 7) reward terms, rewards.ROBOT_TERMS order."""
    prey_terms: np.ndarray
    """(B, 3) prey reward terms, rewards.PREY_TERMS order."""


def enclosure_condition(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """(B,) bool: every robot in formation, max|ρi − l0| ≤ ε_r and every gap within ε_g of
    2π/N (spec §5). Never true for N < 3 (the prey cannot be inside their hull)."""
    out = np.zeros(state.batch_size, dtype=bool)
    enclosure_batch(state.robot_pos, state.prey_pos, state.in_formation,
                    cfg.formation_radius, cfg.enclose_radius_tol, cfg.enclose_gap_tol, out)
    return out


def update_formation(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Latch formation mode at r ≤ l0; release it beyond formation_exit_factor·l0. Returns the
    ranges (B, N) m."""
    r = np.empty(state.robot_pos.shape[:2])
    latch_formation(state.robot_pos, state.prey_pos, state.in_formation, cfg.formation_radius,
                    cfg.formation_exit_factor, r)
    return r


def update_metrics(state: WorldState, metrics: Metrics, contacts: Contacts,
                   range_before: np.ndarray, cfg: HuntingConfig,
                   weights: tuple[np.ndarray, np.ndarray] | None = None) -> StepEvents:
    """Fold one step into ``metrics`` (in place) and return its events.

    Formation latch and time to l0; minimum separation (centre distance, contact below 2d)
    and contact onsets; minimum obstacle clearance (centre to surface, contact below d) and
    onsets; path lengths; first robot–prey contact (≤ d + prey_radius); the enclosure
    condition, its consecutive steps, and the time it first held for enclose_hold_time; the
    reward terms (``weights`` = (robot_weights(cfg), prey_weights(cfg)), computed if None).
    """
    if weights is None:
        weights = (robot_weights(cfg), prey_weights(cfg))
    b, n = state.robot_pos.shape[:2]
    ev = StepEvents(range_before, np.empty((b, n)), np.empty((b, n), np.int64),
                    np.empty((b, n), np.int64), np.empty(b, bool), np.empty((b, n), bool),
                    np.empty(b, bool), np.empty((b, n, len(ROBOT_TERMS))),
                    np.empty((b, len(PREY_TERMS))))
    mt = metrics
    update_events(
        state.robot_pos, state.prey_pos, state.in_formation, state.time,
        contacts.pair_distance, contacts.obstacle_gap, contacts.prey_distance,
        contacts.robot_step_length, contacts.prey_step_length,
        cfg.formation_radius, cfg.formation_exit_factor, cfg.robot_radius, cfg.prey_radius,
        cfg.enclose_radius_tol, cfg.enclose_gap_tol, cfg.hold_steps, cfg.dt,
        mt.min_separation, mt.min_obstacle_clearance, mt.robot_collisions,
        mt.obstacle_collisions, mt.path_length, mt.prey_path_length, mt.time_to_l0,
        mt.enclosed_now, mt.enclosed_steps, mt.time_to_enclose, mt.time_to_contact,
        mt.robot_contact, mt.obstacle_contact, range_before, weights[0], weights[1],
        ev.range_after, ev.robot_onsets, ev.obstacle_onsets, ev.enclosed, ev.contact,
        ev.first_contact, ev.robot_terms, ev.prey_terms)
    return ev
