"""Robotics realism options (``hunting_env.core.realism``): sensing range, observation noise,
control delay.

Each option is validated like every config field (the rule-driven fuzzing of test_fuzz.py
covers them too); off, the simulator builds nothing of them; a constructed geometry shows the
sensing range hides exactly the bodies beyond it; the noise is seeded, zero-mean with the
configured σ (a tolerance from the sample size); a delay of k shifts the applied command by
exactly k steps, for external and scripted commands alike; the built-in controller gets worse
under a strong degradation (a robust direction only)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hunting_env.core.config import make_config
from hunting_env.core.observe import observe_all, robot_obs_layout
from hunting_env.core.realism import ABSENT_RANGE
from hunting_env.core.sim import HuntingSim
from hunting_env.envs.bounds import OBS_POSITION_LIMIT, ObservationBounds

# -- validation ---------------------------------------------------------------------------------
BAD = [
    ("sensing_range", 0.0, ValueError, r"a real number in \(0, 1000\] m"),
    ("sensing_range", -1.0, ValueError, r"a real number in \(0, 1000\] m"),
    ("sensing_range", math.inf, ValueError, r"\(0, 1000\]"),
    ("sensing_range", math.nan, ValueError, r"\(0, 1000\]"),
    ("sensing_range", "8", TypeError, r"a real number"),
    ("obs_noise_std", -0.1, ValueError, r"a real number in \[0, 1000\] m \(positions\)"),
    ("obs_noise_std", 2e3, ValueError, r"\[0, 1000\]"),
    ("obs_noise_std", None, TypeError, r"a real number"),
    ("control_delay_steps", -1, ValueError, r"an integer in \[0, 1000\] steps"),
    ("control_delay_steps", 1001, ValueError, r"an integer in \[0, 1000\]"),
    ("control_delay_steps", 1.5, TypeError, r"an integer"),
    ("control_delay_steps", True, TypeError, r"an integer"),
]


@pytest.mark.parametrize(("name", "value", "error", "allowed"), BAD)
def test_bad_values_are_refused_naming_the_field_and_what_is_allowed(name, value, error,
                                                                     allowed) -> None:
    with pytest.raises(error, match=rf"^{name}=.* is invalid: allowed .*{allowed}"):
        make_config(**{name: value})


def test_the_options_default_off_and_normalise() -> None:
    cfg = make_config()
    assert (cfg.sensing_range, cfg.obs_noise_std, cfg.control_delay_steps) == (None, 0.0, 0)
    cfg = make_config(sensing_range=np.float32(8), obs_noise_std=1, control_delay_steps=np.int8(2))
    assert (cfg.sensing_range, cfg.obs_noise_std, cfg.control_delay_steps) == (8.0, 1.0, 2)
    assert type(cfg.obs_noise_std) is float and type(cfg.control_delay_steps) is int


# -- off ----------------------------------------------------------------------------------------
def _rollout(cfg, seed: int = 3, steps: int = 40, b: int = 2) -> list[np.ndarray]:
    sim = HuntingSim(cfg, b)
    sim.reset(seed=seed)
    out = [sim.robot_obs.copy()]
    for _ in range(steps):
        sim.step()
        out += [sim.robot_obs.copy(), sim.state.robot_pos.copy(), sim.state.prey_pos.copy()]
    return out


def test_off_builds_nothing_and_gives_the_default_trajectories_bit_for_bit() -> None:
    base = make_config(prey="jink")
    off = make_config(prey="jink", sensing_range=None, obs_noise_std=0.0, control_delay_steps=0)
    sim = HuntingSim(off, 1)
    assert sim.realism is None and sim.prey_visible.all()
    for a, b in zip(_rollout(base), _rollout(off), strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_range_that_hides_nothing_leaves_the_observations_exact() -> None:
    """The degraded path rewrites the prey range and the formation gaps from the view: with
    nothing hidden and no noise they equal the kernel's to float32 rounding."""
    cfg = make_config(n_robots=5, sensing_range=1000.0)
    sim = HuntingSim(cfg, 4)
    sim.reset(seed=11)
    for _ in range(60):  # into formation: the gaps are < 2π
        sim.step()
        exact = observe_all(sim.state, cfg, np.float32)[0]
        np.testing.assert_allclose(sim.robot_obs, exact, rtol=0, atol=2e-6)
    gaps = sim.robot_obs[..., robot_obs_layout(5, cfg.obs_obstacles)["formation_gaps"]]
    assert (gaps < 1).any()


