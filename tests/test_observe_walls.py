"""Robots observe the arena walls (``observe_walls``, opt-in; issues 22/23).

With ``observe_walls`` in an arena every robot observation ends with the walls: the egocentric
vector to the nearest point of the x_min, x_max, y_min, y_max walls / obs_length_scale, after
``others``, so the layout without it is an exact prefix. The built-in controller then reads
those float32 vectors (not the state's), so the paper's controller as a policy over
observations (``GuidancePolicy``) equals it bit for bit in an arena; the view path
(``safety_filter``) takes the view's walls, so ``encircle`` keeps off the walls; a policy trained
without the field is fed the prefix.
"""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.spaces import Box
from hunting_env.baselines.controllers import DeviatedPursuit
from hunting_env.baselines.strong_predators import make_strong_predator

from hunting_env.core import guidance
from hunting_env.core.config import make_config
from hunting_env.core.observe import (
    decode_obs,
    obs_size,
    observe_all,
    robot_layout,
    robot_obs_layout,
)
from hunting_env.core.sim import HuntingSim
from hunting_env.core.state import GuidanceMemory
from hunting_env.envs.bounds import OBS_POSITION_LIMIT, ObservationBounds
from hunting_env.envs.predictors import ObsPrefix, fit_robot_policy

ARENA = (-6.0, -6.0, 6.0, 6.0)  # small: the walls are within reach from the start


def _cfg(**kw):
    return make_config(**{"n_robots": 4, "n_obstacles": 2, "arena": ARENA,
                          "observe_walls": True, **kw})


# -- the layout and the field --------------------------------------------------------------------
@pytest.mark.parametrize(("n", "k"), [(2, 0), (4, 2), (7, 5)])
def test_the_layout_without_walls_is_an_exact_prefix(n: int, k: int) -> None:
    plain, walled = robot_obs_layout(n, k), robot_obs_layout(n, k, walls=True)
    assert list(walled)[:-1] == list(plain) and list(walled)[-1] == "walls"
    assert all(walled[name] == plain[name] for name in plain)
    d0 = obs_size(plain)
    assert walled["walls"] == slice(d0, d0 + 8)


def test_observations_with_walls_extend_those_without_bit_for_bit() -> None:
    cfg = _cfg()
    sim = HuntingSim(cfg, 5)
    sim.reset(seed=3)
    for _ in range(40):
        sim.step()
    on, prey_on = observe_all(sim.state, cfg, np.float32)
    off, prey_off = observe_all(sim.state, cfg.replace(observe_walls=False), np.float32)
    d0 = off.shape[-1]
    assert on.shape[-1] == d0 + 8 and sim.robot_obs.shape[-1] == d0 + 8
    np.testing.assert_array_equal(on[..., :d0], off)
    np.testing.assert_array_equal(prey_on, prey_off)  # the prey's observation is unchanged


def test_without_an_arena_the_field_is_absent() -> None:
    cfg = make_config(observe_walls=True)
    assert "walls" not in robot_layout(cfg)
    sim = HuntingSim(cfg, 2)
    sim.reset(seed=0)
    plain = HuntingSim(cfg.replace(observe_walls=False), 2)
    plain.reset(seed=0)
    np.testing.assert_array_equal(sim.robot_obs, plain.robot_obs)
    assert decode_obs(sim.robot_obs, cfg).walls.shape == (2, 4, 0, 2)


@pytest.mark.parametrize("realism", [{}, {"sensing_range": 3.0, "obs_noise_std": 0.2}])
def test_decoded_walls_are_the_state_sensed_vectors_rounded_to_float32(realism: dict) -> None:
    """Exact, also with a sensing range and noise (which degrade the prey, the robots and the
    obstacles seen, not the robot's own range to the arena's walls)."""
    cfg = _cfg(**realism)
    sim = HuntingSim(cfg, 6)
    sim.reset(seed=7)
    for _ in range(25):
        sim.step()
    walls = decode_obs(sim.robot_obs, cfg).walls
    sensed = guidance.wall_vectors(sim.state.robot_pos, sim.state.robot_heading, cfg.arena)
    big_l = cfg.obs_length_scale
    np.testing.assert_array_equal(
        walls, (sensed / big_l).astype(np.float32).astype(np.float64) * big_l)
    assert not np.array_equal(walls, sensed)  # rounded: what a policy gets, not the state


