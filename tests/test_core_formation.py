"""The circle-formation law against a turning prey (spec §5), the turn-rate estimate it feeds
forward, contact closing, and the controller's corner cases (one robot, obstacles).

Rings are built directly (robots on the l0 circle, in formation) and stepped by the simulator,
so the robots run the built-in controller on their float32 observations exactly as in an
episode; the prey is driven by actions that turn it at its limit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hunting_env.core import guidance
from hunting_env.core.config import make_config
from hunting_env.core.geometry import angle_of, norm, unit, wrap_angle
from hunting_env.core.guidance import estimate_prey_turn_rate, guidance_step
from hunting_env.core.kernels import guidance as guidance_laws
from hunting_env.core.kernels import guidance_avoid, guidance_params
from hunting_env.core.observe import local_view
from hunting_env.core.sim import HuntingSim
from hunting_env.core.state import GuidanceMemory


def _ring_sim(n: int = 4, prey_speed: float = 2.0, batch: int = 1, **kw) -> HuntingSim:
    """B worlds: the prey at the origin heading 0.3 rad, N robots evenly on the l0 circle, in
    formation and moving with it (an already formed ring)."""
    cfg = make_config(scenario="random", n_robots=n, n_obstacles=0, prey_speed=prey_speed,
                      max_cycles=10**6, **kw)
    sim = HuntingSim(cfg, batch)
    sim.reset(seed=0)
    s = sim.state
    s.prey_pos[:] = 0.0
    s.prey_heading[:] = 0.3
    s.robot_pos[:] = cfg.formation_radius * unit(0.3 + 2 * np.pi * np.arange(n) / n)
    s.robot_heading[:] = 0.3
    s.robot_speed[:] = prey_speed
    s.in_formation[:] = True
    sim._refresh_obs()
    return sim


def _turn_at_limit(sign: float) -> np.ndarray:
    """A prey action asking for a turn beyond the limit: the world turns it at exactly
    prey_turn_rate (sign +1 left, −1 right), at full speed."""
    return np.array([[math.cos(sign * 1.5), math.sin(sign * 1.5)]])


JINKS = {  # prey turn direction as a function of time (s): at its limit all the time
    "turn": lambda t: 1.0,
    "jink 1 s": lambda t: 1.0 if int(round(t / 0.1)) // 10 % 2 == 0 else -1.0,
    "jink 0.3 s": lambda t: 1.0 if int(round(t / 0.1)) // 3 % 2 == 0 else -1.0,
}


def ring_errors(sim: HuntingSim, pattern, seconds: float = 20.0, settle: float = 2.0
                ) -> tuple[float, float]:
    """Step the ring with the prey turning at its limit by ``pattern``; return the worst
    |ρ − l0| (m) and the worst angular gap between neighbours (rad) after ``settle`` s."""
    cfg = sim.cfg
    worst_dr = worst_gap = 0.0
    for k in range(int(round(seconds / cfg.dt))):
        t = k * cfg.dt
        sim.step(None, _turn_at_limit(pattern(t)))
        rel = sim.state.robot_pos[0] - sim.state.prey_pos[0]
        bearings = np.sort(angle_of(rel))
        gaps = np.diff(np.concatenate((bearings, bearings[:1] + 2 * np.pi)))
        if t >= settle:
            worst_dr = max(worst_dr, float(np.abs(norm(rel) - cfg.formation_radius).max()))
            worst_gap = max(worst_gap, float(gaps.max()))
        assert sim.state.in_formation[0].all()
    return worst_dr, worst_gap


def _v0_law(monkeypatch) -> None:
    """The v0 formation law: the prey's current velocity fed forward (no turn estimate). A
    memory that has not seen the prey yet estimates no turn (rate 0: the feed-forward is then
    exactly the current velocity), so every step starts from such a memory."""
    real = HuntingSim.step

    def step(self, *args, **kwargs):
        self.memory.prey_seen[...] = 0
        return real(self, *args, **kwargs)

    monkeypatch.setattr(HuntingSim, "step", step)


# -- turn-rate estimate ---------------------------------------------------------------------------
def test_turn_rate_estimate_is_exact_for_the_worlds_kinematics():
    """One robot per world moving under random commands, the prey turning at random rates
    within its limit (and at random speeds): from two consecutive float64 views the estimate
    equals the turn the world applied to 1e-5 rad/s — below what float32 observations resolve
    (≈ 1e-6 m at 2 m over 0.1 s: 5e-6 rad/s), the fixed-point iteration's residual included."""
    rng = np.random.default_rng(7)
    cfg = make_config(scenario="random", n_robots=1, capture="contact", n_obstacles=0,
                      max_cycles=10**6)
    b = 64
    sim = HuntingSim(cfg, b)
    sim.reset(seed=3)
    mem = GuidanceMemory.zeros((b, 1))
    limit = cfg.prey_turn_rate * cfg.dt
    checked = 0
    true_turn = np.zeros(b)
    for k in range(40):
        view = local_view(sim.state, cfg)
        rows = GuidanceMemory(*(getattr(mem, f).reshape(b) for f in mem.__dataclass_fields__))
        rate, aspect, seen = estimate_prey_turn_rate(guidance._flatten(view, b), rows, cfg)
        if k >= 1:
            np.testing.assert_allclose(rate, true_turn / cfg.dt, rtol=0, atol=1e-5)
            checked += 1
        mem.prey_aspect[:, 0], mem.prey_turn_rate[:, 0], mem.prey_seen[:, 0] = aspect, rate, seen
        turn = rng.uniform(-limit, limit, b)
        speed = rng.uniform(0.2, 1.0, b)
        before = sim.state.prey_heading.copy()
        robot = rng.uniform(-1, 1, (b, 1, 2))
        sim.step(robot, speed[:, None] * np.stack((np.cos(turn), np.sin(turn)), axis=1))
        true_turn = wrap_angle(sim.state.prey_heading - before)
    assert checked == 39
    assert np.abs(true_turn).max() > 0.5 * limit  # the prey really turned


