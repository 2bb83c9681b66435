"""The registered Gymnasium ids: API checkers, spaces, time limit, seeding, policies, rendering
and bad input."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import hunting_env
from hunting_env.core import make_config
from hunting_env.core.observe import obs_size, prey_obs_layout, robot_obs_layout
from hunting_env.envs.gym import PredatorsEnv, PreyEscapeEnv
from hunting_env.envs.infos import MODE_CODES, MODE_EXTERNAL, check_flat

IDS = ("hunting_env/PreyEscape-v2", "hunting_env/Predators-v2")


def _only_unbounded_box_warnings(record: list[warnings.WarningMessage]) -> None:
    """The bounds are finite now: the checkers must have nothing to warn about."""
    others = [str(w.message) for w in record]
    assert not others, others


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_env_checker(env_id: str) -> None:
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        gym_check_env(gym.make(env_id).unwrapped)
        gym_check_env(gym.make(env_id, scenario="random", n_robots=3).unwrapped)
    _only_unbounded_box_warnings(record)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_env_checker_render(env_id: str) -> None:
    pytest.importorskip("hunting_env.render")
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        gym_check_env(gym.make(env_id, render_mode="rgb_array").unwrapped,
                      skip_render_check=False)
    _only_unbounded_box_warnings(record)


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_env_checker(env_id: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        sb3_check_env(gym.make(env_id).unwrapped, warn=True)
    _only_unbounded_box_warnings(record)


def test_spaces() -> None:
    prey = gym.make("hunting_env/PreyEscape-v2")
    assert prey.observation_space.shape == (33,) and prey.observation_space.dtype == np.float32
    assert prey.action_space.shape == (2,)
    np.testing.assert_array_equal(prey.action_space.low, -1.0)
    np.testing.assert_array_equal(prey.action_space.high, 1.0)
    pred = gym.make("hunting_env/Predators-v2")
    assert pred.observation_space.shape == (4 * 35,) and pred.action_space.shape == (8,)
    n, k = 3, 1
    pred3 = gym.make("hunting_env/Predators-v2", scenario="random", n_robots=n, obs_obstacles=k)
    d = obs_size(robot_obs_layout(n, k))
    assert d == 9 + 4 * k + 6 * (n - 1)
    assert pred3.observation_space.shape == (n * d,) and pred3.action_space.shape == (2 * n,)
    obs, _ = pred3.reset(seed=0)
    assert obs.shape == (n * d,) and obs.dtype == np.float32
    prey3 = gym.make("hunting_env/PreyEscape-v2", scenario="random", n_robots=n, obs_obstacles=k)
    assert prey3.observation_space.shape == (obs_size(prey_obs_layout(n, k)),)
    assert prey3.observation_space.shape == (1 + 5 * n + 4 * k + 4,)


def test_observation_is_the_robots_views_concatenated() -> None:
    env = PredatorsEnv(scenario="random")
    obs, _ = env.reset(seed=4)
    np.testing.assert_array_equal(obs, env.batch.sim.robot_obs[0].ravel())
    obs, *_ = env.step(np.zeros(8, np.float32))
    np.testing.assert_array_equal(obs, env.batch.sim.robot_obs[0].ravel())


def test_predators_reward_is_the_mean_of_the_robots_rewards() -> None:
    env = PredatorsEnv(scenario="random")
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(5):
        _, r, _, _, info = env.step(rng.uniform(-1, 1, 8).astype(np.float32))
        per_robot = [sum(v for k, v in info.items()
                         if k.startswith("reward_") and k.endswith(f"_{i}")) for i in range(4)]
        assert r == pytest.approx(np.mean(per_robot), rel=1e-12)
        assert [info[f"mode_{i}"] for i in range(4)] == [MODE_EXTERNAL] * 4
        check_flat(info)


def test_prey_escape_reward_terms_and_controller_modes() -> None:
    env = PreyEscapeEnv()
    env.reset(seed=0)
    _, first = env.reset(seed=0)
    _, r, _, _, info = env.step(np.array([1.0, 0.0], np.float32))
    terms = {k: v for k, v in info.items() if k.startswith("reward_")}
    assert set(terms) == {"reward_survive", "reward_enclosed", "reward_captured"}
    assert r == pytest.approx(sum(terms.values()))
    assert r == pytest.approx(env.cfg.reward_time)  # survived one step
    assert all(info[f"mode_{i}"] in MODE_CODES and info[f"mode_{i}"] >= 0 for i in range(4))
    assert all(first[f"mode_{i}"] == MODE_EXTERNAL for i in range(4))  # no step yet
    assert list(info) == list(first)  # the same keys from reset on
    check_flat(info)


def test_defaults_and_prey_argument() -> None:
    assert PredatorsEnv().cfg.prey == "apollonius"
    assert PredatorsEnv(make_config(prey="turn")).cfg.prey == "apollonius"  # prey= replaces it
    assert PredatorsEnv(prey="gap").cfg.prey == "gap"
    assert PreyEscapeEnv().batch.prey_kind == "agent"


def test_time_limit_single_env() -> None:
    # The core's max_cycles ends the episode under the registry's longer TimeLimit ...
    env = gym.make("hunting_env/PreyEscape-v2", max_cycles=12)
    env.reset(seed=0)
    flags = [env.step(np.zeros(2, np.float32))[3] for _ in range(12)]
    assert flags == [False] * 11 + [True]
    # ... and a shorter max_episode_steps ends it through TimeLimit.
    env = gym.make("hunting_env/Predators-v2", max_episode_steps=7)
    env.reset(seed=0)
    flags = [env.step(np.zeros(8, np.float32))[3] for _ in range(7)]
    assert flags == [False] * 6 + [True]
    assert env.spec.max_episode_steps == 7
    assert gym.spec("hunting_env/Predators-v2").max_episode_steps == hunting_env.HuntingConfig(
    ).max_cycles


def test_final_step_info_has_episode_metrics() -> None:
    env = gym.make("hunting_env/PreyEscape-v2", max_cycles=5)
    env.reset(seed=0)
    for _ in range(4):
        *_, info = env.step(np.zeros(2, np.float32))
        assert info["last_episode_length"] == 0  # none has ended yet
    *_, trunc, info = env.step(np.zeros(2, np.float32))
    rich = env.unwrapped.episode_metrics()
    assert trunc and info["last_episode_enclosed"] == 0 and rich["enclosed"] is False
    assert info["last_episode_length"] == 5
    assert [info[f"last_episode_time_to_l0_{i}_valid"] for i in range(4)] == [
        int(np.isfinite(t)) for t in rich["time_to_l0"]]
    check_flat(info)
    _, again = env.reset()
    assert {k: v for k, v in again.items() if k.startswith("last_")} == {
        k: v for k, v in info.items() if k.startswith("last_")}


def test_enclosure_terminates_prey_escape() -> None:
    # A slow prey running straight is enclosed by the paper's controller (see test_vector).
    env = gym.make("hunting_env/PreyEscape-v2", scenario="random", prey_speed=0.5)
    env.reset(seed=7)
    for _ in range(200):
        _, r, term, trunc, info = env.step(np.array([1.0, 0.0], np.float32))
        if term or trunc:
            break
    assert term and not trunc
    assert info["last_episode_enclosed"] == 1 and info["last_episode_time_to_enclose_valid"] == 1
    assert r == pytest.approx(env.unwrapped.cfg.reward_time - env.unwrapped.cfg.reward_enclose)


def test_seeded_resets_and_rollouts_are_deterministic() -> None:
    def rollout(seed: int) -> np.ndarray:
        env = gym.make("hunting_env/Predators-v2", scenario="random")
        obs = [env.reset(seed=seed)[0]]
        for t in range(15):
            obs.append(env.step(np.full(8, np.sin(t), np.float32))[0])
        return np.stack(obs)

    np.testing.assert_array_equal(rollout(3), rollout(3))
    assert not np.array_equal(rollout(3)[0], rollout(4)[0])


def test_np_random_is_the_worlds_generator() -> None:
    env = PreyEscapeEnv(scenario="random")
    env.reset(seed=9)
    assert env.np_random is env.batch.sim.rngs[0]
    assert env.np_random_seed == 9
    env2 = PreyEscapeEnv(scenario="random")
    env2.reset()
    assert env2.np_random_seed == -1  # unseeded: Gymnasium's "unknown seed"


class StillPredictor:
    """An SB3-style predictor whose actions are zero (the body stops)."""

    def __init__(self) -> None:
        self.shapes: list[tuple[int, ...]] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.shapes.append(observation.shape)
        return np.zeros((observation.shape[0], 2), np.float32), state


def test_robot_policy_drives_the_robots_in_prey_escape() -> None:
    robots = StillPredictor()
    env = PreyEscapeEnv(robot_policy=robots)
    env.reset(seed=0)
    start = env.batch.sim.state.robot_pos.copy()
    for _ in range(3):
        *_, info = env.step(np.array([1.0, 0.0], np.float32))
    assert robots.shapes == [(4, 35)] * 3
    assert [info[f"mode_{i}"] for i in range(4)] == [MODE_EXTERNAL] * 4
    np.testing.assert_array_equal(env.batch.sim.state.robot_pos, start)


def test_prey_predictor_drives_the_prey_in_predators() -> None:
    prey = StillPredictor()
    env = PredatorsEnv(prey=prey)
    env.reset(seed=0)
    start = env.batch.sim.state.prey_pos.copy()
    env.step(np.zeros(8, np.float32))
    assert prey.shapes == [(1, 33)]
    np.testing.assert_array_equal(env.batch.sim.state.prey_pos, start)


def test_rgb_array_render() -> None:
    pytest.importorskip("hunting_env.render")
    env = gym.make("hunting_env/Predators-v2", render_mode="rgb_array", scenario="random")
    env.reset(seed=0)
    f0 = env.render()
    assert f0.shape == (700, 700, 3) and f0.dtype == np.uint8
    bounds = env.unwrapped.batch._camera.renderer.bounds
    for _ in range(10):
        env.step(np.ones(8, np.float32))
    f1 = env.render()
    assert not np.array_equal(f0, f1)
    assert env.unwrapped.batch._camera.renderer.bounds == bounds  # fixed within an episode
    env.reset(seed=1)
    env.render()
    assert env.unwrapped.batch._camera.renderer.bounds != bounds  # chosen again at reset


def test_render_without_render_mode_returns_none() -> None:
    env = PreyEscapeEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_bad_input() -> None:
    env = PreyEscapeEnv()
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"PreyEscapeEnv action: action shape \(3,\).*\(2,\)"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="numeric"):
        env.step(np.array(["a", "b"]))
    with pytest.raises(TypeError, match=r"options got an unexpected key 'x'; allowed: "
                                        r"\['obstacles', 'prey_heading'"):
        env.reset(options={"x": 1})
    with pytest.raises(TypeError, match=r"PredatorsEnv\(\) got an unexpected keyword argument "
                                        r"'n_agents'; allowed: \['config', 'max_episode_steps'"):
        gym.make("hunting_env/Predators-v2", n_agents=3)
    for seed in (1.5, True, "3"):
        with pytest.raises(TypeError, match=r"seed=.* is invalid: allowed None or an integer"):
            env.reset(seed=seed)
    with pytest.raises(ValueError, match=r"seed=-2 is invalid"):
        env.reset(seed=-2)
    with pytest.raises(ValueError, match="n_robots"):
        gym.make("hunting_env/Predators-v2", n_robots=0)
    with pytest.raises(ValueError, match="the prey is the learner"):
        PreyEscapeEnv(prey="gap")
    with pytest.raises(ValueError, match="prey='agent'"):
        PredatorsEnv(prey="agent")
    with pytest.raises(ValueError, match="render_mode"):
        PredatorsEnv(render_mode="human")
    pred = PredatorsEnv(max_cycles=1)
    pred.reset(seed=0)
    pred.step(np.zeros(8, np.float32))
    with pytest.raises(RuntimeError, match="call reset"):
        pred.step(np.zeros(8, np.float32))