def test_wall_vectors_point_to_each_walls_nearest_point_in_the_robots_frame() -> None:
    pos, heading = np.array([[1.0, -2.0]]), np.array([0.5])
    x0, y0, x1, y1 = ARENA
    world = np.array([[x0 - 1.0, 0.0], [x1 - 1.0, 0.0], [0.0, y0 + 2.0], [0.0, y1 + 2.0]])
    c, s = np.cos(0.5), np.sin(0.5)
    ego = world @ np.array([[c, -s], [s, c]])  # rotate by −heading
    np.testing.assert_allclose(guidance.wall_vectors(pos, heading, ARENA)[0], ego, atol=1e-12)
    assert guidance.wall_vectors(pos, heading, None) is None


def test_observation_bounds_cover_the_walls_field() -> None:
    cfg = _cfg()
    box = ObservationBounds(cfg).robot.box()
    sl = robot_layout(cfg)["walls"]
    assert box.shape == (sl.stop,)
    assert np.all(box.low[sl] == -OBS_POSITION_LIMIT) and np.all(box.high[sl] == OBS_POSITION_LIMIT)


def test_the_env_spaces_follow_the_layout() -> None:
    """PettingZoo and Gymnasium spaces are the layout's (the bounds build them), and the
    returned observations are the simulator's, walls included."""
    import gymnasium as gym

    from hunting_env import hunting_v2

    env = hunting_v2.parallel_env(arena=ARENA, observe_walls=True)
    d = obs_size(robot_layout(env.config))
    obs, _ = env.reset(seed=1)
    assert env.observation_space("robot_0").shape == (d,) == obs["robot_0"].shape
    np.testing.assert_array_equal(obs["robot_0"], env.sim.robot_obs[0, 0])
    assert env.observation_space("robot_0").contains(obs["robot_0"])
    pred = gym.make("hunting_env/Predators-v2", arena=ARENA, observe_walls=True)
    assert pred.observation_space.shape == (4 * d,)
    assert pred.observation_space.contains(pred.reset(seed=0)[0])


def test_observe_walls_takes_a_bool_only() -> None:
    with pytest.raises(TypeError, match="observe_walls=1 is invalid: allowed True or False"):
        make_config(observe_walls=1)
    assert make_config().observe_walls is False  # off by default (the compiled reference)


# -- the controllers read them -------------------------------------------------------------------
def test_the_simulator_reads_the_observed_walls_not_the_states() -> None:
    assert guidance.state_walls_read(_cfg(observe_walls=False))
    assert not guidance.state_walls_read(_cfg())
    assert guidance.state_walls_read(_cfg(sense_walls=False), shielded=True) is False
    assert guidance.state_walls_read(_cfg(observe_walls=False, sense_walls=False), shielded=True)


def test_policy_over_observations_equals_the_builtin_controller_in_an_arena() -> None:
    """``GuidancePolicy`` (the view path: decode_obs → guidance_step) drives the robots exactly
    as the built-in controller (the fused path on the same float32 walls), and the walls change
    the commands (the test is not vacuous)."""
    cfg = _cfg(scenario="random")
    pol = DeviatedPursuit(cfg)
    b, n = 8, cfg.n_robots
    ref, sim = HuntingSim(cfg, b), HuntingSim(cfg, b)
    ref.reset(seed=11)
    sim.reset(seed=11)
    state, wall_steps = None, 0
    for _ in range(300):
        rows = sim.robot_obs.reshape(b * n, -1)
        act, state = pol.predict(rows, state)
        blind, _, _ = guidance.guidance_actions(sim.robot_obs, sim.memory, sim.alpha, cfg,
                                                walls=np.zeros((b, n, 0, 2)))
        wall_steps += not np.array_equal(blind.reshape(b * n, 2), act)
        ref.step()
        sim.step(act.reshape(b, n, 2))
        np.testing.assert_array_equal(sim.state.robot_pos, ref.state.robot_pos)
        np.testing.assert_array_equal(sim.state.prey_pos, ref.state.prey_pos)
        if ref.done.all():
            break
    assert wall_steps > 10
    for w in range(b):
        np.testing.assert_equal(sim.metrics.summary(w), ref.metrics.summary(w))


