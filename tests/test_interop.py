"""The env through the libraries users reach it with, each with default arguments: PettingZoo's
own test suite, SuperSuit → Stable-Baselines3, TorchRL (PettingZoo and Gymnasium wrappers),
Gymnasium's vector wrappers and RecordVideo. Every rollout crosses an episode end.

Clients that are not installed are skipped (CI installs them all: the ``[dev]`` and ``[render]``
extras)."""

from __future__ import annotations

import functools
import warnings

import gymnasium as gym
import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test

import hunting_env  # noqa: F401  (registers the ids)
from hunting_env import hunting_v2
from hunting_env.envs.infos import check_flat

IDS = ("hunting_env/PreyEscape-v2", "hunting_env/Predators-v2")
SHORT = 12  # steps per episode: every rollout below crosses several episode ends
VARIANTS = {"robots": {}, "prey_agent": {"prey": "agent", "scenario": "random"}}


# -- PettingZoo's own tests, whole episodes -------------------------------------------------------
class _Made:
    """An env constructor that keeps what it made (to check the episodes really ended)."""

    def __init__(self, make, **kw) -> None:
        self.make, self.kw, self.envs = make, kw, []

    def __call__(self):
        env = self.make(max_cycles=SHORT, **self.kw)
        self.envs.append(env)
        return env


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_pettingzoo_api_and_seed_tests_over_whole_episodes(variant: str) -> None:
    kw = VARIANTS[variant]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Agents have different observation")
        warnings.filterwarnings("ignore", message="Observations are different shapes")
        warnings.filterwarnings("ignore", message="We recommend agents to be named")
        parallel_api_test(hunting_v2.parallel_env(max_cycles=SHORT, **kw), num_cycles=3 * SHORT)
        api_test(hunting_v2.env(max_cycles=SHORT, **kw), num_cycles=3 * SHORT)
    par = _Made(hunting_v2.parallel_env, **kw)
    parallel_seed_test(par, num_cycles=3 * SHORT)  # data_equivalence: fails on any NaN info
    assert len(par.envs) == 2 and all(e.agents == [] for e in par.envs)  # both ran to the end
    ends = par.envs[0]
    _, infos = ends.reset(seed=42)
    for agent, info in infos.items():
        assert info["last_episode_length"] == SHORT, agent  # the episode seed_test ended
        check_flat(info, agent)
    seed_test(functools.partial(hunting_v2.env, max_cycles=SHORT, **kw), num_cycles=3 * SHORT)


# -- SuperSuit → Stable-Baselines3 (the PettingZoo tutorial) --------------------------------------
def test_supersuit_to_sb3_ppo_learns_across_episode_ends() -> None:
    ss = pytest.importorskip("supersuit")
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    env = ss.normalize_obs_v0(hunting_v2.parallel_env(max_cycles=SHORT, scenario="random"))
    low = env.observation_space("robot_0").low  # finite bounds: normalize_obs_v0 accepts them
    venv = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 2, num_cpus=0,
                                 base_class="stable_baselines3")
    venv = VecMonitor(venv, info_keywords=("last_episode_length", "last_episode_path_length"))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*render_mode.*")
        model = PPO("MlpPolicy", venv, n_steps=2 * SHORT, batch_size=48, n_epochs=1,
                    device="cpu")  # SuperSuit's VecEnv has no seed(): PPO(seed=…) fails there
        model.learn(2 * (2 * SHORT) * 8)  # two rollouts of 2 × 4 robot rows
    assert model.num_timesteps == 2 * (2 * SHORT) * 8 and model._n_updates == 2
    episodes = list(model.ep_info_buffer)
    assert len(episodes) == 2 * 2 * 8  # every row ended two episodes per rollout
    for ep in episodes:  # the metrics survive SuperSuit's reset-info merge
        assert ep["l"] == SHORT and ep["last_episode_length"] == SHORT
        assert ep["last_episode_path_length"] > 0
    assert np.all(low == 0.0)  # normalize_obs_v0 maps the box onto [0, 1]


# -- TorchRL --------------------------------------------------------------------------------------
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_torchrl_pettingzoo_wrapper(variant: str) -> None:
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="PettingZoo in TorchRL is tested")
        env = PettingZooWrapper(hunting_v2.parallel_env(max_cycles=SHORT, **VARIANTS[variant]))
    check_env_specs(env)
    td = env.rollout(3 * SHORT + 2, break_when_any_done=False)
    groups = ["robot"] + (["prey"] if "prey" in VARIANTS[variant] else [])
    assert set(env.group_map) == set(groups)
    for group in groups:
        done = td["next", group, "done"][..., 0].all(-1)  # all agents of a group end together
        assert done.sum() == 3, group
        length = td["next", group, "info", "last_episode_length"]
        assert (length[: SHORT - 1] == 0).all() and (length[SHORT - 1:] == SHORT).all(), group
        assert td["next", group, "observation"].isfinite().all()