def test_turn_rate_estimate_in_memory_from_float32_observations():
    """Through the simulator (float32 observations, the built-in controller's memory): every
    robot of a formed ring estimates a prey turning at its limit to within 1e-3 rad/s, and a
    fresh memory estimates 0 until it has seen two views."""
    sim = _ring_sim()
    cfg = sim.cfg
    np.testing.assert_array_equal(sim.memory.prey_seen, 0)
    sim.step(None, _turn_at_limit(1.0))
    np.testing.assert_array_equal(sim.memory.prey_turn_rate, 0.0)  # one view only
    np.testing.assert_array_equal(sim.memory.prey_seen, 1)
    sim.step(None, _turn_at_limit(1.0))
    for _ in range(5):
        sim.step(None, _turn_at_limit(1.0))
        np.testing.assert_allclose(sim.memory.prey_turn_rate, cfg.prey_turn_rate, atol=1e-3)
    # The controller estimates the last step's turn when it computes the next command: the
    # reversal shows in memory one step later.
    sim.step(None, _turn_at_limit(-1.0))
    np.testing.assert_allclose(sim.memory.prey_turn_rate, cfg.prey_turn_rate, atol=1e-3)
    sim.step(None, _turn_at_limit(-1.0))
    np.testing.assert_allclose(sim.memory.prey_turn_rate, -cfg.prey_turn_rate, atol=1e-3)


# -- the ring holds against a prey turning at its limit -------------------------------------------
@pytest.mark.parametrize("prey_speed", [2.0, 2.7])
@pytest.mark.parametrize("pattern", list(JINKS))
def test_ring_holds_against_prey_turning_at_its_limit(pattern, prey_speed):
    """A formed ring of 4 around a prey turning (or jinking) at 90°/s: every robot stays within
    5 cm of l0 and every gap within 3° of 90° — the prey stays contained by a wide margin."""
    sim = _ring_sim(prey_speed=prey_speed)
    dr, gap = ring_errors(sim, JINKS[pattern])
    assert dr < 0.05, f"radius error {dr:.3f} m"
    assert gap < math.pi / 2 + math.radians(3), f"gap {math.degrees(gap):.1f}°"


