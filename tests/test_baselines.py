"""hunting_env.baselines.controllers: the paper's controller and the scripted prey as predict()
policies.

The key property: a policy over observations reproduces the core's built-in scripted robots bit
for bit (core stepping, PettingZoo env, SB3's evaluate_policy), for both avoidance rules.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hunting_env.baselines.controllers import (
    CollisionCourse,
    DeviatedPursuit,
    GuidancePolicy,
    PreyMemory,
    PurePursuit,
    RandomPolicy,
    ScriptedPrey,
    preset_params,
    register_preset,
)

from hunting_env.core import HuntingSim, make_config
from hunting_env.core.config import DEG, PAPER_ALPHAS, PREY_MODELS
from hunting_env.core.rollout import run_scripted
from hunting_env.core.state import GuidanceMemory

AVOIDANCE = ("robust", "paper")


def _paper(**kw):
    return make_config(scenario="paper", **kw)


def _random(**kw):
    return make_config(scenario="random", n_obstacles=2, **kw)


def _run_both(cfg, policy, batch: int, seed: int, steps: int | None = None):
    """Step a built-in-controller sim and a policy-driven sim side by side; yield both."""
    ref, pol = HuntingSim(cfg, batch), HuntingSim(cfg, batch)
    ref.reset(seed=seed)
    pol.reset(seed=seed)
    n, state = cfg.n_robots, None
    for _ in range(cfg.max_cycles if steps is None else steps):
        act, state = policy.predict(pol.robot_obs.reshape(batch * n, -1), state)
        out_ref = ref.step()
        pol.step(act.reshape(batch, n, 2))
        yield ref, pol, state, out_ref
        if ref.done.all():
            return


# -- shape contract ------------------------------------------------------------------------------
def test_predict_shapes_single_rows_and_batch():
    cfg = _random()
    sim = HuntingSim(cfg, 3)
    sim.reset(seed=1)
    pol = DeviatedPursuit(cfg)
    obs = sim.robot_obs  # (B, N, D)
    a3, s3 = pol.predict(obs)
    assert a3.shape == (3, 4, 2) and a3.dtype == np.float32
    assert s3.mode.shape == (3, 4)
    a2, s2 = pol.predict(obs.reshape(12, -1))
    assert a2.shape == (12, 2) and a2.dtype == np.float32
    assert s2.mode.shape == (12,)
    np.testing.assert_array_equal(a2, a3.reshape(12, 2))
    a1, s1 = pol.for_robot(1).predict(obs[0, 1])
    assert a1.shape == (2,) and a1.dtype == np.float32
    np.testing.assert_array_equal(a1, a3[0, 1])
    # Actions are normalised velocities: on the unit disc.
    assert np.all(np.linalg.norm(a2, axis=1) <= 1.0 + 1e-6)


def test_row_index_picks_the_robots_alpha():
    """Rows are robot-major: row r is robot r % N and gets that robot's α."""
    cfg = _paper()
    sim = HuntingSim(cfg, 2)
    sim.reset(seed=0)
    pol = DeviatedPursuit(cfg)
    rows = sim.robot_obs.reshape(8, -1)
    np.testing.assert_array_equal(pol.row_alphas((8,)), np.tile(PAPER_ALPHAS, 2))
    act, _ = pol.predict(rows)
    for r in range(8):
        single, _ = pol.for_robot(r % 4).predict(rows[r])
        np.testing.assert_array_equal(single, act[r])
    # The paper's α = ±15°: robot 0 and robot 1 at the same view would steer differently.
    a0, _ = pol.for_robot(0).predict(rows[0])
    a1, _ = pol.for_robot(1).predict(rows[0])
    assert not np.allclose(a0, a1)


def test_alphas_argument():
    cfg = _paper()
    assert np.allclose(DeviatedPursuit(cfg, alphas="paper").alphas, PAPER_ALPHAS)
    assert np.allclose(DeviatedPursuit(cfg, alphas=10 * DEG).alphas, 10 * DEG)
    assert np.allclose(DeviatedPursuit(cfg, alphas=[0.1, -0.2]).alphas, [0.1, -0.2, 0.1, -0.2])
    custom = make_config(scenario="paper", alphas=(0.1, 0.2, -0.1, 0.3))
    assert np.allclose(DeviatedPursuit(custom).alphas, custom.alphas)  # None: the config's
    assert np.allclose(DeviatedPursuit(custom, alphas="paper").alphas, PAPER_ALPHAS)
    assert DeviatedPursuit(cfg, avoidance="paper").params.avoidance == "paper"
    assert DeviatedPursuit(cfg).params.avoidance == "robust"
    assert PurePursuit(cfg).params.tracking == "pure"
    assert CollisionCourse(cfg).params.tracking == "collision_course"


