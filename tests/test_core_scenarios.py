"""Scenarios: seeds matter by default, settings a scenario would ignore raise, the arena contains
the start, placement never overlaps (or raises naming the fields), the chase geometry."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from hunting_env import hunting_v2
from hunting_env.core import scenarios
from hunting_env.core.config import HuntingConfig, make_config
from hunting_env.core.geometry import angle_of, norm, wrap_angle
from hunting_env.core.sim import HuntingSim
from hunting_env.core.state import WorldState

IDS = ("hunting_env/PreyEscape-v2", "hunting_env/Predators-v2")
C = scenarios.START_CLEARANCE


def _ring(k: int, radius: float, dist: float) -> tuple[tuple[float, float, float], ...]:
    """k fixed obstacles of ``radius`` evenly around the origin at ``dist`` (m)."""
    return tuple((dist * math.cos(2 * math.pi * i / k), dist * math.sin(2 * math.pi * i / k),
                  radius) for i in range(k))


def _starts(cfg: HuntingConfig, batch: int, seed: int = 0) -> WorldState:
    sim = HuntingSim(cfg, batch)
    sim.reset(seed=seed)
    assert sim.state is not None
    return sim.state


# -- seeds matter by default ------------------------------------------------------------------
def test_the_default_scenario_is_drawn_from_the_seed():
    assert HuntingConfig().scenario == "random"
    assert scenarios.draws_per_reset(HuntingConfig()) > 0


def test_parallel_env_default_different_seeds_different_starts():
    env = hunting_v2.parallel_env()
    a, _ = env.reset(seed=0)
    pos_a = env.sim.state.robot_pos.copy()
    b, _ = env.reset(seed=0)
    np.testing.assert_array_equal(env.sim.state.robot_pos, pos_a)
    for agent in a:
        np.testing.assert_array_equal(a[agent], b[agent])
    env.reset(seed=1)
    assert not np.allclose(env.sim.state.robot_pos, pos_a)
    assert not np.allclose(env.sim.state.prey_heading, 0.0)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_ids_default_different_seeds_different_starts(env_id):
    env = gym.make(env_id)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_default_runs_1024_different_episodes(env_id):
    vec = gym.make_vec(env_id, num_envs=1024, vectorization_mode="vector_entry_point")
    obs, _ = vec.reset(seed=0)
    first = np.asarray(obs).reshape(1024, -1)
    assert len(np.unique(first, axis=0)) == 1024  # 1024 starts, not one start 1024 times
    again, _ = gym.make_vec(env_id, num_envs=1024, vectorization_mode="vector_entry_point"
                            ).reset(seed=0)
    np.testing.assert_array_equal(np.asarray(again).reshape(1024, -1), first)
    other, _ = vec.reset(seed=1024)  # env 0 now starts like env 1024 would have: a new start
    assert not np.array_equal(np.asarray(other).reshape(1024, -1)[0], first[0])


def test_v0_seeds_keep_v0_random_starts():
    """Where v0's geometry placed robots validly, seed s gives v0's start (values from v0), so
    v0's sweeps and evaluations ran on the same scenarios."""
    s = _starts(HuntingConfig(), 1, seed=0)
    np.testing.assert_allclose(s.robot_pos[0], [
        [11.04680128393244, -5.078610768175917], [3.0108828041682187, 9.87915956282898],
        [-8.890866031532543, 4.859465537383707], [-1.1509603060512352, -16.465985287614757]],
        rtol=0, atol=1e-12)
    assert s.prey_heading[0] == pytest.approx(0.8605556614246863, abs=1e-15)
    np.testing.assert_allclose(s.obstacle_pos[0], [[7.465353272673445, -4.972121142156538],
                                                   [0.32572324916338113, -5.321852743866219]],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.obstacle_radius[0], [1.3158535541215322, 0.9427528289745315],
                               rtol=0, atol=1e-12)


