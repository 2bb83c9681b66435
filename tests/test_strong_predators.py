"""The strong scripted predator (hunting_env.baselines.strong_predators) and its safety hook
(hunting_env.core.steering): shapes, determinism, refusals, decentralization, the guarded ring
radius against the capture rule, and one paired check against the paper's controller."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hunting_env.baselines.controllers import DeviatedPursuit
from hunting_env.baselines.evaluate import run_episodes, scenario_config
from hunting_env.baselines.strong_predators import (
    SlotEncirclement,
    StrongMemory,
    guarded_radius,
    make_strong_predator,
)
from test_capture_v2 import free, place, ring  # the capture tests' world builder

from hunting_env.core.events import enclosure_condition
from hunting_env.core.observe import decode_obs
from hunting_env.core.sim import HuntingSim
from hunting_env.core.steering import robust_clear


def _obs(cfg, batch=6, seed=3, steps=25):
    """Robot observations (B, N, D) float32 of a batch run ``steps`` steps by the policy."""
    sim = HuntingSim(cfg, batch)
    sim.reset(seed=seed)
    pol = SlotEncirclement(cfg)
    state = None
    for _ in range(steps):
        act, state = pol.predict(sim.robot_obs, state)
        sim.step(act)
    return sim.robot_obs.copy()


@pytest.fixture(scope="module")
def cfg():
    return scenario_config("random-fast")


@pytest.fixture(scope="module")
def obs(cfg):
    return _obs(cfg)


def test_shapes_dtypes_and_bounds(cfg, obs):
    pol = make_strong_predator(cfg)
    b, n, d = obs.shape
    a3, s3 = pol.predict(obs)
    a2, s2 = pol.predict(obs.reshape(b * n, d))
    a1, s1 = pol.predict(obs[0, 1])
    assert a3.shape == (b, n, 2) and a2.shape == (b * n, 2) and a1.shape == (2,)
    assert a3.dtype == a2.dtype == a1.dtype == np.float32
    assert s3.side.shape == (b, n) and s2.side.shape == (b * n,) and s1.side.shape == ()
    assert np.all(np.linalg.norm(a2.astype(float), axis=-1) <= 1 + 1e-6)
    np.testing.assert_array_equal(a3.reshape(b * n, 2), a2)
    np.testing.assert_array_equal(a1, a3[0, 1])
    assert np.any(np.abs(a2) > 0.1)  # it moves


def test_deterministic(cfg, obs):
    a, s = SlotEncirclement(cfg).predict(obs)
    b, t = SlotEncirclement(cfg).predict(obs, deterministic=False)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(s.side, t.side)


def test_bad_input_is_refused(cfg, obs):
    pol = SlotEncirclement(cfg)
    with pytest.raises(ValueError, match="observation shape"):
        pol.predict(obs[..., :-1])
    bad = obs.copy()
    bad[0, 0, 2] = np.nan
    with pytest.raises(ValueError, match="NaN or inf"):
        pol.predict(bad)
    with pytest.raises(ValueError, match="leading shape"):
        pol.predict(obs, state=StrongMemory.zeros((2, 2)))
    with pytest.raises(TypeError, match="StrongMemory"):
        pol.predict(obs, state="memory")
    with pytest.raises(ValueError, match="episode_start"):
        pol.predict(obs, state=pol.initial_state(obs.shape[:-1]), episode_start=[True, False])
    with pytest.raises(ValueError, match="gain"):
        SlotEncirclement(cfg, gain=-1.0)
    with pytest.raises(ValueError, match="max_swing"):
        SlotEncirclement(cfg, max_swing=2.0)
    with pytest.raises(ValueError, match="radius_safety"):
        SlotEncirclement(cfg, radius_safety=0.0)
    with pytest.raises(ValueError, match="guards"):
        SlotEncirclement(cfg, guards="two")
    with pytest.raises(ValueError, match="velocity_filter"):
        SlotEncirclement(cfg, velocity_filter=-0.5)
    with pytest.raises(TypeError, match="HuntingConfig"):
        SlotEncirclement({"n_robots": 4})


def test_episode_start_resets_the_memory(cfg, obs):
    pol = SlotEncirclement(cfg)
    lead = obs.shape[:-1]
    kept = StrongMemory(np.ones(lead, np.int8), np.ones(lead + (2,)), np.ones(lead, bool))
    fresh_a, _ = pol.predict(obs)
    reset_a, _ = pol.predict(obs, state=kept, episode_start=True)
    np.testing.assert_array_equal(fresh_a, reset_a)
    kept_a, _ = pol.predict(obs, state=kept, episode_start=False)
    assert not np.array_equal(fresh_a, kept_a)  # the memory is read where not reset


def test_a_robot_acts_on_its_own_row_only(cfg, obs):
    """Permuting the other rows, or replacing them with other observations, leaves a row's
    action unchanged: nothing but the row itself reaches it."""
    pol = SlotEncirclement(cfg)
    rows = obs.reshape(-1, obs.shape[-1])
    base, _ = pol.predict(rows)
    perm = np.random.default_rng(0).permutation(len(rows))
    shuffled, _ = pol.predict(rows[perm])
    np.testing.assert_array_equal(shuffled, base[perm])
    other = _obs(cfg, batch=6, seed=11).reshape(-1, obs.shape[-1])
    mixed = other.copy()
    mixed[5] = rows[5]
    a, _ = pol.predict(mixed)
    np.testing.assert_array_equal(a[5], base[5])
    assert not np.array_equal(a[4], base[4])  # the other rows did change


@pytest.mark.parametrize(("n", "vp"), [(3, 2.7), (3, 3.3)])
def test_the_guarded_radius_is_where_the_capture_rule_starts_to_trap(n, vp):
    """A still uniform ring of N robots around a still prey is trapped (closed and guarded,
    docs/capture.md) inside the guarded radius and not beyond it: the Apollonius bound the
    strategy's ring radius is derived from is the capture rule's own."""
    cfg = free(prey_speed=vp)
    bound = guarded_radius(n, cfg.robot_speed, vp, cfg.robot_radius + cfg.prey_radius)
    assert 1.0 < bound < cfg.enclose_band * cfg.formation_radius
    inside = place(cfg, ring(n, 0.97 * bound, phase=0.3))
    outside = place(cfg, ring(n, 1.03 * bound, phase=0.3))
    assert enclosure_condition(inside.state, inside.cfg)[0]
    assert not enclosure_condition(outside.state, outside.cfg)[0]
    assert guarded_radius(4, 3.0, 2.7, 0.6) == math.inf  # four robots: any radius


def test_robust_clear_turns_off_a_robot_ahead_and_leaves_a_clear_heading():
    """The core hook: heading straight at a robot 1.5 m ahead is rotated out of its cone;
    heading away from it passes unchanged."""
    cfg = free(n_robots=3)
    sim = place(cfg, [(0.0, 0.0), (1.5, 0.0), (-10.0, 8.0)], prey=(10.0, 10.0))
    view = decode_obs(sim.robot_obs[0, :1].astype(float), sim.cfg)
    relevant = np.array([[True, False]])
    h, sp, side, active = robust_clear(view, np.array([0.0]), np.array([3.0]), relevant,
                                       np.zeros(1, np.int8), sim.cfg)
    assert active[0] and side[0] != 0 and abs(h[0]) >= math.asin(0.8 / 1.5) - 1e-9
    h, sp, side, active = robust_clear(view, np.array([math.pi]), np.array([3.0]), relevant,
                                       np.zeros(1, np.int8), sim.cfg)
    assert not active[0] and h[0] == math.pi and sp[0] == 3.0
    # The prey as a moving body (per-row cone radius; NaN: not avoided): heading straight at it
    # is turned off where its cone is asked for and left where it is not.
    at_prey = np.array([math.atan2(*view.prey_rel[0, ::-1])])
    none = np.zeros((1, 2), bool)
    h, _, _, active = robust_clear(view, at_prey, np.array([3.0]), none, np.zeros(1, np.int8),
                                   sim.cfg, prey_cone=np.array([0.75]))
    assert active[0] and abs(h[0] - at_prey[0]) > math.asin(0.75 / norm_of(view.prey_rel[0]))
    h, _, _, active = robust_clear(view, at_prey, np.array([3.0]), none, np.zeros(1, np.int8),
                                   sim.cfg, prey_cone=np.array([np.nan]))
    assert not active[0] and h[0] == at_prey[0]


def norm_of(v: np.ndarray) -> float:
    return float(np.hypot(*v))


def test_it_encloses_three_robot_fast_breakout_where_the_paper_controller_cannot():
    """Paired check on 40 fixed seeds (random-n3-fast, breakout prey at vp/vi = 0.9): the l0
    ring of the paper's controller (v1's law, ``trap_ring=False``) is no trap for three robots
    at this speed (its gaps are not guarded); the strategy's guarded ring is. Measured: 40/40
    against 0/40 (margin 40); required: at least 30 more, and no contact of any kind. v2's
    controller closes its ring to a trapping radius (``controller.trap_ring``): 38/40 when
    measured, slower (39.3 s mean against 27.0 s); the strategy encloses at least as many."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cfg = scenario_config("random-n3-fast").replace(prey="breakout")
    ours = run_episodes(cfg, 40, 7000, robot_policy=SlotEncirclement(cfg)).records
    v1 = cfg.replace(trap_ring=False)
    paper = run_episodes(v1, 40, 7000, robot_policy=DeviatedPursuit(v1)).records
    won = sum(r["enclosed"] for r in ours)
    assert won - sum(r["enclosed"] for r in paper) >= 30
    v2 = run_episodes(cfg, 40, 7000, robot_policy=DeviatedPursuit(cfg)).records
    assert won >= sum(r["enclosed"] for r in v2)
    assert sum(r["robot_collisions"] for r in ours) == 0
    assert sum(r["obstacle_collisions"] for r in ours) == 0
    assert not any(r["captured"] for r in ours)  # no robot–prey contact


def test_registered_as_encircle_and_runs_by_name():
    """``--predators encircle`` (hunting_env.registry.controllers) runs the very predictor the
    factory makes: the same episodes as passing it as ``robot_policy``."""
    from hunting_env.baselines.evaluate import evaluate, run_episodes, scenario_config

    from hunting_env import registry

    assert registry.controllers.entry("encircle").builtin
    cfg = scenario_config("random-n3-fast").replace(prey="breakout")
    ref = run_episodes(cfg, 4, seed=7000, robot_policy=make_strong_predator(cfg))
    report = evaluate(predators=["encircle"], prey=["breakout"], scenarios=["random-n3-fast"],
                      episodes=4, seed=7000, out=None, gif=False, plots=False, progress=False)
    (row,) = report["results"]
    assert row["enclosure_rate"] == np.mean([r["enclosed"] for r in ref.records])
    assert row["episode_time_mean"] == pytest.approx(
        np.mean([r["steps"] for r in ref.records]) * cfg.dt)