def test_bad_inputs_raise_clear_errors():
    cfg = _paper()
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    pol = DeviatedPursuit(cfg)
    with pytest.raises(ValueError, match="robot_index"):
        pol.predict(sim.robot_obs[0, 0])  # which robot? α differ
    PurePursuit(cfg).predict(sim.robot_obs[0, 0])  # α = 0 for all: no ambiguity
    with pytest.raises(ValueError, match="multiple of n_robots"):
        pol.predict(sim.robot_obs[0, :3])
    with pytest.raises(ValueError, match="features|shape"):
        pol.predict(np.zeros((4, 7), np.float32))
    with pytest.raises(ValueError, match="robot_index"):
        DeviatedPursuit(cfg, robot_index=4)
    with pytest.raises(ValueError, match="alphas"):
        DeviatedPursuit(cfg, alphas="table")
    with pytest.raises(ValueError, match="alphas"):
        DeviatedPursuit(cfg, alphas=2.0)  # |α| ≥ π/2
    with pytest.raises(ValueError, match="avoidance"):
        DeviatedPursuit(cfg, avoidance="polite")
    with pytest.raises(TypeError, match="unknown controller parameter"):
        DeviatedPursuit(cfg, gain=3)
    _, state = pol.predict(sim.robot_obs[0])
    with pytest.raises(ValueError, match="state=None"):
        pol.predict(sim.robot_obs.reshape(1, 4, -1), state)
    with pytest.raises(ValueError, match="episode_start"):
        pol.predict(sim.robot_obs[0], state, episode_start=np.ones(3, bool))
    with pytest.raises(ValueError, match="model"):
        ScriptedPrey("zigzag")


# -- controller memory -----------------------------------------------------------------------------
def test_episode_start_gives_fresh_memory():
    """Find a step where the remembered side/partner changes the action; there, episode_start
    must give exactly the fresh-memory action and state, and leave other rows alone."""
    cfg = _random(avoidance="paper")
    pol = DeviatedPursuit(cfg)
    found = False
    for _ref, sim, state, _ in _run_both(cfg, pol, 16, seed=5):
        rows = sim.robot_obs.reshape(64, -1)
        with_mem, new_mem = pol.predict(rows, state)
        fresh, fresh_mem = pol.predict(rows, None)
        differ = np.any(with_mem != fresh, axis=1)
        if not differ.any():
            continue
        found = True
        before = state.copy()
        start = np.zeros(64, bool)
        start[np.flatnonzero(differ)[0]] = True
        mixed, mixed_mem = pol.predict(rows, state, episode_start=start)
        np.testing.assert_array_equal(mixed[start], fresh[start])
        np.testing.assert_array_equal(mixed[~start], with_mem[~start])
        for name in ("mode", "obstacle_side", "avoid_side", "avoid_partner"):
            np.testing.assert_array_equal(getattr(mixed_mem, name)[start],
                                          getattr(fresh_mem, name)[start])
            np.testing.assert_array_equal(getattr(mixed_mem, name)[~start],
                                          getattr(new_mem, name)[~start])
            # predict never writes into the state it was given
            np.testing.assert_array_equal(getattr(state, name), getattr(before, name))
        all_start, _ = pol.predict(rows, state, episode_start=np.ones(64, bool))
        np.testing.assert_array_equal(all_start, fresh)
        break
    assert found, "no step where the controller memory mattered"


def test_returned_state_tracks_the_controller_mode():
    cfg = _paper()
    pol = DeviatedPursuit(cfg)
    modes = set()
    for ref, _sim, state, _ in _run_both(cfg, pol, 1, seed=0):
        np.testing.assert_array_equal(state.mode, ref.memory.mode.reshape(-1))
        modes.update(state.mode.tolist())
    assert {0, 3} <= modes  # tracking, then formation