def test_the_paper_scenario_is_one_keyword_away_and_figures_use_it():
    from hunting_env.analysis import figures

    s = _starts(make_config(scenario="paper"), 3, seed=5)
    np.testing.assert_array_equal(s.robot_pos, np.broadcast_to(scenarios.PAPER_ROBOTS, (3, 4, 2)))
    np.testing.assert_array_equal(s.prey_heading, 0.0)
    traj = figures.paper_trajectory("robust", config=HuntingConfig())
    assert traj.cfg.scenario == "paper"
    np.testing.assert_array_equal(traj.robot_pos[0], scenarios.PAPER_ROBOTS)
    np.testing.assert_array_equal(traj.prey_pos[0], scenarios.PAPER_PREY)


def test_paper_prey_heading_is_used_and_wrapped():
    s = _starts(make_config(scenario="paper", prey_heading=4.0), 1)
    assert s.prey_heading[0] == pytest.approx(4.0 - 2 * math.pi)
    assert s.prey_heading0[0] == s.prey_heading[0]


# -- settings a scenario would ignore -----------------------------------------------------------
def test_obstacle_count_with_the_paper_scenario_raises():
    with pytest.raises(ValueError, match=r"^n_obstacles=5 is ignored by scenario='paper'"):
        make_config(scenario="paper", n_obstacles=5)
    with pytest.raises(ValueError, match=r"^n_obstacles=5 "):
        hunting_v2.parallel_env(scenario="paper", n_obstacles=5)
    with pytest.raises(ValueError, match=r"^n_obstacles=3 "):  # carried over by replace()
        make_config(n_obstacles=3).replace(scenario="paper")
    assert make_config(scenario="paper", n_obstacles=0).n_obstacles_total == 0
    assert make_config(scenario="paper", obstacles=((30.0, 12.0, 1.0),)).n_obstacles_total == 1


@pytest.mark.parametrize("scenario", ["random", "chase"])
def test_prey_heading_with_a_drawn_scenario_raises(scenario):
    with pytest.raises(ValueError, match=rf"^prey_heading=0.5 is ignored by scenario='{scenario}'"):
        make_config(scenario=scenario, prey_heading=0.5)
    with pytest.raises(ValueError, match=r"^prey_heading=0.0 "):  # 0 is a value too
        gym.make("hunting_env/PreyEscape-v2", scenario=scenario, prey_heading=0.0)


def test_obstacle_count_defaults_per_scenario():
    assert make_config().n_random_obstacles == 2
    assert make_config(scenario="chase").n_random_obstacles == 0
    assert make_config(scenario="paper").n_random_obstacles == 0
    assert make_config(scenario="chase", n_obstacles=3).n_obstacles_total == 3
    s = _starts(make_config(scenario="chase", n_obstacles=3), 4)
    assert s.obstacle_radius.shape == (4, 3)


# -- the arena contains the start ---------------------------------------------------------------
def test_arena_not_containing_the_paper_start_raises():
    with pytest.raises(ValueError, match=r"^arena=\(0.0, 0.0, 24.0, 24.0\) does not contain "
                                         r"the Table 1 start"):
        make_config(scenario="paper", arena=(0.0, 0.0, 24.0, 24.0))
    cfg = make_config(scenario="paper", arena=(-0.3, -0.3, 24.3, 24.3))  # touching is inside
    assert _starts(cfg, 1).robot_pos[0, 0, 0] == 0.0


def test_arena_not_containing_a_fixed_obstacle_raises():
    with pytest.raises(ValueError, match=r"^arena=.*does not contain obstacles \[\(19"):
        make_config(arena=(-20.0, -20.0, 20.0, 20.0),
                    obstacles=((-15.0, 5.0, 1.0), (19.5, 0.0, 1.0)))


def test_arena_too_small_for_the_bodies_raises():
    with pytest.raises(ValueError, match=r"^arena=.*too small for robot_radius=1.5"):
        make_config(arena=(0.0, 0.0, 8.1, 8.1), robot_radius=1.5, prey_radius=1.0)