def test_v0_law_lags_a_prey_turning_at_its_limit(monkeypatch):
    """The comparison: feeding the prey's current velocity forward (v0) leaves the ring
    ≈ vp·ω·dt/(2 k_r) behind a prey turning at its limit (0.07–0.09 m at 2 m/s); the
    feed-forward of the estimated turn removes the lag (< 5 mm)."""
    new_dr, _ = ring_errors(_ring_sim(), JINKS["turn"])
    _v0_law(monkeypatch)
    old_dr, _ = ring_errors(_ring_sim(), JINKS["turn"])
    assert old_dr > 0.06
    assert new_dr < 0.005


# -- corner cases that used to crash --------------------------------------------------------------
@pytest.mark.parametrize("avoidance", ["robust", "paper", "none"])
def test_one_robot_in_formation_next_to_an_obstacle(avoidance):
    """N = 1 in formation, the prey leading it into an obstacle: every rule runs (no robot to
    avoid: used to raise 'argmin of an empty sequence' / IndexError) and keeps clear of it."""
    cfg = make_config(scenario="random", n_robots=1, capture="contact", n_obstacles=0,
                      avoidance=avoidance,
                      obstacles=((3.0, 0.0, 0.5),), max_cycles=100)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    s = sim.state
    s.prey_pos[:] = 0.0
    s.prey_heading[:] = 0.0
    s.robot_pos[0, 0] = (1.8, 0.0)
    s.in_formation[:] = True
    sim._refresh_obs()
    for _ in range(30):
        sim.step()
    assert sim.metrics.obstacle_collisions[0] == 0
    assert sim.metrics.min_obstacle_clearance[0] >= cfg.robot_radius


@pytest.mark.parametrize("avoidance", ["robust", "paper", "none"])
def test_one_robot_random_episodes_run(avoidance):
    cfg = make_config(scenario="random", n_robots=1, capture="contact", avoidance=avoidance,
                      max_cycles=200)
    sim = HuntingSim(cfg, 8)
    sim.reset(seed=0)
    for _ in range(cfg.max_cycles):
        sim.step()
    assert np.isfinite(sim.metrics.path_length).all()


def test_boxed_in_search_without_other_robots():
    """The boxed-in fallback (every heading blocked) with no other robot: the latest first
    contact is taken over obstacles alone (used to reduce over an empty robot axis)."""
    cfg = make_config(scenario="random", n_robots=1, capture="contact", n_obstacles=0,
                      max_cycles=10)
    t = np.array([guidance_avoid._min_time_to_contact(
        c, 1.0, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, bool), np.array([[2.0, 0.0]]),
        np.array([1.0]), np.ones(1, bool), cfg.robot_radius) for c in (0.0, math.pi / 2, math.pi)])
    assert t[0] == pytest.approx(2.0 - 1.0 - cfg.robot_radius)  # straight at it
    assert np.isinf(t[1:]).all()


def test_guidance_step_keeps_every_memory_field():
    cfg = make_config(scenario="random", n_robots=3)
    sim = HuntingSim(cfg, 2)
    sim.reset(seed=1)
    _, mem = guidance_step(local_view(sim.state, cfg), sim.memory, sim.alpha, cfg)
    for name in GuidanceMemory.__dataclass_fields__:
        assert getattr(mem, name).shape == (2, 3), name