# -- equivalence with the built-in controller ----------------------------------------------------
@pytest.mark.parametrize("avoidance", AVOIDANCE)
def test_policy_reproduces_builtin_controller_paper_scenario(avoidance):
    cfg = _paper(avoidance=avoidance)
    pol = DeviatedPursuit(cfg, avoidance=avoidance)
    steps = 0
    for ref, sim, _, _ in _run_both(cfg, pol, 1, seed=0):
        np.testing.assert_array_equal(sim.state.robot_pos, ref.state.robot_pos)
        np.testing.assert_array_equal(sim.state.prey_pos, ref.state.prey_pos)
        steps += 1
    assert ref.done.all() and np.isfinite(ref.metrics.time_to_enclose[0])
    assert steps > 100
    np.testing.assert_equal(sim.metrics.summary(0), ref.metrics.summary(0))  # NaN == NaN


@pytest.mark.parametrize("avoidance", AVOIDANCE)
@pytest.mark.parametrize("policy_cls", [DeviatedPursuit, PurePursuit, CollisionCourse])
def test_policy_reproduces_builtin_controller_random_obstacles(policy_cls, avoidance):
    pol = policy_cls(_random(), avoidance=avoidance)
    cfg = _random().replace(controller=pol.params)
    for ref, sim, _, _ in _run_both(cfg, pol, 12, seed=100):
        np.testing.assert_array_equal(sim.state.robot_pos, ref.state.robot_pos)
        np.testing.assert_array_equal(sim.state.robot_heading, ref.state.robot_heading)
    assert ref.done.all()
    assert ref.metrics.obstacle_collisions.shape == (12,)
    np.testing.assert_array_equal(sim.metrics.min_obstacle_clearance,
                                  ref.metrics.min_obstacle_clearance)


@pytest.mark.parametrize("avoidance", AVOIDANCE)
@pytest.mark.parametrize("scenario,seeds", [("paper", [0]), ("random", [3, 4, 5])])
def test_policy_in_pettingzoo_env_matches_builtin(scenario, seeds, avoidance):
    """hunting_v2.parallel_env driven by DeviatedPursuit over the agents' observations gives
    exactly the trajectory of the core's built-in scripted predators."""
    from hunting_env import hunting_v2

    cfg = make_config(scenario=scenario, avoidance=avoidance)
    pol = DeviatedPursuit(cfg)
    for seed in seeds:
        env = hunting_v2.parallel_env(cfg)
        obs, _ = env.reset(seed=seed)
        ref = HuntingSim(cfg, 1)
        ref.reset(seed=seed)
        names = [f"robot_{i}" for i in range(cfg.n_robots)]
        state, start, steps = None, True, 0
        while env.agents:
            rows = np.stack([obs[a] for a in names])
            act, state = pol.predict(rows, state, episode_start=np.full(len(names), start))
            start = False
            obs, _, term, trunc, infos = env.step({a: act[i] for i, a in enumerate(names)})
            ref.step()
            steps += 1
            np.testing.assert_array_equal(env.sim.state.robot_pos[0], ref.state.robot_pos[0])
            np.testing.assert_array_equal(env.sim.state.prey_pos[0], ref.state.prey_pos[0])
        assert ref.done[0] and steps == int(ref.state.steps[0])
        assert infos[names[0]]["last_episode_enclosed"] == int(
            np.isfinite(ref.metrics.time_to_enclose[0]))


# -- SB3's evaluate_policy --------------------------------------------------------------------
def test_sb3_evaluate_policy_with_predators_adapter():
    """SB3's own evaluate_policy runs the policy over the shared-parameter adapter (rows =
    robots, autoreset, episode_start) and sees the built-in controller's episode lengths."""
    evaluation = pytest.importorskip("stable_baselines3.common.evaluation")
    from hunting_env.envs.sb3 import PredatorsSB3VecEnv

    cfg = make_config(scenario="random", prey="straight", max_cycles=300)
    venv = PredatorsSB3VecEnv(num_envs=2, config=cfg, prey="straight", seed=7)
    pol = DeviatedPursuit(venv.cfg)
    # 2 worlds × 4 robots = 8 rows; 16 episodes = 2 per row, so every row crosses an autoreset.
    _, lengths = evaluation.evaluate_policy(pol, venv, n_eval_episodes=16,
                                            return_episode_rewards=True, warn=False)
    expected: list[int] = []
    for b in range(2):  # world b: seeded 7 + b, then its generator continues at the autoreset
        sim = HuntingSim(cfg, 1)
        sim.reset(seed=7 + b)
        for _ in range(2):
            while not sim.done[0]:
                sim.step()
            expected += [int(sim.state.steps[0])] * cfg.n_robots
            sim.reset()
    assert sorted(lengths) == sorted(expected)
    venv.close()


