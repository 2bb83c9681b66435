"""Every view validates before it mutates: a refused call leaves the env exactly as it was, so a
refused step followed by the same clean step equals a clean run — per view (PettingZoo parallel
and AEC, Gymnasium single and vector in each autoreset mode, the batched env, SB3). Bad policy
outputs name the policy and are never reshaped; bad seeds are refused with our message."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from hunting_env import hunting_v2
from hunting_env.core.sim import HuntingSim
from hunting_env.envs.batch import HuntingBatchEnv
from hunting_env.envs.gym import PredatorsEnv, PreyEscapeEnv
from hunting_env.envs.gym_vector import PredatorsVectorEnv, PreyEscapeVectorEnv
from hunting_env.envs.predictors import PolicyRunner

BAD_ACTIONS = {  # an action of one agent (2,), and the message naming what is wrong
    "nan": (np.array([np.nan, 0.0]), "NaN or inf"),
    "inf": (np.array([0.0, -np.inf]), "NaN or inf"),
    "string": (np.array(["0.5", "1"]), "numeric"),
    "string list": (["0.5", "1"], "numeric"),
    "complex": (np.array([0.5 + 1j, 0.0]), "numeric"),
    "object": (np.array([0.5, None], dtype=object), "numeric"),
    "ragged": ([[0.5], [0.1, 0.2]], "ragged or non-numeric"),
    "short": (np.zeros(1), r"shape \(1,\)"),
    "long": (np.zeros(3), r"shape \(3,\)"),
    "2-d": (np.zeros((1, 2)), r"shape \(1, 2\)"),
}


def sim_snapshot(sim: HuntingSim) -> dict[str, object]:
    """Everything of a simulator that evolves (state, memory, metrics, observations, flags,
    generators)."""
    out: dict[str, object] = {}
    for group in ("state", "memory", "metrics"):
        obj = getattr(sim, group)
        for name in obj.__dataclass_fields__:
            out[f"{group}.{name}"] = np.array(getattr(obj, name))
    out.update(robot_obs=sim.robot_obs.copy(), prey_obs=sim.prey_obs.copy(),
               done=sim.done.copy(), rngs=[r.bit_generator.state for r in sim.rngs])
    return out


def assert_same_sim(a: HuntingSim, b: HuntingSim) -> None:
    sa, sb = sim_snapshot(a), sim_snapshot(b)
    assert sa.keys() == sb.keys()
    for k in sa:
        if k == "rngs":
            assert sa[k] == sb[k]
        else:
            assert np.array_equal(sa[k], sb[k], equal_nan=True), k


class Recording:
    """An SB3-style predictor with fixed actions; records episode_start; its output can be
    replaced by something bad."""

    def __init__(self, action=(0.4, 0.3)) -> None:
        self.action = np.asarray(action, np.float32)
        self.starts: list[list[bool]] = []
        self.bad: object = None

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.starts.append(np.asarray(episode_start).tolist())
        if self.bad is not None:
            return self.bad
        return np.tile(self.action, (len(observation), 1)), state


def _acts(env, rng) -> dict[str, np.ndarray]:
    return {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}


# -- PettingZoo parallel ------------------------------------------------------------------------
@pytest.mark.parametrize("bad", sorted(BAD_ACTIONS))
@pytest.mark.parametrize("agent", ["robot_0", "robot_3", "prey"])
def test_parallel_refused_step_leaves_the_env_as_it_was(bad: str, agent: str) -> None:
    value, message = BAD_ACTIONS[bad]
    kw = dict(prey="agent", scenario="random", max_cycles=30)
    env, twin = hunting_v2.parallel_env(**kw), hunting_v2.parallel_env(**kw)
    rng = np.random.default_rng(0)
    env.reset(seed=3)
    twin.reset(seed=3)
    for _ in range(5):
        acts = _acts(env, rng)
        env.step(acts)
        twin.step(acts)
    acts = _acts(env, rng)
    with pytest.raises(ValueError, match=rf"agent '{agent}'.*{message}"):
        env.step({**acts, agent: value})
    assert_same_sim(env.sim, twin.sim)
    np.testing.assert_equal(env.step(acts), twin.step(acts))  # obs, rewards, flags, infos


def test_parallel_refused_calls_of_every_kind() -> None:
    env, twin = hunting_v2.parallel_env(prey="agent"), hunting_v2.parallel_env(prey="agent")
    env.reset(seed=1)
    twin.reset(seed=1)
    acts = _acts(env, np.random.default_rng(2))
    for bad, error, message in [
        ({k: v for k, v in acts.items() if k != "robot_2"}, ValueError,
         r"no action for agent\(s\) \['robot_2'\]"),
        ({**acts, "robot_7": np.zeros(2)}, ValueError, r"unknown agent\(s\) \['robot_7'\]"),
        (list(acts.values()), TypeError, "actions must be a dict"),
    ]:
        with pytest.raises(error, match=message):
            env.step(bad)
    for seed, error in [(1.5, TypeError), (True, TypeError), ("7", TypeError),
                        (np.float64(2.0), TypeError), (-1, ValueError)]:
        with pytest.raises(error, match=r"seed=.* is invalid: allowed None or an integer >= 0"):
            env.reset(seed=seed)  # refused before anything is reset
    assert_same_sim(env.sim, twin.sim)
    np.testing.assert_equal(env.step(acts), twin.step(acts))
    env.reset(seed=np.int64(4))  # NumPy integers are integers
    twin.reset(seed=4)
    assert_same_sim(env.sim, twin.sim)


@pytest.mark.parametrize(("bad", "message"), [
    ((np.zeros((2, 1)), None), r"prey policy \(Recording\) output: action shape \(2, 1\)"),
    ((np.full((1, 2), np.nan), None), r"prey policy \(Recording\) output.*NaN"),
    (np.zeros((1, 2)), r"prey policy \(Recording\): predict\(\) must return \(actions, state\)"),
])
def test_parallel_bad_prey_policy_output_names_the_policy(bad, message) -> None:
    prey, ref = Recording(), Recording()
    env, twin = hunting_v2.parallel_env(prey=prey), hunting_v2.parallel_env(prey=ref)
    env.reset(seed=0)
    twin.reset(seed=0)
    acts = _acts(env, np.random.default_rng(0))
    prey.bad = bad
    with pytest.raises(ValueError, match=message):
        env.step(acts)
    prey.bad = None
    prey.starts.pop()  # the refused call
    np.testing.assert_equal(env.step(acts), twin.step(acts))
    np.testing.assert_equal(env.step(acts), twin.step(acts))
    assert prey.starts == ref.starts == [[True], [False]]  # the refusal did not start an episode


def test_step_before_reset_and_after_the_end() -> None:
    env = hunting_v2.parallel_env(max_cycles=1)
    with pytest.raises(RuntimeError, match=r"step\(\) called before reset\(\)"):
        env.step({})
    with pytest.raises(RuntimeError, match=r"before reset\(\)"):
        env.episode_metrics()
    env.reset(seed=0)
    env.step({a: np.zeros(2) for a in env.agents})
    with pytest.raises(RuntimeError, match=r"episode has ended.*call reset\(\)"):
        env.step({f"robot_{i}": np.zeros(2) for i in range(4)})


# -- PettingZoo AEC -----------------------------------------------------------------------------
def test_aec_refuses_a_bad_action_at_once_naming_its_agent() -> None:
    aec, twin = hunting_v2.env(prey="agent"), hunting_v2.env(prey="agent")
    aec.reset(seed=5)
    twin.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(2 * 5):
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        if aec.agent_selection == "robot_1":
            with pytest.raises(ValueError, match="agent 'robot_1': actions must be numeric"):
                aec.step(np.array([1j, 0]))  # refused at robot_1's own turn, not stored
        assert aec.agent_selection == twin.agent_selection
        aec.step(a)
        twin.step(a)
    assert_same_sim(aec.unwrapped.sim, twin.unwrapped.sim)
    for agent in aec.agents:
        np.testing.assert_equal(aec.last(), twin.last())
        np.testing.assert_array_equal(aec.observe(agent), twin.observe(agent))


# -- Gymnasium single envs ----------------------------------------------------------------------
@pytest.mark.parametrize("cls", [PreyEscapeEnv, PredatorsEnv])
def test_gym_refused_step_leaves_the_env_as_it_was(cls) -> None:
    env, twin = cls(scenario="random"), cls(scenario="random")
    env.reset(seed=2)
    twin.reset(seed=2)
    size = env.action_space.shape[0]
    good = np.linspace(-1, 1, size).astype(np.float32)
    for bad in (np.full(size, np.nan), np.zeros(size + 1), np.array(["1"] * size),
                np.zeros(size, complex), [[0.0]] * size + [[0.0, 1.0]]):
        with pytest.raises(ValueError, match=f"{cls.__name__} action"):
            env.step(bad)
    with pytest.raises(TypeError, match="seed=1.5 is invalid"):
        env.reset(seed=1.5)
    assert_same_sim(env.batch.sim, twin.batch.sim)
    np.testing.assert_equal(env.step(good), twin.step(good))


def test_gym_robot_policy_transposed_output_is_refused_not_reshaped() -> None:
    robots = Recording()
    env = PreyEscapeEnv(robot_policy=robots)
    env.reset(seed=0)
    robots.bad = (np.zeros((2, 4)), None)  # (2, N) instead of (N, 2): same size
    with pytest.raises(ValueError, match=r"robot_policy \(Recording\) output: action shape "
                                         r"\(2, 4\) is wrong; expected \(4, 2\)"):
        env.step(np.zeros(2, np.float32))
    assert env.batch.sim.state.steps[0] == 0


# -- Gymnasium vector envs ------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["NextStep", "SameStep", "Disabled"])
@pytest.mark.parametrize("cls", [PreyEscapeVectorEnv, PredatorsVectorEnv])
def test_vector_refused_step_leaves_the_env_as_it_was(cls, mode: str) -> None:
    kw = dict(scenario="random", max_cycles=4, autoreset_mode=mode)
    env, twin = cls(3, **kw), cls(3, **kw)
    env.reset(seed=0)
    twin.reset(seed=0)
    size = env.single_action_space.shape[0]
    good = np.tile(np.linspace(-1, 1, size, dtype=np.float32), (3, 1))
    bad = good.copy()
    bad[2, 0] = np.nan
    for t in range(9):  # crosses episode ends (and, in NextStep, steps with pending resets)
        with pytest.raises(ValueError, match="actions: actions contain NaN"):
            env.step(bad)
        assert_same_sim(env.batch.sim, twin.batch.sim)
        out, ref = env.step(good), twin.step(good)
        assert data_equivalence(out, ref, exact=True), t  # final_obs is an object array
        if mode == "Disabled" and (out[2] | out[3]).any():
            done = out[2] | out[3]
            assert data_equivalence(env.reset(options={"reset_mask": done}),
                                    twin.reset(options={"reset_mask": done.copy()}), exact=True)


# -- the batched env ------------------------------------------------------------------------------
def test_batch_nan_prey_actions_refused_before_the_controller_moves() -> None:
    # A slow prey is enclosed within ~80 steps: the controller's memory changes on the way
    # (tracking → formation), so a refusal that let it update would be caught.
    kw = dict(prey="agent", scenario="random", prey_speed=0.5, max_cycles=90)
    env, twin = HuntingBatchEnv(num_envs=2, **kw), HuntingBatchEnv(num_envs=2, **kw)
    env.reset(seed=7)
    twin.reset(seed=7)
    prey = np.array([[1.0, 0.0], [0.5, 0.5]])
    bad = prey.copy()
    bad[1, 1] = np.nan
    modes = set()
    for _ in range(90):
        with pytest.raises(ValueError, match="prey actions.*NaN"):
            env.step(None, bad)  # the paper's controller drives the robots
        assert_same_sim(env.sim, twin.sim)
        out, ref = env.step(None, prey), twin.step(None, prey)
        np.testing.assert_equal(out, ref)  # NaN (not happened) metrics compare equal here
        modes |= set(out[4]["mode"].ravel().tolist())
    assert {0, 3} <= modes  # tracking and formation: the memory did change


def test_batch_bad_policy_output_leaves_every_policy_as_it_was() -> None:
    robots, prey = Recording((0.2, 0.1)), Recording()
    ref_robots, ref_prey = Recording((0.2, 0.1)), Recording()
    env = HuntingBatchEnv(num_envs=2, prey=prey, robot_policy=robots)
    twin = HuntingBatchEnv(num_envs=2, prey=ref_prey, robot_policy=ref_robots)
    env.reset(seed=1)
    twin.reset(seed=1)
    prey.bad = (np.zeros((2, 2, 1)), None)  # after the robot policy proposed its actions
    with pytest.raises(ValueError, match=r"prey policy \(Recording\) output: action shape"):
        env.step()
    prey.bad = None
    robots.starts.pop()
    prey.starts.pop()
    for _ in range(2):
        np.testing.assert_equal(env.step(), twin.step())
    assert robots.starts == ref_robots.starts and robots.starts[0] == [True] * 8
    assert prey.starts == ref_prey.starts == [[True, True], [False, False]]


def test_policy_runner_never_reshapes_and_names_the_policy() -> None:
    policy = Recording()
    runner = PolicyRunner(policy, 8, name="robot_policy")
    obs = np.zeros((8, 35), np.float32)
    for bad, message in [((np.zeros((2, 8)), None), r"shape \(2, 8\) is wrong; expected \(8, 2\)"),
                         ((np.zeros(16), None), r"shape \(16,\) is wrong"),
                         ((np.array([["a", "b"]] * 8), None), "numeric"),
                         ("nope", r"predict\(\) must return \(actions, state\)")]:
        policy.bad = bad
        with pytest.raises(ValueError, match=rf"robot_policy \(Recording\).*{message}"):
            runner(obs)
        assert runner.episode_start.all()  # a refused output starts nothing
    policy.bad = None
    assert runner(obs).shape == (8, 2) and not runner.episode_start.any()


# -- SB3 adapters -------------------------------------------------------------------------------
def test_sb3_refused_step_leaves_the_env_as_it_was() -> None:
    pytest.importorskip("stable_baselines3")
    from hunting_env.envs.sb3 import PredatorsSB3VecEnv

    env = PredatorsSB3VecEnv(2, seed=0, max_cycles=3, scenario="random")
    twin = PredatorsSB3VecEnv(2, seed=0, max_cycles=3, scenario="random")
    env.reset()
    twin.reset()
    good = np.full((8, 2), 0.5, np.float32)
    for _ in range(4):  # crosses an episode end (same-step autoreset)
        with pytest.raises(ValueError, match="NaN"):
            env.step(np.full((8, 2), np.nan, np.float32))
        assert_same_sim(env.batch.sim, twin.batch.sim)
        obs, rew, done, infos = env.step(good)
        ref = twin.step(good)
        np.testing.assert_equal((obs, rew, done), ref[:3])
        for a, b in zip(infos, ref[3], strict=True):
            a.get("episode", {}).pop("t", None)  # wall-clock time
            b.get("episode", {}).pop("t", None)
            np.testing.assert_equal(a, b)