# -- no overlaps at reset ------------------------------------------------------------------------
PLACEABLE = {
    "default": {},
    # capture='contact' where N = 16 meets the default l0 = 2 m: enclosure refuses a ring
    # that tight (16 robots need l0 ≥ 2.051 m with the avoidance margin); placement is the same.
    "n16-tight-arena": dict(n_robots=16, arena=(0.0, 0.0, 8.1, 8.1), n_obstacles=0,
                            capture="contact"),
    # l0 = 6 m: 16 robots of radius 1 fit on the enclosure circle (a config check).
    "n16-large-radii": dict(n_robots=16, robot_radius=1.0, prey_radius=1.0, formation_radius=6.0),
    "n16-arena-obstacles": dict(n_robots=16, arena=(-12.0, -10.0, 14.0, 16.0), n_obstacles=16,
                                capture="contact"),
    "n3-large-radius-arena": dict(n_robots=3, robot_radius=1.2, arena=(0.0, 0.0, 9.0, 9.0)),
    "fixed-obstacles": dict(obstacles=((14.0, 0.0, 4.0), (-3.0, -12.0, 2.5), (0.0, 6.0, 1.0))),
    "fixed-ring": dict(n_robots=8, obstacles=_ring(12, 4.5, 14.0)),
    "chase": dict(scenario="chase"),
    "chase-n3-fast": dict(scenario="chase", n_robots=3, prey_speed=2.7),
    "chase-n16-arena-obstacles": dict(scenario="chase", n_robots=16, n_obstacles=4,
                                      arena=(0.0, 0.0, 30.0, 26.0), capture="contact",
                                      obstacles=((20.0, 13.0, 2.0), (10.0, 18.0, 1.5))),
}


@pytest.mark.parametrize("name", list(PLACEABLE))
def test_no_overlaps_at_reset(name):
    cfg = make_config(**PLACEABLE[name])
    s = _starts(cfg, 400, seed=17)
    d, dp = cfg.robot_radius, cfg.prey_radius
    rr = norm(s.robot_pos[:, :, None] - s.robot_pos[:, None])
    rr[:, np.arange(cfg.n_robots), np.arange(cfg.n_robots)] = np.inf
    assert rr.min() >= 2 * d + C - 1e-9, "robots overlap"
    assert norm(s.robot_pos - s.prey_pos[:, None]).min() >= d + dp + C - 1e-9, "robot on prey"
    present = s.obstacle_radius > 0
    gap = norm(s.robot_pos[:, :, None] - s.obstacle_pos[:, None]) - s.obstacle_radius[:, None]
    assert np.where(present[:, None], gap, np.inf).min(initial=np.inf) >= d + C - 1e-9, (
        "robot in obstacle")
    prey_gap = norm(s.prey_pos[:, None] - s.obstacle_pos) - s.obstacle_radius
    assert np.where(present, prey_gap, np.inf).min(initial=np.inf) >= dp + C - 1e-9, (
        "prey in obstacle")
    if cfg.arena is not None:
        x0, y0, x1, y1 = cfg.arena
        for pos, r in ((s.robot_pos, d), (s.prey_pos, dp)):
            assert (pos[..., 0] - r >= x0).all() and (pos[..., 0] + r <= x1).all()
            assert (pos[..., 1] - r >= y0).all() and (pos[..., 1] + r <= y1).all()
        opos, orad = s.obstacle_pos[present], s.obstacle_radius[present]
        assert (opos[:, 0] - orad >= x0).all() and (opos[:, 0] + orad <= x1).all()
        assert (opos[:, 1] - orad >= y0).all() and (opos[:, 1] + orad <= y1).all()
    # A drawn start, not one start: robots and prey headings vary across the batch.
    assert len(np.unique(s.robot_pos[:, 0].round(6), axis=0)) == 400
    assert len(np.unique(s.prey_heading)) == 400


def test_fixed_obstacles_that_block_most_of_a_window_use_the_exact_search(monkeypatch):
    """A ring of obstacles leaves little room: most random candidates miss it, the exact search
    places those robots, still clear (checked in test_no_overlaps_at_reset['fixed-ring'])."""
    cfg = make_config(**PLACEABLE["fixed-ring"])
    calls = []
    search = scenarios._search_windows
    monkeypatch.setattr(scenarios.ring, "_search_windows",
                        lambda *a: calls.append(len(a[1])) or search(*a))
    s = _starts(cfg, 200, seed=1)
    assert sum(calls) > 100  # robots placed by the search (of 1600)
    gap = norm(s.robot_pos[:, :, None] - s.obstacle_pos[:, None]) - s.obstacle_radius[:, None]
    assert gap.min() >= cfg.robot_radius + C - 1e-9


