"""The hard scripted prey (core/prey.py): 'jink' at its turn limit and 'breakout' through the
ring before it closes — each law checked on constructed states, and each against the paper's
controller where it should be harder than the gap prey it extends; and the safety layer every
scripted prey passes its heading through (``prey_avoid_surfaces``): off obstacles and walls,
out of a corner, and no change at all in open space."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hunting_env.core.config import PREY_MODELS, make_config
from hunting_env.core.geometry import angle_of, unit, wrap_angle
from hunting_env.core.prey import (
    BREAKOUT_LEAD,
    JINK_AMPLITUDE,
    breakout_heading,
    gap_heading,
    prey_heading_command,
)
from hunting_env.core.rollout import run_episodes
from hunting_env.core.sim import HuntingSim


def _world(cfg, robots, prey_heading: float = 0.0, in_formation=None, robot_vel=None):
    """A one-world state: the prey at the origin, robots at ``robots`` (N, 2) m moving at
    ``robot_vel`` (N, 2) m/s (still by default) — a start set through ``reset(options=…)``;
    ``in_formation`` (N,) is what the formation latch must give for it (none by default)."""
    sim = HuntingSim(cfg, 1)
    n = cfg.n_robots
    vel = np.zeros((n, 2)) if robot_vel is None else np.asarray(robot_vel, float)
    sim.reset(seed=0, options={"prey_pos": [[0.0, 0.0]], "prey_heading": [prey_heading],
                               "robot_pos": np.asarray(robots, float)[None],
                               "robot_speed": np.linalg.norm(vel, axis=1)[None],
                               "robot_heading": angle_of(vel)[None]})
    want = np.zeros(n, bool) if in_formation is None else np.asarray(in_formation)
    np.testing.assert_array_equal(sim.state.in_formation[0], want)  # latched by the start
    return sim


def test_jink_turns_at_its_limit_about_the_gap_bisector():
    """Far, still robots: after the first swing the jink prey turns at exactly its limit on
    almost every step and its heading stays within ±A (+ one step) of the gap bisector."""
    cfg = make_config(scenario="random", n_obstacles=0, prey="jink", max_cycles=10**6)
    robots = 40.0 * unit(np.array([0.4, 1.9, 3.3, 4.6]))
    sim = _world(cfg, robots)
    limit = cfg.prey_turn_rate * cfg.dt
    turns, offsets = [], []
    for k in range(100):
        before = float(sim.state.prey_heading[0])
        sim.step(np.zeros((1, 4, 2)))  # the robots stay put
        if k >= 15:
            turns.append(abs(wrap_angle(sim.state.prey_heading[0] - before)))
            offsets.append(wrap_angle(sim.state.prey_heading[0]
                                      - gap_heading(sim.state, cfg)[0]))
    turns, offsets = np.array(turns), np.array(offsets)
    assert np.mean(np.isclose(turns, limit, atol=1e-9)) > 0.85
    assert np.abs(offsets).max() <= JINK_AMPLITUDE + limit + 1e-9
    assert offsets.min() < -0.8 * JINK_AMPLITUDE and offsets.max() > 0.8 * JINK_AMPLITUDE


def test_jink_period_follows_the_turn_limit():
    """The swing's half period is the time to sweep 2A at the limit: halve the limit and the
    same command holds twice as long."""
    for rate in (math.pi / 2, math.pi / 4):
        cfg = make_config(scenario="random", n_obstacles=0, prey="jink", prey_turn_rate=rate)
        sim = _world(cfg, 40.0 * unit(np.array([0.4, 1.9, 3.3, 4.6])))
        s = sim.state
        half = 2 * JINK_AMPLITUDE / rate
        base = gap_heading(s, cfg)[0]
        offs = []
        for t in np.arange(0.0, 2 * half, cfg.dt / 4):
            s.time[:] = t - cfg.dt  # the command is for the end of the step
            offs.append(wrap_angle(prey_heading_command(s, cfg)[0] - base))
        offs = np.array(offs)
        switch = np.flatnonzero(np.diff(np.sign(offs)))
        np.testing.assert_allclose(np.array(switch[:1]) * cfg.dt / 4, half, atol=cfg.dt / 4)


def test_breakout_ignores_robots_in_formation_and_runs_from_the_late_one():
    """Three robots in formation and one still approaching (moving with the prey: no lead):
    the prey heads straight away from the late robot, whatever the ring around it."""
    cfg = make_config(scenario="random", n_obstacles=0, prey="breakout")
    robots = [(2.0, 0.0), (-1.0, 1.7), (-1.0, -1.7), (0.0, 9.0)]
    vel = np.tile(unit(0.0) * cfg.prey_speed, (4, 1))  # everyone moves like the prey
    sim = _world(cfg, robots, in_formation=[True, True, True, False], robot_vel=vel)
    h = breakout_heading(sim.state, cfg)[0]
    assert wrap_angle(h - (-math.pi / 2)) == pytest.approx(0.0, abs=1e-12)
    # Every robot in formation: it is the gap prey.
    sim.state.in_formation[:] = True
    np.testing.assert_array_equal(breakout_heading(sim.state, cfg), gap_heading(sim.state, cfg))


def test_breakout_leads_the_approaching_robots():
    """A late robot crossing sideways is fled where it will be (lead BREAKOUT_LEAD of its
    arrival time), not where it is."""
    cfg = make_config(scenario="random", n_robots=3, n_obstacles=0, prey="breakout")
    robots = [(2.0, 0.0), (-2.0, 0.0), (0.0, 9.0)]
    vel = np.array([[cfg.prey_speed, 0.0], [cfg.prey_speed, 0.0], [3.0, 0.0]])
    sim = _world(cfg, robots, in_formation=[True, True, False], robot_vel=vel)
    h = breakout_heading(sim.state, cfg)[0]
    tau = 9.0 / cfg.robot_speed
    ahead = np.array([0.0, 9.0]) + BREAKOUT_LEAD * tau * np.array([3.0 - cfg.prey_speed, 0.0])
    assert wrap_angle(h - (angle_of(ahead) + math.pi)) == pytest.approx(0.0, abs=1e-12)
    assert abs(wrap_angle(h - (-math.pi / 2))) > 0.05  # not the current position's opposite


@pytest.mark.slow
def test_breakout_no_longer_beats_the_paper_controller():
    """vp/vi = 0.9, random scenarios, capture by contact: the paper's controller catches the gap
    prey and the breakout prey every time. (v1 caught the breakout prey in at most half the
    episodes: the last robot, fled straight, had to pass the ring of robots already in
    formation with 0.3 m/s to spare, and the formation robots never made room for it. v2's
    ring counts a robot within reach as a member and opens its slot; the robot joins through
    it.)"""
    rates = {}
    for prey in ("gap", "breakout"):
        for tracking in ("deviated", "pure"):
            cfg = make_config(scenario="random", prey=prey, prey_speed=2.7, tracking=tracking,
                              capture="contact")
            recs = run_episodes(cfg, 20, seed=0).records
            rates[prey, tracking] = np.mean([r["captured"] for r in recs])
    assert rates["gap", "deviated"] >= 0.9
    assert rates["breakout", "deviated"] >= 0.9
    assert rates["breakout", "pure"] >= 0.9


# -- the surface-avoidance layer (prey_avoid_surfaces) -----------------------------------------
STILL_ROBOTS = np.array([[-40.0, 0.0], [-40.0, 3.0], [-40.0, -3.0], [-43.0, 0.0]])
"""Far behind the prey, held still (zero actions): they never come near it."""
ARENA = (-12.0, -12.0, 12.0, 12.0)
CORNER_ROBOTS = np.array([[-10.0, -10.0], [-7.0, -10.0], [-10.0, -7.0], [-7.0, -7.0]])


def _prey_run(avoid: bool, dt: float, seconds: float, prey_pos=(0.0, 0.0),
              prey_heading: float = 0.0, obstacles=None, robots=STILL_ROBOTS, prey="straight",
              **overrides):
    """One world from a constructed start (``reset(options=…)``), the robots still: the
    prey's metrics and its path (T + 1, 2) m over ``seconds``."""
    cfg = make_config(scenario="random", prey=prey, dt=dt, max_cycles=10**6,
                      prey_avoid_surfaces=avoid,
                      n_obstacles=0 if obstacles is None else len(obstacles), **overrides)
    sim = HuntingSim(cfg, 1)
    options = {"prey_pos": [list(prey_pos)], "prey_heading": [prey_heading],
               "robot_pos": np.asarray(robots, float)[None], "robot_speed": np.zeros((1, 4))}
    if obstacles is not None:
        options["obstacles"] = np.asarray(obstacles, float)[None]
    sim.reset(seed=0, options=options)
    path = [sim.state.prey_pos[0].copy()]
    for _ in range(int(round(seconds / dt))):
        sim.step(np.zeros((1, 4, 2)))
        path.append(sim.state.prey_pos[0].copy())
    return sim.metrics, np.array(path)