def test_the_shield_reads_the_observed_walls() -> None:
    """Robots 0.1 m from each wall commanded straight into it: the shield
    (robot_action='shielded') holds them off with the observation's walls, as the fused
    controller given those walls does; without walls the commands would pass."""
    cfg = _cfg(robot_action="shielded")
    edge = ARENA[2] - cfg.robot_radius - 0.1
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=2, options={"robot_pos": [[[-edge, 0.0], [edge, 1.0], [1.0, -edge],
                                              [-1.0, edge]]], "prey_pos": [[0.0, 0.0]]})
    walls = decode_obs(sim.robot_obs, cfg).walls  # (1, N, 4, 2)
    nearest = walls[0, np.arange(4), np.arange(4)]  # robot i is near wall i
    into = (nearest / np.linalg.norm(nearest, axis=-1, keepdims=True)).astype(np.float32)[None]
    got = sim.shielded_actions(into)
    memory = GuidanceMemory.zeros((1, cfg.n_robots))
    want, _, _ = guidance.guidance_actions(sim.robot_obs, memory, sim.alpha, cfg, command=into,
                                           walls=walls)
    blind, _, _ = guidance.guidance_actions(sim.robot_obs, memory, sim.alpha, cfg, command=into,
                                            walls=np.zeros((1, cfg.n_robots, 0, 2)))
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(blind, into)  # nothing else in the way
    toward = np.einsum("rk,rk->r", got[0].astype(float), into[0].astype(float))
    assert np.all(toward * cfg.robot_speed * cfg.dt <= 0.1)


def test_safety_filter_keeps_a_robot_off_the_views_walls() -> None:
    """A robot 0.1 m from the x_max wall commanded at full speed into it: the view path's filter
    (``safety_filter``, what encircle calls) cuts the approach to the gap it has; without the
    view's walls the command passes."""
    cfg = make_config(n_robots=3, n_obstacles=0, arena=ARENA, observe_walls=True,
                      max_cycles=10)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0, options={"robot_pos": [[[ARENA[2] - cfg.robot_radius - 0.1, 0.0],
                                              [0.0, 3.0], [0.0, -3.0]]],
                               "robot_heading": [[0.0, 0.0, 0.0]], "prey_pos": [[-3.0, 0.0]]})
    view = decode_obs(sim.robot_obs[0], cfg)
    cmd = np.array([[cfg.robot_speed, 0.0], [0.0, 0.0], [0.0, 0.0]])
    out = guidance.safety_filter(view, cmd, cfg)
    gap = view.walls[0, 1, 0] - cfg.robot_radius  # x_max wall straight ahead
    assert 0.0 < out[0, 0] * cfg.dt <= gap
    blind = decode_obs(sim.robot_obs[0, :, :-8], cfg.replace(observe_walls=False))
    np.testing.assert_array_equal(guidance.safety_filter(blind, cmd, cfg), cmd)


# -- encircle keeps off the walls ----------------------------------------------------------------
PINNED = {"robot_pos": [[[0.0, 3.0], [0.0, -3.0], [-2.0, 0.0], [1.0, 6.0]]],
          "prey_pos": [[11.0, 0.5]], "prey_heading": [0.0]}


def _encircle_pinned(observe: bool) -> dict:
    """encircle against a prey driven into the x = 12 m wall of a 24 m arena."""
    cfg = make_config(n_robots=4, formation_radius=2.0, prey="straight",
                      arena=(-12.0, -12.0, 12.0, 12.0), observe_walls=observe, max_cycles=400)
    pol = make_strong_predator(cfg)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0, options=PINNED)
    state = None
    for _ in range(cfg.max_cycles):
        act, state = pol.predict(sim.robot_obs.reshape(4, -1), state)
        out = sim.step(act.reshape(1, 4, 2))
        if out.terminated[0] or out.truncated[0]:
            break
    return sim.metrics.summary(0)


def test_encircle_with_observed_walls_never_touches_a_wall_by_a_pinned_prey() -> None:
    on, off = _encircle_pinned(True), _encircle_pinned(False)
    assert on["enclosed"] and on["robot_collisions"] == 0 and on["wall_collisions"] == 0
    assert off["wall_collisions"] > 0  # measured: 3 onsets without the field


@pytest.mark.filterwarnings("ignore:prey_speed=3.3 >= robot_speed")
@pytest.mark.parametrize(("tier", "cell", "prey"), [("hard", "n3-arena", "gap"),
                                                    ("expert", "x-arena-small", "gap"),
                                                    ("hard", "arena-fast", "breakout")])
