"""Events and metrics: formation mode, time to l0, enclosure (spec §5), contact capture,
collisions, separation, obstacle clearance and path length."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import HuntingConfig
from .geometry import TWO_PI, angle_of, angular_gaps, norm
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


def enclosure_condition(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """(B,) bool: every robot in formation, max|ρi − l0| ≤ ε_r and every gap within ε_g of
    2π/N (spec §5). Never true for N < 3 (the prey cannot be inside their hull)."""
    n = state.n_robots
    if n < 3:
        return np.zeros(state.batch_size, dtype=bool)
    offset = state.robot_pos - state.prey_pos[:, None, :]
    rho = norm(offset)
    g_plus, _ = angular_gaps(angle_of(offset), np.ones_like(rho, dtype=bool))
    return (state.in_formation.all(axis=1)
            & (np.abs(rho - cfg.formation_radius).max(axis=1) <= cfg.enclose_radius_tol)
            & (np.abs(g_plus - TWO_PI / n).max(axis=1) <= cfg.enclose_gap_tol))


def update_formation(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Latch formation mode at r ≤ l0; release it beyond formation_exit_factor·l0. Returns the
    ranges (B, N) m."""
    r = norm(state.prey_pos[:, None, :] - state.robot_pos)
    l0 = cfg.formation_radius
    state.in_formation = (state.in_formation | (r <= l0)) & (r <= cfg.formation_exit_factor * l0)
    return r


def update_metrics(state: WorldState, metrics: Metrics, contacts: Contacts,
                   range_before: np.ndarray, cfg: HuntingConfig) -> StepEvents:
    """Fold one step into ``metrics`` (in place) and return its events."""
    d = cfg.robot_radius
    r = update_formation(state, cfg)
    t = state.time
    reached = (r <= cfg.formation_radius) & np.isnan(metrics.time_to_l0)
    metrics.time_to_l0[reached] = np.broadcast_to(t[:, None], r.shape)[reached]

    pair = contacts.pair_distance
    metrics.min_separation = np.minimum(metrics.min_separation, pair.min(axis=(1, 2)))
    touching = pair < 2 * d
    new_pairs = touching & ~metrics.robot_contact
    metrics.robot_contact = touching
    robot_onsets = new_pairs.sum(axis=2)
    metrics.robot_collisions += robot_onsets.sum(axis=1) // 2

    gap = contacts.obstacle_gap
    if gap.shape[2]:
        metrics.min_obstacle_clearance = np.minimum(metrics.min_obstacle_clearance,
                                                    gap.min(axis=(1, 2)))
        hit = gap < d
        obstacle_onsets = (hit & ~metrics.obstacle_contact).sum(axis=2)
        metrics.obstacle_contact = hit
        metrics.obstacle_collisions += obstacle_onsets.sum(axis=1)
    else:
        obstacle_onsets = np.zeros_like(robot_onsets)

    metrics.path_length += contacts.robot_step_length
    metrics.prey_path_length += contacts.prey_step_length

    contact = contacts.prey_distance <= d + cfg.prey_radius
    first_contact = contact.any(axis=1) & np.isnan(metrics.time_to_contact)
    metrics.time_to_contact[first_contact] = t[first_contact]

    now = enclosure_condition(state, cfg)
    metrics.enclosed_now = now
    metrics.enclosed_steps = np.where(now, metrics.enclosed_steps + 1, 0)
    held = (metrics.enclosed_steps >= cfg.hold_steps) & np.isnan(metrics.time_to_enclose)
    metrics.time_to_enclose[held] = t[held] - (cfg.hold_steps - 1) * cfg.dt
    return StepEvents(range_before, r, robot_onsets, obstacle_onsets, held, contact,
                      first_contact)
