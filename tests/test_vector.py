"""HuntingBatchEnv and the Gymnasium vector envs: same-step partial autoreset, equivalence with
the core and with single envs (autoresets included), policies, seeding, bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode

import hunting_env  # noqa: F401  (registers the ids)
from hunting_env.core import HuntingSim, make_config
from hunting_env.core.observe import robot_obs_layout
from hunting_env.envs.batch import BatchObs, HuntingBatchEnv, stack_infos
from hunting_env.envs.gym_vector import PredatorsVectorEnv, PreyEscapeVectorEnv
from hunting_env.envs.views import time_limit_truncated

# Chasing robots catch a straight-running prey by contact after ~20–35 steps, at different
# steps in different random scenarios; a 35-step limit truncates the slower ones.
CHASE = dict(scenario="random", capture="contact", prey="straight", max_cycles=35)
# A slow prey is enclosed by the paper's controller after ~65–85 steps; 85 truncates the rest
# (and in one env terminates on the limit step itself, seeded 7).
ENCLOSE = dict(scenario="random", prey_speed=0.5, max_cycles=85)


def chase(robot_obs: np.ndarray, n: int, k: int = 2) -> np.ndarray:
    """Every robot heads straight for the prey at full speed: (..., N·D) or (..., N, D) obs →
    (..., N, 2) actions (a deterministic function of the observation)."""
    obs = robot_obs.reshape(robot_obs.shape[:-1] + (n, -1)) if robot_obs.ndim == 2 else robot_obs
    p = obs[..., robot_obs_layout(n, k)["prey_pos"]].astype(np.float64)
    return p / np.maximum(np.linalg.norm(p, axis=-1, keepdims=True), 1e-9)


def prey_actions(b: int) -> np.ndarray:
    """A fixed, different desired velocity for each env's prey."""
    return np.tile([1.0, 0.3], (b, 1)) * np.cos(np.arange(b))[:, None]


# -- HuntingBatchEnv vs HuntingSim ---------------------------------------------------------------
def test_batch_env_equals_sim_with_partial_autoreset() -> None:
    cfg = make_config(**CHASE)
    b, n = 5, cfg.n_robots
    env = HuntingBatchEnv(cfg, b)
    sim = HuntingSim(cfg, b)
    obs, _ = env.reset(seed=11)
    sim.reset(seed=11)
    np.testing.assert_array_equal(obs.robot, sim.robot_obs)
    np.testing.assert_array_equal(obs.prey, sim.prey_obs)
    ended_at: dict[int, list[int]] = {}
    returns = np.zeros((b, n))
    for t in range(80):
        act = chase(obs.robot, n)
        obs, rew, term, trunc, info = env.step(act)
        out = sim.step(act)
        returns += out.robot_reward
        np.testing.assert_array_equal(rew.robot, out.robot_reward)
        np.testing.assert_array_equal(rew.prey, out.prey_reward)
        np.testing.assert_array_equal(term, out.terminated)
        np.testing.assert_array_equal(trunc, out.truncated)
        done = out.terminated | out.truncated
        if done.any():
            idx = np.flatnonzero(done)
            assert "_final_obs" in info
            np.testing.assert_array_equal(info["_final_obs"], done)
            np.testing.assert_array_equal(info["final_obs"].robot, sim.robot_obs)
            np.testing.assert_array_equal(info["final_obs"].prey, sim.prey_obs)
            fi = info["final_info"]
            for i in idx:
                summary = sim.metrics.summary(int(i))
                assert fi["metrics"]["robot_collisions"][i] == summary["robot_collisions"]
                np.testing.assert_array_equal(fi["metrics"]["time_to_l0"][i],
                                              summary["time_to_l0"])
                assert fi["episode_length"][i] == sim.state.steps[i]
                np.testing.assert_allclose(fi["robot_return"][i], returns[i], rtol=1e-12)
                ended_at.setdefault(int(i), []).append(t)
            returns[idx] = 0.0
            sim.reset(index=idx)
        else:
            assert "_final_obs" not in info and "final_info" not in info
        np.testing.assert_array_equal(obs.robot, sim.robot_obs)
        np.testing.assert_array_equal(obs.prey, sim.prey_obs)
    steps = sorted({t for ts in ended_at.values() for t in ts})
    assert len(ended_at) == b and len(steps) >= 3, f"too few autoresets: {ended_at}"


