"""The infos contract of every view: flat, numeric, finite, the same keys from reset on, no
reserved keys; episode metrics derived generically from ``Metrics.summary()`` (a new metric
flows through without edits)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import hunting_env  # noqa: F401  (registers the ids)
from hunting_env import hunting_v2
from hunting_env.core.config import make_config
from hunting_env.core.state import Metrics
from hunting_env.envs.infos import LENGTH_KEY, NOT_HAPPENED, EpisodeInfo, check_flat


def test_summary_rules() -> None:
    info = EpisodeInfo(make_config(n_robots=3, scenario="random", n_obstacles=0))
    fresh = info.initial
    assert fresh[LENGTH_KEY] == 0
    assert fresh["last_episode_enclosed"] == 0 and isinstance(fresh["last_episode_enclosed"], int)
    assert [k for k in fresh if k.startswith("last_episode_time_to_l0_")] == [
        "last_episode_time_to_l0_0", "last_episode_time_to_l0_0_valid",
        "last_episode_time_to_l0_1", "last_episode_time_to_l0_1_valid",
        "last_episode_time_to_l0_2", "last_episode_time_to_l0_2_valid"]
    # NaN / inf in a fresh episode ("not happened") → the sentinel and a flag
    assert fresh["last_episode_time_to_enclose"] == NOT_HAPPENED
    assert fresh["last_episode_time_to_enclose_valid"] == 0
    assert fresh["last_episode_min_obstacle_clearance_valid"] == 0  # no obstacles at all
    assert "last_episode_path_length_valid" not in fresh  # always a real value
    check_flat(fresh)
    summary = {**Metrics.fresh(1, 3, 0).summary(0), "time_to_enclose": 4.5, "enclosed": True}
    flat = info.flat(summary, length=45)
    assert flat["last_episode_time_to_enclose"] == 4.5
    assert flat["last_episode_time_to_enclose_valid"] == 1 and flat["last_episode_enclosed"] == 1
    assert list(flat) == list(fresh) == list(info.keys)
    with pytest.raises(ValueError, match="changed its keys"):
        info.flat({**summary, "surprise": 1.0}, 3)


def test_a_new_metric_flows_through_every_view(monkeypatch: pytest.MonkeyPatch) -> None:
    original = Metrics.summary

    def summary(self, b: int = 0):  # what another engineer adds to Metrics.summary()
        out = original(self, b)
        t = float(self.time_to_contact[b])
        return {**out, "new_flag": bool(np.isfinite(t)), "new_time": t,
                "new_per_robot": [1.5] * self.path_length.shape[1],
                "new_group": {"a": 2, "b": math.inf}}

    monkeypatch.setattr(Metrics, "summary", summary)
    new = {"last_episode_new_flag", "last_episode_new_time", "last_episode_new_time_valid",
           "last_episode_new_per_robot_0", "last_episode_new_per_robot_3",
           "last_episode_new_group_a", "last_episode_new_group_b",
           "last_episode_new_group_b_valid"}
    env = hunting_v2.parallel_env(max_cycles=3, capture="contact")
    _, infos = env.reset(seed=0)
    assert new <= set(infos["robot_0"])
    while env.agents:
        *_, infos = env.step({a: np.zeros(2) for a in env.agents})
    check_flat(infos["robot_0"])
    assert infos["robot_0"]["last_episode_new_group_b"] == NOT_HAPPENED
    single = gym.make("hunting_env/Predators-v2", max_cycles=3)
    _, info = single.reset(seed=0)
    assert new <= set(info)
    vec = gym.make_vec("hunting_env/PreyEscape-v2", num_envs=2,
                       vectorization_mode="vector_entry_point", max_cycles=3)
    _, vinfo = vec.reset(seed=0)
    assert new <= set(vinfo) and {f"_{k}" for k in new} <= set(vinfo)


def test_a_non_numeric_metric_is_refused_clearly(monkeypatch: pytest.MonkeyPatch) -> None:
    original = Metrics.summary
    monkeypatch.setattr(Metrics, "summary", lambda self, b=0: {**original(self, b), "who": "x"})
    with pytest.raises(TypeError, match="metric 'last_episode_who' = 'x'.*cannot be an info"):
        hunting_v2.parallel_env()


@pytest.mark.parametrize("env_id", ["hunting_env/PreyEscape-v2", "hunting_env/Predators-v2"])
def test_gym_infos_keep_their_keys_and_types(env_id: str) -> None:
    env = gym.make(env_id, max_cycles=4, scenario="random")
    _, first = env.reset(seed=0)
    check_flat(first)
    for t in range(9):
        *_, term, trunc, info = env.step(env.action_space.sample())
        check_flat(info, f"step {t}")
        assert list(info) == list(first)
        assert all(type(info[k]) is type(first[k]) for k in info)  # int stays int
        if term or trunc:
            _, again = env.reset()
            assert list(again) == list(first)


@pytest.mark.parametrize("n_robots,n_obstacles", [(1, 0), (3, 0), (4, 2)])
def test_the_fast_flattening_equals_the_general_rules(n_robots: int, n_obstacles: int) -> None:
    """``EpisodeInfo.flat`` reads plain summaries by a precomputed plan; it must give what the
    general rules give (keys, order, values and types) on any values, and hand anything not
    shaped like the fresh summary to the general rules."""
    cfg = make_config(n_robots=n_robots, scenario="random", n_obstacles=n_obstacles,
                      capture="contact" if n_robots < 3 else "enclosure")  # enclosure: N ≥ 3
    info = EpisodeInfo(cfg)
    fresh = Metrics.fresh(1, n_robots, cfg.n_obstacles_total).summary(0)
    rng = np.random.default_rng(0)
    specials = (math.nan, math.inf, -math.inf, 0.0, -0.0, 1e300)

    def value(v: object) -> object:
        if isinstance(v, bool):
            return bool(rng.integers(2))
        if isinstance(v, int):
            return int(rng.integers(-5, 50))
        pick = rng.integers(len(specials) + 1)
        return float(rng.normal()) if pick == len(specials) else specials[pick]

    for _ in range(300):
        summary = {k: [value(x) for x in v] if isinstance(v, list) else value(v)
                   for k, v in fresh.items()}
        plain = info._plain_values(summary)
        assert plain is not None
        fast, general = info._entries(plain), info._entries(info._values(summary))
        assert list(fast) == list(general)
        assert all(type(fast[k]) is type(general[k]) and (fast[k] == general[k])
                   for k in general)
        assert info.flat(summary, 7) == {**general, LENGTH_KEY: 7}
    # not the fresh shape: NumPy values, a tuple, a longer list → the general rules
    odd = {**fresh, "min_separation": np.float64(2.5)}
    assert info._plain_values(odd) is None
    assert info.flat(odd, 1)["last_episode_min_separation"] == 2.5
    assert info._plain_values({**fresh, "time_to_l0": tuple(fresh["time_to_l0"])}) is None
    longer = {**fresh, "time_to_l0": [*fresh["time_to_l0"], 1.0]}
    assert info._plain_values(longer) is None
    with pytest.raises(ValueError, match="changed its keys"):
        info.flat(longer, 1)
    missing = dict(fresh)
    del missing["captured"]
    assert info._plain_values(missing) is None
    with pytest.raises(ValueError, match="changed its keys"):
        info.flat(missing, 1)


def test_robot_wall_contacts_are_episode_infos() -> None:
    """``wall_collisions`` / ``time_to_wall_collision`` (robot–wall onsets, issue 22) reach
    every agent's infos like the prey's wall contacts: 0 and NOT_HAPPENED with a 0 flag before
    any episode ended; after an episode in which robot_0 drove from (3, 0) into the wall
    x_max = 5 and stayed pressed into it, 1 onset at (5 − 3 − d) / v with a 1 flag."""
    env = hunting_v2.parallel_env(n_robots=3, scenario="random", n_obstacles=0,
                                  capture="contact", arena=(-5.0, -5.0, 5.0, 5.0), dt=0.5,
                                  max_cycles=3)
    _, infos = env.reset(seed=0, options={
        "robot_pos": [[3.0, 0.0], [-3.0, 3.0], [0.0, 3.0]], "robot_heading": [0.0, 0.0, 0.0],
        "prey_pos": [0.0, -2.0], "prey_heading": math.pi})
    first = infos["robot_0"]
    assert first["last_episode_wall_collisions"] == 0
    assert type(first["last_episode_wall_collisions"]) is int
    assert first["last_episode_time_to_wall_collision"] == NOT_HAPPENED
    assert first["last_episode_time_to_wall_collision_valid"] == 0
    while env.agents:
        *_, infos = env.step({a: np.array([1.0, 0.0]) if a == "robot_0" else np.zeros(2)
                              for a in env.agents})
    cfg = env.config
    for agent_info in infos.values():
        check_flat(agent_info)
        assert list(agent_info) == list(first)
        assert agent_info["last_episode_wall_collisions"] == 1
        assert agent_info["last_episode_obstacle_collisions"] == 0
        assert agent_info["last_episode_time_to_wall_collision"] == pytest.approx(
            (2.0 - cfg.robot_radius) / cfg.robot_speed, abs=1e-12)
        assert agent_info["last_episode_time_to_wall_collision_valid"] == 1