# -- sensing range: a constructed geometry ------------------------------------------------------
R = 6.0
START = {  # robot 1 is 5.99 m (surface) from robot 0, robot 2 6.01 m: one seen, one not
    "robot_pos": [[[0.0, 0.0], [0.0, 6.29], [-6.31, 0.0]]],
    "robot_heading": [[0.0, 0.5, -2.0]],
    "prey_pos": [[5.0, -3.0]],
    "prey_heading": [0.0],
    "obstacles": [[[0.0, -5.5, 0.5], [-3.0, 3.0, 1.0]]],
}


def _geometry_sim(**kw) -> HuntingSim:
    cfg = make_config(**{"n_robots": 3, "capture": "contact", "n_obstacles": 2,
                         "prey": "straight", "sensing_range": R, **kw})
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0, options=START)
    return sim


def _slots(sim: HuntingSim, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lay = robot_obs_layout(sim.cfg.n_robots, sim.cfg.obs_obstacles)
    n, k = sim.cfg.n_robots, sim.cfg.obs_obstacles
    return (obs[..., lay["obstacles"]].reshape(n, k, 4),
            obs[..., lay["others"]].reshape(n, n - 1, 6))


def test_the_range_hides_exactly_the_bodies_beyond_it() -> None:
    sim = _geometry_sim()
    cfg = sim.cfg
    exact = observe_all(sim.state, cfg, np.float32)[0][0]
    got = sim.robot_obs[0]
    lay = robot_obs_layout(3, cfg.obs_obstacles)
    ob_x, ot_x = _slots(sim, exact)
    ob, ot = _slots(sim, got)
    # The prey (surface 5.53 m from robot 0, > 10 m from the others).
    np.testing.assert_array_equal(sim.prey_visible[0], [True, False, False])
    # Robot 0 sees robot 1 (slot 0) and both obstacles; robot 2 (slot 1) is an absent robot.
    np.testing.assert_array_equal(ot[0, 0], ot_x[0, 0])
    np.testing.assert_array_equal(ot[0, 1], [-ABSENT_RANGE, 0, 0, 0, 0, ot_x[0, 1, 5]])
    np.testing.assert_array_equal(ob[0], ob_x[0])
    # Robot 1 sees robot 0 and the obstacle 3.45 m away, not robot 2 nor the one 11.3 m away.
    np.testing.assert_array_equal(ot[1, 0], ot_x[1, 0])
    np.testing.assert_array_equal(ot[1, 1, :5], [-ABSENT_RANGE, 0, 0, 0, 0])
    np.testing.assert_array_equal(ob[1, 0], ob_x[1, 0])
    np.testing.assert_array_equal(ob[1, 1], 0.0)  # the layout's empty slot
    # Robot 2 sees neither robot (6.01 m and 8.6 m) and only the near obstacle.
    np.testing.assert_array_equal(ot[2, :, :5], [[-ABSENT_RANGE, 0, 0, 0, 0]] * 2)
    np.testing.assert_array_equal(ot[2, :, 5], ot_x[2, :, 5])  # the index order is kept
    np.testing.assert_array_equal(ob[2, 0], ob_x[2, 0])
    np.testing.assert_array_equal(ob[2, 1], 0.0)
    # Own speed and formation flag are exact; at a reset the unseen prey is its true start.
    for name in ("self_speed", "self_in_formation", "prey_pos", "prey_vel"):
        np.testing.assert_array_equal(got[:, lay[name]], exact[:, lay[name]])
    assert ABSENT_RANGE == OBS_POSITION_LIMIT  # in the observation bounds, at their edge


def test_an_unseen_prey_is_its_last_sighting_moved_on_at_its_last_velocity() -> None:
    """Robots held still; a straight prey leaves robot 0's range: robot 0 then observes its
    last sighting extrapolated, which for a straight prey is the truth; a turning prey is
    observed where its last sighting's velocity would have carried it."""
    lay = robot_obs_layout(3, 2)
    sim = _geometry_sim()
    still = np.zeros((1, 3, 2))
    seen = []
    for _ in range(6):
        sim.step(still)
        seen.append(sim.prey_visible[0, 0])
        exact = observe_all(sim.state, sim.cfg, np.float32)[0][0]
        np.testing.assert_allclose(sim.robot_obs[0, :, lay["prey_pos"]],
                                   exact[:, lay["prey_pos"]], atol=1e-6)
    assert seen[0] and not seen[-1]  # it left the range and is still tracked

    sim = _geometry_sim(prey="turn", turn_rate=-0.8)
    last = None
    for _ in range(8):
        if sim.prey_visible[0, 0]:
            last = (sim.state.prey_pos[0].copy(), sim.state.prey_vel[0].copy(),
                    int(sim.state.steps[0]))
        sim.step(still)
    assert not sim.prey_visible[0, 0] and last is not None
    pos, vel, step = last
    guess = pos + vel * (int(sim.state.steps[0]) - step) * sim.cfg.dt
    rel = guess - sim.state.robot_pos[0, 0]
    h = sim.state.robot_heading[0, 0]
    ego = [math.cos(h) * rel[0] + math.sin(h) * rel[1],
           -math.sin(h) * rel[0] + math.cos(h) * rel[1]]
    np.testing.assert_allclose(sim.robot_obs[0, 0, lay["prey_pos"]] * sim.cfg.obs_length_scale,
                               ego, atol=1e-5)
    assert np.linalg.norm(guess - sim.state.prey_pos[0]) > 0.1  # not the truth: it turned


# -- noise --------------------------------------------------------------------------------------
SIGMA = 0.2


def _noise(seed: int, b: int, cfg=None) -> np.ndarray:
    """Noisy − exact robot observations (b, N, D) at a reset, in observation units."""
    cfg = cfg or make_config(obs_noise_std=SIGMA)
    sim = HuntingSim(cfg, b)
    sim.reset(seed=seed)
    exact = observe_all(sim.state, cfg, np.float32)[0]
    return sim.robot_obs.astype(np.float64) - exact.astype(np.float64)


def test_noise_is_seeded_with_the_world() -> None:
    a, b = _noise(5, 3), _noise(5, 3)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, _noise(6, 3), atol=1e-3)
    np.testing.assert_array_equal(a[1], _noise(6, 1)[0])  # world 1 of seed 5 = world 0 of 6
    # A reset with the same seed replays the noise of every step.
    cfg = make_config(obs_noise_std=SIGMA)
    sim = HuntingSim(cfg, 2)
    runs = []
    for _ in range(2):
        sim.reset(seed=9)
        run = [sim.robot_obs.copy()]
        for _ in range(5):
            sim.step()
            run.append(sim.robot_obs.copy())
        runs.append(run)
    for x, y in zip(*runs, strict=True):
        np.testing.assert_array_equal(x, y)