def test_final_info_is_the_vector_layout_of_each_ended_worlds_record() -> None:
    """``final_info`` (built column-wise) is ``stack_infos`` of each ended world's own record;
    ``final_metrics=False`` (the views') leaves out only ``metrics``; ``last_episode_rows[b]``
    is ``last_episode``'s row b as Python numbers; and a world reset in the middle of a batch
    starts with fresh metrics and controller memory (``clear``), like a new simulator."""
    from hunting_env.core.state import GuidanceMemory, Metrics

    cfg = make_config(**CHASE)
    b, n = 6, cfg.n_robots
    full, lean = HuntingBatchEnv(cfg, b), HuntingBatchEnv(cfg, b)
    obs, _ = full.reset(seed=3)
    lean.reset(seed=3)
    ends = 0
    for _ in range(70):
        act = chase(obs.robot, n)
        # the record of each world as it stands before the step, to compare after it ends
        returns_before, prey_before = full.robot_return.copy(), full.prey_return.copy()
        obs, rew, term, trunc, info = full.step(act)
        _, _, _, _, lean_info = lean._step(act, final_metrics=False)
        done = term | trunc
        if not done.any():
            assert "final_info" not in info and "final_info" not in lean_info
            continue
        ends += int(done.sum())
        idx = np.flatnonzero(done)
        rows = [{"metrics": None, "robot_return": returns_before[i] + rew.robot[i],
                 "prey_return": prey_before[i] + rew.prey[i],
                 "episode_length": int(info["elapsed_steps"][i]), "mode": info["mode"][i]}
                for i in idx]
        ref = stack_infos(idx, rows, b)
        fi = info["final_info"]
        assert list(fi) == list(ref)  # same keys, same order
        for key in ("robot_return", "prey_return", "episode_length", "mode"):
            assert fi[key].dtype == ref[key].dtype and fi[key].shape == ref[key].shape, key
            np.testing.assert_array_equal(fi[key], ref[key])
            np.testing.assert_array_equal(fi["_" + key], done)
        assert list(lean_info["final_info"]) == [k for k in fi if k not in ("metrics",
                                                                            "_metrics")]
        for key, value in lean_info["final_info"].items():
            np.testing.assert_array_equal(value, fi[key])
        for i in idx:
            row = full.last_episode_rows[i]
            assert row == {k: v[i].item() for k, v in full.last_episode.items()}
            assert all(type(v) is type(full.last_episode[k][i].item()) for k, v in row.items())
            assert row["last_episode_length"] == info["elapsed_steps"][i] > 0
            assert fi["metrics"]["robot_collisions"][i] == row["last_episode_robot_collisions"]
        # the reset worlds start as in a fresh simulator
        fresh_m = Metrics.fresh(len(idx), n, cfg.n_obstacles_total)
        fresh_g = GuidanceMemory.zeros((len(idx), n))
        for got, want in ((full.sim.metrics.take(idx), fresh_m),
                          (full.sim.memory.take(idx), fresh_g)):
            for key, value in vars(want).items():
                np.testing.assert_array_equal(getattr(got, key), value, err_msg=key)
                assert getattr(got, key).dtype == value.dtype, key
    assert ends >= 6, ends


def test_batch_env_scripted_controller_equals_sim() -> None:
    cfg = make_config(**ENCLOSE)
    env, sim = HuntingBatchEnv(cfg, 3, prey="agent"), HuntingSim(cfg, 3)
    env.reset(seed=2)
    sim.reset(seed=2)
    for _ in range(20):
        obs, rew, *_ = env.step(prey_actions=prey_actions(3))
        out = sim.step(None, prey_actions(3))
        np.testing.assert_array_equal(obs.robot, sim.robot_obs)
        np.testing.assert_array_equal(rew.robot, out.robot_reward)
    np.testing.assert_array_equal(env.sim.memory.mode, sim.memory.mode)
    assert (sim.memory.mode >= 0).all()  # driven by the controller, not by actions


def test_returned_arrays_are_copies() -> None:
    env = HuntingBatchEnv(num_envs=2)
    obs, _ = env.reset(seed=0)
    obs.robot[:] = 99.0
    assert not np.any(env.sim.robot_obs == 99.0)


def test_prey_name_replaces_config_prey() -> None:
    env = HuntingBatchEnv(make_config(prey="sinusoid"), 1, prey="gap")
    assert env.cfg.prey == "gap" and env.prey_kind == "scripted"


