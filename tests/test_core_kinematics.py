"""Kinematics of the core against closed forms: eqs (1)–(2), the first-order responses of
eqs (12)–(13), and the prey's turn-rate limit (an exact circular arc)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hunting_env.core.config import make_config
from hunting_env.core.geometry import angle_of, norm, unit, wrap_angle
from hunting_env.core.sim import HuntingSim
from hunting_env.core.state import WorldState
from hunting_env.core.world import step_world


def world(robot_pos, robot_heading, robot_speed, prey_pos=(50.0, 50.0), prey_heading=0.0,
          prey_speed=2.0) -> WorldState:
    """One world (B = 1) without obstacles, robots far from the prey and from each other."""
    rp = np.asarray(robot_pos, dtype=float)[None]
    n = rp.shape[1]
    return WorldState(
        robot_pos=rp.copy(), robot_heading=np.asarray(robot_heading, float).reshape(1, n),
        robot_speed=np.asarray(robot_speed, float).reshape(1, n),
        prey_pos=np.asarray(prey_pos, float).reshape(1, 2),
        prey_heading=np.array([prey_heading], float), prey_speed=np.array([prey_speed], float),
        prey_heading0=np.array([prey_heading], float), obstacle_pos=np.zeros((1, 0, 2)),
        obstacle_radius=np.zeros((1, 0)), in_formation=np.zeros((1, n), bool),
        time=np.zeros(1), steps=np.zeros(1, np.int64))


def test_constant_velocity_moves_exactly_v_dt_per_step():
    """Infinite gains: a robot commanded a constant velocity moves v·dt every step (eq 2)."""
    cfg = make_config(scenario="random", n_robots=3, n_obstacles=0, dt=0.1)
    assert math.isinf(cfg.speed_gain) and math.isinf(cfg.heading_gain)
    vel = np.array([[[3.0, 0.0], [-1.2, 2.1], [0.3, -0.7]]])  # m/s, all ≤ vi
    s = world([[0, 0], [10, 0], [0, 10]], [1.0, -2.0, 0.5], [0.0, 3.0, 1.0])
    start, prey0 = s.robot_pos.copy(), s.prey_pos.copy()
    for k in range(1, 51):
        contacts = step_world(s, vel, np.zeros(1), np.array([cfg.prey_speed]), cfg)
        np.testing.assert_allclose(s.robot_pos, start + k * cfg.dt * vel, rtol=0, atol=1e-11)
        np.testing.assert_allclose(s.robot_heading, angle_of(vel), rtol=0, atol=1e-12)
        np.testing.assert_allclose(s.robot_speed, norm(vel), rtol=0, atol=1e-12)
        np.testing.assert_allclose(contacts.robot_step_length, norm(vel) * cfg.dt, atol=1e-12)
    np.testing.assert_allclose(s.prey_pos, prey0 + [[50 * cfg.dt * cfg.prey_speed, 0.0]],
                               atol=1e-11)
    np.testing.assert_allclose(s.time, 50 * cfg.dt)


def test_speed_command_is_capped_at_robot_speed():
    cfg = make_config(scenario="random", n_robots=1, capture="contact", n_obstacles=0)
    s = world([[0, 0]], [0.0], [0.0])
    step_world(s, np.array([[[30.0, 0.0]]]), np.zeros(1), np.array([2.0]), cfg)
    np.testing.assert_allclose(s.robot_pos[0, 0], [cfg.robot_speed * cfg.dt, 0.0], atol=1e-12)


def test_speed_response_eq12_is_exact():
    """v̇ = −k1 (v − v_des): v(t) = v_des + (v0 − v_des) e^{−k1 t}, distance in closed form."""
    k1, v0, v_des, theta = 2.0, 3.0, 1.0, 0.7
    cfg = make_config(scenario="random", n_robots=1, capture="contact", n_obstacles=0,
                      speed_gain=k1, dt=0.1)
    s = world([[0, 0]], [theta], [v0])
    cmd = (v_des * unit(np.array(theta)))[None, None, :]
    for k in range(1, 41):
        step_world(s, cmd, np.zeros(1), np.array([2.0]), cfg)
        t = k * cfg.dt
        decay = math.exp(-k1 * t)
        dist = v_des * t + (v0 - v_des) * (1 - decay) / k1
        np.testing.assert_allclose(s.robot_speed[0, 0], v_des + (v0 - v_des) * decay,
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(s.robot_pos[0, 0], dist * unit(np.array(theta)),
                                   rtol=0, atol=1e-11)


def _heading_run(substeps: int, k2: float = 6.0, theta0: float = 2.5, theta_d: float = -0.5,
                 v: float = 3.0, steps: int = 10) -> tuple[np.ndarray, np.ndarray, float]:
    cfg = make_config(scenario="random", n_robots=1, capture="contact", n_obstacles=0,
                      heading_gain=k2,
                      substeps=substeps, dt=0.1)
    s = world([[0, 0]], [theta0], [v])
    cmd = (v * unit(np.array(theta_d)))[None, None, :]
    headings = []
    for _ in range(steps):
        step_world(s, cmd, np.zeros(1), np.array([2.0]), cfg)
        headings.append(s.robot_heading[0, 0])
    return np.array(headings), s.robot_pos[0, 0].copy(), steps * cfg.dt


def _heading_closed_form(t, k2=6.0, theta0=2.5, theta_d=-0.5):
    return theta_d + wrap_angle(theta0 - theta_d) * np.exp(-k2 * np.asarray(t))


def test_heading_response_eq13_matches_closed_form():
    """θ̇ = −k2 wrap(θ − θ_des): θ(t) = θ_des + (θ0 − θ_des) e^{−k2 t} at every step, and the
    position (the integral of v ê(θ(t))) converges to the quadrature with enough sub-steps."""
    headings, pos, t_end = _heading_run(substeps=200)
    t = 0.1 * np.arange(1, 11)
    np.testing.assert_allclose(headings, wrap_angle(_heading_closed_form(t)), atol=1e-12)
    # Reference position by composite Simpson quadrature on a fine grid.
    grid = np.linspace(0.0, t_end, 200_001)
    th = _heading_closed_form(grid)
    w = np.ones_like(grid)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    ref = 3.0 * (grid[1] - grid[0]) / 3.0 * np.array([(w * np.cos(th)).sum(),
                                                      (w * np.sin(th)).sum()])
    assert norm(pos - ref) < 1e-6
    # The sub-step scheme is second order: 4× the sub-steps, ~16× smaller error.
    _, pos50, _ = _heading_run(substeps=50)
    _, pos1, _ = _heading_run(substeps=1)
    err1, err50, err200 = norm(pos1 - ref), norm(pos50 - ref), norm(pos - ref)
    assert err1 > 1e-3  # one sub-step per 0.1 s is visibly off: sub-steps are needed
    assert 8.0 < err50 / err200 < 32.0


def test_prey_turn_rate_limit_gives_an_exact_arc():
    """A prey asked to reverse turns at prey_turn_rate, so its path is a circle of radius
    vp / prey_turn_rate; each step's heading change is exactly prey_turn_rate·dt."""
    cfg = make_config(scenario="random", n_robots=1, capture="contact", n_obstacles=0, dt=0.1,
                      prey_turn_rate=math.radians(60))
    theta0 = 0.3
    s = world([[-500, -500]], [0.0], [0.0], prey_pos=(4.0, -2.0), prey_heading=theta0)
    radius = cfg.prey_speed / cfg.prey_turn_rate
    centre = s.prey_pos[0] + radius * unit(np.array(theta0 + math.pi / 2))
    prev = theta0
    for k in range(1, 80):
        # Ask for a turn beyond the limit (0.9π, clear of the ±π wrap).
        step_world(s, np.zeros((1, 1, 2)), s.prey_heading + 0.9 * math.pi,
                   np.array([cfg.prey_speed]), cfg)
        turn = wrap_angle(s.prey_heading[0] - prev)
        assert turn == pytest.approx(cfg.prey_turn_rate * cfg.dt, abs=1e-12)
        prev = s.prey_heading[0]
        assert norm(s.prey_pos[0] - centre) == pytest.approx(radius, abs=1e-10)
        assert s.prey_heading[0] == pytest.approx(
            float(wrap_angle(theta0 + k * cfg.prey_turn_rate * cfg.dt)), abs=1e-10)