def test_noise_leaves_the_start_and_the_worlds_draws_alone() -> None:
    noisy, exact = HuntingSim(make_config(obs_noise_std=SIGMA), 2), HuntingSim(make_config(), 2)
    for sim in (noisy, exact):
        sim.reset(seed=4)
        sim.reset()  # a second episode continues each world's generator
    np.testing.assert_array_equal(noisy.state.robot_pos, exact.state.robot_pos)
    assert [g.bit_generator.state for g in noisy.rngs] == [g.bit_generator.state
                                                           for g in exact.rngs]


def test_noise_is_zero_mean_with_the_configured_std() -> None:
    """Positions (prey and robots, m) and the robots' velocity components away from their
    bound (m/s): mean within 5 standard errors σ/√n of 0, sample std within 5 of its standard
    error σ/√(2n) of σ; the self features are exact."""
    cfg = make_config(obs_noise_std=SIGMA)
    n, k = cfg.n_robots, cfg.obs_obstacles
    lay = robot_obs_layout(n, k)
    d = _noise(1000, 400, cfg)
    exact = observe_all(_reset_state(cfg, 1000, 400), cfg)[0]
    L, V = cfg.obs_length_scale, cfg.robot_speed
    others = d[..., lay["others"]].reshape(-1, n - 1, 6)
    others_x = exact[..., lay["others"]].reshape(-1, n - 1, 6)
    pos = np.concatenate((d[..., lay["prey_pos"]].ravel(), others[..., 0:2].ravel())) * L
    free = np.abs(others_x[..., 2:4]) < 1 - 6 * SIGMA / V  # never clipped (P < 1e-9)
    vel = others[..., 2:4][free] * V
    for sample in (pos, vel):
        m = sample.size
        assert m > 2000  # enough for the 5-standard-error bounds to mean something
        assert abs(sample.mean()) < 5 * SIGMA / math.sqrt(m)
        assert abs(sample.std(ddof=1) - SIGMA) < 5 * SIGMA / math.sqrt(2 * (m - 1))
    for name in ("self_speed", "self_in_formation"):
        np.testing.assert_array_equal(d[..., lay[name]], 0.0)
    np.testing.assert_array_equal(d[..., lay["obstacles"]][..., 2::4], 0.0)  # radii
    np.testing.assert_array_equal(d[..., lay["obstacles"]][..., 3::4], 0.0)  # present flags


