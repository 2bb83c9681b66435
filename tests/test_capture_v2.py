"""Capture v2, "trapped and held" (``core.events`` module docstring), on constructed trajectories,
each case in both directions (must count / must not count), with grazing and boundary cases.

Robots are driven through public paths: ``HuntingSim.step`` with robot actions (world-frame
velocities turned into egocentric actions), prey actions, or the built-in controller and prey
models. Starts are placed by ``place`` — the one place that writes a start into the simulator
(until a public ``reset(options=…)`` exists; swap it there).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from hunting_env.core.config import make_config
from hunting_env.core.events import enclosure_condition, ring_tests, update_formation
from hunting_env.core.geometry import rotate
from hunting_env.core.sim import HuntingSim

TOL = 1e-9


def place(cfg, robots, prey=(0.0, 0.0), prey_heading=0.0, batch=1) -> HuntingSim:
    """A simulator of ``cfg`` reset, then set to robots at ``robots`` (N, 2) m and the prey at
    ``prey`` heading ``prey_heading`` rad, every body at rest (the start-placing helper);
    n_robots is set to the number of robots given."""
    robots = np.asarray(robots, float)
    if cfg.n_robots != len(robots):
        cfg = cfg.replace(n_robots=len(robots))
    sim = HuntingSim(cfg, batch)
    sim.reset(seed=0)
    s = sim.state
    s.robot_pos[...] = robots
    s.prey_pos[...] = np.asarray(prey, float)
    s.prey_heading[...] = prey_heading
    s.prey_heading0[...] = prey_heading
    s.robot_heading[...] = 0.0
    s.robot_speed[...] = 0.0
    s.prey_speed[...] = 0.0
    s.in_formation[...] = False
    sim._range = update_formation(s, cfg)
    sim._refresh_obs()
    return sim


def ring(n, radius, centre=(0.0, 0.0), phase=0.0):
    """N points evenly on a circle (m), the first at bearing ``phase`` rad."""
    a = phase + 2 * math.pi * np.arange(n) / n
    return np.stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)], axis=1)


def at_bearings(deg, radius, centre=(0.0, 0.0)):
    a = np.radians(np.asarray(deg, float))
    r = np.broadcast_to(np.asarray(radius, float), a.shape)
    return np.stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)], axis=1)


def drive(sim, vel=None, prey=(0.0, 0.0)):
    """One step: robots at world-frame velocities ``vel`` (N, 2) m/s (None: at rest), the prey
    at its action ``prey`` (ahead, left: fraction of prey_speed, its own frame)."""
    n = sim.cfg.n_robots
    v = np.zeros((n, 2)) if vel is None else np.asarray(vel, float)
    acts = rotate(v[None] / sim.cfg.robot_speed, -sim.state.robot_heading)
    return sim.step(acts, np.asarray(prey, float).reshape(1, 2))


def run(sim, steps, vel=None, prey=(0.0, 0.0), until_done=True):
    """``steps`` steps of ``drive``; the simulator's metrics summary of world 0."""
    for _ in range(steps):
        out = drive(sim, vel(sim) if callable(vel) else vel,
                    prey(sim) if callable(prey) else prey)
        if until_done and (out.terminated[0] or out.truncated[0]):
            break
    return sim.metrics.summary(0)