def test_encircle_on_benchmark_arena_cells_keeps_off_walls_and_robots(tier: str, cell: str,
                                                                      prey: str) -> None:
    """The benchmark's cell (its seeds), 10 episodes: with the field no robot–robot and no
    robot–wall contact (measured without: 11, 26 and 47 wall onsets; on arena-fast × breakout
    also robot–robot ones)."""
    from hunting_env.baselines.benchmark.suites import TIERS
    from hunting_env.baselines.evaluate.run import run_episodes

    t = TIERS[tier]
    base = t.cell(cell).config().replace(prey=prey)
    assert base.observe_walls  # the arena cells set it
    counts = {}
    for observe in (True, False):
        cfg = base.replace(observe_walls=observe)
        batch = run_episodes(cfg, 10, t.seed_base, robot_policy=make_strong_predator(cfg))
        counts[observe] = (sum(r["robot_collisions"] for r in batch.records),
                           sum(r["wall_collisions"] for r in batch.records))
    assert counts[True] == (0, 0)
    assert counts[False][1] > 0


# -- policies trained without the field ----------------------------------------------------------
class _Recorder:
    """A predictor of a fixed observation size that records what it is fed."""

    def __init__(self, size: int) -> None:
        self.observation_space = Box(-1.0, 1.0, (size,), np.float32)
        self.robot_action = "residual"
        self.seen: list[np.ndarray] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.seen.append(np.array(observation))
        return np.zeros(observation.shape[:-1] + (2,), np.float32), state


def test_a_policy_trained_without_walls_is_fed_the_prefix() -> None:
    cfg = _cfg()
    d = obs_size(robot_layout(cfg))
    d0 = obs_size(robot_obs_layout(cfg.n_robots, cfg.obs_obstacles))
    old, new = _Recorder(d0), _Recorder(d)
    fitted = fit_robot_policy(old, cfg)
    assert isinstance(fitted, ObsPrefix) and fitted.robot_action == "residual"
    assert fit_robot_policy(new, cfg) is new  # its own size: as it is
    assert fit_robot_policy(old, cfg.replace(observe_walls=False)) is old
    obs = np.random.default_rng(0).normal(size=(8, d)).astype(np.float32)
    fitted.predict(obs)
    np.testing.assert_array_equal(old.seen[0], obs[:, :d0])


def test_the_evaluation_accepts_both_sizes_on_an_arena_cell() -> None:
    from hunting_env.baselines.evaluate.specs import Side, _fits

    cfg = _cfg()
    d = obs_size(robot_layout(cfg))
    d0 = obs_size(robot_obs_layout(cfg.n_robots, cfg.obs_obstacles))
    for size, fits in ((d, True), (d0, True), (d0 - 6, False)):
        side = Side("x", make_policy=lambda _seed, s=size: _Recorder(s))
        assert _fits(side, cfg, "robot") is fits
    side = Side("x", make_policy=lambda _seed: _Recorder(d))
    assert not _fits(side, cfg.replace(observe_walls=False), "robot")


def test_a_set_features_policy_runs_on_the_prefix_of_an_arena_cell() -> None:
    """``for_n_robots`` rebuilds a set-features policy for the layout without the walls (it has
    no wall input), and the evaluation's fitting feeds it the prefix: the same actions as on
    the observations without the field."""
    pytest.importorskip("stable_baselines3")
    from test_set_features import CFG, _act, _set_model

    from hunting_env.policies.features import for_n_robots

    model = _set_model()
    cfg = CFG.replace(n_robots=5, arena=ARENA, observe_walls=True)
    policy = for_n_robots(model, cfg)
    d0 = obs_size(robot_obs_layout(5, cfg.obs_obstacles))
    assert policy.observation_space.shape == (d0,)
    fitted = fit_robot_policy(policy, cfg)
    assert isinstance(fitted, ObsPrefix)
    sim = HuntingSim(cfg, 3)
    sim.reset(seed=4)
    rows = sim.robot_obs.reshape(15, -1)
    assert rows.shape[-1] == d0 + 8
    np.testing.assert_array_equal(fitted.predict(rows, deterministic=True)[0],
                                  _act(policy, rows[:, :d0]))