def _reset_state(cfg, seed: int, b: int):
    sim = HuntingSim(cfg, b)
    sim.reset(seed=seed)
    return sim.state


def test_noisy_observations_stay_in_the_observation_bounds() -> None:
    cfg = make_config(obs_noise_std=5.0, sensing_range=5.0, n_robots=6, obs_obstacles=3)
    bounds = ObservationBounds(cfg).robot
    sim = HuntingSim(cfg, 16)
    sim.reset(seed=2)
    for _ in range(30):
        obs = sim.robot_obs
        assert (obs >= bounds.low).all() and (obs <= bounds.high).all()
        sim.step()


# -- delay --------------------------------------------------------------------------------------
def _world_velocity(sim: HuntingSim) -> np.ndarray:
    return sim.state.robot_vel[0] / sim.cfg.robot_speed


@pytest.mark.parametrize("k", [1, 3])
def test_a_delay_of_k_applies_every_external_command_exactly_k_steps_later(k: int) -> None:
    """World-frame commands W_t (fractions of vi, pointing away from the prey: no contact)
    given as egocentric actions: with delay k the robot moves with W_{t−k}, and for the first k
    steps with its start velocity."""
    cfg = make_config(n_robots=1, capture="contact", n_obstacles=0, control_delay_steps=k)
    rng = np.random.default_rng(0)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=1)
    start = _world_velocity(sim)
    away = sim.state.robot_pos[0, 0] - sim.state.prey_pos[0]
    base = math.atan2(away[1], away[0])
    sent = []
    for t in range(12):
        a = base + rng.uniform(-0.5, 0.5)
        w = rng.uniform(0.3, 1.0) * np.array([math.cos(a), math.sin(a)])
        h = sim.state.robot_heading[0, 0]
        ego = np.array([math.cos(h) * w[0] + math.sin(h) * w[1],
                        -math.sin(h) * w[0] + math.cos(h) * w[1]])
        sim.step(ego.reshape(1, 1, 2))
        sent.append(w)
        want = start[0] if t < k else sent[t - k]
        np.testing.assert_allclose(_world_velocity(sim)[0], want, atol=1e-12)