# -- contact capture: the final phase closes onto the prey ----------------------------------------
def _closing_run(sim: HuntingSim, seconds: float) -> tuple[float, float]:
    """Step a ring (prey jinking at its limit) until contact or ``seconds``; return (time of
    first contact or inf, the smallest robot–robot separation m)."""
    for k in range(int(round(seconds / sim.cfg.dt))):
        out = sim.step(None, _turn_at_limit(JINKS["jink 1 s"](k * sim.cfg.dt)))
        if out.terminated[0]:
            break
    t = float(sim.metrics.time_to_contact[0])
    return (t if np.isfinite(t) else math.inf), float(sim.metrics.min_separation[0])


@pytest.mark.parametrize("n", [3, 4, 6, 8])
def test_a_held_ring_closes_onto_the_prey_under_contact_capture(n):
    """capture='contact': a formed ring closes and touches the jinking prey within 4 s, robots
    never touching each other (N = 6, 8 do not fit around the prey at contact range: one robot
    closes); capture='enclosure': the same ring stays at l0."""
    sim = _ring_sim(n=n, capture="contact")
    t, sep = _closing_run(sim, 6.0)
    assert t < 4.0, f"no contact within 4 s (N={n})"
    assert sep >= 2 * sim.cfg.robot_radius
    ring = _ring_sim(n=n)
    t, _ = _closing_run(ring, 6.0)
    assert math.isinf(t)
    rho = norm(ring.state.robot_pos[0] - ring.state.prey_pos[0])
    np.testing.assert_allclose(rho, ring.cfg.formation_radius, atol=0.05)


def test_an_open_ring_does_not_close():
    """Robots in formation but all on one side of the prey (a gap > π): no robot is in the
    closing phase — it waits until the ring holds the prey."""
    sim = _ring_sim(n=4, capture="contact")
    s = sim.state
    s.robot_pos[0] = sim.cfg.formation_radius * unit(0.3 + np.radians([0, 40, 80, 120]))
    sim._refresh_obs()
    view = local_view(s, sim.cfg)
    rows = guidance._flatten(view, 4)
    assert not guidance.ring_closed(rows, sim.cfg).any()
    s.robot_pos[0] = sim.cfg.formation_radius * unit(0.3 + np.radians([0, 90, 180, 270]))
    rows = guidance._flatten(local_view(s, sim.cfg), 4)
    assert guidance.ring_closed(rows, sim.cfg).all()
    assert guidance.closing_robots(rows, sim.cfg).all()
    # Only the lowest-index robot closes when N robots do not fit at contact range.
    six = _ring_sim(n=6, capture="contact")
    rows = guidance._flatten(local_view(six.state, six.cfg), 6)
    np.testing.assert_array_equal(guidance.closing_robots(rows, six.cfg), np.arange(6) == 0)


@pytest.mark.parametrize("scenario", ["paper", "random"])
def test_contact_capture_ends_by_contact_with_the_builtin_robots(scenario):
    """≥ 95 % of episodes end by contact, none with a robot–robot contact (the issue's target;
    measured 100 % of 1 + 60 episodes for every prey model)."""
    cfg = make_config(scenario=scenario, capture="contact", prey="gap")
    e = 1 if scenario == "paper" else 40
    sim = HuntingSim(cfg, e)
    sim.reset(seed=0)
    for _ in range(cfg.max_cycles):
        sim.step()
        if sim.done.all():
            break
    caught = np.isfinite(sim.metrics.time_to_contact)
    assert caught.mean() >= 0.95
    assert (sim.metrics.robot_collisions == 0).all()


# -- v2: the ring takes every robot in, and refuses what cannot fit ------------------------------
def _late_arrivals_sim(n: int, l0: float, prey_speed: float = 2.0, arc_deg: float = 50.0,
                       **kw) -> HuntingSim:
    """One world: the prey at the origin running straight along +x at ``prey_speed``, and N
    robots 6–9 m from it, within ±``arc_deg`` of its tail (50°: all from behind — the
    latecomers' case: the first few reach l0 and spread, the rest must find a slot)."""
    cfg = make_config(scenario="random", n_robots=n, n_obstacles=0, formation_radius=l0,
                      prey_speed=prey_speed, prey="straight", max_cycles=10**6, **kw)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    s = sim.state
    s.prey_pos[:] = 0.0
    s.prey_heading[:] = 0.0
    s.prey_heading0[:] = 0.0
    bearings = math.pi + np.radians(np.linspace(-arc_deg, arc_deg, n))
    ranges = np.linspace(6.0, 9.0, n)[np.argsort(np.random.default_rng(n).random(n))]
    s.robot_pos[0] = ranges[:, None] * unit(bearings)
    s.robot_heading[0] = 0.0
    s.in_formation[:] = False
    sim._refresh_obs()
    return sim