def _run_prey_model(prey: str, steps: int = 200) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                              HuntingSim]:
    cfg = make_config(scenario="random", n_robots=1, capture="contact", n_obstacles=0, prey=prey,
                      dt=0.1)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=3)
    t, pos, heading = [0.0], [sim.state.prey_pos[0].copy()], [sim.state.prey_heading[0]]
    for _ in range(steps):
        sim.step()
        t.append(sim.state.time[0])
        pos.append(sim.state.prey_pos[0].copy())
        heading.append(sim.state.prey_heading[0])
    return np.array(t), np.array(pos), np.array(heading), sim


def test_constant_turn_prey_follows_its_law_on_the_analytic_circle():
    """The 'turn' prey: θp(t) = θ0 + ωt at every step and its path is the circle of radius
    vp/ω through its start (tangent to θ0)."""
    t, pos, heading, sim = _run_prey_model("turn")
    cfg = sim.cfg
    theta0 = sim.state.prey_heading0[0]
    np.testing.assert_allclose(wrap_angle(heading - (theta0 + cfg.turn_rate * t)), 0.0,
                               atol=1e-9)
    radius = cfg.prey_speed / cfg.turn_rate
    centre = pos[0] + radius * unit(np.array(theta0 + math.pi / 2))
    np.testing.assert_allclose(norm(pos - centre), radius, atol=1e-9)