# -- seeding --------------------------------------------------------------------------------------
def test_env_b_of_a_batch_seeded_s_is_a_single_env_seeded_s_plus_b() -> None:
    batch = HuntingBatchEnv(num_envs=3, scenario="random")
    obs, _ = batch.reset(seed=40)
    for b in range(3):
        single, _ = HuntingBatchEnv(num_envs=1, scenario="random").reset(seed=40 + b)
        np.testing.assert_array_equal(obs.robot[b], single.robot[0])
    assert not np.array_equal(obs.robot[0], obs.robot[1])


def test_reset_with_one_seed_per_env() -> None:
    batch = HuntingBatchEnv(num_envs=2, scenario="random")
    obs, _ = batch.reset(seed=[10, 3])
    for b, s in enumerate((10, 3)):
        single, _ = HuntingBatchEnv(num_envs=1, scenario="random").reset(seed=s)
        np.testing.assert_array_equal(obs.prey[b], single.prey[0])


# -- policies -------------------------------------------------------------------------------------
class RecordingPredictor:
    """SB3-style predictor: fixed actions, records what it is called with."""

    def __init__(self, action: tuple[float, float]) -> None:
        self.action = np.asarray(action, dtype=np.float32)
        self.calls: list[tuple[tuple[int, ...], np.ndarray]] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.calls.append((observation.shape, np.array(episode_start)))
        return np.tile(self.action, (observation.shape[0], 1)), state


def test_prey_predictor_gets_episode_start_for_autoreset_rows() -> None:
    prey = RecordingPredictor((0.0, 0.0))  # a prey that stands still
    world = {k: v for k, v in CHASE.items() if k != "prey"}
    env = HuntingBatchEnv(num_envs=4, prey=prey, **world)
    obs, _ = env.reset(seed=5)
    assert env.prey_kind == "policy"
    saw_reset = False
    for _ in range(60):
        before = len(prey.calls)
        obs, _, term, trunc, info = env.step(chase(obs.robot, 4))
        assert len(prey.calls) == before + 1
        shape, start = prey.calls[-1]
        assert shape == (4, env.prey_obs_size)
        if before == 0:
            assert start.all()
        if "_final_obs" in info:
            env.step(chase(obs.robot, 4))
            np.testing.assert_array_equal(prey.calls[-1][1], term | trunc)
            saw_reset = True
            break
        assert not start.any() or before == 0
    assert saw_reset
    # A still prey: its speed feature is 0 in every observation.
    assert np.all(env.obs.prey[:, 0] == 0.0)


def test_robot_policy_rows_and_episode_start() -> None:
    robots = RecordingPredictor((0.0, 0.0))  # robots stand still
    env = HuntingBatchEnv(num_envs=3, prey="agent", robot_policy=robots,
                          scenario="random", max_cycles=4)
    env.reset(seed=1)
    for _ in range(4):
        _, _, _, trunc, info = env.step(prey_actions=prey_actions(3))
    assert trunc.all()
    np.testing.assert_array_equal(info["final_info"]["metrics"]["path_length"], 0.0)
    assert (info["mode"] == -1).all()
    start_pos = env.sim.state.robot_pos.copy()  # the new episodes' start
    env.step(prey_actions=prey_actions(3))
    shape, start = robots.calls[-1]
    assert shape == (3 * 4, env.robot_obs_size)
    assert start.all() and not robots.calls[-2][1].any()
    np.testing.assert_array_equal(env.sim.state.robot_pos, start_pos)


# -- Gymnasium vector envs vs Gymnasium's SyncVectorEnv over single envs -------------------------
def _same(ours, ref, what: str) -> None:
    assert data_equivalence(ours, ref, exact=True), (what, ours, ref)


