"""Robotics realism as configuration options: a sensing range, observation noise, a control delay.

Three ``HuntingConfig`` fields, each off by default; with all three off the simulator does not
build a ``Realism`` at all and runs exactly its original path (the same bits). They are applied
inside ``HuntingSim`` — to :attr:`HuntingSim.robot_obs`, which every view hands to a policy and
from which the built-in paper controller computes its commands, and to the command the world
steps with, whoever chose it — so every view (PettingZoo, Gymnasium, vector, SB3, evaluation)
and both the scripted robots and a learner's robots get the same degradation.

``sensing_range`` R (m; None = unlimited)
    A robot senses a body when the body's nearest point lies within R of the robot's centre
    (range to the centre minus the body's radius ≤ R: the prey's ``prey_radius``, a robot's
    ``robot_radius``, an obstacle's own radius). The observation layout has no room for "not
    seen" except the obstacles' present flag, and the observation space must not change, so:

    - an unseen obstacle slot is an absent one (all four features 0, the layout's encoding of
      an empty slot); the slots stay nearest first, so the seen ones come first;
    - an unseen robot's slot reads as a robot parked ``ABSENT_RANGE`` L (the observation
      bound, 1 km at the default L) straight behind the observer, standing still, not in
      formation (the ``lower_index`` flag is kept: it is the slot's fixed index order, not
      sensed). Zeros would put the robot *on* the observer (a contact to every avoidance rule);
      1 km away every rule of the controller ignores it, as it ignores any far robot;
    - an unseen prey is observed where the robot's own track of it predicts: its last sighting
      (position and velocity, as measured, noise included) moved on at that velocity for the
      time since (a constant-velocity track, the predict step of any tracker). A held position
      would leave a robot circling the point a 2 m/s prey left; a zero vector would read as a
      prey on top of the robot. The prediction is exact for a straight prey and drifts for one
      that turns, which is the degradation. At a reset every robot is briefed with the prey's
      true start (its first observation, if the prey is beyond R, is that start).
      :attr:`HuntingSim.prey_visible` (B, N) says which robots see the prey now.

    The formation gaps are recomputed from what the robot sees (the seen robots in formation,
    around the observed prey).
``obs_noise_std`` σ (m for positions, m/s for velocities)
    Independent zero-mean Gaussian noise of standard deviation σ on every position and velocity
    component a robot observes of the prey, the other robots and the obstacles (obstacle radii,
    own speed and every flag stay exact: a robot knows its own state). Fresh every step and
    independent per observer. The prey range is the length of the noisy position; a noisy
    velocity component is clipped to its body's top speed (±prey_speed, ±robot_speed: the box
    of ``hunting_env.envs.bounds``, which the views would clip to anyway), here in the core so the
    built-in controller and a policy read the same numbers. Positions are not clipped (the
    views clip only beyond 100 L, as without noise), so their noise is exactly Gaussian; a
    velocity component near its bound has a censored one. Visibility is decided on the true
    geometry (the sensor detects what is there; noise is on the measurement). World b's noise
    comes from its own generator, spawned from the world's seed generator at each reset
    (``Generator.spawn``: the world's own draws, hence its starts, are untouched): a reset with
    the same seed gives the same noise, and a world of a batch gets the noise of a single world
    with its seed.
``control_delay_steps`` k
    A FIFO of k commands per robot: the command decided at step t (the paper controller's, a
    learner's, a residual sum, a shielded command as its filter left it) is applied at step
    t + k. A command is stored as the world-frame velocity it asks for (its egocentric
    direction taken at the heading it was decided at) and applied in the robot's frame of the
    step it takes effect: the robot then moves with the velocity it asked for k steps before
    (an egocentric FIFO would compound each turn onto a heading the robot did not have when it
    decided). A reset fills the robot's FIFO with its
    start velocity (its start heading and speed): robots keep moving as they were for the
    first k steps (they start in motion at robot_speed, so "stop" would be a command nobody
    gave). The prey is not delayed.

The prey's observation is not degraded (the built-in prey models read the world, not an
observation, so a range on the prey's observation would reach only learned prey).
"""

from __future__ import annotations

import numpy as np

from .config import HuntingConfig
from .geometry import TWO_PI
from .observe import OBSTACLE_FEATURES, OTHER_FEATURES, robot_obs_layout
from .state import WorldState

ABSENT_RANGE = 100.0
"""Where an unseen robot's slot puts it: this many obs_length_scale straight behind the
observer (``hunting_env.envs.bounds.OBS_POSITION_LIMIT``: the farthest an observation can say)."""


def realism_on(cfg: HuntingConfig) -> bool:
    """Whether ``cfg`` turns on any realism option (else the simulator builds no ``Realism``)."""
    return (cfg.sensing_range is not None or cfg.obs_noise_std > 0.0
            or cfg.control_delay_steps > 0)


