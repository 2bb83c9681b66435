"""The native Stable-Baselines3 VecEnv adapters: the VecEnv contract (terminal_observation,
TimeLimit.truncated, Monitor-style episode stats), seeding through PPO(seed=...), tiny PPO
runs, the attribute/method API, rendering and bad input."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.evaluation import evaluate_policy  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import VecEnv, VecMonitor  # noqa: E402

from hunting_env.core.observe import robot_obs_layout  # noqa: E402
from hunting_env.envs.batch import HuntingBatchEnv  # noqa: E402
from hunting_env.envs.sb3 import PredatorsSB3VecEnv, PreySB3VecEnv  # noqa: E402

# Chasing robots catch a straight-running prey by contact at different steps; 35 truncates.
CHASE = dict(scenario="random", capture="contact", max_cycles=35)
N = 4


def chase_rows(rows: np.ndarray) -> np.ndarray:
    """Robot rows (R, D) → actions (R, 2) straight at the prey."""
    p = rows[:, robot_obs_layout(N, 2)["prey_pos"]].astype(np.float64)
    return (p / np.maximum(np.linalg.norm(p, axis=1, keepdims=True), 1e-9)).astype(np.float32)


def test_adapters_are_sb3_vecenvs_with_the_right_spaces() -> None:
    pred = PredatorsSB3VecEnv(num_envs=3)
    assert isinstance(pred, VecEnv)
    assert pred.num_envs == 3 * N
    assert pred.observation_space.shape == (35,) and pred.action_space.shape == (2,)
    prey = PreySB3VecEnv(num_envs=3)
    assert prey.num_envs == 3
    assert prey.observation_space.shape == (33,) and prey.action_space.shape == (2,)
    assert pred.reset().shape == (3 * N, 35) and prey.reset().shape == (3, 33)


def test_predators_vecenv_contract_against_the_batched_env() -> None:
    b = 3
    venv = PredatorsSB3VecEnv(num_envs=b, prey="straight", seed=4, **CHASE)
    ref = HuntingBatchEnv(num_envs=b, prey="straight", **CHASE)  # same worlds, no SB3 layer
    obs = venv.reset()
    ref_obs, _ = ref.reset(seed=4)
    np.testing.assert_array_equal(obs, ref_obs.robot.reshape(b * N, -1))
    returns = np.zeros(b * N)
    lengths = np.zeros(b, int)
    counts = {"terminated": 0, "truncated": 0}
    for _ in range(60):
        act = chase_rows(obs)
        obs, rew, dones, infos = venv.step(act)
        r_obs, r_rew, term, trunc, r_info = ref.step(act.reshape(b, N, 2))
        assert rew.dtype == np.float32 and dones.dtype == bool and len(infos) == b * N
        np.testing.assert_allclose(rew, r_rew.robot.ravel(), rtol=1e-6)
        returns += r_rew.robot.ravel()
        lengths += 1
        np.testing.assert_array_equal(dones, np.repeat(term | trunc, N))
        for row, info in enumerate(infos):
            e = row // N
            if dones[row]:
                last = r_info["final_obs"].robot[e, row % N]
                np.testing.assert_array_equal(info["terminal_observation"], last)
                assert not np.array_equal(obs[row], last)  # obs is the next episode's first
                assert info["TimeLimit.truncated"] == bool(trunc[e] and not term[e])
                assert info["episode"]["l"] == lengths[e]
                assert info["episode"]["r"] == pytest.approx(returns[row], abs=1e-5)
                assert info["episode"]["t"] >= 0.0
                assert info["last_episode_captured"] == int(term[e])
                assert info["last_episode_length"] == lengths[e]
                assert all(isinstance(v, (int, float)) for k, v in info.items()
                           if k.startswith("last_episode_"))
            else:
                assert info == {"TimeLimit.truncated": False}
        for e in np.flatnonzero(term | trunc):
            counts["terminated"] += int(term[e])
            counts["truncated"] += int(trunc[e])
            returns[e * N:(e + 1) * N] = 0.0
            lengths[e] = 0
        np.testing.assert_array_equal(obs, r_obs.robot.reshape(b * N, -1))
    assert counts["terminated"] >= 2 and counts["truncated"] >= 1, counts


def test_prey_vecenv_contract_truncation() -> None:
    venv = PreySB3VecEnv(num_envs=4, seed=0, max_cycles=6, scenario="paper")
    first = obs = venv.reset()
    for t in range(6):
        obs, rew, dones, infos = venv.step(np.zeros((4, 2), np.float32))
        if t < 5:
            assert not dones.any()
    assert dones.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert info["episode"]["l"] == 6
        assert info["episode"]["r"] == pytest.approx(6 * venv.cfg.reward_time)
        assert info["terminal_observation"].shape == (33,)
    # The paper scenario restarts identically: the returned obs is a new episode's first.
    np.testing.assert_array_equal(obs, first)
    assert not np.array_equal(infos[0]["terminal_observation"], first[0])


class FirstObs(BaseCallback):
    """Records the observation PPO starts its first rollout from."""

    def _on_training_start(self) -> None:
        self.first = np.array(self.model._last_obs)

    def _on_step(self) -> bool:
        return True


def _tiny_ppo(venv: VecEnv, seed: int) -> tuple[PPO, FirstObs]:
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=2, seed=seed, verbose=0,
                device="cpu")
    return model, FirstObs()


@pytest.mark.parametrize("make", [
    lambda: PredatorsSB3VecEnv(num_envs=2, scenario="random", max_cycles=20),
    lambda: PreySB3VecEnv(num_envs=8, scenario="random", max_cycles=20),
], ids=["predators", "prey"])
def test_tiny_ppo_learns_through_the_adapter(make) -> None:
    venv = make()
    model, cb = _tiny_ppo(venv, seed=0)
    probe = torch.as_tensor(np.linspace(-1, 1, venv.observation_space.shape[0],
                                        dtype=np.float32)[None])
    with torch.no_grad():
        before = model.policy.get_distribution(probe).distribution.mean.clone()
    model.learn(256, callback=cb)
    with torch.no_grad():
        after = model.policy.get_distribution(probe).distribution.mean
    assert model.num_timesteps >= 256
    assert not torch.allclose(before, after)  # the update changed the policy
    assert len(model.ep_info_buffer) >= venv.num_envs  # Monitor-style stats reached SB3
    assert all(ep["l"] == 20 and np.isfinite(ep["r"]) for ep in model.ep_info_buffer)


def test_ppo_seed_seeds_the_adapter() -> None:
    firsts = []
    for seed in (0, 0, 1):
        venv = PreySB3VecEnv(num_envs=4, scenario="random")
        model, cb = _tiny_ppo(venv, seed=seed)
        model.learn(1, callback=cb)
        firsts.append(cb.first)
    np.testing.assert_array_equal(firsts[0], firsts[1])
    assert not np.array_equal(firsts[0], firsts[2])
    # World b of a run seeded 0 is the single world seeded b.
    single, _ = HuntingBatchEnv(num_envs=1, scenario="random").reset(seed=2)
    np.testing.assert_array_equal(firsts[0][2], single.prey[0])


def test_seed_method_and_constructor_seed() -> None:
    venv = PredatorsSB3VecEnv(num_envs=2, scenario="random")
    assert venv.seed(10) == [10] * N + [11] * N  # rows of one world share its seed
    a = venv.reset()
    b = PredatorsSB3VecEnv(num_envs=2, scenario="random", seed=10).reset()
    np.testing.assert_array_equal(a, b)
    c = venv.reset()  # a seed is used once: the next reset continues the generators
    assert not np.array_equal(a, c)


def test_attribute_and_method_api() -> None:
    venv = PreySB3VecEnv(num_envs=3, max_cycles=9)
    assert venv.get_attr("render_mode") == [None] * 3
    assert venv.get_attr("num_envs", indices=[0, 2]) == [3, 3]
    assert venv.has_attr("cfg") and not venv.has_attr("no_such_attribute")
    with pytest.raises(ValueError, match="all rows"):
        venv.set_attr("autoreset", False, indices=[1])
    venv.set_attr("autoreset", True)
    assert venv.batch.autoreset is True
    venv.reset()
    with pytest.warns(UserWarning, match="render_mode"):
        assert venv.env_method("render") == [None] * 3  # one call on the shared batched env
    assert venv.env_is_wrapped(Monitor) == [True] * 3
    assert venv.env_is_wrapped(VecMonitor) == [False] * 3


def test_evaluate_policy_uses_the_episode_infos() -> None:
    venv = PreySB3VecEnv(num_envs=2, max_cycles=9, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=32, seed=0, device="cpu")
    rewards, lengths = evaluate_policy(model, venv, n_eval_episodes=4,
                                       return_episode_rewards=True, warn=True)
    assert lengths == [9] * 4
    assert rewards == pytest.approx([9 * venv.cfg.reward_time] * 4)


def test_render_returns_world0_frame() -> None:
    pytest.importorskip("hunting_env.render")
    venv = PredatorsSB3VecEnv(num_envs=2, render_mode="rgb_array", scenario="random", seed=0)
    venv.reset()
    frame = venv.render()
    assert frame.shape == (700, 700, 3) and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame, venv.batch.render())
    venv.step(np.ones((2 * N, 2), np.float32))
    assert not np.array_equal(frame, venv.render())
    plain = PreySB3VecEnv(num_envs=1)
    plain.reset()
    with pytest.warns(UserWarning):
        assert plain.render() is None


def test_bad_input() -> None:
    venv = PredatorsSB3VecEnv(num_envs=2)
    venv.reset()
    with pytest.raises(ValueError, match=r"action shape \(2, 2\).*expected \(8, 2\)"):
        venv.step(np.zeros((2, 2), np.float32))
    bad = np.zeros((8, 2), np.float32)
    bad[5, 1] = np.inf
    with pytest.raises(ValueError, match="NaN or inf"):
        venv.step(bad)
    with pytest.raises(RuntimeError, match="step_async"):
        venv.step_wait()
    venv.set_options({"a": 1})
    with pytest.raises(TypeError, match=r"options\[0\] got an unexpected key 'a'; allowed: "):
        venv.reset()
    with pytest.raises(ValueError, match="seed"):
        PreySB3VecEnv(num_envs=1, seed=-3)
    with pytest.raises(ValueError, match="the prey is the learner"):
        PreySB3VecEnv(num_envs=1, prey="gap")
    with pytest.raises(TypeError, match=r"PredatorsSB3VecEnv\(\) got an unexpected keyword "
                                        r"argument 'n_agents'"):
        PredatorsSB3VecEnv(num_envs=1, n_agents=2)


def test_the_old_vector_module_still_exports_the_adapters() -> None:
    import hunting_env.envs.sb3
    import hunting_env.envs.vector  # the 1.0 compat module (its old path: hunting_env.vector)

    assert hunting_env.envs.vector.PredatorsSB3VecEnv is hunting_env.envs.sb3.PredatorsSB3VecEnv
    assert hunting_env.envs.vector.PreySB3VecEnv is hunting_env.envs.sb3.PreySB3VecEnv
    assert hunting_env.envs.vector.HuntingBatchEnv is HuntingBatchEnv
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        hunting_env.envs.vector.Nope  # noqa: B018