# -- infeasible placement raises, naming the fields -----------------------------------------------
@pytest.mark.parametrize(("overrides", "pattern"), [
    (dict(n_robots=16, robot_radius=1.0, arena=(0.0, 0.0, 10.0, 10.0)),
     r"^n_robots=16 robots with robot_radius=1.0 do not fit around the prey .*arena="),
    (dict(n_robots=16, robot_radius=3.5), r"^n_robots=16 robots with robot_radius=3.5 "),
    (dict(scenario="chase", n_robots=16, robot_radius=1.5),
     r"^n_robots=16 robots with robot_radius=1.5 do not fit in the 90° sector"),
    (dict(obstacles=((0.5, 0.0, 1.0),)), r"^obstacles=.*overlap the prey's start"),
    (dict(obstacles=_ring(24, 5.0, 14.0)), r"^obstacles=.*leave a robot no start position"),
    (dict(scenario="chase", n_robots=3, obstacles=_ring(24, 5.0, 9.0)),
     r"^obstacles=.*leave a robot no start position"),
    (dict(scenario="paper", obstacles=((12.0, 1.0, 1.0),)),
     r"^obstacles=.*overlap a body of the Table 1 start"),
    (dict(scenario="paper", robot_radius=6.5), r"^robot_radius=6.5 .*Table 1 bodies overlap"),
])
def test_infeasible_placement_raises_at_construction(overrides, pattern):
    with pytest.raises(ValueError, match=pattern):
        make_config(**overrides)


def test_a_start_the_search_cannot_place_raises_at_reset(monkeypatch):
    """The reset-time guard behind check_start: a ValueError naming the fields, not an
    overlap."""
    monkeypatch.setattr(scenarios.ring, "_every_window_has_room", lambda *a: True)
    cfg = make_config(obstacles=_ring(24, 5.0, 14.0))  # check_start bypassed
    with pytest.raises(ValueError, match=r"^obstacles=.*leave a robot no start position"):
        HuntingSim(cfg, 2).reset(seed=0)


# -- batch = singles ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["chase-n16-arena-obstacles", "fixed-ring", "n16-tight-arena"])
def test_a_batch_of_resets_equals_single_resets(name):
    cfg = make_config(**PLACEABLE[name])
    batch = _starts(cfg, 6, seed=30)
    for b in range(6):
        single = _starts(cfg, 1, seed=30 + b)
        for field in ("robot_pos", "prey_pos", "prey_heading", "obstacle_pos",
                      "obstacle_radius"):
            np.testing.assert_array_equal(getattr(batch, field)[b], getattr(single, field)[0])


# -- the chase ------------------------------------------------------------------------------------
@pytest.mark.parametrize("overrides", [{}, dict(n_robots=3, prey_speed=2.7),
                                       dict(n_robots=16, capture="contact"),
                                       dict(n_robots=1, capture="contact")])
def test_chase_robots_start_behind_the_prey_within_the_sector(overrides):
    cfg = make_config(scenario="chase", **overrides)
    s = _starts(cfg, 300, seed=8)
    rel = s.robot_pos - s.prey_pos[:, None]
    off_tail = np.abs(wrap_angle(angle_of(rel) - (s.prey_heading[:, None] + math.pi)))
    assert off_tail.max() <= scenarios.CHASE_HALF_ANGLE + 1e-12
    rng = norm(rel)
    lo, hi = scenarios.CHASE_RANGE
    assert rng.min() >= lo - 1e-9 and rng.max() <= hi + 1e-9
    # The prey runs away: every robot is behind it along its heading, at least cos 45° of the way.
    ahead = np.einsum("bnx,bx->bn", -rel, np.stack((np.cos(s.prey_heading),
                                                    np.sin(s.prey_heading)), axis=-1))
    assert (ahead >= rng * math.cos(scenarios.CHASE_HALF_ANGLE) - 1e-9).all()
    # Spread across the sector, in slot order (robot 0 on the prey's right-hand side).
    if cfg.n_robots > 1:
        side = wrap_angle(angle_of(rel) - s.prey_heading[:, None] - math.pi)
        assert (np.diff(side, axis=1) > 0).all()
        assert np.ptp(off_tail) > 0.3