@pytest.mark.parametrize("dt", [0.1, 0.5])
@pytest.mark.parametrize("radius", [0.05, 1.0])
def test_straight_prey_aimed_at_an_obstacle_keeps_off_it(radius, dt):
    """A straight prey aimed at the centre of an obstacle 3 m ahead (surface to surface), its
    v1 collision-cone deflection given a 0.3 m detection range (``obstacle_range``, shared
    with the robots), so that it acts too late: without the layer it runs into the obstacle,
    with it (look-ahead vp/ω + vp·dt from the kinematics, whatever obstacle_range is) it
    records no contact and goes on past the obstacle."""
    obstacle = [3.0 + radius + 0.3, 0.0, radius]
    runs = {avoid: _prey_run(avoid, dt, 6.0, obstacles=[obstacle], obstacle_range=0.3)
            for avoid in (False, True)}
    assert runs[False][0].prey_obstacle_collisions[0] >= 1
    metrics, path = runs[True]
    assert metrics.prey_obstacle_collisions[0] == 0
    gap = np.hypot(*(path - obstacle[:2]).T) - radius - 0.3
    assert gap.min() > 0.0 and path[-1, 0] > obstacle[0] + radius + 1.0  # past it


@pytest.mark.parametrize("dt", [0.1, 0.5])
@pytest.mark.parametrize(("start", "heading"), [((0.0, 0.0), 0.0), ((-10.0, 11.0), 0.05)],
                         ids=["head-on", "grazing"])