def _assert_vector_matches_sync(env_id: str, kwargs: dict, mode: AutoresetMode, n_steps: int,
                                b: int, act) -> dict[str, int]:
    """Step the batched vector entry point and Gymnasium's reference ``SyncVectorEnv`` over b
    single envs (env i seeded 7 + i) side by side, in autoreset ``mode``: observations,
    rewards, flags and every info (final ones included) must be identical."""
    ours = gym.make_vec(env_id, num_envs=b, vectorization_mode="vector_entry_point",
                        autoreset_mode=mode, **kwargs)
    ref = gym.make_vec(env_id, num_envs=b, vectorization_mode="sync",
                       vector_kwargs={"autoreset_mode": mode}, **kwargs)
    assert ours.autoreset_mode is ours.metadata["autoreset_mode"] is mode
    obs, info = ours.reset(seed=7)
    ref_obs, ref_info = ref.reset(seed=7)
    _same(obs, ref_obs, "reset obs")
    _same(info, ref_info, "reset info")
    seen = {"terminated": 0, "truncated": 0, "both": 0, "steps_with_ends": 0, "resets": 0}
    for t in range(n_steps):
        actions = act(obs)
        obs, rew, term, trunc, info = ours.step(actions)
        ref_obs, ref_rew, ref_term, ref_trunc, ref_info = ref.step(actions)
        for what, x, y in (("obs", obs, ref_obs), ("reward", rew, ref_rew),
                           ("terminated", term, ref_term), ("truncated", trunc, ref_trunc),
                           ("info", info, ref_info)):
            _same(x, y, f"{what} at step {t}")
        for inf in (info, info.get("final_info", {})):
            assert not set(inf) & {"episode", "terminal_observation"}
        done = term | trunc
        seen["steps_with_ends"] += bool(done.any())
        seen["terminated"] += int(term.sum())
        seen["truncated"] += int(trunc.sum())
        seen["both"] += int((term & trunc).sum())
        if mode is AutoresetMode.DISABLED and done.any():
            obs, info = ours.reset(options={"reset_mask": done})
            ref_obs, ref_info = ref.reset(options={"reset_mask": done.copy()})
            _same(obs, ref_obs, "masked reset obs")
            _same(info, ref_info, "masked reset info")
            seen["resets"] += 1
    return seen


MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED]


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
def test_predators_vector_equals_sync_vector_env(mode: AutoresetMode) -> None:
    b, n = 6, 4
    seen = _assert_vector_matches_sync(
        "hunting_env/Predators-v2", {**CHASE, "prey": "straight"}, mode, 75, b,
        lambda obs: chase(obs, n).reshape(b, -1).astype(np.float32))
    assert seen["terminated"] >= 3 and seen["truncated"] >= 1, seen
    assert seen["steps_with_ends"] >= 3, seen


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
def test_prey_escape_vector_equals_sync_vector_env(mode: AutoresetMode) -> None:
    # max_episode_steps = max_cycles: the singles' TimeLimit fires on the core's limit step.
    # (v2's hold is 2 R_b / vp: 12 s at ENCLOSE's vp = 0.5, so a faster prey and longer
    # episodes here; 91 steps: some episodes end by enclosure, some on the limit step itself,
    # others are truncated — probed on the v2 rule and formation law)
    b = 6
    seen = _assert_vector_matches_sync(
        "hunting_env/PreyEscape-v2", {**ENCLOSE, "prey_speed": 1.5, "max_cycles": 91,
                                      "max_episode_steps": 91},
        mode, 153, b,
        lambda obs: prey_actions(b).astype(np.float32))
    assert seen["terminated"] >= 3 and seen["truncated"] >= 1, seen
    assert seen["both"] >= 1, seen  # terminated on the limit step: truncated too (TimeLimit)


def test_next_step_autoreset_ignores_the_actions_of_reset_envs() -> None:
    vec = PreyEscapeVectorEnv(2, scenario="paper", max_cycles=3, autoreset_mode="NextStep")
    first, _ = vec.reset(seed=0)
    start = vec.batch.sim.state.prey_pos.copy()
    for _ in range(3):
        obs, rew, term, trunc, info = vec.step(np.ones((2, 2), np.float32))
    assert trunc.all() and info["last_episode_length"].tolist() == [3, 3]
    assert not np.array_equal(obs, first)  # the last observation, not yet a reset one
    obs, rew, term, trunc, info = vec.step(np.ones((2, 2), np.float32))  # ignored: a reset
    assert not (term | trunc).any() and (rew == 0.0).all()
    assert (info["mode_0"] == -1).all() and (info["reward_survive"] == 0.0).all()
    np.testing.assert_array_equal(obs, first)  # the paper scenario's start, not moved
    np.testing.assert_array_equal(vec.batch.sim.state.prey_pos, start)
    np.testing.assert_array_equal(vec.batch.sim.state.steps, 0)
    assert info["last_episode_length"].tolist() == [3, 3]  # still the episode that ended
    obs, rew, *_ = vec.step(np.ones((2, 2), np.float32))
    np.testing.assert_array_equal(vec.batch.sim.state.steps, 1)