def test_chase_with_three_robots_and_a_fast_prey_runs():
    """vp/vi = 0.9, N = 3: accepted, and the robots really chase (the range closes slowly)."""
    cfg = make_config(scenario="chase", n_robots=3, prey_speed=2.7, prey="straight")
    sim = HuntingSim(cfg, 16)
    sim.reset(seed=0)
    assert sim.state is not None
    r0 = norm(sim.state.robot_pos - sim.state.prey_pos[:, None])
    for _ in range(20):
        sim.step()
    r1 = norm(sim.state.robot_pos - sim.state.prey_pos[:, None])
    assert np.isfinite(sim.robot_obs).all()
    # 2 s of a tail chase closes at most (vi − vp cos 45°)·2 s, far less than head-on (vi + vp).
    assert ((r0 - r1) <= (cfg.robot_speed - cfg.prey_speed * math.cos(math.pi / 4)) * 2.0
            + 1e-6).all()
    assert (r1 < r0).mean() > 0.5  # and they do gain on it


# -- the compiled start placement is bit for bit the NumPy one ----------------------------------
# _reference_*: the pre-kernel NumPy implementation of initial_state / _place_robots / _random
# (scenarios.py before _start_kernels), frozen here as the oracle — do not "fix" or speed it up.
# It calls the scenarios helpers the kernels did not replace (start_region, _search_windows,
# the constants); the clearance and arena tests, which scenarios now takes from the kernels,
# are frozen here too (_reference_clear_of, _reference_inside).
def _reference_clear_of(pos, fixed, radius):
    if not len(fixed):
        return np.ones(pos.shape[:-1], dtype=bool)
    gap = norm(pos[..., None, :] - fixed[:, :2]) - fixed[:, 2] - radius
    return (gap >= scenarios.START_CLEARANCE).all(axis=-1)


def _reference_inside(pos, radius, arena):
    x0, y0, x1, y1 = arena
    return ((pos[..., 0] - radius >= x0) & (pos[..., 0] + radius <= x1)
            & (pos[..., 1] - radius >= y0) & (pos[..., 1] + radius <= y1))


def _reference_initial_state(cfg: HuntingConfig, uniforms: np.ndarray) -> WorldState:
    S = scenarios
    b, n = uniforms.shape[0], cfg.n_robots
    if cfg.scenario == "paper":
        robot_pos = np.broadcast_to(np.array(S.PAPER_ROBOTS), (b, n, 2)).copy()
        prey_pos = np.broadcast_to(np.array(S.PAPER_PREY), (b, 2)).copy()
        prey_heading = np.full(b, float(wrap_angle(cfg.paper_heading)))
        rand_obs = np.zeros((b, 0, 3))
    else:
        prey_pos, prey_heading, robot_pos, rand_obs = _reference_random(cfg, uniforms)
    fixed = S._fixed_obstacles(cfg)
    obstacles = np.concatenate((rand_obs, np.broadcast_to(fixed, (b,) + fixed.shape)), axis=1)
    los = angle_of(prey_pos[:, None, :] - robot_pos)
    return WorldState(
        robot_pos=robot_pos,
        robot_heading=los,
        robot_speed=np.full((b, n), float(cfg.robot_speed)),
        prey_pos=prey_pos,
        prey_heading=prey_heading.copy(),
        prey_speed=np.full(b, float(cfg.prey_speed)),
        prey_heading0=prey_heading.copy(),
        obstacle_pos=np.ascontiguousarray(obstacles[..., :2]),
        obstacle_radius=np.ascontiguousarray(obstacles[..., 2]),
        in_formation=np.zeros((b, n), dtype=bool),
        time=np.zeros(b),
        steps=np.zeros(b, dtype=np.int64),
    )