def test_straight_prey_keeps_off_the_arena_walls(start, heading, dt):
    """At an arena wall head-on (12 m ahead) and at a grazing 0.05 rad (0.7 m from the wall,
    14 m to go): a wall contact without the layer, none with it, and the prey keeps moving
    (it runs along the wall or away from it, never stops)."""
    runs = {avoid: _prey_run(avoid, dt, 10.0, prey_pos=start, prey_heading=heading,
                             robots=CORNER_ROBOTS, arena=ARENA) for avoid in (False, True)}
    assert runs[False][0].prey_wall_collisions[0] >= 1
    metrics, path = runs[True]
    assert metrics.prey_wall_collisions[0] == 0 and metrics.prey_obstacle_collisions[0] == 0
    steps = np.hypot(*np.diff(path, axis=0).T)
    np.testing.assert_allclose(steps, 2.0 * dt, rtol=0.05)  # full speed (arcs: chords)
    inner = np.array(ARENA) + np.array([1, 1, -1, -1]) * 0.3
    assert (path[:, 0] > inner[0]).all() and (path[:, 0] < inner[2]).all()
    assert (path[:, 1] > inner[1]).all() and (path[:, 1] < inner[3]).all()


@pytest.mark.parametrize("dt", [0.1, 0.5])
def test_prey_wedged_into_a_corner_turns_out_of_it(dt):
    """Heading into a corner 0.7 m from both walls (inside its turning radius vp/ω = 1.27 m,
    so it cannot help touching): with the layer it slides along the walls while it turns,
    moves on every step, and leaves the corner; without it, it stays pinned there."""
    start, corner = (11.0, 11.0), np.array([11.7, 11.7])  # the centre's corner position
    runs = {avoid: _prey_run(avoid, dt, 6.0, prey_pos=start, prey_heading=math.pi / 4,
                             robots=CORNER_ROBOTS, arena=ARENA) for avoid in (False, True)}
    _, pinned = runs[False]
    assert np.hypot(*(pinned[-1] - corner)) < 1e-9
    metrics, path = runs[True]
    assert np.isfinite(path).all()
    assert (np.hypot(*np.diff(path, axis=0).T) > 0.05 * 2.0 * dt).all()  # never stuck
    assert np.hypot(*(path[-1] - corner)) > 3.0
    assert metrics.prey_wall_collisions[0] <= runs[False][0].prey_wall_collisions[0]


@pytest.mark.parametrize("prey", PREY_MODELS)
def test_in_open_space_the_layer_changes_nothing(prey):
    """No obstacle, no arena: every heading is free, so every scripted model moves exactly as
    with the switch off — the whole closed loop (the paper's controller chasing it), bit for
    bit, until the episodes end."""
    out = {}
    for avoid in (False, True):
        cfg = make_config(scenario="random", n_obstacles=0, prey=prey,
                          prey_avoid_surfaces=avoid, max_cycles=150)
        sim = HuntingSim(cfg, 4)
        sim.reset(seed=7)
        rows = []
        for _ in range(150):
            sim.step()
            rows.append(np.concatenate([sim.state.prey_pos.ravel(), sim.state.prey_heading,
                                        sim.state.robot_pos.ravel()]))
        out[avoid] = np.array(rows)
    np.testing.assert_array_equal(out[True], out[False])