def test_autoreset_mode_is_checked() -> None:
    with pytest.raises(ValueError, match=r"autoreset_mode='sometimes' is invalid: allowed one "
                                         r"of \['NextStep', 'SameStep', 'Disabled'\]"):
        PredatorsVectorEnv(2, autoreset_mode="sometimes")
    vec = PredatorsVectorEnv(2, autoreset_mode="Disabled", max_cycles=1)
    vec.reset(seed=0)
    vec.step(np.zeros((2, 8), np.float32))
    with pytest.raises(RuntimeError, match="call reset"):
        vec.step(np.zeros((2, 8), np.float32))
    with pytest.raises(ValueError, match=r"options\['reset_mask'\]=.* at least one True"):
        vec.reset(options={"reset_mask": np.zeros(2, bool)})
    with pytest.raises(TypeError, match=r"options got an unexpected key 'foo'; allowed: .*"
                                        r"'reset_mask'"):
        vec.reset(options={"foo": 1})


def test_time_limit_truncated_rule() -> None:
    term = np.array([True, True, False, False])
    trunc = np.array([False, False, True, False])
    info = {"elapsed_steps": np.array([10, 4, 10, 3])}
    np.testing.assert_array_equal(time_limit_truncated(term, trunc, info, 10),
                                  [True, False, True, False])


def test_make_vec_uses_the_batched_core_with_registry_limit() -> None:
    vec = gym.make_vec("hunting_env/Predators-v2", num_envs=1024,
                       vectorization_mode="vector_entry_point")
    assert isinstance(vec, PredatorsVectorEnv)
    assert vec.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP  # Gymnasium's default
    assert vec.autoreset_mode is AutoresetMode.NEXT_STEP
    assert vec.batch.sim.batch_size == 1024
    assert vec.cfg.max_cycles == hunting_env.DEFAULT_MAX_EPISODE_STEPS
    assert vec.cfg.prey == "apollonius"
    assert vec.observation_space.shape == (1024, 4 * 35)
    assert vec.single_observation_space.shape == (4 * 35,)
    assert vec.action_space.shape == (1024, 8) and vec.single_action_space.shape == (8,)
    obs, _ = vec.reset(seed=0)
    obs2, rew, term, trunc, info = vec.step(vec.action_space.sample())
    assert obs2.shape == (1024, 4 * 35) and obs2.dtype == np.float32
    assert rew.shape == term.shape == trunc.shape == (1024,)
    assert info["reward_progress_3"].shape == (1024,) and info["_reward_progress_3"].all()
    assert not np.array_equal(obs, obs2)


def test_make_vec_max_episode_steps_lowers_the_limit() -> None:
    vec = gym.make_vec("hunting_env/PreyEscape-v2", num_envs=3,
                       vectorization_mode="vector_entry_point", max_episode_steps=5)
    assert vec.cfg.max_cycles == 5
    vec.reset(seed=0)
    truncs = [vec.step(np.zeros((3, 2), np.float32))[3] for _ in range(5)]
    assert not np.any(truncs[:4]) and truncs[4].all()
    vec_long = PreyEscapeVectorEnv(2, max_cycles=50, max_episode_steps=600)
    assert vec_long.cfg.max_cycles == 50  # the smaller limit wins


def test_vector_render_returns_env0_frame() -> None:
    pytest.importorskip("hunting_env.render")
    vec = PredatorsVectorEnv(3, render_mode="rgb_array", scenario="random")
    vec.reset(seed=0)
    (f0,) = vec.render()
    assert f0.shape == (700, 700, 3) and f0.dtype == np.uint8
    vec.step(np.ones((3, 8), np.float32))
    (f1,) = vec.render()
    assert not np.array_equal(f0, f1)
    np.testing.assert_array_equal(f1, vec.batch.render())


# -- stack_infos ----------------------------------------------------------------------------------
def test_stack_infos_layout() -> None:
    out = stack_infos(np.array([2, 0]), [{"a": 1.5, "m": {"l": [1.0, 2.0]}},
                                         {"a": 3.0, "m": {"l": [3.0, 4.0]}}], 3)
    np.testing.assert_array_equal(out["a"], [3.0, 0.0, 1.5])
    np.testing.assert_array_equal(out["_a"], [True, False, True])
    np.testing.assert_array_equal(out["m"]["l"], [[3, 4], [0, 0], [1, 2]])
    np.testing.assert_array_equal(out["m"]["_l"], [True, False, True])


