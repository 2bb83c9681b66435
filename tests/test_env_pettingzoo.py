"""The PettingZoo env ``hunting_v2``: API conformance, thin-view equality with the core,
determinism, episode ends, the paper controller through the action interface, pickling and
rendering."""

from __future__ import annotations

import functools
import pickle
import types
import warnings

import cloudpickle
import numpy as np
import pytest
from gymnasium.spaces import Box
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test

from hunting_env import hunting_v2
from hunting_env.core.config import make_config
from hunting_env.core.guidance import guidance_step
from hunting_env.core.observe import decode_obs, obs_size, prey_obs_layout, robot_obs_layout
from hunting_env.core.rewards import PREY_TERMS, ROBOT_TERMS
from hunting_env.core.rollout import run_scripted
from hunting_env.core.sim import velocity_to_action
from hunting_env.core.state import GuidanceMemory
from hunting_env.envs.bounds import OBS_POSITION_LIMIT
from hunting_env.envs.infos import MODE_EXTERNAL, NOT_HAPPENED, EpisodeInfo, check_flat
from hunting_env.envs.pettingzoo import HuntingEnv

# The observation bounds are finite, so PettingZoo's checkers have nothing to say about them;
# any warning but these means the env broke a convention.
ALLOWED_WARNINGS = (
    "We recommend agents to be named in the format",  # "prey" has no _<number> suffix
    # PettingZoo's API test resets with options={"options": 1}: the env names the unknown key
    # and ignores it (a start key it would use; hunting_env.core.starts)
    "options got an unexpected key 'options'; allowed: ['obstacles'",
)
HETEROGENEOUS = (  # with prey="agent" the prey's observation differs from the robots'
    "Agents have different observation space sizes",
    "Observations are different shapes",
)

VARIANTS = {
    "scripted": dict(prey="sinusoid"),
    "agent": dict(prey="agent", scenario="random", n_robots=5, n_obstacles=3),
}


class ConstantPrey:
    """A frozen 'learned' prey with SB3's predict(): always the same action; records calls."""

    def __init__(self, action: tuple[float, float] = (0.5, 0.5)) -> None:
        self.action = np.asarray(action, dtype=np.float32)
        self.calls: list[tuple[np.ndarray, np.ndarray]] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.calls.append((np.array(observation), np.array(episode_start)))
        return np.tile(self.action, (len(observation), 1)), state


def _check_warnings(record: list[warnings.WarningMessage], heterogeneous: bool = False) -> None:
    allowed = ALLOWED_WARNINGS + (HETEROGENEOUS if heterogeneous else ())
    bad = [str(w.message) for w in record
           if not any(str(w.message).startswith(a) for a in allowed)]
    assert not bad, bad


def _random_actions(env: HuntingEnv, rng: np.random.Generator, scale: float = 1.2
                    ) -> dict[str, np.ndarray]:
    return {a: (scale * rng.uniform(-1, 1, 2)).astype(np.float32) for a in env.agents}