def free(**kw):
    """A config of the unbounded plane with no random obstacles (the warning of a prey at least
    as fast as the robots silenced: those are wanted here)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "prey_speed=", UserWarning)
        return make_config(scenario="random", n_obstacles=0, **kw)


# -- must NOT count ------------------------------------------------------------------------------

@pytest.mark.parametrize(("speed", "vp"), [(1.0, 2.0), (1.5, 2.0), (2.0, 2.0), (3.3, 3.3),
                                           (3.5, 3.5)])
def test_a_prey_running_straight_through_still_robots_is_never_enclosed(speed, vp):
    """Four robots at rest (action 0) on a 1.5 m square, the prey driven straight through it:
    the trap closes while it is inside (seen), but the founders are motionless, so no hold
    lasts H = max(1, 2 R_b / vp) — at any prey speed, vp > vi included."""
    cfg = free(prey_speed=vp)
    sq = np.array([(0.75, 0.75), (-0.75, 0.75), (-0.75, -0.75), (0.75, -0.75)])
    sim = place(cfg, sq, prey=(-4.0, 0.0))
    m = run(sim, int(8.0 / (speed * cfg.dt)) + 1, prey=(speed / vp, 0.0))
    assert sim.state.prey_pos[0, 0] > 3.0  # it went through
    assert 0.0 < m["longest_contained"] < cfg.hold_time_required
    assert not m["enclosed"]


def _overtake_ring(vp, controller):
    cfg = free(prey_speed=vp, max_cycles=400)
    robots = ring(4, cfg.formation_radius, phase=math.pi / 4)
    if controller:  # the built-in controller and the straight prey from the l0 ring
        sim = place(cfg, robots, prey=(0.0, 0.0))
        for _ in range(400):
            out = sim.step()
            if out.terminated[0] or out.truncated[0]:
                break
        return cfg, sim, sim.metrics.summary(0)
    # Driven: the ring moves along +x at vi, the prey starts at its centre and overtakes.
    sim = place(cfg, robots, prey=(0.0, 0.0))
    vel = np.tile([cfg.robot_speed, 0.0], (4, 1))
    m = run(sim, 200, vel=vel, prey=(1.0, 0.0))
    return cfg, sim, m


@pytest.mark.parametrize("vp", [3.3, 3.5])
@pytest.mark.parametrize("controller", [False, True])
def test_a_prey_faster_than_the_robots_overtaking_through_a_ring_is_never_enclosed(vp,
                                                                                   controller):
    """vp = 3.3–3.5 > vi = 3: from the l0 ring, driven straight at vi (the prey overtakes from
    the centre) or under the built-in controller against the straight prey: the prey leaves
    (ends beyond the band of every robot) and is never enclosed."""
    cfg, sim, m = _overtake_ring(vp, controller)
    rel = sim.state.robot_pos[0] - sim.state.prey_pos[0]
    assert np.hypot(*rel.T).min() > cfg.enclose_band * cfg.formation_radius
    assert not m["enclosed"]
    assert m["longest_contained"] < cfg.hold_time_required


def test_a_wide_gap_the_prey_reaches_first_is_not_trapped_and_a_narrow_ring_is():
    """Three robots at 2 m with a 170° gap (margin 5° so that the gap is 'closed'): the prey
    reaches the fence of that gap long before a robot can: never trapped. The same robots
    spaced 120°: trapped at once and enclosed after H."""
    cfg = free(enclose_gap_margin=math.radians(5.0))
    wide = place(cfg, at_bearings([0.0, 95.0, 190.0], 2.0))
    assert not enclosure_condition(wide.state, wide.cfg)[0]
    m = run(wide, 60)
    assert m["longest_contained"] == 0.0 and not m["enclosed"]
    even = place(cfg, at_bearings([0.0, 120.0, 240.0], 2.0))
    assert enclosure_condition(even.state, even.cfg)[0]
    m = run(even, 60)
    assert m["enclosed"] and m["time_to_enclose"] == 0.0


def test_a_prey_slipping_out_through_a_gap_during_the_hold_is_not_enclosed():
    """Four still robots on a 1.5 m square around a still prey: held from t = 0. After 1.5 s
    (< H = 3 s) the prey runs out through a gap at vp: the hold breaks before it reaches the
    fence, and the prey is never enclosed. Staying put instead, it is enclosed at H."""
    cfg = free()
    sq = np.array([(0.75, 0.75), (-0.75, 0.75), (-0.75, -0.75), (0.75, -0.75)])
    sim = place(cfg, sq)
    m = run(sim, 15)
    assert m["contained"] and not m["enclosed"]
    m = run(sim, 30, prey=(1.0, 0.0))
    assert not m["enclosed"]
    assert 1.5 - TOL <= m["longest_contained"] < 1.5 + 0.75 / cfg.prey_speed
    stay = place(cfg, sq)
    m = run(stay, 60)
    assert m["enclosed"] and m["time_to_enclose"] == 0.0


# -- MUST count ---------------------------------------------------------------------------------

def test_a_still_prey_pinned_against_a_wall_by_three_robots_on_a_semicircle_is_enclosed():
    """The wall closes the back of the ring: enclosed after H. The same three robots with the
    prey 4 m from the wall (farther than R_b): a 220° gap, never trapped."""
    cfg = free(arena=(-10.0, -10.0, 10.0, 10.0))
    prey = (0.0, -10.0 + cfg.prey_radius)
    semi = at_bearings([20.0, 90.0, 160.0], 2.0, centre=prey)
    m = run(place(cfg, semi, prey=prey), 60)
    assert m["enclosed"] and m["time_to_enclose"] == 0.0
    prey = (0.0, -10.0 + 4.0)
    semi = at_bearings([20.0, 90.0, 160.0], 2.0, centre=prey)
    m = run(place(cfg, semi, prey=prey), 60)
    assert m["longest_contained"] == 0.0 and not m["enclosed"]


def test_a_tight_moving_ring_holds_while_a_fifth_robot_lags_12_m_behind():
    """Four robots on a 1.5 m ring moving with a straight prey at vp; a fifth 12 m behind (no
    veto): enclosed at H. Without the fourth ring robot (a 180° gap): never trapped."""
    cfg = free(n_robots=5)
    vp = cfg.prey_speed
    robots = np.vstack([ring(4, 1.5, phase=math.pi / 4), [(-12.0, 0.0)]])
    vel = np.tile([vp, 0.0], (5, 1))
    m = run(place(cfg, robots), 60, vel=vel, prey=(1.0, 0.0))
    assert m["enclosed"] and m["time_to_enclose"] == 0.0
    robots = np.vstack([at_bearings([90.0, 180.0, 270.0], 1.5), [(-12.0, 0.0), (-12.0, 3.0)]])
    m = run(place(cfg, robots), 60, vel=vel, prey=(1.0, 0.0))
    assert m["longest_contained"] == 0.0 and not m["enclosed"]


def test_an_obstacle_inside_the_ring_does_not_open_it():
    """Fourteen robots evenly on a 5 m ring about the prey and an obstacle (radius 0.3 m) 1 m
    from the prey, between it and the ring: trapped (the guards alone trap it; a barrier only
    blocks escapes). Taken as an element of the fence, the obstacle's edge points near the
    prey left the gaps beside it unguarded (the test with the barriers alone says not
    trapped), which kept such rings from ever holding a slow prey among obstacles (issue-22
    grid: 45–65 % enclosed)."""
    from hunting_env.core.kernels.trap import EL_COLS, _heads_table, _trap, _trap_elements

    cfg = free(n_robots=14, formation_radius=5.0, prey_speed=1.5)
    q = ring(14, 5.0, phase=0.1)
    op, orad = np.array([[1.0, 0.0]]), np.array([0.3])
    band = cfg.enclose_band * cfg.formation_radius
    args = (q[:, 0].copy(), q[:, 1].copy(), 14, 0.0, 0.0, op, orad, np.zeros(4), False,
            cfg.prey_radius, band, math.pi - cfg.enclose_gap_margin,
            cfg.robot_speed / cfg.prey_speed, cfg.robot_radius + cfg.prey_radius,
            _heads_table(cfg.enclose_escape_headings), np.empty((20, EL_COLS)), np.empty(14),
            np.empty(14))
    with_barriers, _, used = _trap_elements(*args, True)
    assert used == 1 and not with_barriers
    assert _trap(*args)[0]
    # The same ring without its robots on the far side is no trap, obstacle or not.
    half = q[np.cos(np.arctan2(q[:, 1], q[:, 0])) > 0]
    args_half = (half[:, 0].copy(), half[:, 1].copy(), len(half)) + args[3:]
    assert not _trap(*args_half)[0]


def test_the_built_in_controller_encloses_a_straight_prey_from_the_l0_ring():
    """Defaults (vp = 2 < vi = 3), the controller and the straight prey, from the l0 ring:
    enclosed, the hold started within the first seconds."""
    cfg = free()
    sim = place(cfg, ring(4, cfg.formation_radius, phase=math.pi / 4))
    for _ in range(cfg.max_cycles):
        out = sim.step()
        if out.terminated[0] or out.truncated[0]:
            break
    m = sim.metrics.summary(0)
    assert out.terminated[0] and m["enclosed"]
    assert m["time_to_enclose"] < 5.0


@pytest.mark.parametrize("n", [9, 10])
def test_many_robots_at_a_small_l0_are_enclosed_with_some_waiting_outside_the_band(n):
    """N = 9–10 at l0 = 1.5 m from random starts under the controller: every episode enclosed
    (v1: 0.3–0.4 %), and in some of them robots were beyond the band when it happened."""
    cfg = make_config(scenario="random", n_obstacles=0, n_robots=n, formation_radius=1.5)
    sim = HuntingSim(cfg, 6)
    sim.reset(seed=5)
    outside = 0
    ended = np.zeros(6, bool)
    for _ in range(cfg.max_cycles):
        out = sim.step()
        rel = sim.state.robot_pos - sim.state.prey_pos[:, None]
        far = np.hypot(rel[..., 0], rel[..., 1]) > cfg.enclose_band * cfg.formation_radius
        outside += int((far.any(axis=1) & out.terminated & ~ended).sum())
        ended |= out.terminated | out.truncated
        if ended.all():
            break
    assert np.isfinite(sim.metrics.time_to_enclose).all()
    assert outside >= 1


def test_a_prey_jinking_inside_a_tight_ring_is_enclosed():
    """Four still robots on a 1.5 m square, the prey zig-zagging slowly inside (its heading
    flipping ±45° every 0.5 s, 0.2 m/s): held throughout, enclosed at H."""
    cfg = free()
    sq = np.array([(0.75, 0.75), (-0.75, 0.75), (-0.75, -0.75), (0.75, -0.75)])
    sim = place(cfg, sq)

    def jink(s):
        k = int(round(s.state.time[0] / cfg.dt))
        return (0.07, 0.07 if (k // 5) % 2 == 0 else -0.07)

    m = run(sim, 60, prey=jink)
    assert m["enclosed"] and m["time_to_enclose"] == 0.0
    assert sim.metrics.prey_path_length[0] > 0.4  # it did move


def test_an_obstacle_closes_a_gap():
    """Three robots at 0°, 90°, 180° (a 180° gap below the prey) and an obstacle 1.5 m below it
    (radius 0.6): the obstacle blocks the gap, enclosed at H; without it never trapped."""
    cfg = make_config(scenario="random", n_obstacles=0, obstacles=((0.0, -1.5, 0.6),))
    robots = at_bearings([0.0, 90.0, 180.0], 2.0)
    m = run(place(cfg, robots), 60)
    assert m["enclosed"] and m["time_to_enclose"] == 0.0
    m = run(place(free(), robots), 60)
    assert m["longest_contained"] == 0.0 and not m["enclosed"]


# -- grazing and boundary cases -----------------------------------------------------------------

@pytest.mark.parametrize(("r", "trapped"), [(3.0, True), (3.0 + 1e-9, False)])
def test_a_guard_exactly_at_the_band_edge_counts_and_just_beyond_does_not(r, trapped):
    """Robots at ±60° at 2 m and one at 180° at R_b = 3 m exactly (a guard: ≤) or 1 nm beyond
    (not a guard: a 240° gap)."""
    cfg = free()
    robots = np.vstack([at_bearings([60.0, -60.0], 2.0), [(-r, 0.0)]])
    sim = place(cfg, robots)
    t = ring_tests(sim.state, sim.cfg)
    assert bool(t["contained"][0]) is trapped
    assert t["guards"][0] == (3 if trapped else 2)


@pytest.mark.parametrize(("gap", "trapped"), [(170.0 - 1e-6, True), (170.0 + 1e-6, False)])
def test_a_gap_exactly_at_the_limit(gap, trapped):
    """π − margin = 170°: a gap just below it closes, just above it does not (robots 10× faster
    than the prey, so that 'guarded' holds across the wide gap and 'closed' decides)."""
    cfg = free(robot_speed=30.0)
    robots = at_bearings([0.0, gap, gap + (360.0 - gap) / 2], 2.0)
    sim = place(cfg, robots)
    assert bool(enclosure_condition(sim.state, sim.cfg)[0]) is trapped


def test_the_hold_start_within_a_step_is_timed_by_bisection():
    """Four still robots at (±1, ±1), the prey from (−2, 0) along +x at 0.5 m/s (robots 10×
    faster: guarded throughout). The left gap, 2·atan(1 / (1 + x)), falls below 170° at
    x* = 1/tan 85° − 1: the hold starts at t* = (x* + 2) / 0.5 s, mid-step."""
    cfg = free(robot_speed=30.0)
    sq = np.array([(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)])
    sim = place(cfg, sq, prey=(-2.0, 0.0))
    m = run(sim, 30, prey=(0.25, 0.0))
    x_star = 1.0 / math.tan(math.radians(85.0)) - 1.0
    t_star = (x_star + 2.0) / 0.5
    assert abs(t_star / cfg.dt - round(t_star / cfg.dt)) > 0.1  # mid-step
    assert sim.metrics.contained_since[0] == pytest.approx(t_star, abs=TOL)
    assert m["contained"]


def test_a_faster_prey_overtaking_from_the_back_of_a_driven_ring_is_not_enclosed():
    """vp = 3.3 > vi = 3, the l0 ring driven straight at vi, the prey starting 1.3 m behind the
    ring's centre: it crosses the ring at 0.3 m/s relative, guarded until ≈ 0.5 m past the
    centre, trapped ≈ 3.5 s, then escapes. With H = 2 R_b / vp (1.82 s) the rule counted it;
    H = 2 R_b / (vp − vi) (20 s) is longer than any straight faster prey can stay near a
    founder, whatever the ring does."""
    assert cfg_hold(3.3) > 2 * 1.5 * 2.0 / 0.3
    cfg = free(prey_speed=3.3, max_cycles=400)
    sim = place(cfg, ring(4, cfg.formation_radius, phase=math.pi / 4), prey=(-1.3, 0.0))
    m = run(sim, 200, vel=np.tile([cfg.robot_speed, 0.0], (4, 1)), prey=(1.0, 0.0),
            until_done=False)
    rel = sim.state.robot_pos[0] - sim.state.prey_pos[0]
    assert np.hypot(*rel.T).min() > cfg.enclose_band * cfg.formation_radius  # it escaped
    assert not m["enclosed"]


def cfg_hold(vp: float) -> float:
    """hold_time_required of the free test config at prey speed vp."""
    return free(prey_speed=vp).hold_time_required


def test_the_hold_bound_follows_the_relative_speed():
    """H = max(hold, 2 R_b / vp) for a slower prey (and at vp = vi: a ring can keep pace),
    2 R_b / (vp − vi) for a faster one (R_b = 1.5 · 2 m = 3 m, vi = 3 m/s)."""
    assert cfg_hold(2.0) == pytest.approx(6.0 / 2.0, abs=1e-5)
    assert cfg_hold(3.0) == pytest.approx(6.0 / 3.0, abs=1e-5)
    assert cfg_hold(3.5) == pytest.approx(6.0 / 0.5, abs=1e-5)
    assert cfg_hold(6.0) == pytest.approx(6.0 / 3.0, abs=1e-5)
