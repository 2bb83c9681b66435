"""A strong scripted prey from pursuit–evasion theory: run where the team's interception comes last.

``InterceptionPrey(cfg)`` (or ``make_strong_prey(cfg)``, the factory a registry can hold) is an
SB3-style predictor over the prey's own observation (``hunting_env.core.observe.prey_obs_layout``)::

    prey = InterceptionPrey(cfg)
    action, state = prey.predict(obs)            # obs (B, Dp) or (Dp,) -> (B, 2) or (2,) float32
    batch = run_episodes(cfg, 300, 7000, prey_policy=prey)

It uses nothing but the observation (robots' egocentric positions, obstacles, wall distances)
and the configuration's constants (speeds, radii, turn-rate limit, the formation radius l0 the
capture rule's ring size comes from). Everything is vectorised in NumPy over the rows. The
action is a unit vector in the prey's frame — the direction to turn toward at full speed —
decoded by the world exactly as every prey action is (``hunting_env.core.sim.prey_command``:
direction = turn, length = speed fraction; the world turns at most ``prey_turn_rate · dt`` per
step).

See :class:`InterceptionPrey` for the idea and its sources, and
``benchmarks/strong_prey_check.py`` for the measurement against every built-in prey and
scripted controller (paired seeds): at vp/vi = 0.9 it is enclosed by the deviated-pursuit
controllers in about 21 % of random episodes where every built-in prey is enclosed in all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hunting_env.core.config import HuntingConfig
from hunting_env.core.geometry import angle_of, wrap_angle
from hunting_env.core.observe import OBSTACLE_FEATURES, obs_size, prey_obs_layout
from hunting_env.core.prey import PREY_MARGIN

from .controllers import as_bool_rows, split_obs

__all__ = ["InterceptionMemory", "InterceptionPrey", "make_strong_prey", "ring_needs"]

ACTION_DTYPE = np.float32
_TINY = 1e-9
_CHUNK = 64
"""Rows planned together (speed only: every row is planned on its own)."""


@dataclass
class InterceptionMemory:
    """Per row, what :class:`InterceptionPrey` keeps between calls (only for arena walls: the
    observation gives the walls in world axes but everything else in the prey's frame, so the
    prey recovers its world heading from how its wall distances moved during the last step)."""

    walls: np.ndarray
    """(R, 4) m: the last observation's wall distances (x − x_min, x_max − x, y − y_min,
    y_max − y)."""
    turn: np.ndarray
    """(R,) rad: the turn the world made on the last step (the last action's direction
    clipped to ±prey_turn_rate·dt)."""
    valid: np.ndarray
    """(R,) bool: ``walls`` and ``turn`` come from a previous step of the same episode."""

    @classmethod
    def fresh(cls, rows: int) -> InterceptionMemory:
        return cls(np.zeros((rows, 4)), np.zeros(rows), np.zeros(rows, dtype=bool))


class InterceptionPrey:
    """Run for the heading along which the team needs longest to bring enough robots to the prey.

    **Idea.** For each candidate heading u (``headings`` evenly spaced offsets from the current
    heading, "keep going" first) the prey predicts its own path — the exact path the world gives
    it under that command: an arc at the turn-rate limit ω (radius vp/ω) until it faces u, then
    straight at vp, cut where it meets an obstacle or a wall — and for every robot k the
    earliest time t_k(u) at which robot k, running straight at its top speed vi from where it is
    now, can be at contact distance r_c = robot_radius + prey_radius of the prey on that path.
    A ring traps the prey only when at least m robots hold it (the capture rule, docs/capture.md),
    so the prey maximises the m-th smallest of the t_k(u) — the time at which the m-th robot can
    be there: it runs for the gap the ring closes last, ignoring robots that are already close
    (they cannot be shaken off by a slower prey and cannot trap it alone) and fleeing the ones
    the ring still waits for. It re-plans every step.

    m (``needed``) is the fewest robots a regular ring at l0 traps in open space: the smallest
    m ≥ 3 for which the capture rule's "guarded" test holds on the gap bisector of a regular
    m-gon of radius l0, l0 sin(π/m) − r_c ≤ λ l0 cos(π/m) with λ = vi/vp, capped at n_robots
    (default speeds, vp = 2: m = 3; vp = 2.7: m = 4; a prey the rule says no N-ring can hold in
    open space plays for the last robot, m = N).

    **Sources.**

    - Time-to-reach and the dominance region: a pursuer at speed vi reaches a point x at time
      |x − p_k|/vi (instant turns: the robots' default infinite gains make that exact), the
      evader at |x − p|/vp; the points the evader reaches first form its Apollonius region —
      R. Isaacs, *Differential Games* (1965); for many pursuers the evader's dominance region
      is the intersection of the Apollonius discs and its best play is to run for the point
      of that region it reaches last: A. Von Moll, D. Casbeer, E. Garcia, D. Milutinović,
      *The multi-pursuer single-evader game* (J. Intell. Robot. Syst., 2019); M. Dorothy,
      D. Maity, D. Shishika, A. Von Moll, *One Apollonius Circle is Enough for Many
      Pursuit-Evasion Games* (arXiv:2111.09205). t_k(u) is that construction along a ray (the
      built-in ``apollonius`` prey is the case m = 1, without turning or contact distance).
    - Capture needs several pursuers at once (k-capture): S. D. Bopardikar, S. Suri,
      *k-Capture in Multiagent Pursuit Evasion* (arXiv:1108.1561) — so the evader's value is
      the k-th arrival, not the first. Here k = m from the capture rule's own guarded test.
    - Closed form along the straight part (the same algebra as the rule's "guarded" test,
      docs/capture.md step 4): with d = p_k − Q (Q the arc's end, reached after τ s),
      a = d·u, c0 = r_c + vi τ, λ = vi/vp, robot k is at contact at run length s where
      |s u − d| = c0 + λ s, i.e. (1 − λ²) s² − 2 (a + λ c0) s + |d|² − c0² = 0: for λ > 1 the
      one positive root, for λ = 1 s = (|d|² − c0²) / (2 (a + c0)) when a + c0 > 0, for λ < 1
      the smaller root when real and a + λ c0 > 0, else never.
    - The turn-rate limit: the prey's own path includes the turn (a Dubins-like
      turn-then-straight path, L. E. Dubins, Amer. J. Math. 79, 1957): a robot that reaches
      the arc's end within τ catches the prey while it turns, so a heading behind the prey
      costs the ~1–2 s of turning during which the robots close in. This is also the
      commitment: the current heading has no turning cost, so the prey switches to another
      gap only when that one is better by what the turn costs — no dithering, and no tuned
      hysteresis constant.
    - Barriers: a straight part that meets an obstacle (inflated by prey_radius + PREY_MARGIN,
      as the built-in prey) or an arena wall is cut there at length L; the prey is taken to be
      stuck at the cut, so a robot that cannot intercept it before reaches it when it reaches
      the cut point. A run into a wall or an obstacle is worth only what it reaches.

    **What it does not use:** the robots' velocities and formation flags (a worst case: any
    robot may turn at once toward any point), time, the world frame. Walls are in world axes in
    the observation: the prey recovers its world heading from the change of its wall distances
    over the last step (the chord of the arc the world moved it along) plus half the turn it
    made; on an episode's first step, or in a row where it did not move, walls are ignored.

    **Known weak cells** (``benchmarks/strong_prey_check.py``, seeds 7000–7299): in ``chase-fast``
    against pure pursuit and collision course it survives 1.2–1.9 s less than the ``straight``
    prey (the team starts behind, so running straight on is already close to the best run,
    and the turn that puts the last robot astern costs more against pursuers aiming at the
    prey than the worst case says); at vp = 2 the ``repulsive`` prey escapes 2/300 episodes by
    being pushed into orbiting an obstacle, the strong prey none (it survives 3–4 s longer).

    Args:
        config: the env's ``HuntingConfig`` (observation layout, speeds, radii, turn rate,
            formation radius l0).
        headings: number of candidate headings (evenly spaced; default the capture rule's
            ``enclose_escape_headings``, 72: 5° apart).
        needed: m, the robots the ring needs (default: from the capture rule, above).
    """

    def __init__(self, config: HuntingConfig | None = None, *, headings: int | None = None,
                 needed: int | None = None) -> None:
        cfg = config if config is not None else HuntingConfig()
        if not isinstance(cfg, HuntingConfig):
            raise TypeError(f"config must be a HuntingConfig or None, got {type(cfg).__name__}")
        m = cfg.enclose_escape_headings if headings is None else headings
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 4:
            raise ValueError(f"headings={headings!r} is invalid: allowed an integer >= 4")
        k = ring_needs(cfg) if needed is None else needed
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) \
                or not 1 <= k <= cfg.n_robots:
            raise ValueError(f"needed={needed!r} is invalid: allowed an integer in "
                             f"[1, n_robots={cfg.n_robots}]")
        self.config = cfg
        self.headings = int(m)
        self.needed = int(k)
        self.layout = prey_obs_layout(cfg.n_robots, cfg.obs_obstacles)
        self.obs_size = obs_size(self.layout)
        self._plan_paths()

    @classmethod
    def from_config(cls, config: HuntingConfig, **kwargs: Any) -> InterceptionPrey:
        """The prey for the env of ``config`` (keyword arguments as the constructor)."""
        return cls(config, **kwargs)

    def _plan_paths(self) -> None:
        """The candidate paths in the prey's frame (x forward, y left), the same for every row:
        offset δ_c, the arc's end Q_c (turning at ω for τ_c = |δ_c|/ω s), the straight part's
        direction u_c."""
        cfg = self.config
        vp, omega = cfg.prey_speed, cfg.prey_turn_rate
        delta = wrap_angle(2.0 * np.pi * np.arange(self.headings) / self.headings)
        rho = vp / omega
        self.offsets = delta
        self.arc_end = np.stack((rho * np.sin(np.abs(delta)),
                                 np.sign(delta) * rho * (1.0 - np.cos(delta))), axis=-1)
        self.direction = np.stack((np.cos(delta), np.sin(delta)), axis=-1)
        self.turn_time = np.abs(delta) / omega

    # -- decoding ------------------------------------------------------------------------------
    def _decode(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(robots (R, N, 2) m, obstacle centres (R, K, 2) m, their inflated radii (R, K) m,
        0 where absent, wall distances (R, 4) m) in the prey's frame."""
        cfg, lay = self.config, self.layout
        rows, n, k = obs.shape[0], cfg.n_robots, cfg.obs_obstacles
        scale = cfg.obs_length_scale
        robots = obs[:, lay["robots"]].reshape(rows, n, 5)[..., 0:2] * scale
        ob = obs[:, lay["obstacles"]].reshape(rows, k, OBSTACLE_FEATURES)
        present = ob[..., 3] > 0.5
        radius = np.where(present, ob[..., 2] * scale + cfg.prey_radius + PREY_MARGIN, 0.0)
        walls = obs[:, lay["walls"]] * scale
        return robots, ob[..., 0:2] * scale, radius, walls

    # -- the plan ------------------------------------------------------------------------------
    def arrival_times(self, obs: np.ndarray, wall_heading: np.ndarray | None = None
                      ) -> np.ndarray:
        """t_k(u_c) (N, R, M) s: when robot k can first be at contact with the prey on
        candidate path c (inf: never), for observations ``obs`` (R, Dp) float64 (see the class
        docstring); ``wall_heading`` (R,) rad: the prey's world heading (NaN: unknown), used to
        cut runs at the arena walls (None: no walls)."""
        cfg = self.config
        robots, obst, radius, walls = self._decode(obs)
        vi, vp = cfg.robot_speed, cfg.prey_speed
        lam, r_c = vi / vp, cfg.robot_radius + cfg.prey_radius
        length = self.arena_cut(walls, wall_heading, obst, radius)  # (R, M)
        # per-candidate constants (M,), robots (N, R, 1): every product is (N, R, M), the
        # candidates last (long contiguous inner loops), the robots first (cheap reductions)
        qx, qy = self.arc_end[:, 0], self.arc_end[:, 1]
        ux, uy = self.direction[:, 0], self.direction[:, 1]
        tau = self.turn_time
        c0 = r_c + vi * tau
        # C-ordered (N, R, 1) inputs, or NumPy keeps the transposed layout in every result
        rx = np.ascontiguousarray(robots[..., 0].T)[..., None]
        ry = np.ascontiguousarray(robots[..., 1].T)[..., None]
        dx, dy = rx - qx, ry - qy  # robots from each arc end
        a = dx * ux + dy * uy
        dist2 = dx * dx + dy * dy
        const = dist2 - c0 * c0  # > 0: robot not yet at the arc end when the prey is
        lin = a + lam * c0
        with np.errstate(divide="ignore", invalid="ignore"):
            if lam > 1.0:
                quad = lam * lam - 1.0
                s = (np.sqrt(lin * lin + quad * const) - lin) / quad
            elif lam == 1.0:
                s = np.where(a + c0 > 0, const / (2.0 * (a + c0)), np.inf)
            else:
                quad = 1.0 - lam * lam
                disc = lin * lin - quad * const
                s = np.where((disc >= 0) & (lin > 0),
                             (lin - np.sqrt(np.maximum(disc, 0.0))) / quad, np.inf)
        t = tau + s / vp
        if np.isfinite(length).any():
            # the prey stuck at the cut: the robot gets there when it reaches the cut point
            run = np.where(np.isfinite(length), length, 0.0)
            t_cut = (np.hypot(rx - (qx + run * ux), ry - (qy + run * uy)) - r_c) / vi
            t = np.where(s > length, np.maximum(t_cut, tau + run / vp), t)
        # caught during the turn: the robot reaches the arc's end first
        t_arc = np.maximum(np.sqrt(dist2) - r_c, 0.0) / vi
        return np.where(const <= 0.0, np.minimum(t_arc, tau), t)

    def scores(self, obs: np.ndarray, wall_heading: np.ndarray | None = None) -> np.ndarray:
        """(R, M) s: per candidate heading, when the m-th robot (m = ``needed``) can be there —
        the value the prey maximises."""
        t = self.arrival_times(obs, wall_heading)
        if self.needed == t.shape[0]:
            return t.max(axis=0)
        return np.partition(t, self.needed - 1, axis=0)[self.needed - 1]

    def arena_cut(self, walls: np.ndarray, wall_heading: np.ndarray | None, obst: np.ndarray,
                  radius: np.ndarray) -> np.ndarray:
        """(R, M) m: each candidate's straight part (from its arc end Q_c along u_c) cut where
        the prey's disc meets an obstacle (inflated radii ``radius``, 0: absent) or, where the
        world heading ``wall_heading`` (R,) rad is known, an arena wall (inf: never)."""
        rows, m = walls.shape[0], self.headings
        qx, qy = self.arc_end[:, 0], self.arc_end[:, 1]
        ux, uy = self.direction[:, 0], self.direction[:, 1]
        length = np.full((rows, m), np.inf)
        if obst.shape[1]:  # first hit of the ray Q + s u with each inflated circle (K, R, M)
            wx = np.ascontiguousarray(obst[..., 0].T)[..., None] - qx
            wy = np.ascontiguousarray(obst[..., 1].T)[..., None] - qy
            proj = wx * ux + wy * uy
            dist2 = wx * wx + wy * wy
            r2 = np.ascontiguousarray((radius * radius).T)[..., None]
            disc = proj * proj - dist2 + r2
            real = np.ascontiguousarray((radius > 0).T)[..., None] & (proj > 0)
            s_hit = np.where(real & (disc > 0),
                             np.maximum(proj - np.sqrt(np.maximum(disc, 0.0)), 0.0), np.inf)
            s_hit = np.where(real & (dist2 < r2), 0.0, s_hit)  # already touching: blocked
            length = s_hit.min(axis=0)
        if wall_heading is not None and self.config.arena is not None:
            known = np.isfinite(wall_heading)
            h = np.where(known, wall_heading, 0.0)
            c, s = np.cos(h)[:, None], np.sin(h)[:, None]
            q, u = self.arc_end[None], self.direction[None]
            # the arc end's wall offsets and the direction, in world axes (R, M)
            qx_w = walls[:, 0:1] + c * q[..., 0] - s * q[..., 1]  # x − x_min of the arc end
            qy_w = walls[:, 2:3] + s * q[..., 0] + c * q[..., 1]
            wx_w, wy_w = c * u[..., 0] - s * u[..., 1], s * u[..., 0] + c * u[..., 1]
            span_x = (walls[:, 0] + walls[:, 1])[:, None]
            span_y = (walls[:, 2] + walls[:, 3])[:, None]
            r = self.config.prey_radius
            with np.errstate(divide="ignore", invalid="ignore"):
                tx = np.where(wx_w > _TINY, (span_x - r - qx_w) / wx_w,
                              np.where(wx_w < -_TINY, (r - qx_w) / wx_w, np.inf))
                ty = np.where(wy_w > _TINY, (span_y - r - qy_w) / wy_w,
                              np.where(wy_w < -_TINY, (r - qy_w) / wy_w, np.inf))
            cut = np.maximum(np.minimum(tx, ty), 0.0)
            length = np.where(known[:, None], np.minimum(length, cut), length)
        return length

    # -- the predictor -------------------------------------------------------------------------
    def predict(self, observation: Any, state: InterceptionMemory | None = None,
                episode_start: Any = None, deterministic: bool = True
                ) -> tuple[np.ndarray, InterceptionMemory]:
        """Actions (…, 2) float32 (unit vectors in the prey's frame: turn toward, full speed)
        for prey observations (…, Dp), and the memory to pass back as ``state``.
        ``deterministic`` is ignored: the policy is deterministic."""
        obs, single = split_obs(observation, self.obs_size, "InterceptionPrey")
        lead = obs.shape[:-1]
        flat = np.asarray(obs, dtype=np.float64).reshape(-1, self.obs_size)
        if not np.all(np.isfinite(flat)):
            raise ValueError("InterceptionPrey: observation holds NaN or infinite values; "
                             "allowed finite numbers")
        rows = flat.shape[0]
        memory = self._memory(state, rows, lead, episode_start)
        walls = flat[:, self.layout["walls"]] * self.config.obs_length_scale
        heading = self._world_heading(walls, memory)
        best = np.empty(rows, dtype=np.int64)
        for lo in range(0, rows, _CHUNK):  # rows in chunks: the (N, rows, M) scratch stays in cache
            part = slice(lo, lo + _CHUNK)
            score = self.scores(flat[part], None if heading is None else heading[part])
            best[part] = np.argmax(score, axis=1)  # ties: the lowest offset, 0 = keep going
        delta = self.offsets[best]
        action = np.stack((np.cos(delta), np.sin(delta)), axis=-1).astype(ACTION_DTYPE)
        max_turn = self.config.prey_turn_rate * self.config.dt
        turned = np.clip(wrap_angle(angle_of(action.astype(np.float64))), -max_turn, max_turn)
        new = InterceptionMemory(walls=walls, turn=turned, valid=np.ones(rows, dtype=bool))
        action = action.reshape(lead + (2,))
        return (action[0] if single else action), new

    def _world_heading(self, walls: np.ndarray, memory: InterceptionMemory) -> np.ndarray | None:
        """The prey's world heading (R,) rad from the last step's displacement (NaN where
        unknown), or None without an arena."""
        if self.config.arena is None:
            return None
        dx = walls[:, 0] - memory.walls[:, 0]
        dy = walls[:, 2] - memory.walls[:, 2]
        moved = memory.valid & (np.hypot(dx, dy) > 1e-6)
        chord = np.arctan2(dy, dx)
        return np.where(moved, wrap_angle(chord + 0.5 * memory.turn), np.nan)

    def _memory(self, state: InterceptionMemory | None, rows: int, lead: tuple[int, ...],
                episode_start: Any) -> InterceptionMemory:
        if state is None:
            return InterceptionMemory.fresh(rows)
        if not isinstance(state, InterceptionMemory):
            raise TypeError(f"state must be the InterceptionMemory a previous predict() "
                            f"returned, or None; got {type(state).__name__}")
        if state.valid.shape != (rows,):
            raise ValueError(f"state holds {state.valid.shape[0]} rows, the observation "
                             f"{rows}; pass state=None to start fresh")
        if episode_start is None:
            return state
        start = as_bool_rows(episode_start, lead).reshape(rows)
        return InterceptionMemory(state.walls, state.turn, state.valid & ~start)


def ring_needs(config: HuntingConfig) -> int:
    """m: the fewest robots (≥ 3) whose regular ring of radius l0 the capture rule counts as
    guarded in open space — l0 sin(π/m) − r_c ≤ λ l0 cos(π/m), λ = vi/vp (the rule's test on
    the gap bisector, docs/capture.md step 4) — capped at n_robots."""
    lam = config.robot_speed / config.prey_speed
    l0, r_c = config.formation_radius, config.robot_radius + config.prey_radius
    for m in range(3, config.n_robots + 1):
        if l0 * math.sin(math.pi / m) - r_c <= lam * l0 * math.cos(math.pi / m):
            return m
    return config.n_robots


def make_strong_prey(config: HuntingConfig | None = None) -> InterceptionPrey:
    """The strong scripted prey for the env of ``config`` (registration-friendly factory)."""
    return InterceptionPrey(config)
