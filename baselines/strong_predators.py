"""Strong scripted predators for the hard cases: a prey as fast as the robots, or faster.

The paper's controller brings robots in by deviated pursuit and forms its l0 ring only once a
robot is within l0 of the prey. Against a prey at vp/vi ≥ 0.9 that is a tail chase closing at
vi − vp, and the l0 ring it forms is not a trap for N = 3 (an escape through a 120° gap of a
2 m ring reaches the fence before a guard can reach the prey's path, ``docs/capture.md``
rule 4). The strategy here changes both.

``SlotEncirclement`` — interception slots on a guarded ring
-------------------------------------------------------------
1. **Slots** (interception-point assignment spread by angular slots). Every robot reads, from
   its own row, the bearings of all robots as seen from the prey; its slot bearing is the
   midpoint of its two cyclic neighbours' bearings (the consensus that spreads N robots to
   2π/N around the prey, cyclic order kept — arrival order picks the slots), clipped to
   ``max_swing`` of its own bearing so the path to it never crosses the prey.
   Any three guards can close the ring under the capture rule (v2), so once three robots are
   within the capture band R_b of the prey they share the slots among themselves (the
   default ``guards='three'``) and do not wait for a robot still in a tail chase; until then
   every robot spreads among all, so the first guards leave the widest gap toward the robots
   still coming in (a gap-seeking prey then turns back toward them).
2. **Interception**. The slot point p_p + ρ*·ê(φ*) moves with the prey; the robot heads for
   the point where it meets it: |d + v̄_p T| = vi T (d from the robot to the slot point), the
   collision-course construction applied to the slot instead of the prey (Isaacs,
   *Differential Games*, 1965: the interception point of a constant-velocity target), with
   v̄_p the prey's velocity low-passed over ``velocity_filter`` s (kept in the line-of-sight
   frame, which does not depend on the robot's own heading; only beyond the capture band), so
   a jinking prey does not send the robot to and fro. Near the slot (when the proportional
   correction fits in vi) it docks with u = v_p + K·d on the velocity seen now.
3. **Guarded radius** (Apollonius encirclement). The ring radius ρ* is chosen so that a ring of
   N robots at ρ* is a trap for a prey of top speed vp: the prey's straight run through the
   middle of a gap (half-angle θ = π/N) leaves the ring at s = ρ* cos θ, where a guard at
   ρ* sin θ from that point, with head start r_c (contact distance), reaches it first iff
   ρ* (sin θ − λ cos θ) ≤ r_c, λ = vi/vp — neighbouring Apollonius circles overlap across the
   gap, the encirclement condition of slower pursuers around a faster evader (Jin & Qu,
   "Pursuit-evasion games with multi-pursuer vs. one fast evader", WCICA 2010; Chen, Zha,
   Peng, Hu, "Multi-player pursuit–evasion games with one superior evader", Automatica 71,
   2016; Ramana & Kothari, "Pursuit-evasion games of high speed evader", J. Intell. Robot.
   Syst. 85, 2017). ρ* = clip(``radius_safety`` × that bound, r_c + ``prey_clearance`` + 0.4
   m, l0), with N = 3 under ``guards='three'``: 2 m (l0) at vp = 2 m/s, ≈ 1.45 m at 2.7 m/s,
   1.15 m (the floor) at 3.3 m/s.

Safety: the desired velocity is held off the prey (its closing speed toward the prey may use
at most the gap beyond r_c + ``prey_clearance`` in one step, whether the prey moves as seen or
is held still by an obstacle), then goes through the robust rule's two layers, the project's
own: the cone search (``hunting_env.core.steering.robust_clear``, the search the robust rule
runs, with the paper's priority rule — a robot farther from the prey than another, or behind a
ring member, yields to it; ring members yield only to obstacles — and the prey as one more
moving body, cone radius r_c + ``prey_clearance``, for every robot coming in and for a ring
member the prey threatens or that is near an obstacle: see ``PREY_THREAT_HORIZON``; a member
docking onto its slot moves straight at the prey's centre and the cone would hold it off its
slot) and the separation filter
(``hunting_env.core.guidance.safety_filter``, the prey added as an obstacle where it is and
where it will be after the step), which rules out robot–robot, robot–obstacle and robot–prey
contacts within a step. The filter also keeps each robot off the arena's walls where the
observation carries them (``observe_walls``, which the benchmark's arena cells set: the view's
``walls``, discs after the obstacles); without them a robot does not see the walls, and one the
prey drives into a corner cannot get out of its way. Where no command keeps off the prey, the
walls and the robots at once (a robot the prey drives into a wall or a neighbour), a row whose
filtered command breaks a wall's or a robot's budget is filtered again without the prey's two
discs, as the built-in controller ranks the prey below walls and robots: measured on the
benchmark's four arena cells (20 episodes per prey) 0 robot–robot and 0 robot–wall contacts,
for more episodes with a robot–prey touch (e.g. arena-fast 13 → 30 of 80).

Decentralized as the paper's: each row is one robot's own observation (``decode_obs``); the
only memory is what each row keeps of its own past views (``StrongMemory``: the avoidance side
and the filtered prey velocity; pass it back as ``state``, ``episode_start`` resets rows).
Rows are observation rows of any leading shape — unlike the paper's controller it has no
per-robot parameter, so a row needs no robot index. SB3-style ``predict`` (see
``hunting_env.baselines.controllers``): actions (…, 2) float32 on the unit disc (egocentric
velocity / robot_speed).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from hunting_env.core.config import HuntingConfig, make_config
from hunting_env.core.geometry import TWO_PI, angle_of, norm, rotate, unit
from hunting_env.core.guidance import safety_filter
from hunting_env.core.kernels.guidance_params import SEPARATION_EPS
from hunting_env.core.observe import decode_obs, obs_size, robot_layout
from hunting_env.core.sim import velocity_to_action
from hunting_env.core.steering import robust_clear

from .controllers import as_bool_rows

PREY_THREAT_HORIZON = 1.0
"""s: a ring member steers out of the prey's cone only if contact would come sooner than this
(and the prey closes faster than the member's docking explains, by PREY_THREAT_SLACK)."""
PREY_THREAT_SLACK = 0.1
"""m/s: see PREY_THREAT_HORIZON."""
PREY_THREAT_OBSTACLE = 1.0
"""m: a ring member this close to an obstacle's surface always keeps out of the prey's cone."""

__all__ = ["SlotEncirclement", "StrongMemory", "guarded_radius", "make_strong_predator"]


def guarded_radius(n_robots: int, robot_speed: float, prey_speed: float,
                   contact: float) -> float:
    """The largest radius (m) of a uniform ring of ``n_robots`` that intercepts a prey of top
    speed ``prey_speed`` running straight through the middle of a gap (the Apollonius
    condition above; ``contact`` = robot + prey radius, m); ``inf`` when every radius does."""
    theta = math.pi / n_robots
    lam = robot_speed / prey_speed if prey_speed > 0 else math.inf
    excess = math.sin(theta) - lam * math.cos(theta)
    return contact / excess if excess > 0 else math.inf


@dataclass
class StrongMemory:
    """What a ``SlotEncirclement`` row keeps between steps."""

    side: np.ndarray
    """(…) int8: the robust cone search's side (+1 / −1 / 0 = not avoiding)."""
    prey_vel_los: np.ndarray
    """(…, 2) m/s: the prey's velocity low-passed (``velocity_filter``), in the frame of the
    line of sight (x toward the prey: the frame does not depend on the robot's heading)."""
    seen: np.ndarray
    """(…) bool: ``prey_vel_los`` holds a past view."""

    @classmethod
    def zeros(cls, lead: tuple[int, ...]) -> StrongMemory:
        return cls(np.zeros(lead, np.int8), np.zeros(lead + (2,)), np.zeros(lead, bool))


def _check_positive(name: str, value: Any, upper: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name}={value!r} is invalid: allowed a real number")
    v = float(value)
    if not (math.isfinite(v) and v > 0 and (upper is None or v <= upper)):
        allowed = "> 0" if upper is None else f"in (0, {upper}]"
        raise ValueError(f"{name}={value!r} is invalid: allowed a finite number {allowed}")
    return v


class SlotEncirclement:
    """Interception slots on a guarded ring (module docstring), a decentralized predictor.

    Args:
        config: the env's ``HuntingConfig`` (observation layout, speeds, radii, dt). Its
            controller's avoidance is set to ``'robust'`` (this policy's safety layer).
        gain: K (s⁻¹), the docking gain toward the slot point.
        max_swing: rad in (0, π/2]: the slot bearing stays this close to the robot's own
            bearing from the prey (so its path goes around the prey, not through it).
        radius_safety: in (0, 1]: ρ* is this fraction of the guarded radius (the bound holds
            for the gap's bisector only; other headings and a moving ring need a margin).
        prey_clearance: m: robots keep at least this beyond contact distance from the prey.
        guards: ``'three'`` (default): the ring radius is the guarded radius of three robots,
            and the robots within the capture band share the slots once three are there —
            any three guards can close the ring (capture rule v2), so the team does not wait
            for a robot still in a tail chase; ``'all'``: a ring of all N robots.
        velocity_filter: s, the time constant of the low-pass filter on the prey's velocity
            the interception leads by (0: the velocity seen now). A jinking prey swings its
            velocity ±45° every 2/3 s; leading by the swing sends the robot to and fro.
            Only beyond the capture band (near the prey the line of sight turns fast as the
            robot moves round it); docking and the safety layers use the velocity seen now.
    """

    def __init__(self, config: HuntingConfig | None = None, *, gain: float = 1.5,
                 max_swing: float = math.radians(60.0), radius_safety: float = 0.75,
                 prey_clearance: float = 0.15, guards: str = "three",
                 velocity_filter: float = 0.5) -> None:
        if guards not in ("three", "all"):
            raise ValueError(f"guards={guards!r} is invalid: allowed 'three' (a ring any three "
                             "robots can close) or 'all' (a ring of all N)")
        self.guards = guards
        base = config if config is not None else HuntingConfig()
        if not isinstance(base, HuntingConfig):
            raise TypeError(f"config must be a HuntingConfig or None, got {type(base).__name__}")
        self.gain = _check_positive("gain", gain)
        self.max_swing = _check_positive("max_swing", max_swing, math.pi / 2)
        self.radius_safety = _check_positive("radius_safety", radius_safety, 1.0)
        self.prey_clearance = _check_positive("prey_clearance", prey_clearance)
        self.velocity_filter = (0.0 if velocity_filter == 0
                                else _check_positive("velocity_filter", velocity_filter))
        self.config: HuntingConfig = make_config(
            base, controller=replace(base.controller, avoidance="robust"))
        cfg = self.config
        self.obs_size = obs_size(robot_layout(cfg))
        self.contact = cfg.robot_radius + cfg.prey_radius
        floor = self.contact + self.prey_clearance + 0.4
        bound = guarded_radius(3 if guards == "three" else max(cfg.n_robots, 3),
                               cfg.robot_speed, cfg.prey_speed, self.contact)
        self.ring_radius = float(min(cfg.formation_radius,
                                     max(floor, self.radius_safety * bound)))
        """ρ* (m): the ring the slots lie on."""
        self.member_range = self.ring_radius + 2 * (2 * cfg.robot_radius + cfg.controller.margin)
        """m: a robot this close to the prey is a ring member (yields only to obstacles)."""
        self.slot_range = (cfg.enclose_band * cfg.formation_radius if guards == "three"
                           else math.inf)
        """m: the robots within this range of the prey share the slots (``guards``)."""

    def initial_state(self, lead: tuple[int, ...]) -> StrongMemory:
        """Fresh memory for observations with leading shape ``lead``."""
        return StrongMemory.zeros(lead)

    def predict(self, observation: Any, state: StrongMemory | None = None,
                episode_start: Any = None, deterministic: bool = True
                ) -> tuple[np.ndarray, StrongMemory]:
        """Actions (…, 2) float32 on the unit disc (egocentric velocity / robot_speed) for robot
        observations (…, D), and the memory to pass back as ``state``. ``deterministic`` is
        ignored (the policy is deterministic)."""
        obs = np.asarray(observation)
        if obs.ndim == 0 or obs.shape[-1] != self.obs_size:
            raise ValueError(f"{type(self).__name__}: observation shape {obs.shape} is wrong; "
                             f"expected (..., {self.obs_size}) for this configuration "
                             f"(n_robots={self.config.n_robots}, "
                             f"obs_obstacles={self.config.obs_obstacles})")
        if not np.issubdtype(obs.dtype, np.floating) and not np.issubdtype(obs.dtype,
                                                                           np.integer):
            raise TypeError(f"observation dtype {obs.dtype} is invalid: allowed real numbers")
        if not np.all(np.isfinite(obs)):
            raise ValueError("observation holds NaN or inf: allowed finite values only")
        lead = obs.shape[:-1]
        memory = self._memory(state, lead, episode_start)
        rows = int(np.prod(lead, dtype=np.int64))
        flat = obs.reshape(rows, self.obs_size)
        cmd, new = self._command(flat, StrongMemory(memory.side.reshape(rows),
                                                    memory.prey_vel_los.reshape(rows, 2),
                                                    memory.seen.reshape(rows)))
        action = velocity_to_action(cmd, self.config.robot_speed).reshape(lead + (2,))
        return action, StrongMemory(new.side.reshape(lead), new.prey_vel_los.reshape(lead + (2,)),
                                    new.seen.reshape(lead))

    # -- the strategy -------------------------------------------------------------------------
    def desired_velocity(self, view: Any, prey_vel_far: np.ndarray | None = None
                         ) -> tuple[np.ndarray, np.ndarray]:
        """(desired velocity (R, 2) m/s egocentric before the safety layers, ring member (R,)
        bool) of rows ``view`` (a ``LocalView`` with leading shape (R,)); ``prey_vel_far``
        (R, 2) m/s: the prey velocity the interception (far from the slot) leads by (None:
        the observed one)."""
        cfg = self.config
        vi, dt = cfg.robot_speed, cfg.dt
        r = view.prey_rel  # robot → prey
        dist = norm(r)
        vp = view.prey_vel
        # Bearings around the prey: own and the others' (from this robot's row only).
        phi = angle_of(-r)
        swing = np.zeros_like(phi)
        if cfg.n_robots > 1:
            # The slot set of a robot within the capture band of the prey, once at least three
            # robots are there: the robots there (the guards the capture rule counts), since
            # three can close the ring; robots farther away are not waited for. Otherwise
            # (fewer guards, or this robot still farther) it spreads among all robots, so the
            # guards leave the widest gap toward the robots still coming in.
            q_other = view.other_rel - r[:, None, :]
            near = norm(q_other) <= self.slot_range
            guards = near.sum(axis=1) + 1
            counted = near | ((dist > self.slot_range) | (guards < 3))[:, None]
            ccw = np.mod(angle_of(q_other) - phi[:, None], TWO_PI)
            g_plus = np.where(counted, ccw, np.inf).min(axis=1)
            g_minus = np.where(counted, TWO_PI - ccw, np.inf).min(axis=1)
            some = np.isfinite(g_plus)
            swing[some] = np.clip(0.5 * (g_plus[some] - g_minus[some]), -self.max_swing,
                                  self.max_swing)
        slot = phi + swing
        d = r + self.ring_radius * unit(slot)  # robot → slot point
        dock = vp + self.gain * d
        u = dock.copy()
        fast = norm(dock) > vi
        if np.any(fast):
            lead_v = vp if prey_vel_far is None else prey_vel_far
            u[fast] = self._intercept(d[fast], lead_v[fast], norm(lead_v[fast]), vi)
        # Off the prey: close on it by at most the gap beyond r_c + clearance per step, both
        # if it moves as observed and if it does not move (a prey held by an obstacle or a
        # wall still shows the velocity it commands).
        e = r / np.maximum(dist, 1e-9)[:, None]
        closing = np.einsum("ij,ij->i", u, e)
        limit = np.maximum(dist - self.contact - self.prey_clearance, 0.0) / dt
        over = np.maximum(closing - limit - np.minimum(np.einsum("ij,ij->i", vp, e), 0.0), 0.0)
        u = u - over[:, None] * e
        speed = norm(u)
        u = u * np.minimum(1.0, vi / np.maximum(speed, 1e-12))[:, None]
        return u, dist <= self.member_range

    @staticmethod
    def _intercept(d: np.ndarray, vp: np.ndarray, sp: np.ndarray, vi: float) -> np.ndarray:
        """Velocity (speed vi) meeting a point at ``d`` moving at ``vp``: d/T + vp with the
        smallest T > 0 solving |d + vp T| = vi T; where none exists (a faster point moving
        away), vi along d/τ + vp with τ = |d|/vi (lead by the time to cover d)."""
        a = vi * vi - sp * sp
        b = np.einsum("ij,ij->i", d, vp)
        c = np.einsum("ij,ij->i", d, d)
        disc = b * b + a * c
        out = np.empty_like(d)
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.where(a > 1e-9, (b + np.sqrt(np.maximum(disc, 0.0))) / np.maximum(a, 1e-9),
                         np.where((b < 0) & (disc >= 0) & (a < -1e-9),
                                  (b + np.sqrt(np.maximum(disc, 0.0))) / np.minimum(a, -1e-9),
                                  np.nan))
        ok = np.isfinite(t) & (t > 1e-9)
        out[ok] = d[ok] / t[ok, None] + vp[ok]
        tau = np.sqrt(c[~ok]) / vi
        lead = d[~ok] / np.maximum(tau, 1e-9)[:, None] + vp[~ok]
        out[~ok] = vi * lead / np.maximum(norm(lead), 1e-12)[:, None]
        return out

    def _command(self, obs: np.ndarray, memory: StrongMemory
                 ) -> tuple[np.ndarray, StrongMemory]:
        """Velocity commands (R, 2) m/s after both safety layers, and the new memory (R,)."""
        cfg = self.config
        view = decode_obs(obs, cfg)
        side = memory.side
        beta = angle_of(view.prey_rel)
        v_los = rotate(view.prey_vel, -beta)
        if self.velocity_filter > 0:
            a = min(1.0, cfg.dt / self.velocity_filter)
            v_los = np.where(memory.seen[:, None],
                             memory.prey_vel_los + a * (v_los - memory.prey_vel_los), v_los)
            # Only far from the prey (beyond the capture band): near it the line of sight
            # turns fast as the robot moves round, and the ring must follow the prey as it is.
            far = (norm(view.prey_rel) > cfg.enclose_band * cfg.formation_radius)[:, None]
            u, member = self.desired_velocity(view, np.where(far, rotate(v_los, beta),
                                                             view.prey_vel))
        else:
            u, member = self.desired_velocity(view)
        r = view.prey_rel
        dist = norm(r)
        # The paper's priority rule: yield to a ring member, or to a robot nearer the prey
        # (ties: the robot of lower index yields... as in the controller, the lower acts).
        other_dist = norm(r[:, None, :] - view.other_rel)
        other_member = other_dist <= self.member_range
        tie = np.abs(dist[:, None] - other_dist) <= 1e-5 * np.maximum(dist[:, None], 1.0)
        acts = other_member | ((dist[:, None] > other_dist) & ~tie) | (tie & ~view.other_lower)
        relevant = acts & (norm(view.other_rel) < cfg.controller.avoid_range) & ~member[:, None]
        speed = norm(u)
        # The prey's cone: for every robot still coming in; for a ring member only while the
        # prey threatens it — it closes faster than the member's own docking explains
        # (K·(ρ − ρ*), plus PREY_THREAT_SLACK) and would touch it within PREY_THREAT_HORIZON.
        # A member docking onto its slot moves straight at the prey's centre, slowly, with its
        # approach already bounded above; the cone would hold it off its slot for good.
        e = r / np.maximum(dist, 1e-9)[:, None]
        closing = np.einsum("ij,ij->i", u - view.prey_vel, e)
        gap = dist - self.contact - self.prey_clearance
        docking = self.gain * np.maximum(dist - self.ring_radius, 0.0) + PREY_THREAT_SLACK
        threat = (closing > docking) & (gap < closing * PREY_THREAT_HORIZON)
        # ... and near an obstacle (clearance below PREY_THREAT_OBSTACLE), where the prey could
        # pin it against the obstacle.
        clear = np.where(view.obstacle_radius > 0,
                         norm(view.obstacle_rel) - view.obstacle_radius - cfg.robot_radius,
                         np.inf).min(axis=1, initial=np.inf)
        threat |= clear < PREY_THREAT_OBSTACLE
        cone = np.where(~member | threat, self.contact + self.prey_clearance, np.nan)
        heading, speed2, new_side, _ = robust_clear(view, angle_of(u), speed, relevant, side,
                                                    cfg, prey_cone=cone)
        moving = speed > 1e-9
        cmd = np.where(moving[:, None], speed2[:, None] * np.stack(
            (np.cos(heading), np.sin(heading)), axis=-1), u)
        new_side = np.where(moving, new_side, 0).astype(np.int8)
        # The separation filter, with the prey as two more obstacles, where it is and where it
        # will be at the step's end moving as observed: no robot–prey contact within the step
        # whether it moves or is held.
        prey_now_next = np.stack((r, r + view.prey_vel * cfg.dt), axis=1)
        guarded = dataclasses.replace(
            view, obstacle_rel=np.concatenate((view.obstacle_rel, prey_now_next), axis=1),
            obstacle_radius=np.concatenate(
                (view.obstacle_radius, np.full((len(r), 2), cfg.prey_radius
                                               + self.prey_clearance)), axis=1))
        out = safety_filter(guarded, cmd, cfg)
        # Where no command keeps off the prey and a wall or a robot at once (a robot the prey
        # drives into a wall or a neighbour), the filter's least violating one may break the
        # wall's or the robot's budget: those rows drop the prey's discs (the controller's own
        # prey row stays, dropped by the filter where it cannot hold), as the built-in
        # controller ranks the prey below walls and robots.
        bad = self._breaks_budget(view, out)
        if bad.any():
            out[bad] = safety_filter(_rows(view, bad), cmd[bad], cfg)
        return out, StrongMemory(new_side, v_los, np.ones(len(r), bool))

    def _breaks_budget(self, view: Any, cmd: np.ndarray) -> np.ndarray:
        """(R,) bool: rows whose command ``cmd`` (R, 2) m/s closes on a wall of the view or on
        another robot faster than the separation filter's budget allows within one step (a
        wall: its gap − ε; a robot: half of the gap beyond 2d − ε)."""
        cfg = self.config
        d, dt, slack = cfg.robot_radius, cfg.dt, 1e-9
        dist = norm(view.other_rel)  # (R, J) m
        toward = np.einsum("rjk,rk->rj", view.other_rel, cmd) / np.maximum(dist, 1e-12)
        bad = np.any(toward * 2 * dt > dist - 2 * d - SEPARATION_EPS + slack, axis=1)
        walls = view.walls
        if walls.shape[-2] > 0:
            dist = norm(walls)  # (R, W) m to each wall's nearest point
            toward = np.einsum("rwk,rk->rw", walls, cmd) / np.maximum(dist, 1e-12)
            bad |= np.any(toward * dt > dist - d - SEPARATION_EPS + slack, axis=1)
        return bad

    def _memory(self, state: StrongMemory | None, lead: tuple[int, ...],
                episode_start: Any) -> StrongMemory:
        fresh = StrongMemory.zeros(lead)
        if state is None:
            return fresh
        if not isinstance(state, StrongMemory):
            raise TypeError(f"state must be the StrongMemory a previous predict() returned, or "
                            f"None; got {type(state).__name__}")
        if state.side.shape != lead:
            raise ValueError(f"state is for observations of leading shape {state.side.shape}, "
                             f"got {lead}; pass state=None to start fresh")
        if episode_start is None:
            return state
        start = as_bool_rows(episode_start, lead)
        return StrongMemory(np.where(start, fresh.side, state.side).astype(np.int8),
                            np.where(start[..., None], 0.0, state.prey_vel_los),
                            np.where(start, False, state.seen))


def _rows(view: Any, rows: np.ndarray) -> Any:
    """The rows ``rows`` (a bool mask) of a view with leading shape (R,)."""
    return dataclasses.replace(view, **{f.name: getattr(view, f.name)[rows]
                                        for f in dataclasses.fields(view)})


def make_strong_predator(cfg: HuntingConfig | None = None) -> SlotEncirclement:
    """The strong scripted predator for ``cfg`` (``SlotEncirclement`` with its defaults)."""
    return SlotEncirclement(cfg)