def _reference_place_robots(cfg, region, first, u):
    S = scenarios
    n = cfg.n_robots
    centre = np.asarray(region.centre)
    bearing = first[:, None, None] + (np.arange(n)[None, :, None]
                                      + 2 * region.jitter_frac * (u[..., 0] - 0.5)) * region.slot
    rng = region.r_min + (region.r_max - region.r_min) * u[..., 1]
    cand = centre + rng[..., None] * np.stack((np.cos(bearing), np.sin(bearing)), axis=-1)
    fixed = S._fixed_obstacles(cfg)
    if not len(fixed):
        return cand[:, :, 0]
    ok = _reference_clear_of(cand, fixed, cfg.robot_radius)
    pick = np.argmax(ok, axis=-1)
    pos = np.take_along_axis(cand, pick[..., None, None], axis=-2)[..., 0, :]
    missed = ~ok.any(axis=-1)
    if missed.any():
        middle = first[:, None] + region.slot * np.arange(n)
        found_pos, found = S._search_windows(region, middle[missed], rng[..., 0][missed],
                                             u[..., 0, 0][missed], cfg.obstacles,
                                             cfg.robot_radius)
        if not (found & _reference_clear_of(found_pos, fixed, cfg.robot_radius)).all():
            raise ValueError(S._blocked_message(cfg, region))
        pos[missed] = found_pos
    return pos


def _reference_random(cfg, u):
    S = scenarios
    b, n = u.shape[0], cfg.n_robots
    region = S.start_region(cfg)
    prey_pos = np.broadcast_to(np.asarray(region.centre), (b, 2)).copy()
    prey_heading = 2.0 * np.pi * u[:, 0] - np.pi
    prey_heading = np.where(prey_heading <= -np.pi, np.pi, prey_heading)
    if cfg.scenario == "random":
        first = 2.0 * np.pi * u[:, 1 + n]
    else:
        first = prey_heading + np.pi - S.CHASE_HALF_ANGLE + region.slot / 2
    m = S.n_random_obstacles(cfg)
    k = 2 + 2 * n + m * S.OBSTACLE_TRIES * 4
    tries = np.empty((b, n, S.PLACEMENT_TRIES if cfg.obstacles else 1, 2))
    tries[:, :, 0, 0], tries[:, :, 0, 1] = u[:, 2 + n:2 + 2 * n], u[:, 1:1 + n]
    if cfg.obstacles:
        tries[:, :, 1:] = u[:, k:].reshape(b, n, S.PLACEMENT_TRIES - 1, 2)
    robot_pos = _reference_place_robots(cfg, region, first, tries)
    k = 2 + 2 * n
    fixed = S._fixed_obstacles(cfg)
    obstacles = np.zeros((b, m, 3))
    d = cfg.robot_radius
    rows = np.arange(b)
    for slot in range(m):
        cu = u[:, k:k + S.OBSTACLE_TRIES * 4].reshape(b, S.OBSTACLE_TRIES, 4)
        k += S.OBSTACLE_TRIES * 4
        radius = (S.OBSTACLE_RADIUS[0]
                  + (S.OBSTACLE_RADIUS[1] - S.OBSTACLE_RADIUS[0]) * cu[..., 0])
        who = np.minimum((cu[..., 1] * n).astype(int), n - 1)
        start = robot_pos[rows[:, None], who]
        frac = 0.3 + 0.5 * cu[..., 2]
        along = prey_pos[:, None, :] + frac[..., None] * (start - prey_pos[:, None, :])
        side_angle = angle_of(start - prey_pos[:, None, :]) + np.pi / 2
        side = np.stack((np.cos(side_angle), np.sin(side_angle)), axis=-1)
        centre_c = along + (3.0 * (cu[..., 3] - 0.5))[..., None] * side
        ok = norm(centre_c - prey_pos[:, None, :]) > radius + max(3.0, cfg.prey_radius + 1.0)
        gap_r = norm(centre_c[:, :, None, :] - robot_pos[:, None, :, :])
        ok &= (gap_r > (radius + d + 1.0)[..., None]).all(axis=-1)
        prev = np.concatenate((obstacles[:, :slot], np.broadcast_to(fixed, (b,) + fixed.shape)),
                              axis=1)
        if prev.shape[1]:
            gap_o = norm(centre_c[:, :, None, :] - prev[:, None, :, :2])
            ok &= (gap_o > radius[..., None] + prev[:, None, :, 2] + 2 * d + 1.0).all(axis=-1)
        if cfg.arena is not None:
            ok &= _reference_inside(centre_c, radius, cfg.arena)
        first_ok = np.argmax(ok, axis=1)
        found = ok[rows, first_ok]
        obstacles[:, slot, :2] = np.where(found[:, None], centre_c[rows, first_ok], S._FAR)
        obstacles[:, slot, 2] = np.where(found, radius[rows, first_ok], 0.0)
    return prey_pos, prey_heading, robot_pos, obstacles