# 16 robots of radius 0.3 m need l0 ≥ 2.051 m; at l0 = 1.5 m they fit with radius 0.15 m.
# arc 175°: arrivals from every side but straight ahead of the prey.
_LATE = [(9, 1.5, 50.0, {}), (10, 1.5, 50.0, {})]
_STACKED = [(16, 1.5, 50.0, {"robot_radius": 0.15}), (16, 2.051, 50.0, {}),
            (16, 1.5, 175.0, {"robot_radius": 0.15}), (16, 2.051, 175.0, {})]


@pytest.mark.parametrize("n, l0, arc, extra",
                         _LATE + [pytest.param(*p, marks=pytest.mark.xfail(
                             strict=True, reason="known: of 16 robots arriving in a pack, 2 "
                             "stay stacked 0.3–1.5 m outside the ring (absolute separation "
                             "budget)"))
                                  for p in _STACKED])
def test_every_robot_reaches_the_ring(n, l0, arc, extra):
    """N robots arriving around a straight prey: within 60 s every one of them is in formation
    mode and within the capture band (1.5·l0; on main 5–6 robots took the ring and the rest
    waited just outside it), the ring is nearly uniform (every gap < 1.5·2π/N, every range
    within 0.1 m of l0), and no two robots ever touch."""
    sim = _late_arrivals_sim(n, l0, arc_deg=arc, **extra)
    cfg = sim.cfg
    for _ in range(600):
        sim.step()
    s = sim.state
    rel = s.robot_pos[0] - s.prey_pos[0]
    rho = norm(rel)
    b = np.sort(angle_of(rel))
    gaps = np.diff(np.concatenate((b, b[:1] + 2 * np.pi)))
    assert s.in_formation[0].all(), rho
    assert rho.max() <= cfg.enclose_band * l0
    assert np.abs(rho - l0).max() < 0.1, rho
    assert gaps.max() < 1.5 * 2 * np.pi / n, np.degrees(gaps)
    assert sim.metrics.robot_collisions[0] == 0
    assert sim.metrics.min_separation[0] >= 2 * cfg.robot_radius


def test_joining_robots_are_counted_in_the_gaps():
    """The formation law's gaps are to the nearest ring members, and a robot within R_join of
    the prey is one even before it enters formation mode (a robot farther out is not)."""
    cfg = make_config(scenario="random", n_robots=3)
    reach = guidance_params.join_reach(cfg)
    assert reach == pytest.approx(cfg.formation_radius + 2 * (2 * cfg.robot_radius
                                                              + cfg.controller.margin))
    prey = np.array([-2.0, 0.0])  # this robot is at (2, 0) from the prey: bearing 0
    others = np.array([[0.0, 2.0], [0.0, -2.0]]) + prey  # bearings ±90°, in formation
    gp, gm = guidance_laws._member_gaps(prey[0], prey[1], others,
                                            np.array([True, True]), reach)
    assert (gp, gm) == pytest.approx((math.pi / 2, math.pi / 2))
    # A joining robot (not in formation) at bearing +45°, inside R_join: it closes the ccw gap.
    joiner = (reach - 0.1) * unit(math.pi / 4)[None] + prey
    gp, gm = guidance_laws._member_gaps(prey[0], prey[1], np.vstack((others, joiner)),
                                            np.array([True, True, False]), reach)
    assert (gp, gm) == pytest.approx((math.pi / 4, math.pi / 2))
    outside = (reach + 0.1) * unit(math.pi / 4)[None] + prey
    gp, _ = guidance_laws._member_gaps(prey[0], prey[1], np.vstack((others, outside)),
                                           np.array([True, True, False]), reach)
    assert gp == pytest.approx(math.pi / 2)