@pytest.mark.parametrize("env_id", IDS)
def test_torchrl_gym_env_on_the_registered_ids(env_id: str) -> None:
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.gym import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(env_id, max_cycles=SHORT)  # probes frameskip: our TypeError must say so
    env.auto_register_info_dict()  # builds the info spec from reset: the keys must not change
    check_env_specs(env)
    td = env.rollout(3 * SHORT + 2, break_when_any_done=False)
    assert td["next", "done"].sum() == 3
    length = td["next", "last_episode_length"]
    assert (length[: SHORT - 1] == 0).all() and (length[SHORT - 1:] == SHORT).all()


@pytest.mark.parametrize("mode", ["SameStep", "Disabled"])
def test_torchrl_gym_wrapper_over_the_vector_entry_point(mode: str) -> None:
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.gym import GymWrapper
    from torchrl.envs.utils import check_env_specs

    vec = gym.make_vec(IDS[0], num_envs=3, vectorization_mode="vector_entry_point",
                       autoreset_mode=mode, max_cycles=SHORT)
    env = GymWrapper(vec)  # TorchRL accepts SameStep or Disabled, not Gymnasium's NextStep
    check_env_specs(env)
    td = env.rollout(2 * SHORT + 2, break_when_any_done=False)
    assert td.batch_size == (3, 2 * SHORT + 2) and td["next", "done"].sum() == 3 * 2


# -- Gymnasium's vector wrappers on the vector entry point (default: next-step autoreset) ----------
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_vector_wrappers(env_id: str) -> None:
    from gymnasium.wrappers import vector as vw

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no wrapper may complain about the env
        # the config's own notice that a 12-step episode cannot last v2's 3 s hold
        warnings.filterwarnings("ignore", "enclose_hold_time=.*no episode can end", UserWarning)
        envs = gym.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point",
                            max_cycles=SHORT)
        stats = vw.RecordEpisodeStatistics(envs)
        norm = vw.NormalizeObservation(stats)
        wrapped = vw.DictInfoToList(vw.ClipReward(vw.NormalizeReward(norm), -5.0, 5.0))
        wrapped = vw.RescaleAction(wrapped, np.float32(-2.0), np.float32(2.0))
        wrapped.reset(seed=0)
        ended = []
        for _ in range(2 * SHORT + 1):
            obs, _, term, trunc, infos = wrapped.step(wrapped.action_space.sample())
            ended += [i for i in infos if "episode" in i]
    assert envs.metadata["autoreset_mode"] is gym.vector.AutoresetMode.NEXT_STEP
    assert len(ended) == 2 * 4 and all(i["episode"]["l"] == SHORT for i in ended)
    assert all(i["last_episode_length"] == SHORT for i in ended)
    assert norm.obs_rms.count > 2 * SHORT * 4 and np.isfinite(obs).all()


# -- RecordVideo ----------------------------------------------------------------------------------
def test_record_video(tmp_path) -> None:
    pytest.importorskip("moviepy")  # the [render] extra
    pytest.importorskip("hunting_env.render")
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")  # moviepy's video backend

    env = gym.make(IDS[0], render_mode="rgb_array", max_cycles=SHORT)
    env = gym.wrappers.RecordVideo(env, str(tmp_path), episode_trigger=lambda e: e == 1,
                                   disable_logger=True)
    for episode in range(2):
        env.reset(seed=episode)
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            done = term or trunc
    env.close()
    videos = sorted(tmp_path.glob("*.mp4"))
    assert [v.name for v in videos] == ["rl-video-episode-1.mp4"]
    reader = imageio_ffmpeg.read_frames(str(videos[0]))
    meta = next(reader)
    frames = [np.frombuffer(f, np.uint8).reshape(700, 700, 3) for f in reader]
    assert meta["size"] == (700, 700)
    assert len(frames) == SHORT + 1  # the reset frame and one per step
    assert not np.array_equal(frames[0], frames[-1])  # the bodies moved


@pytest.mark.parametrize("env_id", ["hunting_env/PreyEscape-v2", "hunting_env/Predators-v2"])
def test_the_module_prefix_registers_the_ids_in_a_fresh_interpreter(env_id: str) -> None:
    """A process that has not imported hunting_env (what every subprocess client starts)
    cannot make the bare id, and can with Gymnasium's ``hunting_env:`` prefix."""
    import subprocess
    import sys

    code = (
        "import sys, gymnasium as gym\n"
        f"try:\n    gym.make({env_id!r})\nexcept gym.error.Error as e:\n"
        "    print('bare id refused:', type(e).__name__)\n"
        f"env = gym.make('hunting_env:' + {env_id!r})\n"
        "obs, _ = env.reset(seed=0)\n"
        "print('made', obs.shape, 'hunting_env' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True).stdout.splitlines()
    assert out[0] == "bare id refused: NamespaceNotFound"
    assert out[1].startswith("made (") and out[1].endswith("True")


def test_sb3_subproc_vec_env_with_the_prefix() -> None:
    """SB3's SubprocVecEnv (fresh worker processes) steps the id given with the prefix."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = make_vec_env("hunting_env:hunting_env/PreyEscape-v2", n_envs=2, seed=0,
                       vec_env_cls=SubprocVecEnv)
    try:
        obs = vec.reset()
        obs, rewards, dones, infos = vec.step(np.zeros((2, 2), dtype=np.float32))
        assert obs.shape[0] == 2 and np.isfinite(obs).all() and len(infos) == 2
    finally:
        vec.close()