def _assert_bitwise_equal(got: WorldState, want: WorldState) -> None:
    for field in ("robot_pos", "robot_heading", "robot_speed", "prey_pos", "prey_heading",
                  "prey_speed", "prey_heading0", "obstacle_pos", "obstacle_radius",
                  "in_formation", "time", "steps"):
        g, w = getattr(got, field), getattr(want, field)
        assert g.dtype == w.dtype and g.shape == w.shape, field
        assert g.flags.c_contiguous, field
        np.testing.assert_array_equal(g, w, err_msg=field)
        if g.dtype == np.float64:  # the bits: signed zeros too
            np.testing.assert_array_equal(g.view(np.uint64), w.view(np.uint64), err_msg=field)


def _edge_uniforms(cfg: HuntingConfig, batch: int, seed: int) -> np.ndarray:
    """Uniforms with the interval's edges in some rows: 0 (the prey heading −π → π), the
    largest float below 1, and ½ (no jitter, no sideways shift)."""
    u = np.random.default_rng(seed).random((batch, scenarios.draws_per_reset(cfg)))
    u[0, 0] = 0.0
    u[1, ::2] = np.nextafter(1.0, 0.0)
    u[2, 1::3] = 0.5
    return u


# Fixed obstacles on the robots' ranges (so candidates miss them and further ones are tried),
# one set for the open plane and one inside the arena.
_FIXED_OPEN = ((15.0, 5.0, 2.0), (-9.0, -4.5, 1.0), (-2.0, 15.0, 1.2), (7.5, -4.0, 1.0))
_ARENA = (-11.0, -10.0, 12.0, 11.0)
_FIXED_ARENA = ((7.0, 3.0, 1.5), (-3.5, -5.0, 1.0), (-1.0, 7.5, 1.2))


@pytest.mark.parametrize("arena", [False, True], ids=["open", "arena"])
@pytest.mark.parametrize("fixed", [False, True], ids=["no-fixed", "fixed"])
@pytest.mark.parametrize("scenario", ["random", "chase"])
def test_compiled_starts_equal_the_numpy_reference_bit_for_bit(scenario, fixed, arena):
    """initial_state (kernels + NumPy's atan2) against the frozen NumPy implementation: every
    field bitwise equal, 5 × 5 configs × 64 worlds each here, 12,800 worlds over the 8 cases."""
    worlds = 0
    for n in (1, 2, 3, 4, 8):
        for m in range(5):
            kw = dict(scenario=scenario, n_robots=n, n_obstacles=m,
                      capture="contact" if n < 3 else "enclosure")  # enclosure needs N ≥ 3
            if arena:
                kw["arena"] = _ARENA
            if fixed:
                kw["obstacles"] = _FIXED_ARENA if arena else _FIXED_OPEN
            cfg = make_config(**kw)
            u = _edge_uniforms(cfg, 64, seed=1000 * n + 10 * m + 2 * arena + fixed)
            _assert_bitwise_equal(scenarios.initial_state(cfg, u),
                                  _reference_initial_state(cfg, u))
            worlds += len(u)
    assert worlds == 1600