def test_formation_correction_gets_the_authority_left_in_its_direction():
    """vp/vi = 0.9: a robot beside the prey, 0.5 m outside l0, gets its whole radial correction
    (k_r·0.5 = 0.75 m/s; v1 capped every correction at vi − vp = 0.3 m/s); a robot behind the
    prey closing along the prey's velocity is held to |u| = vi exactly."""
    cfg = make_config(scenario="random", n_robots=4, prey_speed=2.7)
    prm = guidance_params.guidance_params(cfg)[0]
    l0, vi = cfg.formation_radius, cfg.robot_speed
    # Beside: robot at (0, l0 + 0.5) from the prey, prey moving +x at 2.7 m/s.
    ux, uy = guidance_laws._formation_velocity(0.0, -(l0 + 0.5), 2.7, 0.0, 1.0, 1.0, 0.0,
                                                   l0, prm)
    assert (ux, uy) == pytest.approx((2.7, -0.75))
    # Behind: robot at (−(l0 + 0.5), 0): the correction (+0.75, 0) along v_p is cut to 0.3.
    ux, uy = guidance_laws._formation_velocity(l0 + 0.5, 0.0, 2.7, 0.0, 1.0, 1.0, 0.0,
                                                   l0, prm)
    assert (ux, uy) == pytest.approx((vi, 0.0))
    # Ahead, closing against the prey's velocity: up to vi + vp of correction is usable.
    ux, uy = guidance_laws._formation_velocity(-(l0 + 2.0), 0.0, 2.7, 0.0, 1.0, 1.0, 0.0,
                                                   l0, prm)
    assert (ux, uy) == pytest.approx((2.7 - 3.0, 0.0))


@pytest.mark.parametrize("seed", range(2))
def test_separation_filter_keeps_every_pair_apart_whatever_each_commands(seed):
    """The guarantee the joining robots rely on (ring members never yield; only the filter
    keeps them apart): two robots that each filter an arbitrary command never come within 2d
    in the step (random pairs 0.62–1.4 m apart, random commands up to vi)."""
    rng = np.random.default_rng(seed)
    cfg = make_config(scenario="random", n_robots=2, capture="contact")
    prm, _, _, _, grid = guidance_params.guidance_params(cfg)
    d, vi, dt = cfg.robot_radius, cfg.robot_speed, cfg.dt
    e, lim = np.zeros((2, 2)), np.zeros(2)  # the robot, then the prey row (not used here)
    no_obs = np.zeros((0, 2)), np.zeros(0)
    no_prey = (100.0, 0.0, 0.0)
    worst = math.inf
    for _ in range(2000):
        p = rng.uniform(-1, 1, 2)
        p *= rng.uniform(2 * d + 0.021, 1.4) / np.linalg.norm(p)  # robot j relative to i
        ci, cj = (unit(rng.uniform(-np.pi, np.pi)) * rng.uniform(0, vi) for _ in range(2))
        ui = guidance_avoid._separation_filter(ci[0], ci[1], p[None], *no_obs, prm, grid, e,
                                                  lim, *no_prey)
        uj = guidance_avoid._separation_filter(cj[0], cj[1], -p[None], *no_obs, prm, grid,
                                                  e, lim, *no_prey)
        rel_v = np.subtract(uj, ui)
        t = np.clip(-(p @ rel_v) / max(rel_v @ rel_v, 1e-12), 0.0, dt)  # closest in the step
        worst = min(worst, float(np.linalg.norm(p + rel_v * t)))
        assert np.hypot(*ui) <= vi + 1e-9 and np.hypot(*uj) <= vi + 1e-9
    assert worst >= 2 * d