def test_sb3_evaluate_policy_with_prey_adapter():
    evaluation = pytest.importorskip("stable_baselines3.common.evaluation")
    from hunting_env.envs.sb3 import PreySB3VecEnv

    cfg = make_config(scenario="paper", prey="straight", max_cycles=300)
    venv = PreySB3VecEnv(num_envs=2, config=cfg, seed=0)
    prey = ScriptedPrey("straight", venv.cfg)
    _, lengths = evaluation.evaluate_policy(prey, venv, n_eval_episodes=4,
                                            return_episode_rewards=True, warn=False)
    expected = len(run_scripted(cfg, 0)) - 1  # the paper scenario: every episode the same
    assert lengths == [expected] * 4
    venv.close()


# -- scripted prey from observations ------------------------------------------------------------
@pytest.mark.parametrize("model", PREY_MODELS)
@pytest.mark.parametrize("scenario", ["paper", "random"])
def test_scripted_prey_policy_tracks_builtin_prey(model, scenario):
    """The prey rebuilt from its observation follows the built-in model to float32 precision
    until the episode ends, with the same enclosure time. The repulsive prey's 1/r³ law is
    chaotic once the ring surrounds it (as in test_compiled_equivalence: an ulp grows without
    bound): its path is compared until the capture hold starts (v2's 3 s hold in a tight ring
    grew float32's 1e-7 m to 1.6 mm in its last 4 steps), its enclosure time as the others'."""
    cfg = make_config(scenario=scenario, prey=model)
    batch = 8 if scenario == "random" else 1
    ref, pol_sim = HuntingSim(cfg, batch), HuntingSim(cfg, batch)
    ref.reset(seed=3)
    pol_sim.reset(seed=3)
    prey, state = ScriptedPrey(model, cfg), None
    worst, done = np.zeros(batch), np.zeros(batch, bool)
    compared = np.ones(batch, bool)  # still comparing the path
    while not done.all():
        act, state = prey.predict(pol_sim.prey_obs, state)
        out = ref.step()
        pol_sim.step(None, act)
        if model == "repulsive":
            compared &= ~ref.metrics.contained_now
        err = np.abs(ref.state.prey_pos - pol_sim.state.prey_pos).max(axis=1)
        worst = np.where(done | ~compared, worst, np.maximum(worst, err))
        done |= out.terminated | out.truncated
    assert worst.max() < 1e-3  # m; float32 observations: ~1e-6 m for the continuous models
    # Event times are exact within the step (not on the step grid): they follow the float32
    # path differences (≤ 1e-3 m above, so ≤ ~1e-3 s).
    np.testing.assert_allclose(ref.metrics.time_to_enclose, pol_sim.metrics.time_to_enclose,
                               rtol=0, atol=1e-3)
    assert isinstance(state, PreyMemory) and np.allclose(state.time, ref.state.time)


def test_scripted_prey_turn_dead_reckons_heading_and_resets():
    cfg = _paper(prey="turn")
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    prey, state = ScriptedPrey("turn", cfg), None
    for _ in range(30):
        act, state = prey.predict(sim.prey_obs[0], state)
        assert act.shape == (2,)
        sim.step(None, act[None])
    turned = float(sim.state.prey_heading[0] - cfg.paper_heading)
    assert math.isclose(float(state.heading[0]), turned, abs_tol=1e-6)
    assert turned > 0.5  # ω = 0.2 rad/s for 3 s (turn-rate limited): it really turned
    act, fresh = prey.predict(sim.prey_obs[0], state, episode_start=True)
    assert fresh.time[0] == pytest.approx(cfg.dt) and fresh.heading[0] != state.heading[0]