def test_the_layer_sees_only_the_observed_obstacles():
    """The layer works from what the prey observes: with ``obs_obstacles=0`` it sees no
    obstacle (and there is no wall), so the prey aimed at one runs into it exactly as with the
    switch off, bit for bit; with the default 2 observed it keeps off."""
    obstacle = [3.5, 0.0, 0.2]
    runs = {(avoid, k): _prey_run(avoid, 0.1, 4.0, obstacles=[obstacle], obstacle_range=0.3,
                                  obs_obstacles=k) for avoid in (False, True) for k in (0, 2)}
    np.testing.assert_array_equal(runs[True, 0][1], runs[False, 0][1])
    assert runs[True, 0][0].prey_obstacle_collisions[0] >= 1
    assert runs[True, 2][0].prey_obstacle_collisions[0] == 0


# -- keeping off the robots (prey_avoid_robots) ---------------------------------------------------
def _touched(metrics) -> bool:
    return bool(metrics.summary(0)["captured"])


@pytest.mark.parametrize("dt", [0.1, 0.5])
def test_fast_prey_aimed_at_a_still_robot_keeps_off_it(dt):
    """A straight prey at vp = 2.85 m/s (turning radius vp/ω = 1.8 m) aimed at a robot held
    still 2.5 m ahead: without the robot check it runs into the robot (a touch: centres within
    the two radii), with it it turns away in time (``robot_lookahead``), never touches, and
    goes on at full speed."""
    robots = np.array([[2.5 + 0.6, 0.0], [-40.0, 3.0], [-40.0, -3.0], [-43.0, 0.0]])
    runs = {on: _prey_run(True, dt, 4.0, robots=robots, prey_speed=2.85,
                          prey_avoid_robots=on) for on in (False, True)}
    assert _touched(runs[False][0])
    metrics, path = runs[True]
    assert not _touched(metrics)
    gap = np.hypot(*(path - robots[0]).T) - 0.6
    assert gap.min() > 0.0
    np.testing.assert_allclose(np.hypot(*np.diff(path, axis=0).T), 2.85 * dt, rtol=0.05)


def test_prey_sliding_along_a_wall_keeps_off_a_robot_held_at_it():
    """The v2 grid's touch (16 robots, arena): the prey slides along a wall (0.8 m from it,
    grazing toward it) into a robot held still against the wall 3 m ahead. Without the robot
    check it touches the robot; with it, it turns off the wall in time and touches neither the
    robot nor the wall — the surfaces come first, so it never buys the robot's clearance with
    a wall contact."""
    robots = np.array([[11.68, 3.0], [-10.0, -10.0], [-7.0, -10.0], [-10.0, -7.0]])
    runs = {on: _prey_run(True, 0.1, 4.0, prey_pos=(11.2, 0.0), prey_heading=math.pi / 2 - 0.05,
                          robots=robots, arena=ARENA, prey_speed=1.5, prey_avoid_robots=on)
            for on in (False, True)}
    assert _touched(runs[False][0])
    metrics, _ = runs[True]
    assert not _touched(metrics)
    assert metrics.prey_wall_collisions[0] == 0 and metrics.prey_obstacle_collisions[0] == 0


@pytest.mark.parametrize("prey", ["straight", "breakout"])
def test_robots_out_of_reach_change_nothing(prey):
    """Robots held still 40 m behind never come within the check's reach: the prey moves
    exactly as with the switch off, bit for bit (a free heading is never changed)."""
    runs = {on: _prey_run(True, 0.1, 6.0, prey=prey, prey_avoid_robots=on)
            for on in (False, True)}
    np.testing.assert_array_equal(runs[True][1], runs[False][1])


def test_under_contact_capture_the_prey_does_not_keep_off_the_robots():
    """capture='contact': a touch is the capture, so the prey aimed at a robot held still runs
    into it whatever ``prey_avoid_robots`` says — bit for bit the same path."""
    robots = np.array([[2.5 + 0.6, 0.0], [-40.0, 3.0], [-40.0, -3.0], [-43.0, 0.0]])
    runs = {on: _prey_run(True, 0.1, 1.5, robots=robots, prey_speed=2.85, capture="contact",
                          prey_avoid_robots=on) for on in (False, True)}
    np.testing.assert_array_equal(runs[True][1], runs[False][1])
    assert _touched(runs[True][0])