@pytest.mark.parametrize("keep_off", [True, False])
def test_the_filter_keeps_a_robot_off_a_prey_running_at_it(keep_off):
    """``controller.keep_off_prey`` (enclosure capture): a robot that filters an arbitrary
    command never touches a prey that moves anywhere at up to its speed within the step (random
    prey 0.9–2 m away, random commands and prey motions); without it (v1's filter) a command
    straight at the prey touches it."""
    rng = np.random.default_rng(3)
    cfg = make_config(scenario="random", keep_off_prey=keep_off)
    prm, _, _, _, grid = guidance_params.guidance_params(cfg)
    d, rp, vi, vp, dt = (cfg.robot_radius, cfg.prey_radius, cfg.robot_speed, cfg.prey_speed,
                         cfg.dt)
    e, lim = np.zeros((1, 2)), np.zeros(1)
    none = np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    worst = math.inf
    for _ in range(3000):
        p = unit(rng.uniform(-np.pi, np.pi)) * rng.uniform(d + rp + vp * dt + 0.01, 2.0)
        c = -p / np.linalg.norm(p) * vi if rng.uniform() < 0.5 else (
            unit(rng.uniform(-np.pi, np.pi)) * rng.uniform(0, vi))
        u = guidance_avoid._separation_filter(c[0], c[1], *none, prm, grid, e, lim, p[0], p[1],
                                              vp)
        q = unit(rng.uniform(-np.pi, np.pi)) * rng.uniform(0, vp)  # the prey's velocity
        q = -p / np.linalg.norm(p) * vp if rng.uniform() < 0.5 else q  # often straight at it
        rel_v = q - np.asarray(u)
        t = np.clip(-(p @ rel_v) / max(rel_v @ rel_v, 1e-12), 0.0, dt)
        worst = min(worst, float(np.linalg.norm(p + rel_v * t)))
    if keep_off:
        assert worst >= d + rp
    else:
        assert worst < d + rp


def test_a_robot_that_cannot_keep_off_the_prey_closes_on_it_as_little_as_it_can():
    """Where the prey row cannot hold with the others (a robot between a fast prey 0.61 m away
    and an obstacle, a neighbour above it), the filter relaxes the prey row only as far as the
    robot and obstacle rows force: its closing speed on the prey is within the bisection's
    resolution (vi/2^PREY_RELAX_STEPS) of the least any velocity obeying those rows has
    (searched on a fine polar grid), whatever the command — v2's first filter dropped the row
    and passed a command straight at the prey (closing ≈ vi)."""
    cfg = make_config(scenario="random", prey_speed=2.85)
    prm, _, _, _, grid = guidance_params.guidance_params(cfg)
    d, vi, dt = cfg.robot_radius, cfg.robot_speed, cfg.dt
    prey = np.array([0.25, -0.555])  # 0.609 m: inside one step of the prey's reach
    others = np.array([[-0.1, 0.66]])  # a neighbour 0.67 m away, above
    obst, orad = np.array([[0.9, 0.0]]), np.array([0.58])  # 0.02 m off its surface, right
    e, lim = np.zeros((3, 2)), np.zeros(3)
    eu = prey / np.linalg.norm(prey)
    ang, spd = np.meshgrid(np.linspace(-np.pi, np.pi, 1441), np.linspace(0, vi, 301))
    v = np.stack((spd * np.cos(ang), spd * np.sin(ang)), axis=-1).reshape(-1, 2)
    nb = others[0] / np.linalg.norm(others[0])
    ob = obst[0] / np.linalg.norm(obst[0])
    ok = ((v @ nb <= (np.linalg.norm(others[0]) - 2 * d - guidance_params.SEPARATION_EPS)
           / (2 * dt)) & (v @ ob <= (np.linalg.norm(obst[0]) - orad[0] - d
                                     - guidance_params.SEPARATION_EPS) / dt))
    least = float((v[ok] @ eu).min())
    step = (vi - (np.linalg.norm(prey) - d - cfg.prey_radius - 2.85 * dt
                  - guidance_params.SEPARATION_EPS) / dt) / 2 ** guidance_params.PREY_RELAX_STEPS
    for command in ([0.0, -vi], [vi, 0.0], [0.0, 0.0], [-vi, 0.0]):
        u = np.asarray(guidance_avoid._separation_filter(
            command[0], command[1], others, obst, orad, prm, grid, e, lim, prey[0], prey[1],
            2.85))
        assert u @ nb <= (np.linalg.norm(others[0]) - 2 * d) / (2 * dt)  # still off the robot
        assert u @ ob <= (np.linalg.norm(obst[0]) - orad[0] - d) / dt  # and the obstacle
        assert u @ eu <= least + step + 1e-6, (command, u @ eu, least)


