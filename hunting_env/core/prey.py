"""Scripted prey models (spec §6), batched, deterministic given the state.

Non-accelerating ('straight'), accelerating ('sinusoid', 'turn'), smart ('apollonius',
'repulsive', 'gap') and hard ('jink', 'breakout': beyond the paper, to make an evaluation that
separates controllers). Every model returns a desired heading; the world limits the turn rate.
Models other than Apollonius (which accounts for obstacles and walls in its run lengths) are
deflected around obstacles (inflated by prey radius + PREY_MARGIN) by the same collision-cone
rule the robots use. With ``prey_avoid_surfaces`` (v2's default) every model's heading then
passes one safety layer (``kernels/prey.py``'s ``_keep_off_surfaces``): a heading whose path
would bring the prey's disc onto an obstacle it observes (its ``obs_obstacles`` nearest) or an
arena wall within the step and the look-ahead ``avoid_lookahead`` becomes the nearest reachable
heading that does not — a free heading is never changed. With ``prey_avoid_robots`` (v2's
default) the same layer keeps the prey off the robots too: each robot moving on at its
velocity, over this step and the shorter look-ahead ``robot_lookahead`` (the surfaces first:
where no turn is free of both, the one free of the surfaces that meets a robot last). No
model draws random numbers: each is a function of the world state (positions, velocities,
formation flags, time), so a prey rebuilt from its observation
(``baselines.controllers.ScriptedPrey``) follows it too.

The models are compiled (``kernels/prey.py``, one world per iteration), proven equal — bit for
bit with the same C library — to the NumPy implementation they replaced by
tests/test_compiled_equivalence.py (with the layer off); ``PreyHeadings`` runs them (through
``threads``: chunked when threads are on). The kernels never call back here
(``tests/test_layout.py``). The functions below other than ``prey_heading_command`` give one
model's heading before the obstacle deflection and the safety layer (not wrapped), for any
configuration.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import threads
from .config import HuntingConfig
from .kernels.prey import (
    BREAKOUT_LEAD,
    JINK_AMPLITUDE,
    PREY_CODES,
    PREY_MARGIN,
    avoid_lookahead,
    prey_params,
    robot_lookahead,
)
from .state import WorldState

__all__ = ["BREAKOUT_LEAD", "JINK_AMPLITUDE", "PREY_MARGIN", "apollonius_heading",
           "avoid_lookahead", "breakout_heading", "gap_heading", "jink_heading",
           "prey_heading_command", "repulsive_heading", "robot_lookahead"]


class PreyHeadings:
    """The compiled scripted prey of one configuration, its parameters prepared once (what
    ``prey.prey_heading_command`` runs, and what the simulator keeps)."""

    def __init__(self, cfg) -> None:
        self.prm, self.code, self.arena, self.has_arena, self.n_cand = prey_params(cfg)

    def __call__(self, state, model: str | None = None, raw: bool = False) -> np.ndarray:
        """Desired prey heading (B,) rad of ``model`` (a PREY_CODES name; None = the
        configuration's), ``raw`` = before the obstacle deflection and the surface-avoidance
        layer, and not wrapped."""
        code = self.code if model is None else PREY_CODES[model]
        out = np.empty(state.prey_pos.shape[0])
        f = np.ascontiguousarray
        threads.run_prey_heading_batch(
            f(state.prey_pos, dtype=float), f(state.prey_heading, dtype=float),
            f(state.prey_speed, dtype=float), f(state.prey_heading0, dtype=float),
            f(state.time, dtype=float), f(state.robot_pos, dtype=float),
            f(state.robot_heading, dtype=float), f(state.robot_speed, dtype=float),
            f(state.in_formation, dtype=np.bool_), f(state.obstacle_pos, dtype=float),
            f(state.obstacle_radius, dtype=float), self.prm, code, self.arena, self.has_arena,
            self.n_cand, raw, out)
        return out


@lru_cache(maxsize=64)
def prey_headings(cfg) -> PreyHeadings:
    """The ``PreyHeadings`` of ``cfg`` (cached: configurations are frozen)."""
    return PreyHeadings(cfg)


def prey_heading_state(state, cfg, model: str | None = None, raw: bool = False) -> np.ndarray:
    """``prey_heading_command`` on a WorldState: desired prey heading (B,) rad, of ``model``
    (a PREY_CODES name; None = ``cfg.prey``), ``raw`` = before the obstacle deflection and not
    wrapped."""
    return prey_headings(cfg)(state, model, raw)


def prey_heading_command(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Desired prey heading (B,) rad, wrapped, for the configured scripted model.

    The world turns the prey to this heading by the end of the step (within the turn-rate
    limit), so the time-varying laws are evaluated at the step's end, t + dt: then θp(t) follows
    θ0 + A sin(Ωt) or θ0 + ωt at every step instead of lagging one step behind.
    """
    return prey_heading_state(state, cfg)


def apollonius_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Head where the prey gets farthest before any robot can reach it (spec §6).

    With γ = vp/vi, robot j's Apollonius disc has centre c_j = (p_p − γ² p_j)/(1 − γ²) and
    radius ρ_j = γ|p_p − p_j|/(1 − γ²); along heading u the prey leaves it after
    s_j = −w·u + sqrt((w·u)² − |w|² + ρ_j²), w = p_p − c_j. The prey takes the candidate
    heading (``apollonius_headings`` of them from its current one, "keep going" included)
    maximising min_j s_j, also capped by the arena walls and the obstacles. A prey at least as
    fast as the robots has no discs: it runs like the repulsive one.
    """
    return prey_heading_state(state, cfg, "apollonius", raw=True)


def repulsive_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """θp = direction of Σ_j (p_p − p_j)/|p_p − p_j|³."""
    return prey_heading_state(state, cfg, "repulsive", raw=True)


def gap_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """The bisector of the largest angular gap between the robots' bearings from the prey."""
    return prey_heading_state(state, cfg, "gap", raw=True)


def jink_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """The gap prey jinking at its turn limit: θ_cmd = θ_gap + s(t)·A, where θ_gap is the gap
    prey's heading, A = JINK_AMPLITUDE and s(t) = +1 for (t mod T) < T/2, else −1, with
    T = 4A/ω_max (ω_max = prey_turn_rate). Half a period is exactly the time to swing from
    θ_gap − A to θ_gap + A at ω_max, so the heading sweeps a triangle wave about the gap
    bisector at the turn limit (T = 4/3 s at 90°/s) — inside a ring, the manoeuvre that left
    the v0 formation law a step behind. t is the end of the step (see
    ``prey_heading_command``)."""
    return prey_heading_state(state, cfg, "jink", raw=True)


def breakout_heading(state: WorldState, cfg: HuntingConfig) -> np.ndarray:
    """Break through the ring before it closes: flee the robots that are still on their way.

    Robots already in formation move with the prey whatever it does (the formation law feeds
    its velocity forward), so the prey ignores them and heads for the bisector of the widest
    angular gap between the robots not yet in formation, each seen where it will be: its
    relative position extrapolated by its relative velocity over BREAKOUT_LEAD of its time to
    arrive, w_j = (p_j − p_p) + k·(|p_j − p_p|/vi)·(v_j − v_p). With one such robot it runs
    straight away from it, so the last robot must win a tail chase through the ring at
    vi − vp. Once every robot is in formation it is the gap prey (widest gap between all).
    """
    return prey_heading_state(state, cfg, "breakout", raw=True)