def test_sinusoid_prey_follows_its_law():
    t, _, heading, sim = _run_prey_model("sinusoid", steps=150)
    cfg = sim.cfg
    theta0 = sim.state.prey_heading0[0]
    law = theta0 + cfg.sinusoid_amplitude * np.sin(cfg.sinusoid_frequency * t)
    np.testing.assert_allclose(wrap_angle(heading - law), 0.0, atol=1e-9)
    # Distance covered is exactly vp·t (the arc of each step has the full length).
    np.testing.assert_allclose(sim.metrics.prey_path_length[0], cfg.prey_speed * t[-1])


def test_compiled_modulo_and_wrap_are_numpys_bit_for_bit() -> None:
    """The kernels' ``_mod_two_pi`` (fast paths for x in [−2π, 4π)) is ``np.mod(x, 2π)`` as
    numba compiles it and as NumPy computes it, bit for bit, and ``_wrap`` is
    ``geometry.wrap_angle``: at the branch edges, their neighbours, ±0, tiny, huge and
    non-finite values, and 200,000 random angles."""
    from numba import njit

    from hunting_env.core.kernels.util import _mod_two_pi, _wrap

    two_pi = 2 * math.pi
    edges = np.array([k * two_pi for k in (-3, -2, -1, 0, 1, 2, 3)] + [math.pi, -math.pi])
    near = np.concatenate([np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf)])
    special = np.array([0.0, -0.0, 5e-324, -5e-324, 1e-17, -1e-17, 1e300, -1e300, np.inf,
                        -np.inf, np.nan])
    rng = np.random.default_rng(0)
    x = np.concatenate([edges, near, special, rng.uniform(-5 * two_pi, 5 * two_pi, 200_000),
                        rng.uniform(-1e-9, 1e-9, 1000)])

    @njit
    def numba_mod(v, out):  # numba's own np.mod, the formula the fast paths replace
        for i in range(v.size):
            out[i] = np.mod(v[i], two_pi)

    @njit
    def ours(v, out_mod, out_wrap):
        for i in range(v.size):
            out_mod[i], out_wrap[i] = _mod_two_pi(v[i]), _wrap(v[i])

    ref, got, wrapped = np.empty_like(x), np.empty_like(x), np.empty_like(x)
    numba_mod(x, ref)
    ours(x, got, wrapped)
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(got.view(np.int64)[~np.isnan(ref)],
                                      ref.view(np.int64)[~np.isnan(ref)])
        np.testing.assert_array_equal(got.view(np.int64)[~np.isnan(ref)],
                                      np.mod(x, two_pi).view(np.int64)[~np.isnan(ref)])
        assert np.array_equal(np.isnan(got), np.isnan(ref))
        expect = wrap_angle(x)
    np.testing.assert_array_equal(wrapped.view(np.int64)[~np.isnan(expect)],
                                  expect.view(np.int64)[~np.isnan(expect)])
    assert np.array_equal(np.isnan(wrapped), np.isnan(expect))
