"""No body passes through an obstacle or a wall (issue 22): every body's motion within a step is
swept against the obstacles (inflated by its radius) and the walls (shrunk by it); at its first
contact it stops at the surface and slides along it (``kernels.physics.step_physics``).

Measured on v1 (ends projected, paths not swept): at dt = 0.5 a prey driven at an obstacle of
radius 0.05 m ended on its far side and nothing was recorded; a robot passed through too. Here:
large steps (0.5, 1, 2 s) and tiny obstacles (0.05, 0.01 m), head on, at a grazing angle and
through a gap too narrow for the body; every expectation is a hand computation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_core_safety import _world as _safety_world  # the one world builder

from hunting_env.core.config import make_config
from hunting_env.core.events import update_formation, update_metrics
from hunting_env.core.kernels.util import RESOLVE_TOL
from hunting_env.core.sim import HuntingSim
from hunting_env.core.state import Metrics, WorldState
from hunting_env.core.world import step_world

DTS = (0.5, 1.0, 2.0)
RADII = (0.05, 0.01)
FAR = (-40.0, -40.0)  # where the bodies not under test wait, motionless
ARENA = (-50.0, -50.0, 50.0, 50.0)


def _world(robot_pos, prey_pos, obstacles) -> WorldState:
    """One world at rest (test_core_safety's builder): robots at ``robot_pos`` (N, 2), the prey
    at ``prey_pos``, circular ``obstacles`` (x, y, radius)."""
    return _safety_world(robot_pos, obstacles, prey_pos=prey_pos)


class _Run:
    """A world stepped with fixed commands, its metrics folded in after every step."""

    def __init__(self, cfg, state: WorldState) -> None:
        self.cfg, self.s = cfg, state
        self.m = Metrics.fresh(1, state.n_robots, state.obstacle_pos.shape[1])
        self.robot_paths: list[np.ndarray] = []
        self.prey_paths: list[np.ndarray] = []

    def step(self, robot_vel=(0.0, 0.0), prey_heading=0.0, prey_speed=0.0) -> None:
        before = update_formation(self.s, self.cfg)
        vel = np.broadcast_to(np.asarray(robot_vel, float), (1, self.s.n_robots, 2)).copy()
        paths = step_world(self.s, vel, np.array([prey_heading]), np.array([prey_speed]),
                           self.cfg)
        self.robot_paths.append(paths.robot_path[0].copy())
        self.prey_paths.append(paths.prey_path[0].copy())
        update_metrics(self.s, self.m, paths, before, self.cfg)


def _cfg(dt: float, substeps: int = 1, arena=ARENA):
    return make_config(scenario="random", n_robots=1, capture="contact", n_obstacles=0, dt=dt,
                       substeps=substeps, arena=arena, max_cycles=100)


def _depth(pos, radius, state, arena=ARENA) -> float:
    """Deepest overlap (m) of discs of ``radius`` at ``pos`` (K, 2) with an obstacle or a wall
    (≤ 0: none)."""
    pos = np.atleast_2d(pos)
    gap = (np.linalg.norm(pos[:, None, :] - state.obstacle_pos[0][None], axis=-1)
           - state.obstacle_radius[0][None] - radius)
    x0, y0, x1, y1 = arena
    walls = np.stack([pos[:, 0] - x0, x1 - pos[:, 0], pos[:, 1] - y0, y1 - pos[:, 1]]) - radius
    return float(max(-gap.min(), -walls.min()))


# -- head on: the body stops at the surface, the contact is recorded at its time -----------------


@pytest.mark.parametrize("dt", DTS)
@pytest.mark.parametrize("radius", RADII)
def test_the_prey_driven_at_a_thin_obstacle_stops_at_it(dt, radius):
    """Straight at an obstacle 1 m ahead (reached within the first step at every dt): the prey
    ends on the near side, touching it, and stays there; one prey–obstacle contact, at the
    time it reached the surface: (1 − radius − prey_radius) / prey_speed."""
    cfg = _cfg(dt)
    pr, vp = cfg.prey_radius, cfg.prey_speed
    run = _Run(cfg, _world([FAR], (0.0, 0.0), [(1.0, 0.0, radius)]))
    for _ in range(3):
        run.step(prey_heading=0.0, prey_speed=vp)
        x, y = run.s.prey_pos[0]
        assert x < 1.0, "the prey is on the obstacle's far side"
        assert _depth(run.s.prey_pos, pr, run.s) <= RESOLVE_TOL
        assert x == pytest.approx(1.0 - radius - pr, abs=RESOLVE_TOL) and abs(y) < 1e-12
    m = run.m.summary(0)
    assert m["prey_obstacle_collisions"] == 1  # resting on it afterwards is no new onset
    assert m["time_to_prey_obstacle_collision"] == pytest.approx((1.0 - radius - pr) / vp,
                                                                 rel=0, abs=1e-12)
    assert m["prey_wall_collisions"] == 0 and math.isnan(m["time_to_prey_wall_collision"])
    # the swept path is the motion that happened: it ends where the prey stopped
    np.testing.assert_allclose(run.prey_paths[0][-1], run.s.prey_pos[0], rtol=0, atol=1e-12)
    assert run.m.prey_path_length[0] == pytest.approx(1.0 - radius - pr, abs=1e-9)


@pytest.mark.parametrize("dt", DTS)
@pytest.mark.parametrize("radius", RADII)
@pytest.mark.parametrize("substeps", [1, 4])
def test_a_robot_driven_at_a_thin_obstacle_stops_at_it(dt, radius, substeps):
    """Straight at an obstacle 1 m ahead: the robot ends on the near side touching it (v1: on
    the far side), counted as one obstacle contact (the events find it on the swept path, the
    sub-step points of the motion that happened), at the exact time it reached the surface,
    τ = (1 − radius − d) / robot_speed (from the sweep: within the sub-step the robot does not
    move at constant velocity)."""
    cfg = _cfg(dt, substeps)
    d, v = cfg.robot_radius, cfg.robot_speed
    run = _Run(cfg, _world([(0.0, 0.0)], FAR, [(1.0, 0.0, radius)]))
    for _ in range(3):
        run.step(robot_vel=(v, 0.0))
        x, y = run.s.robot_pos[0, 0]
        assert x < 1.0, "the robot is on the obstacle's far side"
        assert _depth(run.s.robot_pos[0], d, run.s) <= RESOLVE_TOL
        assert x == pytest.approx(1.0 - radius - d, abs=RESOLVE_TOL) and abs(y) < 1e-12
    tau = (1.0 - radius - d) / v
    m = run.m.summary(0)
    assert m["obstacle_collisions"] == 1
    assert m["time_to_obstacle_collision"] == pytest.approx(tau, rel=0, abs=1e-12)
    for path in run.robot_paths:  # no sub-step point beyond the surface either
        assert (path[:, 0, 0] <= 1.0 - radius - d + RESOLVE_TOL).all()
    assert run.m.path_length[0, 0] == pytest.approx(1.0 - radius - d, abs=1e-9)


@pytest.mark.parametrize("dt", DTS)
def test_bodies_driven_at_a_wall_stop_on_it_and_the_prey_records_it(dt):
    """Straight at the wall x = 1 (arena (−50, −50, 1, 50)), reached within the first step:
    both bodies end on it (x = 1 − radius), one wall contact each, at (1 − radius − x0) /
    speed (the robot's: ``wall_collisions``, not an obstacle collision)."""
    arena = (-50.0, -50.0, 1.0, 50.0)
    cfg = _cfg(dt, arena=arena)
    d, pr, v, vp = cfg.robot_radius, cfg.prey_radius, cfg.robot_speed, cfg.prey_speed
    run = _Run(cfg, _world([(0.0, 5.0)], (0.0, -5.0), np.zeros((0, 3))))
    for _ in range(2):
        run.step(robot_vel=(v, 0.0), prey_heading=0.0, prey_speed=vp)
        assert run.s.robot_pos[0, 0, 0] == pytest.approx(1.0 - d, abs=1e-12)
        assert run.s.prey_pos[0, 0] == pytest.approx(1.0 - pr, abs=1e-12)
    m = run.m.summary(0)
    assert m["prey_wall_collisions"] == 1 and m["prey_obstacle_collisions"] == 0
    assert m["time_to_prey_wall_collision"] == pytest.approx((1.0 - pr) / vp, abs=1e-12)
    assert m["wall_collisions"] == 1 and m["obstacle_collisions"] == 0  # the robot's, likewise
    assert m["time_to_wall_collision"] == pytest.approx((1.0 - d) / v, abs=1e-12)


# -- grazing: a body that only touches is not stopped; a slide keeps its tangential progress ------


@pytest.mark.parametrize("dt", DTS)
@pytest.mark.parametrize("miss", [1e-6, 1e-9])
def test_a_body_that_only_grazes_an_obstacle_is_not_stopped(dt, miss):
    """A path that passes the inflated obstacle ``miss`` m outside it (down to a nanometre):
    both bodies move as if it were not there (to 1e-12 m) and no contact is recorded."""
    cfg = _cfg(dt)
    d, pr, v, vp = cfg.robot_radius, cfg.prey_radius, cfg.robot_speed, cfg.prey_speed
    r_o = 0.05
    obstacles = [(1.0, 5.0 + r_o + d + miss, r_o), (1.0, -5.0 - r_o - pr - miss, r_o)]
    run = _Run(cfg, _world([(0.0, 5.0)], (0.0, -5.0), obstacles))
    free = _Run(cfg, _world([(0.0, 5.0)], (0.0, -5.0), [(30.0, 30.0, r_o)] * 2))
    for r in (run, free):
        r.step(robot_vel=(v, 0.0), prey_heading=0.0, prey_speed=vp)
    np.testing.assert_allclose(run.s.robot_pos, free.s.robot_pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.s.prey_pos, free.s.prey_pos, rtol=0, atol=1e-12)
    m = run.m.summary(0)
    assert m["prey_obstacle_collisions"] == 0 and m["obstacle_collisions"] == 0


def _slide_end(e, v, dt, rho):
    """Where a body driven at ``v`` m/s along +x for ``dt`` s, starting 1 m left of the centre
    of a circle of radius rho with its line ``e`` m above the centre (0 < e < rho), ends
    relative to that centre, and when it touches: at (−√(ρ² − e²), e), after t₀ = (1 −
    √(ρ² − e²)) / v. Held by the circle, it moves with its drive's tangential part: the angle
    θ between the normal and the drive grows as dθ/dt = (v/ρ) sin θ from θ₀ = asin(e/ρ), so
    tan(θ/2) = tan(θ₀/2) e^{v t/ρ}; at θ = 90° (the top, after ρ/v · ln(1/tan(θ₀/2))) it
    leaves and goes straight on. Returns ((x, y), t₀)."""
    t0 = (1.0 - math.sqrt(rho * rho - e * e)) / v
    rest = dt - t0
    q0 = math.tan(0.5 * math.asin(e / rho))
    t_top = rho / v * math.log(1.0 / q0)
    if rest >= t_top:
        return (v * (rest - t_top), rho), t0
    phi = math.pi - 2.0 * math.atan(q0 * math.exp(v * rest / rho))
    return (rho * math.cos(phi), rho * math.sin(phi)), t0


@pytest.mark.parametrize("dt", DTS)
@pytest.mark.parametrize("radius", RADII)
def test_a_body_driven_at_a_grazing_angle_slides_round_and_goes_on(dt, radius):
    """A path that cuts the inflated obstacle 40 % of its radius deep: the body stops at the
    surface and slides round it with its drive's tangential part (past the top it goes
    straight on: at the larger steps it ends beside or past the obstacle, not held up),
    never inside it, where the hand computation puts it (``_slide_end``); the prey records
    the contact at its exact time."""
    cfg = _cfg(dt)
    d, pr, v, vp = cfg.robot_radius, cfg.prey_radius, cfg.robot_speed, cfg.prey_speed
    rho_r, rho_p = radius + d, radius + pr
    e_r, e_p = 0.6 * rho_r, 0.6 * rho_p
    ox = 1.0
    obstacles = [(ox, 5.0 - e_r, radius), (ox, -5.0 - e_p, radius)]
    run = _Run(cfg, _world([(0.0, 5.0)], (0.0, -5.0), obstacles))
    run.step(robot_vel=(v, 0.0), prey_heading=0.0, prey_speed=vp)
    for pos, rho, e, oy, speed in ((run.s.robot_pos[0, 0], rho_r, e_r, 5.0 - e_r, v),
                                   (run.s.prey_pos[0], rho_p, e_p, -5.0 - e_p, vp)):
        end, _ = _slide_end(e, speed, dt, rho)
        np.testing.assert_allclose(pos - (ox, oy), end, rtol=0, atol=1e-9)
    assert _depth(run.s.robot_pos[0], d, run.s) <= RESOLVE_TOL
    assert _depth(run.s.prey_pos, pr, run.s) <= RESOLVE_TOL
    m = run.m.summary(0)
    assert m["obstacle_collisions"] == 1 and m["prey_obstacle_collisions"] == 1
    assert m["time_to_obstacle_collision"] == pytest.approx(_slide_end(e_r, v, dt, rho_r)[1],
                                                            abs=1e-12)
    assert m["time_to_prey_obstacle_collision"] == pytest.approx(
        _slide_end(e_p, vp, dt, rho_p)[1], abs=1e-12)


@pytest.mark.parametrize("dt", DTS)
def test_a_body_pressed_along_a_wall_keeps_its_progress_along_it(dt):
    """Driven at 45° into the wall y = 1: the body stops on it and slides along it with its
    drive's tangential part, v/√2, for the rest of the step."""
    arena = (-50.0, -50.0, 50.0, 1.0)
    cfg = _cfg(dt, arena=arena)
    pr, vp = cfg.prey_radius, cfg.prey_speed
    run = _Run(cfg, _world([FAR], (0.0, 0.0), np.zeros((0, 3))))
    run.s.prey_heading[0] = math.pi / 4  # already heading there: a straight path
    run.step(prey_heading=math.pi / 4, prey_speed=vp)
    wall = 1.0 - pr
    step = vp * dt
    along = wall + (step - wall * math.sqrt(2.0)) / math.sqrt(2.0)  # to the wall, then along
    np.testing.assert_allclose(run.s.prey_pos[0], (along, wall), rtol=0, atol=1e-12)
    assert run.m.summary(0)["time_to_prey_wall_collision"] == pytest.approx(
        wall * math.sqrt(2.0) / vp, abs=1e-12)


# -- a gap too narrow for the body --------------------------------------------------------------


@pytest.mark.parametrize("dt", DTS)
@pytest.mark.parametrize("radius", RADII)
def test_a_body_driven_into_a_gap_too_narrow_stops_in_its_mouth(dt, radius):
    """Two thin obstacles 0.5 m apart (centres) — the bodies (radius 0.3 m) do not fit between
    them. Driven straight at the middle, each stops where it touches both (the inflated circles'
    meeting point on the centre line) and stays there: never through, never inside."""
    cfg = _cfg(dt)
    d, pr, v, vp = cfg.robot_radius, cfg.prey_radius, cfg.robot_speed, cfg.prey_speed
    g, ox = 0.25, 1.0
    obstacles = [(ox, 5.0 + g, radius), (ox, 5.0 - g, radius),
                 (ox, -5.0 + g, radius), (ox, -5.0 - g, radius)]
    run = _Run(cfg, _world([(0.0, 5.0)], (0.0, -5.0), obstacles))
    for _ in range(3):
        run.step(robot_vel=(v, 0.0), prey_heading=0.0, prey_speed=vp)
        for pos, r, yc in ((run.s.robot_pos[0, 0], d, 5.0), (run.s.prey_pos[0], pr, -5.0)):
            mouth = ox - math.sqrt((radius + r) ** 2 - g * g)
            assert pos[0] < ox
            np.testing.assert_allclose(pos, (mouth, yc), rtol=0, atol=1e-9)
        assert _depth(run.s.robot_pos[0], d, run.s) <= RESOLVE_TOL
        assert _depth(run.s.prey_pos, pr, run.s) <= RESOLVE_TOL
    m = run.m.summary(0)
    assert m["prey_obstacle_collisions"] == 2  # it touches both, once each
    assert m["obstacle_collisions"] == 2


def test_a_gap_wide_enough_is_passed_untouched():
    """The same two obstacles 1 m apart (gap 0.9 m between surfaces at radius 0.05 m): the bodies
    (0.6 m wide) pass between them as if they were not there."""
    cfg = _cfg(1.0)
    v, vp = cfg.robot_speed, cfg.prey_speed
    obstacles = [(1.0, 5.5, 0.05), (1.0, 4.5, 0.05), (1.0, -4.5, 0.05), (1.0, -5.5, 0.05)]
    run = _Run(cfg, _world([(0.0, 5.0)], (0.0, -5.0), obstacles))
    run.step(robot_vel=(v, 0.0), prey_heading=0.0, prey_speed=vp)
    np.testing.assert_allclose(run.s.robot_pos[0, 0], (v, 5.0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.s.prey_pos[0], (vp, -5.0), rtol=0, atol=1e-12)
    m = run.m.summary(0)
    assert m["obstacle_collisions"] == 0 and m["prey_obstacle_collisions"] == 0


# -- random thin obstacles: no body crosses one ----------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_random_thin_obstacles_are_never_crossed(seed):
    """Robots and the prey under random full-speed commands at dt = 1 s (8 sub-steps) among 12
    obstacles of radius 0.01–0.05 m, 40 steps: after every step no body is inside an obstacle
    or a wall, and no swept path (its sub-step points joined) comes within an obstacle's own
    radius of its centre — a body that reaches one stops at it or slides round it. (v1: the
    paths ran straight through; a sub-step's chord of 0.375 m between points outside an
    inflated obstacle stays ≥ 0.24 m from its centre.)"""
    rng = np.random.default_rng(seed)
    arena = (0.0, 0.0, 12.0, 12.0)
    cfg = make_config(scenario="random", n_robots=3, n_obstacles=0, dt=1.0, substeps=8,
                      arena=arena, max_cycles=100, formation_radius=1.0)
    d, pr = cfg.robot_radius, cfg.prey_radius
    obstacles = np.column_stack([rng.uniform(1.0, 11.0, (12, 2)), rng.uniform(0.01, 0.05, 12)])
    while True:
        pos = rng.uniform(0.5, 11.5, (4, 2))
        s = _world(pos[:3], pos[3], obstacles)
        if (_depth(pos[:3], d + 0.01, s, arena) < 0 and _depth(pos[3], pr + 0.01, s, arena) < 0
                and min(np.linalg.norm(pos[i] - pos[j]) for i in range(3)
                        for j in range(i + 1, 3)) > 2 * d):
            break
    run = _Run(cfg, s)
    contacts = 0
    for _ in range(40):
        a = rng.uniform(-np.pi, np.pi, 3)
        run.step(robot_vel=3.0 * np.stack([np.cos(a), np.sin(a)], -1),
                 prey_heading=rng.uniform(-np.pi, np.pi), prey_speed=2.0)
        assert _depth(run.s.robot_pos[0], d, run.s, arena) <= RESOLVE_TOL
        assert _depth(run.s.prey_pos, pr, run.s, arena) <= RESOLVE_TOL
        paths = [*np.moveaxis(run.robot_paths[-1], 1, 0), run.prey_paths[-1]]
        for path in paths:
            p0, seg = path[:-1], np.diff(path, axis=0)
            ln2 = np.maximum((seg * seg).sum(-1), 1e-300)
            for ox, oy, r_o in obstacles:
                t = np.clip(((np.array([ox, oy]) - p0) * seg).sum(-1) / ln2, 0.0, 1.0)
                near = np.linalg.norm(p0 + t[:, None] * seg - (ox, oy), axis=-1)
                assert (near > r_o).all(), "a path crossed an obstacle"
    contacts = run.m.obstacle_collisions[0] + run.m.prey_obstacle_collisions[0]
    assert contacts > 0  # the case does reach obstacles


# -- robot–wall contact onsets, through the simulator from given starts ---------------------------
# A box arena (−5, −5, 5, 5): a robot of radius d rests on wall x_max at x = 5 − d. The prey waits
# motionless in a corner region, the robots are driven by direct actions (world-frame
# velocities as fractions of robot_speed, turned into each robot's egocentric frame).

BOX = (-5.0, -5.0, 5.0, 5.0)


def _box_sim(dt: float, robot_pos, substeps: int = 1, obstacles=None) -> HuntingSim:
    """One world in BOX, robots at ``robot_pos`` (N, 2) heading +x, the prey at rest at
    (−3, −3); ``obstacles`` (K, 3) fill the config's K obstacle slots."""
    n, k = len(robot_pos), 0 if obstacles is None else len(obstacles)
    cfg = make_config(scenario="random", n_robots=n, capture="contact", n_obstacles=k, dt=dt,
                      substeps=substeps, arena=BOX, max_cycles=100)
    sim = HuntingSim(cfg, 1)
    options = {"robot_pos": [robot_pos], "robot_heading": [[0.0] * n],
               "prey_pos": [[-3.0, -3.0]], "prey_speed": [0.0]}
    if obstacles is not None:
        options["obstacles"] = [obstacles]
    sim.reset(seed=0, options=options)
    return sim


def _go(sim: HuntingSim, vel) -> dict:
    """One step with every robot driven at world-frame velocity ``vel`` ((2,) or (N, 2),
    fractions of robot_speed), the prey held still; returns the metrics' summary."""
    h = sim.state.robot_heading[0]
    v = np.broadcast_to(np.asarray(vel, float), (len(h), 2))
    c, s = np.cos(h), np.sin(h)
    ego = np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], -1)
    sim.step(ego[None], np.zeros((1, 2)))
    return sim.metrics.summary(0)


@pytest.mark.parametrize("dt", DTS)
@pytest.mark.parametrize("substeps", [1, 4])
def test_a_robot_driven_into_a_wall_counts_one_onset_at_its_exact_time(dt, substeps):
    """From (3, 0) straight at wall x_max = 5: it touches at (5 − 3 − d) / v, reached in the
    first or the second step, and stays pressed into it for 4 steps: one onset, at that time,
    not an obstacle collision and not the prey's."""
    sim = _box_sim(dt, [[3.0, 0.0]], substeps)
    d, v = sim.cfg.robot_radius, sim.cfg.robot_speed
    for _ in range(4):
        m = _go(sim, (1.0, 0.0))
    np.testing.assert_allclose(sim.state.robot_pos[0, 0], (5.0 - d, 0.0), rtol=0, atol=1e-12)
    assert m["wall_collisions"] == 1
    assert m["time_to_wall_collision"] == pytest.approx((2.0 - d) / v, rel=0, abs=1e-12)
    assert m["obstacle_collisions"] == 0 and math.isnan(m["time_to_obstacle_collision"])
    assert m["prey_wall_collisions"] == 0
    assert sim.metrics.wall_contact[0, 0].tolist() == [False, True, False, False]


def test_a_robot_resting_and_sliding_on_a_wall_is_no_new_onset():
    """On wall x_max after one onset: pressed into it at 45° (it slides up at v/√2), then
    driven along it both ways: still one onset, and it moved along the wall as the slide
    says (x stays 5 − d)."""
    dt = 0.5
    sim = _box_sim(dt, [[3.0, 0.0]])
    d, v = sim.cfg.robot_radius, sim.cfg.robot_speed
    counts, ys = [], []
    for vel in [(1.0, 0.0), (1.0, 0.0), (math.sqrt(0.5), math.sqrt(0.5)), (0.0, 1.0),
                (0.0, -1.0), (1.0, 0.0)]:
        counts.append(_go(sim, vel)["wall_collisions"])
        ys.append(sim.state.robot_pos[0, 0, 1])
        if len(counts) >= 2:
            assert sim.state.robot_pos[0, 0, 0] == pytest.approx(5.0 - d, abs=1e-12)
    assert counts == [0, 1, 1, 1, 1, 1]
    slide = v * dt / math.sqrt(2.0)
    np.testing.assert_allclose(ys, [0.0, 0.0, slide, slide + v * dt, slide, slide], rtol=0,
                               atol=1e-12)
    assert sim.metrics.time_to_wall_collision[0] == pytest.approx((2.0 - d) / v, abs=1e-12)


def test_a_robot_that_leaves_a_wall_and_comes_back_counts_two_onsets():
    """Onto wall x_max (onset 1 at (2 − d) / v), back 0.75 m, then at it again (onset 2, 0.25 s
    into that step): two onsets, the first one's time kept."""
    dt = 0.5
    sim = _box_sim(dt, [[3.0, 0.0]])
    d, v = sim.cfg.robot_radius, sim.cfg.robot_speed
    counts = [_go(sim, vel)["wall_collisions"]
              for vel in [(1.0, 0.0), (1.0, 0.0), (-0.5, 0.0), (1.0, 0.0), (1.0, 0.0)]]
    assert counts == [0, 1, 1, 2, 2]
    assert sim.metrics.time_to_wall_collision[0] == pytest.approx((2.0 - d) / v, abs=1e-12)
    assert sim.metrics.obstacle_collisions[0] == 0


@pytest.mark.parametrize("short", [0.01, 1e-6])
def test_a_robot_that_stops_short_of_a_wall_counts_none(short):
    """Driven at wall x_max and stopped ``short`` m before it (1.5 m, then the rest less
    ``short``), then held still: no onset, no time, not in contact."""
    dt = 0.5
    sim = _box_sim(dt, [[3.0, 0.0]])
    d, v = sim.cfg.robot_radius, sim.cfg.robot_speed
    rest = 5.0 - d - short - 3.0 - v * dt
    for vel in [(1.0, 0.0), (rest / (v * dt), 0.0), (0.0, 0.0), (0.0, 0.0)]:
        m = _go(sim, vel)
    assert sim.state.robot_pos[0, 0, 0] == pytest.approx(5.0 - d - short, abs=1e-12)
    assert m["wall_collisions"] == 0 and math.isnan(m["time_to_wall_collision"])
    assert not sim.metrics.wall_contact.any()


@pytest.mark.parametrize("start", [(3.5, 3.5), (3.5, 4.0)])
def test_a_robot_driven_into_a_corner_counts_both_walls(start):
    """At 45° into the corner (5, 5) from ``start``: from (3.5, 3.5) it meets both walls at
    once, at 1.2 √2 / v; from (3.5, 4) it meets y_max first, at 0.7 √2 / v, and slides along it
    into x_max. Two onsets (x_max and y_max, each on its own), the robot in the corner, and
    held there for two more steps no further one."""
    sim = _box_sim(1.0, [start])
    d, v = sim.cfg.robot_radius, sim.cfg.robot_speed
    for _ in range(3):
        m = _go(sim, (math.sqrt(0.5), math.sqrt(0.5)))
    np.testing.assert_allclose(sim.state.robot_pos[0, 0], (5.0 - d, 5.0 - d), rtol=0,
                               atol=1e-12)
    assert m["wall_collisions"] == 2 and m["obstacle_collisions"] == 0
    first = (5.0 - d - max(start)) * math.sqrt(2.0) / v
    assert m["time_to_wall_collision"] == pytest.approx(first, rel=0, abs=1e-12)
    assert sim.metrics.wall_contact[0, 0].tolist() == [False, True, False, True]


def test_robot_wall_and_robot_obstacle_contacts_are_counted_apart():
    """Robot 0 from (3, 0) into wall x_max, robot 1 from (−3, 0) back into an obstacle of
    radius 0.2 at (−4, 0), both in the first step: one wall onset at (2 − d) / v and one
    obstacle onset at (1 − 0.2 − d) / v, each in its own count and state."""
    sim = _box_sim(1.0, [[3.0, 0.0], [-3.0, 0.0]], obstacles=[[-4.0, 0.0, 0.2]])
    d, v = sim.cfg.robot_radius, sim.cfg.robot_speed
    for _ in range(2):
        m = _go(sim, [(1.0, 0.0), (-1.0, 0.0)])
    assert m["wall_collisions"] == 1 and m["obstacle_collisions"] == 1
    assert m["time_to_wall_collision"] == pytest.approx((2.0 - d) / v, abs=1e-12)
    assert m["time_to_obstacle_collision"] == pytest.approx((0.8 - d) / v, abs=1e-12)
    assert sim.metrics.wall_contact[0].tolist() == [[False, True, False, False], [False] * 4]
    assert sim.metrics.obstacle_contact[0, :, 0].tolist() == [False, True]