# -- bad input ------------------------------------------------------------------------------------
def test_bad_input_raises_clear_errors() -> None:
    env = HuntingBatchEnv(num_envs=2)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 4\).*expected \(2, 4, 2\)"):
        env.step(np.zeros((2, 4)))
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full((2, 4, 2), np.nan))
    with pytest.raises(ValueError, match=r"prey actions.*expected \(2, 2\)"):
        env.step(prey_actions=np.zeros(2))
    with pytest.raises(ValueError, match="num_envs"):
        HuntingBatchEnv(num_envs=0)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="one per world"):
        env.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="prey="):
        HuntingBatchEnv(prey="wolf")
    with pytest.raises(TypeError, match=r"HuntingBatchEnv\(\) got an unexpected keyword "
                                        r"argument 'speed'; allowed: \['autoreset'"):
        HuntingBatchEnv(speed=3.0)
    with pytest.raises(ValueError, match="render_mode"):
        HuntingBatchEnv(render_mode="human")
    with pytest.raises(ValueError, match="robot_policy"):
        HuntingBatchEnv(robot_policy="paper")
    agent = HuntingBatchEnv(num_envs=2, prey="agent")
    agent.reset(seed=0)
    with pytest.raises(ValueError, match=r"prey='agent'.*prey_actions"):
        agent.step()


def test_vector_env_bad_input() -> None:
    vec = PredatorsVectorEnv(2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"Predators actions: action shape \(2, 2\)"):
        vec.step(np.zeros((2, 2), np.float32))
    bad = np.zeros((2, 8), np.float32)
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        vec.step(bad)
    with pytest.raises(TypeError, match=r"options got an unexpected key 'foo'; allowed: .*"
                                        r"'reset_mask'"):
        vec.reset(options={"reset_mask": np.ones(2, bool), "foo": 1})
    with pytest.raises(TypeError, match=r"PredatorsVectorEnv\(\) got an unexpected keyword "
                                        r"argument 'frameskip'"):
        PredatorsVectorEnv(2, frameskip=1)
    with pytest.raises(ValueError, match="prey='agent'"):
        PredatorsVectorEnv(2, prey="agent")
    with pytest.raises(ValueError, match="the prey is the learner"):
        PreyEscapeVectorEnv(2, prey="gap")
    with pytest.raises(ValueError, match="max_episode_steps"):
        PreyEscapeVectorEnv(2, max_episode_steps=0)


def test_no_autoreset_mode_refuses_to_step_ended_worlds() -> None:
    env = HuntingBatchEnv(num_envs=1, autoreset=False, max_cycles=2)
    env.reset(seed=0)
    env.step()
    obs, _, _, trunc, info = env.step()
    assert trunc[0]
    assert isinstance(info["final_obs"], BatchObs)
    np.testing.assert_array_equal(info["final_obs"].robot, obs.robot)  # no reset happened
    with pytest.raises(RuntimeError, match="call reset"):
        env.step()