def _cap(v: np.ndarray, top: float) -> np.ndarray:
    """Vectors ``v`` (..., 2) longer than ``top`` scaled back to length ``top`` (direction
    kept: a command's)."""
    n = np.hypot(v[..., 0], v[..., 1])
    return v * np.minimum(1.0, top / np.maximum(n, 1e-300))[..., None]


def _clip(v: np.ndarray, top: float) -> np.ndarray:
    """Velocity components ``v`` clipped to [−top, top] (``hunting_env.envs.bounds``' box)."""
    return np.clip(v, -top, top)


def _to_world(v: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Egocentric vectors ``v`` (..., 2) of robots with heading cos ``c``, sin ``s`` → world."""
    return np.stack((c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]), axis=-1)


def _to_ego(v: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """World vectors ``v`` (..., 2) → the egocentric frame of heading cos ``c``, sin ``s``."""
    return np.stack((c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1]), axis=-1)


class Realism:
    """The sensing and actuation model of one configuration over B worlds, with its state:
    the robots' prey tracks, the worlds' noise generators and the command FIFOs.

    ``HuntingSim`` calls :meth:`reset` for the worlds it resets, :meth:`observe` on the exact
    float64 robot observations of those worlds (before they are rounded to float32) and
    :meth:`delay` on the commands of every step."""

    def __init__(self, cfg: HuntingConfig, batch_size: int) -> None:
        self.cfg = cfg
        n, k = cfg.n_robots, cfg.obs_obstacles
        b = batch_size
        self.senses = cfg.sensing_range is not None or cfg.obs_noise_std > 0.0
        """Whether observations are degraded (range or noise)."""
        self.delay_steps = cfg.control_delay_steps
        self._lay = robot_obs_layout(n, k)
        self._noise_width = 4 + 2 * k + 4 * (n - 1)  # normals per robot observation
        self.noise_rngs: list[np.random.Generator | None] = [None] * b
        """World b's noise generator (set at its reset)."""
        self.prey_visible = np.ones((b, n), dtype=bool)
        """(B, N): robot i of world b sees the prey in its last observation."""
        self.track_pos = np.zeros((b, n, 2))
        """(B, N, 2) m, world frame: each robot's last sighting of the prey (as measured)."""
        self.track_vel = np.zeros((b, n, 2))
        """(B, N, 2) m/s, world frame: the prey's velocity at that sighting (as measured)."""
        self.track_step = np.zeros((b, n), dtype=np.int64)
        """(B, N): the env step of that sighting."""
        self.fifo = np.zeros((b, max(self.delay_steps, 1), n, 2))
        """(B, k, N, 2): commands in flight, world-frame velocities / robot_speed; slot
        ``head`` is the oldest (applied next)."""
        self.head = 0

    def reset(self, idx: np.ndarray, fresh: WorldState, gens: list[np.random.Generator]
              ) -> None:
        """Start worlds ``idx`` (np.intp) from their fresh state ``fresh`` (one row per index),
        ``gens`` their generators after the start was drawn: new noise generators, tracks
        briefed with the prey's start, FIFOs full of the start velocities."""
        if self.cfg.obs_noise_std > 0.0:
            for b, g in zip(idx.tolist(), gens, strict=True):
                self.noise_rngs[b] = g.spawn(1)[0]
        n = self.cfg.n_robots
        self.prey_visible[idx] = True
        self.track_pos[idx] = np.repeat(fresh.prey_pos[:, None, :], n, axis=1)
        self.track_vel[idx] = np.repeat(fresh.prey_vel[:, None, :], n, axis=1)
        self.track_step[idx] = fresh.steps[:, None]
        if self.delay_steps:
            start = fresh.robot_vel / self.cfg.robot_speed
            self.fifo[idx] = start[:, None]

    # -- observations ----------------------------------------------------------------------------
    def observe(self, obs: np.ndarray, st: WorldState, idx: np.ndarray) -> np.ndarray:
        """Degrade the exact float64 robot observations ``obs`` (b, N, D) of worlds ``idx``
        (their states ``st``) in place, and return them."""
        cfg, lay = self.cfg, self._lay
        L, V, sigma, r_max = (cfg.obs_length_scale, cfg.robot_speed, cfg.obs_noise_std,
                              cfg.sensing_range)
        b, n = obs.shape[:2]
        if sigma > 0.0:
            z = np.stack([self.noise_rngs[w].standard_normal((n, self._noise_width))
                          for w in idx.tolist()])
        else:
            z = np.zeros((b, n, self._noise_width))
        c, s = np.cos(st.robot_heading), np.sin(st.robot_heading)
        # -- the prey
        pos, vel = obs[..., lay["prey_pos"]], obs[..., lay["prey_vel"]]
        true_range = obs[..., lay["prey_range"].start] * L
        if sigma > 0.0:
            pos = pos + z[..., 0:2] * (sigma / L)
            vel = _clip(vel + z[..., 2:4] * (sigma / V), cfg.prey_speed / V)
        if r_max is not None:
            seen = true_range - cfg.prey_radius <= r_max
            tpos, tvel, tstep = self.track_pos[idx], self.track_vel[idx], self.track_step[idx]
            now = np.broadcast_to(st.steps[:, None], (b, n))
            tpos = np.where(seen[..., None], st.robot_pos + _to_world(pos * L, c, s), tpos)
            tvel = np.where(seen[..., None], _to_world(vel * V, c, s), tvel)
            tstep = np.where(seen, now, tstep)
            self.track_pos[idx], self.track_vel[idx], self.track_step[idx] = tpos, tvel, tstep
            self.prey_visible[idx] = seen
            guess = tpos + tvel * ((now - tstep) * cfg.dt)[..., None]
            pos = np.where(seen[..., None], pos, _to_ego(guess - st.robot_pos, c, s) / L)
            vel = np.where(seen[..., None], vel,
                           _clip(_to_ego(tvel, c, s) / V, cfg.prey_speed / V))
        obs[..., lay["prey_pos"]] = pos
        obs[..., lay["prey_range"].start] = np.hypot(pos[..., 0], pos[..., 1])
        obs[..., lay["prey_vel"]] = vel
        # -- obstacles (absent slots stay all zeros)
        k = cfg.obs_obstacles
        ob = obs[..., lay["obstacles"]].reshape(b, n, k, OBSTACLE_FEATURES)
        present = ob[..., 3] > 0.5
        if r_max is not None:
            present &= np.hypot(ob[..., 0], ob[..., 1]) * L - ob[..., 2] * L <= r_max
        if sigma > 0.0:
            ob[..., 0:2] += z[..., 4:4 + 2 * k].reshape(b, n, k, 2) * (sigma / L)
        ob[~present] = 0.0
        obs[..., lay["obstacles"]] = ob.reshape(b, n, k * OBSTACLE_FEATURES)
        # -- the other robots
        ot = obs[..., lay["others"]].reshape(b, n, n - 1, OTHER_FEATURES)
        seen_robot = np.ones((b, n, n - 1), dtype=bool)
        if r_max is not None:
            seen_robot = np.hypot(ot[..., 0], ot[..., 1]) * L - cfg.robot_radius <= r_max
        if sigma > 0.0:
            o = 4 + 2 * k
            ot[..., 0:2] += z[..., o:o + 2 * (n - 1)].reshape(b, n, n - 1, 2) * (sigma / L)
            ot[..., 2:4] = _clip(ot[..., 2:4] + z[..., o + 2 * (n - 1):].reshape(
                b, n, n - 1, 2) * (sigma / V), 1.0)
        unseen = ~seen_robot
        ot[..., 0][unseen] = -ABSENT_RANGE
        for f in (1, 2, 3, 4):
            ot[..., f][unseen] = 0.0
        obs[..., lay["others"]] = ot.reshape(b, n, (n - 1) * OTHER_FEATURES)
        # -- formation gaps from what is seen: ccw / cw to the nearest seen robot in formation
        obs[..., lay["formation_gaps"]] = _gaps(pos, ot[..., 0:2], ot[..., 4] > 0.5) / TWO_PI
        return obs

    # -- commands --------------------------------------------------------------------------------
    def delay(self, acts: np.ndarray, heading: np.ndarray) -> np.ndarray:
        """The commands (B, N, 2) (egocentric, on the unit disc) to apply now, with ``heading``
        (B, N) rad the robots' headings now: the ones decided ``delay_steps`` steps ago; ``acts``
        (decided now) join the FIFO."""
        c, s = np.cos(heading), np.sin(heading)
        due = self.fifo[:, self.head].copy()
        self.fifo[:, self.head] = _to_world(acts, c, s)
        self.head = (self.head + 1) % self.delay_steps
        return _cap(_to_ego(due, c, s), 1.0)


def _gaps(prey: np.ndarray, others: np.ndarray, member: np.ndarray) -> np.ndarray:
    """(..., 2) rad: the angular gaps (ccw, cw) around the observed prey ``prey`` (..., 2) from
    the observer to the nearest ``member`` (..., J) of ``others`` (..., J, 2) (egocentric, any
    common length unit); 2π where there is none — ``kernels.ring._gap_pair`` on the view."""
    own = np.arctan2(-prey[..., 1], -prey[..., 0])
    rel = others - prey[..., None, :]
    diff = np.mod(np.arctan2(rel[..., 1], rel[..., 0]) - own[..., None], TWO_PI)
    ok = member & (diff > 0.0)
    gp = np.where(ok, diff, TWO_PI)
    gm = np.where(ok, TWO_PI - diff, TWO_PI)
    if gp.shape[-1] == 0:
        return np.full(prey.shape, TWO_PI)
    return np.stack((gp.min(axis=-1), gm.min(axis=-1)), axis=-1)


__all__ = ["ABSENT_RANGE", "Realism", "realism_on"]