@pytest.mark.parametrize("name", list(PLACEABLE))
def test_compiled_starts_equal_the_numpy_reference_on_the_placeable_configs(name):
    """The same on the placement tests' configs (16 robots, tight arenas, a ring of fixed
    obstacles that sends robots to the exact search), and batches of 0 and 1."""
    cfg = make_config(**PLACEABLE[name])
    u = _edge_uniforms(cfg, 300, seed=5)
    _assert_bitwise_equal(scenarios.initial_state(cfg, u), _reference_initial_state(cfg, u))
    for part in (u[:0], u[7:8], u[3:5]):
        _assert_bitwise_equal(scenarios.initial_state(cfg, part),
                              _reference_initial_state(cfg, part))


def test_the_bit_for_bit_check_exercises_every_branch(monkeypatch):
    """The reference comparisons above reach the paths they claim to check: further robot
    candidates, the exact search, absent and present obstacle slots."""
    calls = []
    search = scenarios._search_windows
    monkeypatch.setattr(scenarios.ring, "_search_windows",
                        lambda *a: calls.append(len(a[1])) or search(*a))
    cfg = make_config(**PLACEABLE["fixed-ring"])
    scenarios.initial_state(cfg, _edge_uniforms(cfg, 300, seed=5))
    assert sum(calls) > 0
    for arena, fixed in ((None, _FIXED_OPEN), (_ARENA, _FIXED_ARENA)):
        cfg = make_config(n_robots=4, n_obstacles=4, arena=arena, obstacles=fixed)
        u = _edge_uniforms(cfg, 64, seed=1000 * 4 + 10 * 4 + 2 * (arena is not None) + 1)
        s = scenarios.initial_state(cfg, u)
        # The first candidates are where the same uniforms put robots without fixed obstacles.
        bare = cfg.replace(obstacles=())
        first = scenarios.initial_state(bare, u[:, :scenarios.draws_per_reset(bare)])
        assert (s.robot_pos != first.robot_pos).any()  # a further candidate was taken
        assert (s.obstacle_radius[:, :4] == 0).any()  # a slot no candidate fitted
        assert (s.obstacle_radius[:, :4] > 0).any()


def test_the_clearance_rule_is_the_numpy_one():
    """``scenarios._clear_of`` (the start kernels' rule) equals the frozen NumPy test on random
    discs, those exactly START_CLEARANCE away included, with and without fixed obstacles."""
    rng = np.random.default_rng(3)
    fixed = np.column_stack([rng.uniform(-5, 5, (6, 2)), rng.uniform(0.5, 2, 6)])
    pos = rng.uniform(-7, 7, (40, 50, 2))
    edge = fixed[0, :2] + (fixed[0, 2] + 0.3 + scenarios.START_CLEARANCE) * np.array([1.0, 0.0])
    pos[0, 0] = edge
    clear = scenarios._clear_of
    for f in (fixed, fixed[:0]):
        np.testing.assert_array_equal(clear(pos, f, 0.3), _reference_clear_of(pos, f, 0.3))
    assert clear(pos, fixed, 0.3).any() and not clear(pos, fixed, 0.3).all()
    assert clear(np.asarray(edge), fixed[:1], 0.3) == _reference_clear_of(edge, fixed[:1], 0.3)


def test_the_arena_rule_is_the_numpy_one():
    """``scenarios._inside`` (the start kernels' rule, also what places obstacles in an arena)
    equals the frozen NumPy test on random discs, those touching a wall exactly included."""
    rng = np.random.default_rng(4)
    arena = (-10.0, -8.0, 12.0, 9.0)
    pos = rng.uniform(-13, 14, (500, 2))
    radius = rng.uniform(0.0, 3.0, 500)
    pos[0], radius[0] = (arena[0] + 1.5, 0.0), 1.5  # touching the left wall
    pos[1], radius[1] = (0.0, arena[3] - 2.0), 2.0  # touching the top wall
    got = scenarios._inside(pos, radius, arena)
    np.testing.assert_array_equal(got, _reference_inside(pos, radius, arena))
    assert got[:2].all() and got.any() and not got.all()