def _paper_controller(cfg):
    """A policy over observations only: the paper's controller (decode_obs → guidance_step)."""
    memory = GuidanceMemory.zeros((1, cfg.n_robots))
    alpha = np.asarray(cfg.alphas)[None]

    def act(obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        nonlocal memory
        rows = np.stack([obs[f"robot_{i}"] for i in range(cfg.n_robots)])[None]
        cmd, memory = guidance_step(decode_obs(rows, cfg), memory, alpha, cfg)
        acts = velocity_to_action(cmd, cfg.robot_speed)[0]
        return {f"robot_{i}": acts[i] for i in range(cfg.n_robots)}

    return act


# -- PettingZoo's own conformance tests ------------------------------------------------------
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_parallel_api(variant: str) -> None:
    env = hunting_v2.parallel_env(max_cycles=40, **VARIANTS[variant])
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        parallel_api_test(env, num_cycles=60)
    _check_warnings(record, heterogeneous=variant == "agent")
    assert env.max_cycles == 60  # parallel_api_test sets it; the env honours the assignment


def test_parallel_api_policy_prey() -> None:
    env = hunting_v2.parallel_env(max_cycles=30, prey=ConstantPrey())
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        parallel_api_test(env, num_cycles=30)
    _check_warnings(record)
    assert env.possible_agents == [f"robot_{i}" for i in range(4)]


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_aec_api(variant: str) -> None:
    env = hunting_v2.env(max_cycles=40, **VARIANTS[variant])
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        api_test(env, num_cycles=60)
    _check_warnings(record, heterogeneous=variant == "agent")


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_max_cycles(variant: str) -> None:
    kw = VARIANTS[variant]
    mod = types.SimpleNamespace(parallel_env=functools.partial(hunting_v2.parallel_env, **kw),
                                env=functools.partial(hunting_v2.env, **kw))
    max_cycles_test(mod)


def test_module_conventions() -> None:
    assert hunting_v2.parallel_env is HuntingEnv
    assert hunting_v2.metadata["name"] == "hunting_v2"
    assert hunting_v2.metadata["is_parallelizable"] is True
    assert set(hunting_v2.metadata["render_modes"]) == {"human", "rgb_array"}
    aec = hunting_v2.env(prey="agent")
    raw = hunting_v2.raw_env(prey="agent")
    assert isinstance(aec.unwrapped, HuntingEnv) and isinstance(raw.unwrapped, HuntingEnv)
    assert aec.possible_agents == raw.possible_agents == [f"robot_{i}" for i in range(4)] + [
        "prey"]
    env = hunting_v2.parallel_env(dt=0.05)
    assert env.metadata["render_fps"] == 20  # one frame per step of dt s


# -- spaces, observations, state -------------------------------------------------------------
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_spaces_and_observations_are_the_cores(variant: str) -> None:
    env = hunting_v2.parallel_env(**VARIANTS[variant])
    cfg = env.config
    n, k = cfg.n_robots, cfg.obs_obstacles
    obs, infos = env.reset(seed=3)
    for _ in range(2):
        for i in range(n):
            a = f"robot_{i}"
            space = env.observation_space(a)
            assert space is env.observation_space(a) and env.action_space(a) is env.action_space(a)
            assert isinstance(space, Box) and space.dtype == np.float32
            assert space.shape == (obs_size(robot_obs_layout(n, k)),)
            assert obs[a].dtype == np.float32 and space.contains(obs[a])
            np.testing.assert_array_equal(obs[a], env.sim.robot_obs[0, i])
        if "prey" in env.possible_agents:
            assert env.observation_space("prey").shape == (obs_size(prey_obs_layout(n, k)),)
            np.testing.assert_array_equal(obs["prey"], env.sim.prey_obs[0])
            assert env.observation_space("prey").contains(obs["prey"])
        for a in env.possible_agents:
            act = env.action_space(a)
            assert act.shape == (2,) and act.dtype == np.float32
            np.testing.assert_array_equal(act.low, -1.0)
            np.testing.assert_array_equal(act.high, 1.0)
        state = env.state()
        np.testing.assert_array_equal(
            state, np.concatenate((env.sim.robot_obs[0].ravel(), env.sim.prey_obs[0])))
        assert env.state_space.contains(state)
        obs, *_ = env.step(_random_actions(env, np.random.default_rng(0)))


def test_observation_bounds_are_finite_and_documented() -> None:
    env = hunting_v2.parallel_env(prey="agent", prey_speed=4.5)
    lay = robot_obs_layout(4, env.config.obs_obstacles)
    space = env.observation_space("robot_0")
    for agent in env.possible_agents:
        box = env.observation_space(agent)
        assert np.isfinite(box.low).all() and np.isfinite(box.high).all(), agent
    for name in ("self_speed", "self_in_formation", "formation_gaps"):
        np.testing.assert_array_equal(space.low[lay[name]], 0.0)
        np.testing.assert_array_equal(space.high[lay[name]], 1.0)
    np.testing.assert_array_equal(space.high[lay["prey_pos"]], OBS_POSITION_LIMIT)
    np.testing.assert_array_equal(space.low[lay["prey_pos"]], -OBS_POSITION_LIMIT)
    np.testing.assert_allclose(space.high[lay["prey_vel"]], 4.5 / 3.0)  # prey / robot speed
    assert np.isfinite(env.state_space.low).all() and np.isfinite(env.state_space.high).all()


def test_far_positions_are_clipped_keeping_their_bearing() -> None:
    far = (3e4, 1e4, 2.0)  # an obstacle 30 km away: beyond the 100·L = 1 km limit
    env = hunting_v2.parallel_env(prey="agent", scenario="paper", obstacles=(far,),
                                  obs_obstacles=1)
    lay = robot_obs_layout(4, 1)
    obs, _ = env.reset(seed=0)
    raw = env.sim.robot_obs[0, 0, lay["obstacles"]]  # the core's own, unclipped view
    got = obs["robot_0"][lay["obstacles"]]
    assert np.abs(raw[:2]).max() > OBS_POSITION_LIMIT
    assert np.abs(got[:2]).max() == pytest.approx(OBS_POSITION_LIMIT)
    assert np.arctan2(got[1], got[0]) == pytest.approx(np.arctan2(raw[1], raw[0]), abs=1e-6)
    np.testing.assert_array_equal(got[2:], raw[2:])  # radius and presence are in range
    for a, o in obs.items():
        assert env.observation_space(a).contains(o), a
        assert env.state_space.contains(env.state())
    near = lay["prey_pos"]  # features inside the limit are untouched
    np.testing.assert_array_equal(obs["robot_0"][near], env.sim.robot_obs[0, 0, near])


def test_compiled_clip_gives_the_values_of_the_numpy_clip() -> None:
    """``clipped`` (one compiled pass) is ``clip`` of a copy, bit for bit: values beyond the
    bounds, signed zeros at a zero bound, far pairs, inf and NaN (the slow path)."""
    from hunting_env.envs.bounds import ObservationBounds

    b = ObservationBounds(hunting_v2.parallel_env().config).robot
    rng = np.random.default_rng(0)
    d = b.low.size
    cases = [rng.uniform(-3, 3, (5, 4, d)), rng.uniform(-3, 3, (7, d)), np.zeros((0, d))]
    signed = rng.uniform(-3, 3, (3, d))
    signed[0] = -0.0  # at a 0 bound NumPy's maximum(-0.0, 0.0) gives the bound, 0.0
    cases.append(signed)
    for bad in (5e3, np.inf, -np.inf, np.nan):
        x = rng.uniform(-3, 3, (4, 4, d))
        x[2, 1, b.xs[0]] = bad
        cases.append(x)
    for x in cases:
        x = x.astype(np.float32)
        before = x.copy()
        got, want = b.clipped(x), b.clip(x.copy())
        np.testing.assert_array_equal(x, before)  # the input is not touched
        assert got.dtype == np.float32 and got.shape == x.shape
        assert got.tobytes() == want.tobytes()


def test_docstring_documents_every_observation_slice() -> None:
    doc = HuntingEnv.__doc__
    for section in ("## Description", "## Agents", "## Action Space", "## Observation Space",
                    "## Rewards", "## Episode End", "## Arguments", "## Version History"):
        assert section in doc
    for name in list(robot_obs_layout(4, 2)) + list(prey_obs_layout(4, 2)):
        assert f"`{name}`" in doc, name
    for term in ROBOT_TERMS + PREY_TERMS:
        assert f"``{term}``" in doc, term


def test_infos_carry_mode_and_reward_terms() -> None:
    env = hunting_v2.parallel_env(prey="agent")
    _, first = env.reset(seed=0)
    assert all(first[f"robot_{i}"]["mode"] == MODE_EXTERNAL for i in range(4))
    _, rewards, _, _, infos = env.step(_random_actions(env, np.random.default_rng(1)))
    for a in env.possible_agents:
        terms = {k: v for k, v in infos[a].items() if k.startswith("reward_")}
        assert set(terms) == {f"reward_{t}" for t in (PREY_TERMS if a == "prey" else ROBOT_TERMS)}
        assert rewards[a] == pytest.approx(sum(terms.values()), abs=1e-12)
        assert list(infos[a]) == list(first[a])  # the same keys from reset on
        check_flat(infos[a], a)
        assert infos[a]["last_episode_length"] == 0  # no episode has ended yet
    assert infos["robot_0"]["mode"] == MODE_EXTERNAL  # driven by actions
    assert infos["prey"]["reward_survive"] == env.config.reward_time


# -- determinism and seeding -----------------------------------------------------------------
def _rollout(env: HuntingEnv, seed: int, steps: int, action_seed: int = 7) -> list:
    rng = np.random.default_rng(action_seed)
    for a in env.possible_agents:
        env.action_space(a).seed(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        if not env.agents:
            break
        out.append(env.step(_random_actions(env, rng))[:4])
    return out


def _same(a, b) -> bool:
    try:
        np.testing.assert_equal(a, b)
    except AssertionError:
        return False
    return True


def test_same_seed_same_rollout_many_steps() -> None:
    kw = dict(prey="agent", scenario="random", n_robots=5, n_obstacles=3, max_cycles=300)
    a = _rollout(hunting_v2.parallel_env(**kw), seed=11, steps=150)
    b = _rollout(hunting_v2.parallel_env(**kw), seed=11, steps=150)
    assert len(a) == len(b) == 151  # 150 steps happened: the comparison covers all of them
    for x, y in zip(a, b, strict=True):
        np.testing.assert_equal(x, y)
    c = _rollout(hunting_v2.parallel_env(**kw), seed=12, steps=150)
    assert not _same(a[0], c[0])  # another random scenario
    assert not _same(a[-1], c[-1])


def test_scripted_prey_rollouts_are_deterministic() -> None:
    kw = dict(prey="apollonius", scenario="random", n_robots=4, max_cycles=120)
    a = _rollout(hunting_v2.parallel_env(**kw), seed=5, steps=120)
    b = _rollout(hunting_v2.parallel_env(**kw), seed=5, steps=120)
    assert len(a) == 121
    np.testing.assert_equal(a, b)


def test_reset_without_seed_continues_the_generator() -> None:
    kw = dict(scenario="random", n_robots=4)
    e1, e2 = hunting_v2.parallel_env(**kw), hunting_v2.parallel_env(**kw)
    first, _ = e1.reset(seed=21)
    second, _ = e1.reset()
    e2.reset(seed=21)
    again, _ = e2.reset()
    np.testing.assert_equal(second, again)
    assert not _same(first, second)
    assert e1.np_random is e1.sim.rngs[0]


# -- the paper controller through the action interface ---------------------------------------
def test_paper_controller_through_actions_reproduces_the_core() -> None:
    cfg = make_config(max_cycles=400)
    traj = run_scripted(cfg, seed=0)
    env = hunting_v2.parallel_env(cfg)
    policy = _paper_controller(cfg)
    obs, _ = env.reset(seed=0)
    t = 0
    while env.agents:
        obs, rewards, term, trunc, infos = env.step(policy(obs))
        t += 1
        np.testing.assert_array_equal(env.sim.state.robot_pos[0], traj.robot_pos[t])
        np.testing.assert_array_equal(env.sim.state.prey_pos[0], traj.prey_pos[t])
    assert traj.metrics["enclosed"]
    assert t == len(traj) - 1  # the episode ended at the step the core's own run ended
    assert all(term.values()) and not any(trunc.values())
    expected = EpisodeInfo(cfg).flat(traj.metrics, t)
    for a in env.possible_agents:
        assert {k: infos[a][k] for k in expected} == expected
        assert infos[a]["reward_enclose"] == cfg.reward_enclose
    # v2: enclosure needs the guards (robots within the band), not every robot in formation
    in_form = [infos[f"robot_{i}"]["in_formation"] for i in range(cfg.n_robots)]
    assert in_form == env.sim.state.in_formation[0].astype(int).tolist() and sum(in_form) >= 3
    np.testing.assert_equal(env.episode_metrics(), traj.metrics)  # the rich (NaN) form
    assert env.agents == []
    assert infos["robot_0"]["last_episode_time_to_enclose"] == pytest.approx(
        traj.metrics["time_to_enclose"])
    assert infos["robot_0"]["last_episode_time_to_enclose_valid"] == 1
    assert infos["robot_0"]["last_episode_length"] == t
    _, again = env.reset(seed=0)  # a reset repeats the ended episode's metrics
    assert {k: again["robot_0"][k] for k in expected} == expected


def test_truncation_at_max_cycles() -> None:
    env = hunting_v2.parallel_env(max_cycles=7, prey="agent")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for step in range(1, 8):
        _, _, term, trunc, infos = env.step(_random_actions(env, rng))
        assert set(term) == set(trunc) == set(env.possible_agents)
        assert not any(term.values())
        assert all(trunc.values()) == (step == 7) and any(trunc.values()) == (step == 7)
        assert all((i["last_episode_length"] == 7) == (step == 7) for i in infos.values())
    assert env.agents == []
    assert infos["prey"]["last_episode_enclosed"] == 0
    assert infos["prey"]["last_episode_time_to_enclose"] == NOT_HAPPENED
    assert infos["prey"]["last_episode_time_to_enclose_valid"] == 0
    assert infos["prey"]["last_episode_path_length"] > 0


def test_contact_capture_terminates_at_first_contact() -> None:
    env = hunting_v2.parallel_env(capture="contact", prey="agent")
    cfg = env.config
    obs, _ = env.reset(seed=0)
    lay = robot_obs_layout(cfg.n_robots, cfg.obs_obstacles)
    reach = cfg.robot_radius + cfg.prey_radius
    steps = 0
    while env.agents:
        # every robot heads straight at the prey; the prey keeps straight on at full speed
        acts = {a: obs[a][lay["prey_pos"]] / np.linalg.norm(obs[a][lay["prey_pos"]])
                for a in env.agents if a != "prey"}
        acts["prey"] = np.array([1.0, 0.0], np.float32)
        obs, rewards, term, trunc, infos = env.step(acts)
        steps += 1
        s = env.sim.state
        dist = np.linalg.norm(s.robot_pos[0] - s.prey_pos[0], axis=1)
        # contact is found on the paths swept within the step, at its exact time
        t_contact = env.sim.metrics.time_to_contact[0]
        assert all(term.values()) == bool(np.isfinite(t_contact)), steps
        assert not (dist <= reach).any() or np.isfinite(t_contact)
    assert steps < cfg.max_cycles and not any(trunc.values())
    assert s.time[0] - cfg.dt < t_contact <= s.time[0]
    capture = [infos[f"robot_{i}"]["reward_capture"] for i in range(cfg.n_robots)]
    assert set(capture) <= {0.0, cfg.reward_capture} and cfg.reward_capture in capture
    assert infos["prey"]["reward_captured"] == -cfg.reward_capture
    assert infos["prey"]["last_episode_captured"] == 1
    assert infos["prey"]["last_episode_time_to_contact"] == t_contact  # within the last step


def test_aec_matches_parallel() -> None:
    kw = dict(prey="agent", scenario="random", n_robots=3, max_cycles=25)
    par, aec = hunting_v2.parallel_env(**kw), hunting_v2.env(**kw)
    par.reset(seed=4)
    aec.reset(seed=4)
    rng = np.random.default_rng(0)
    steps = 0
    while par.agents:
        acts = _random_actions(par, rng)
        obs, rewards, term, trunc, _ = par.step(acts)
        steps += 1
        for _ in range(len(acts)):
            agent = aec.agent_selection
            aec.step(acts[agent])
        for a in acts:
            np.testing.assert_array_equal(aec.observe(a), obs[a])
            assert aec.rewards[a] == rewards[a]
            assert aec.truncations[a] == trunc[a] and aec.terminations[a] == term[a]
    assert steps == 25


# -- prey as a frozen policy -----------------------------------------------------------------
def test_policy_prey_equals_agent_prey_with_the_same_actions() -> None:
    policy = ConstantPrey((0.3, 0.8))
    kw = dict(scenario="random", n_robots=4, max_cycles=40)
    with_policy = hunting_v2.parallel_env(prey=policy, **kw)
    as_agent = hunting_v2.parallel_env(prey="agent", **kw)
    o1, _ = with_policy.reset(seed=2)
    as_agent.reset(seed=2)
    rng = np.random.default_rng(3)
    for _ in range(40):
        acts = _random_actions(with_policy, rng)
        o1, r1, *_ = with_policy.step(acts)
        o2, r2, *_ = as_agent.step({**acts, "prey": policy.action})
        for a in acts:
            np.testing.assert_array_equal(o1[a], o2[a])
            assert r1[a] == r2[a]
    assert len(policy.calls) == 40
    assert policy.calls[0][1].tolist() == [True]  # episode_start on the first call only
    assert all(c[1].tolist() == [False] for c in policy.calls[1:])
    assert policy.calls[0][0].shape == (1, with_policy.sim.prey_obs.shape[1])
    with_policy.reset(seed=2)
    with_policy.step(_random_actions(with_policy, rng))
    assert policy.calls[-1][1].tolist() == [True]  # a new episode restarts the policy


def test_scripted_prey_name_goes_into_the_config() -> None:
    env = hunting_v2.parallel_env(prey="gap")
    assert env.config.prey == "gap" and env.prey_control == "scripted"
    assert "prey" not in env.possible_agents


# -- pickling --------------------------------------------------------------------------------
@pytest.mark.parametrize("dumps", [pickle.dumps, cloudpickle.dumps], ids=["pickle", "cloudpickle"])
def test_pickle_round_trip_steps_identically(dumps) -> None:
    env = hunting_v2.parallel_env(prey="agent", scenario="random", n_robots=4, max_cycles=80)
    rng = np.random.default_rng(0)
    env.reset(seed=9)
    for _ in range(10):
        env.step(_random_actions(env, rng))
    copy = pickle.loads(dumps(env))
    assert copy is not env and copy.agents == env.agents
    for _ in range(40):
        acts = _random_actions(env, rng)
        np.testing.assert_equal(copy.step(acts), env.step(acts))
    # the generator travels too: the next random scenario is the same
    np.testing.assert_equal(copy.reset(), env.reset())


# -- rendering -------------------------------------------------------------------------------
def test_render_rgb_array_frames_follow_the_state() -> None:
    env = hunting_v2.parallel_env(render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert isinstance(first, np.ndarray) and first.dtype == np.uint8
    assert first.shape == (700, 700, 3)
    rng = np.random.default_rng(0)
    for _ in range(15):
        env.step({a: np.array([1.0, 0.0], np.float32) for a in env.agents})
    later = env.render()
    assert later.shape == first.shape and not np.array_equal(first, later)
    np.testing.assert_array_equal(env.render(), later)  # same state, same frame
    copy = pickle.loads(pickle.dumps(env))  # a renderer does not stop the env pickling
    np.testing.assert_array_equal(copy.render(), later)
    env.step(_random_actions(env, rng))
    env.close()


def test_render_without_mode_returns_none() -> None:
    env = hunting_v2.parallel_env()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_render_human_headless_window(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pygame")  # the [render] extra; rgb_array needs no pygame
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = hunting_v2.parallel_env(render_mode="human", max_cycles=3)
    env.reset(seed=0)
    while env.agents:
        env.step({a: np.zeros(2, np.float32) for a in env.agents})
    assert env.render() is None  # human mode shows the frame instead of returning it
    env.close()


def test_render_human_without_display_raises_clearly(monkeypatch: pytest.MonkeyPatch) -> None:
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(var, raising=False)
    env = hunting_v2.parallel_env(render_mode="human")
    with pytest.raises(RuntimeError, match="display"):
        env.reset(seed=0)


def test_v1_resolves_to_a_deprecation_naming_v2() -> None:
    """The v1 names still resolve and say which version replaced them: ``hunting_v1`` (as
    PettingZoo does) and the ``-v1`` Gymnasium ids (as Gymnasium does)."""
    import gymnasium as gym
    from pettingzoo.utils.deprecated_module import DeprecatedEnv

    import hunting_env

    with pytest.raises(DeprecatedEnv, match="hunting_v2"):
        hunting_env.hunting_v1.parallel_env()
    for name in ("PreyEscape", "Predators"):
        with pytest.raises(gym.error.DeprecatedEnv, match=f"hunting_env/{name}-v2"):
            gym.make(f"hunting_env/{name}-v1")