def test_scripted_prey_drives_pettingzoo_prey():
    """As a frozen prey inside the env (prey=<predictor>), it reproduces the scripted prey."""
    from hunting_env import hunting_v2

    cfg = _paper(prey="sinusoid")
    env = hunting_v2.parallel_env(cfg, prey=ScriptedPrey("sinusoid", cfg))
    ref = HuntingSim(cfg, 1)
    obs, _ = env.reset(seed=0)
    ref.reset(seed=0)
    pol, state = DeviatedPursuit(cfg), None
    while env.agents:
        act, state = pol.predict(np.stack([obs[f"robot_{i}"] for i in range(4)]), state)
        obs, *_ = env.step({f"robot_{i}": act[i] for i in range(4)})
        ref.step()
        assert np.abs(env.sim.state.prey_pos - ref.state.prey_pos).max() < 1e-4
    assert np.isfinite(ref.metrics.time_to_enclose[0])


# -- random policy --------------------------------------------------------------------------------
def test_random_policy_shapes_range_and_seed():
    obs = np.zeros((6, 10), np.float32)
    a, st = RandomPolicy(3).predict(obs)
    b, _ = RandomPolicy(3).predict(obs)
    c, _ = RandomPolicy(4).predict(obs)
    assert a.shape == (6, 2) and a.dtype == np.float32 and st is None
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all(np.abs(a) <= 1)
    assert RandomPolicy(0).predict(np.zeros(10))[0].shape == (2,)
    many, _ = RandomPolicy(0).predict(np.zeros((4000, 3)))
    assert abs(float(many.mean())) < 0.05 and many.min() < -0.95 and many.max() > 0.95


def test_guidance_policy_is_the_base_of_the_named_ones():
    for cls in (DeviatedPursuit, PurePursuit, CollisionCourse):
        assert issubclass(cls, GuidancePolicy)
    assert isinstance(DeviatedPursuit().initial_state((2, 4)), GuidanceMemory)


# -- the default evaluation cells -----------------------------------------------------------------
def test_default_evaluation_runs_its_cells_and_skips_cells_a_policy_cannot_see():
    """Neither prey nor scenarios given: exactly the (prey, scenario) cells of DEFAULT_CELLS;
    a policy trained for N = 4 observations skips the N = 3 cell instead of failing in it."""
    from types import SimpleNamespace

    from hunting_env.baselines.evaluate import DEFAULT_CELLS, evaluate

    from hunting_env.core.observe import obs_size, robot_obs_layout

    quiet = dict(episodes=1, max_cycles=20, out=None, gif=False, plots=False, progress=False)
    rows = evaluate(predators=["deviated"], **quiet)["results"]
    cells = {(q, s) for s, qs in DEFAULT_CELLS.items() for q in qs}
    assert {(r["prey"], r["scenario"]) for r in rows} == cells
    assert {"chase", "random-fast", "chase-fast", "random-n3-fast"} <= set(DEFAULT_CELLS)
    assert {"jink", "breakout"} <= {q for q, _ in cells}

    cfg = make_config()
    policy = DeviatedPursuit(cfg)
    policy.observation_space = SimpleNamespace(shape=(obs_size(robot_obs_layout(4, 2)),))
    rows = evaluate(predators={"n4-policy": policy}, **quiet)["results"]
    got = {(r["prey"], r["scenario"]) for r in rows}
    assert got == {c for c in cells if c[1] != "random-n3-fast"}
    # Given prey (or scenarios), every combination runs.
    rows = evaluate(predators=["deviated"], prey=["breakout"], **quiet)["results"]
    assert {r["scenario"] for r in rows} == set(DEFAULT_CELLS)


# -- the registered controllers ------------------------------------------------------------------
@pytest.mark.parametrize("name", ["deviated-paper", "pure", "collision_course-paper"])
def test_a_registered_presets_factory_is_its_compiled_controller(name):
    """A preset's registry entry (``hunting_env.registry.controllers``) is a ``cfg -> policy``
    factory over observations; driving the world with it reproduces the compiled controller
    its meta names (the one ``hunting-env evaluate`` runs), bit for bit."""
    from hunting_env import registry

    entry = registry.controllers.entry(name)
    assert entry.builtin and {"tracking", "avoidance"} <= set(entry.meta)
    pol = entry.load()(_random())
    cfg = _random().replace(controller=preset_params(**entry.meta))
    assert pol.params == cfg.controller
    for ref, sim, _, _ in _run_both(cfg, pol, 6, seed=3):
        np.testing.assert_array_equal(sim.state.robot_pos, ref.state.robot_pos)
    assert ref.done.all()


def test_register_preset_needs_a_tracking_law():
    with pytest.raises(TypeError, match="tracking= is required"):
        register_preset("no-tracking", avoidance="robust")