def test_importing_the_vector_module_does_not_import_torch() -> None:
    import subprocess
    import sys

    code = ("import sys, gymnasium as gym, hunting_env.envs.vector, hunting_env.envs.gym_vector; "
            "gym.make_vec('hunting_env/PreyEscape-v2', num_envs=2, "
            "vectorization_mode='vector_entry_point').reset(seed=0); "
            "bad = {'torch', 'stable_baselines3'} & set(sys.modules); assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)


# -- bounded memory while rendering ---------------------------------------------------------------
def test_rendering_envs_keep_bounded_trails() -> None:
    """With render_mode='rgb_array' every env keeps at most TRAIL_LENGTH positions per body,
    however long the episode and whether or not render() is ever called."""
    pytest.importorskip("hunting_env.render")
    from hunting_env import hunting_v2
    from hunting_env.envs.gym import PredatorsEnv
    from hunting_env.render.trails import TRAIL_LENGTH

    steps = 3 * TRAIL_LENGTH  # the robots stand still: nothing ends the episodes
    batch = HuntingBatchEnv(num_envs=2, render_mode="rgb_array", max_cycles=10 * steps)
    gym_env = PredatorsEnv(render_mode="rgb_array", max_cycles=10 * steps)
    par = hunting_v2.parallel_env(render_mode="rgb_array", max_cycles=10 * steps)
    batch.reset(seed=0)
    gym_env.reset(seed=0)
    par.reset(seed=0)
    for _ in range(steps):
        batch.step(np.zeros((2, 4, 2)))
        gym_env.step(np.zeros(8, np.float32))
        par.step({a: np.zeros(2, np.float32) for a in par.agents})
    for env, camera in ((batch, batch._camera), (gym_env.batch, gym_env.batch._camera),
                        (par, par._camera)):
        assert len(camera.robot_trail) == len(camera.prey_trail) == TRAIL_LENGTH
        np.testing.assert_array_equal(camera.prey_trail[-1], env.sim.state.prey_pos[0])
        assert env.render().shape == (700, 700, 3)  # the frame draws the last TRAIL_LENGTH


@pytest.mark.parametrize("read_every_step", [True, False])
def test_last_episode_columns_are_the_latest_rows_however_many_worlds_ended(
        read_every_step: bool) -> None:
    """``last_episode`` is filled from ``last_episode_rows`` when read (entry by entry for a few
    new rows, column-wise for many): read after every step or only at the end (every world then
    ended several times), it holds each world's latest record, with the rows' types."""
    b = 16
    env = HuntingBatchEnv(make_config(scenario="random", prey="straight", max_cycles=3), b,
                          autoreset=True)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    latest: dict[int, dict] = {}
    for t in range(8):
        act = rng.uniform(-1, 1, (b, env.n_robots, 2))
        if t == 4:  # one world ends alone (the others keep running): the few-rows path
            env.reset(seed=[9] * b, mask=np.arange(b) != 5)
        _, _, term, trunc, _ = env.step(act)
        for i in np.flatnonzero(term | trunc):
            latest[int(i)] = env.last_episode_rows[i]
        if read_every_step:
            cols = env.last_episode
            for i, row in latest.items():
                assert {k: v[i].item() for k, v in cols.items()} == row
    assert len(latest) == b
    cols = env.last_episode
    assert cols is env.last_episode  # the same dict (and arrays) every time
    for i, row in latest.items():
        assert {k: v[i].item() for k, v in cols.items()} == row
        assert all(type(v) is type(cols[k][i].item()) for k, v in row.items())


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_a_step_that_returns_only_the_preys_observations_changes_nothing_else(
        mode: AutoresetMode) -> None:
    """``_step(parts=('prey',))`` (the prey views') leaves the robots' observations unclipped
    until something reads them: in lockstep with a batch that returns both, every prey
    observation, reward, end and final observation is the same, ``obs`` is the same whenever
    read (also right after worlds were reset in the middle of the batch), and a robot array a
    caller holds is never written afterwards."""
    cfg = make_config(scenario="random", n_obstacles=2, max_cycles=7)
    b = 8
    both, prey_only = (HuntingBatchEnv(cfg, b, prey="agent", autoreset=mode) for _ in range(2))
    for env in (both, prey_only):
        env.reset(seed=4)
    rng = np.random.default_rng(2)
    held = prey_only.obs.robot
    held_copy = held.copy()
    ends = 0
    for t in range(30):
        act = rng.uniform(-1.2, 1.2, (b, 2))
        if t == 11:  # worlds reset in the middle of the batch, by the caller
            mask = np.arange(b) % 3 == 0
            for env in (both, prey_only):
                env.reset(seed=list(range(b)), mask=mask)
        o1, r1, te1, tr1, i1 = both._step(prey_actions=act)
        o2, r2, te2, tr2, i2 = prey_only._step(prey_actions=act, parts=("prey",))
        assert o2.robot is None
        np.testing.assert_array_equal(o1.prey, o2.prey)
        np.testing.assert_array_equal(r1.prey, r2.prey)
        np.testing.assert_array_equal(te1 | tr1, te2 | tr2)
        ends += int(np.count_nonzero(te1 | tr1))
        assert ("final_obs" in i1) == ("final_obs" in i2)
        if "final_obs" in i1:
            assert i2["final_obs"].robot is None
            np.testing.assert_array_equal(i1["final_obs"].prey, i2["final_obs"].prey)
        if t % 4 == 1:  # read now and then: the robots' part is clipped, then kept up to date
            np.testing.assert_array_equal(both.obs.robot, prey_only.obs.robot)
            np.testing.assert_array_equal(both.obs.prey, prey_only.obs.prey)
    assert ends >= b  # every world ended at least once (max_cycles=7, 30 steps)
    np.testing.assert_array_equal(both.obs.robot, prey_only.obs.robot)
    np.testing.assert_array_equal(held, held_copy)  # handed out once: never written
