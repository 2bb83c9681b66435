"""Recorded trajectories and single-world snapshots: what the renderer and the plots draw from.

Neither the renderer nor the plots ever look inside an env: they take a ``Snapshot`` (one world
at one instant, with optional trails) or a ``Trajectory`` (one world over time).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .config import HuntingConfig
from .sim import HuntingSim
from .state import WorldState


@dataclass
class Snapshot:
    """One world at one instant (positions m, angles rad)."""

    robot_pos: np.ndarray  # (N, 2)
    robot_heading: np.ndarray  # (N,)
    mode: np.ndarray  # (N,) MODE_* codes, −1 = not driven by the controller
    prey_pos: np.ndarray  # (2,)
    prey_heading: float
    obstacle_pos: np.ndarray  # (M, 2)
    obstacle_radius: np.ndarray  # (M,)
    robot_radius: float
    prey_radius: float
    formation_radius: float
    time: float = 0.0
    robot_trail: np.ndarray | None = None  # (T, N, 2)
    prey_trail: np.ndarray | None = None  # (T, 2)


def snapshot(state: WorldState, cfg: HuntingConfig, b: int = 0, mode: np.ndarray | None = None,
             robot_trail: np.ndarray | None = None,
             prey_trail: np.ndarray | None = None) -> Snapshot:
    """World ``b`` of ``state`` as a Snapshot (copies)."""
    n = state.n_robots
    return Snapshot(
        robot_pos=state.robot_pos[b].copy(), robot_heading=state.robot_heading[b].copy(),
        mode=(np.full(n, -1, np.int8) if mode is None else np.asarray(mode).copy()),
        prey_pos=state.prey_pos[b].copy(), prey_heading=float(state.prey_heading[b]),
        obstacle_pos=state.obstacle_pos[b].copy(), obstacle_radius=state.obstacle_radius[b].copy(),
        robot_radius=cfg.robot_radius, prey_radius=cfg.prey_radius,
        formation_radius=cfg.formation_radius, time=float(state.time[b]),
        robot_trail=robot_trail, prey_trail=prey_trail,
    )


@dataclass
class Trajectory:
    """World ``b`` of a run over T recorded instants (reset included)."""

    cfg: HuntingConfig
    time: np.ndarray  # (T,) s
    robot_pos: np.ndarray  # (T, N, 2) m
    robot_heading: np.ndarray  # (T, N) rad
    robot_speed: np.ndarray  # (T, N) m/s
    mode: np.ndarray  # (T, N) MODE_* of the step that led here (first: tracking)
    in_formation: np.ndarray  # (T, N) bool
    prey_pos: np.ndarray  # (T, 2) m
    prey_heading: np.ndarray  # (T,) rad
    obstacle_pos: np.ndarray  # (M, 2) m
    obstacle_radius: np.ndarray  # (M,) m
    metrics: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.time.shape[0]

    def snapshot(self, t: int, trail: int | None = None) -> Snapshot:
        """Instant ``t`` with trails of the last ``trail`` instants (all when None)."""
        lo = 0 if trail is None else max(0, t + 1 - trail)
        c = self.cfg
        return Snapshot(
            robot_pos=self.robot_pos[t], robot_heading=self.robot_heading[t], mode=self.mode[t],
            prey_pos=self.prey_pos[t], prey_heading=float(self.prey_heading[t]),
            obstacle_pos=self.obstacle_pos, obstacle_radius=self.obstacle_radius,
            robot_radius=c.robot_radius, prey_radius=c.prey_radius,
            formation_radius=c.formation_radius, time=float(self.time[t]),
            robot_trail=self.robot_pos[lo:t + 1], prey_trail=self.prey_pos[lo:t + 1],
        )


class Recorder:
    """Collects world ``b`` of a ``HuntingSim`` after every step."""

    def __init__(self, sim: HuntingSim, b: int = 0) -> None:
        self.sim, self.b = sim, b
        self.rows: list[tuple] = []
        self.add()

    def add(self) -> None:
        s, b = self.sim.state, self.b
        assert s is not None
        self.rows.append((float(s.time[b]), s.robot_pos[b].copy(), s.robot_heading[b].copy(),
                          s.robot_speed[b].copy(), self.sim.memory.mode[b].copy(),
                          s.in_formation[b].copy(), s.prey_pos[b].copy(),
                          float(s.prey_heading[b])))

    def trajectory(self) -> Trajectory:
        s, b = self.sim.state, self.b
        assert s is not None
        cols = list(zip(*self.rows, strict=True))
        return Trajectory(
            cfg=self.sim.cfg, time=np.array(cols[0]), robot_pos=np.stack(cols[1]),
            robot_heading=np.stack(cols[2]), robot_speed=np.stack(cols[3]),
            mode=np.stack(cols[4]), in_formation=np.stack(cols[5]), prey_pos=np.stack(cols[6]),
            prey_heading=np.array(cols[7]), obstacle_pos=s.obstacle_pos[b].copy(),
            obstacle_radius=s.obstacle_radius[b].copy(), metrics=self.sim.metrics.summary(b),
        )


def run_scripted(cfg: HuntingConfig, seed: int = 0, steps: int | None = None,
                 stop_on_end: bool = True) -> Trajectory:
    """One episode of the paper's controller against the configured scripted prey, recorded.

    Runs ``steps`` steps (default max_cycles); with ``stop_on_end`` it stops at termination.
    """
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=seed)
    rec = Recorder(sim)
    for _ in range(cfg.max_cycles if steps is None else steps):
        out = sim.step()
        rec.add()
        if stop_on_end and (out.terminated[0] or out.truncated[0]):
            break
    return rec.trajectory()


@dataclass
class EpisodeBatch:
    """Episodes run together as one batch, each read at its own end."""

    records: list[dict[str, Any]]
    """Per episode b: ``Metrics.summary(b)`` on the step it ended, plus ``seed``, ``steps`` and
    ``terminated``."""
    trajectory: Trajectory | None
    """Episode 0 recorded up to its last step (None unless asked for)."""
    env_steps: int
    """World-steps simulated (batch size × batched steps)."""


def run_episodes(cfg: HuntingConfig, episodes: int, seed: int = 0,
                 robot_actions: Callable[[np.ndarray], np.ndarray] | None = None,
                 prey_actions: Callable[[np.ndarray], np.ndarray] | None = None,
                 record_first: bool = False) -> EpisodeBatch:
    """Run ``episodes`` episodes (episode b seeded ``seed + b``) as one ``HuntingSim`` batch.

    ``robot_actions(robot_obs (B, N, D)) -> (B, N, 2)`` and ``prey_actions(prey_obs (B, Dp))
    -> (B, 2)`` drive the robots / the prey; None = the built-in controller / the scripted
    model. Finished episodes keep stepping (the batch moves together) but their record is
    taken on the step they ended and never read again; stepping stops when all have ended.
    """
    if not (isinstance(episodes, (int, np.integer)) and episodes >= 1):
        raise ValueError(f"episodes={episodes!r} is invalid: allowed an integer >= 1")
    b = int(episodes)
    sim = HuntingSim(cfg, b)
    sim.reset(seed=seed)
    recorder = Recorder(sim, 0) if record_first else None
    records: list[dict[str, Any] | None] = [None] * b
    finished = np.zeros(b, dtype=bool)
    steps = 0
    while not finished.all():
        ra = None if robot_actions is None else robot_actions(sim.robot_obs)
        pa = None if prey_actions is None else prey_actions(sim.prey_obs)
        out = sim.step(ra, pa)
        steps += 1
        if recorder is not None and not finished[0]:
            recorder.add()
        ended = (out.terminated | out.truncated) & ~finished
        for k in np.flatnonzero(ended):
            records[k] = {**sim.metrics.summary(int(k)), "seed": int(seed) + int(k),
                          "steps": int(sim.state.steps[k]),
                          "terminated": bool(out.terminated[k])}
        finished |= ended
    traj = None
    if recorder is not None:
        traj = recorder.trajectory()
        traj.metrics = dict(records[0])  # its metrics at its own end, not the batch's
    return EpisodeBatch([r for r in records if r is not None], traj, steps * b)