def test_the_scripted_controller_reads_the_degraded_view_and_its_commands_are_delayed() -> None:
    """What step() applies is the controller's action on the degraded observations
    (sim.robot_obs, which differ from the exact ones) decided k steps before."""
    k = 2
    cfg = make_config(sensing_range=6.0, obs_noise_std=0.3, control_delay_steps=k,
                      prey="jink", n_obstacles=0)
    sim = HuntingSim(cfg, 2)
    sim.reset(seed=21)
    decided = []
    for t in range(25):
        assert not np.allclose(sim.robot_obs, observe_all(sim.state, cfg, np.float32)[0],
                               atol=1e-4)
        act, _ = sim.scripted_actions()  # the controller on sim.robot_obs
        c, s = np.cos(sim.state.robot_heading), np.sin(sim.state.robot_heading)
        a = act.astype(np.float64)
        decided.append(np.stack((c * a[..., 0] - s * a[..., 1],
                                 s * a[..., 0] + c * a[..., 1]), axis=-1))
        sim.step()
        if t >= k:
            got = sim.state.robot_vel / cfg.robot_speed
            np.testing.assert_allclose(got, decided[t - k], atol=1e-6)


def test_a_refused_step_leaves_the_realism_state_alone() -> None:
    cfg = make_config(sensing_range=5.0, obs_noise_std=0.1, control_delay_steps=3)
    sims = [HuntingSim(cfg, 2) for _ in range(2)]
    for sim in sims:
        sim.reset(seed=8)
        sim.step()
    with pytest.raises(ValueError):
        sims[0].step(np.full((2, 4, 2), np.nan))
    for sim in sims:
        sim.step()
    np.testing.assert_array_equal(sims[0].robot_obs, sims[1].robot_obs)
    np.testing.assert_array_equal(sims[0].state.robot_pos, sims[1].state.robot_pos)


# -- the built-in controller under a strong degradation ----------------------------------------
def _survival(cfg, seed: int = 100, b: int = 8) -> tuple[int, float]:
    """(enclosures, mean time to enclosure s, never-enclosed episodes counted as their
    length) of the paper controller on worlds seed … seed + b − 1."""
    sim = HuntingSim(cfg, b)
    sim.reset(seed=seed)
    t = np.full(b, np.nan)
    for step in range(cfg.max_cycles):
        out = sim.step()
        t = np.where(np.isnan(t) & out.terminated, (step + 1) * cfg.dt, t)
        if sim.done.all():
            break
    return int(np.isfinite(t).sum()), float(np.where(np.isnan(t), cfg.max_cycles * cfg.dt,
                                                     t).mean())


@pytest.mark.parametrize("degraded", [{"sensing_range": 3.0}, {"control_delay_steps": 5}],
                         ids=["range", "delay"])
def test_the_paper_controller_does_worse_under_a_strong_degradation(degraded) -> None:
    """Against the jinking prey, on 8 fixed seeds (measured: 8/8 enclosed in ≈ 12 s without;
    range 3 m or a 5-step delay enclose few or none): fewer enclosures and a longer mean
    time."""
    n0, t0 = _survival(make_config(prey="jink"))
    n1, t1 = _survival(make_config(prey="jink", **degraded))
    assert n1 < n0 and t1 > t0


def test_a_world_reset_alone_runs_as_a_single_world_with_its_seed() -> None:
    """A partial reset (the batch views' autoreset) gives world b fresh tracks, noise and FIFO:
    it then runs exactly as a one-world simulator seeded seed + b."""
    cfg = make_config(sensing_range=6.0, obs_noise_std=0.2, control_delay_steps=2, prey="jink")
    batch, single = HuntingSim(cfg, 3), HuntingSim(cfg, 1)
    batch.reset(seed=0)
    for _ in range(7):
        batch.step()
    batch.reset(seed=10, index=[1])
    single.reset(seed=11)
    for _ in range(30):
        np.testing.assert_array_equal(batch.robot_obs[1], single.robot_obs[0])
        np.testing.assert_array_equal(batch.state.robot_pos[1], single.state.robot_pos[0])
        np.testing.assert_array_equal(batch.prey_visible[1], single.prey_visible[0])
        batch.step()
        single.step()