@pytest.mark.parametrize("n, d, margin", [(16, 0.3, 0.2), (10, 0.3, 0.2), (3, 0.5, 0.6),
                                          (12, 0.2, 0.5)])
def test_a_ring_the_robots_cannot_fit_on_is_refused(n, d, margin):
    """capture='enclosure': N robots on the l0 circle must be 2d + δ apart (the avoidance
    rule's spacing); a smaller l0 raises ValueError naming the fields and the smallest l0 that
    works (rounded up to the mm), which is then accepted."""
    need = (2 * d + margin) / (2 * math.sin(math.pi / n))
    smallest = math.ceil(need * 1000) / 1000
    kw = dict(n_robots=n, robot_radius=d, prey_radius=0.3, margin=margin)
    with pytest.raises(ValueError) as err:
        make_config(formation_radius=smallest - 0.002, **kw)
    text = str(err.value)
    assert text.startswith(f"formation_radius={smallest - 0.002!r} is invalid")
    for part in (f"n_robots={n}", f"robot_radius={d:g}", f"controller.margin={margin:g}",
                 f"the smallest formation_radius that works, in mm: {smallest:g} m"):
        assert part in text, (part, text)
    assert make_config(formation_radius=smallest, **kw).formation_radius == smallest
    # capture='contact' only closes in: no ring to fit.
    make_config(formation_radius=smallest - 0.002, capture="contact", **kw)



def test_three_robots_close_their_ring_to_trap_a_fast_prey():
    """``controller.trap_ring``: three robots evenly on the l0 = 2 m ring leave a prey at
    vp/vi = 0.9 an escape through a gap's bisector (the capture rule's *guarded* needs
    l0 ≤ r_c / (sin 60° − λ cos 60°) = 1.94 m), so v1's ring never encloses it; the trapping
    ring (0.85 × 1.94 m) does, in every episode. With four robots every ring traps: l0 is kept."""
    from hunting_env.analysis.sweep_run import cell_config, run_cell
    from hunting_env.core.kernels.guidance import _ring_radius

    rates = {}
    for trap in (True, False):
        cfg = make_config(cell_config(3, 2.0, 0, 0.9, "straight", False), trap_ring=trap)
        rates[trap] = run_cell(cfg, 6)["enclosure_rate"]
    assert rates == {True: 1.0, False: 0.0}
    cfg = make_config(n_robots=3, formation_radius=2.0, prey_speed=2.7)
    prm = guidance_params.guidance_params(cfg)[0]
    lam, r_c = cfg.robot_speed / 2.7, cfg.robot_radius + cfg.prey_radius
    largest = r_c / (math.sin(math.pi / 3) - lam * math.cos(math.pi / 3))
    assert largest == pytest.approx(1.94, abs=0.01)
    assert _ring_radius(2.7, 0.0, prm) == pytest.approx(0.85 * largest, rel=1e-12)
    assert _ring_radius(2.0 * 0.5, 0.0, prm) == 2.0  # slow prey: l0
    four = guidance_params.guidance_params(make_config(prey_speed=2.85))[0]
    assert _ring_radius(0.0, 2.85, four) == 2.0
