"""Starts you can set: ``reset(seed=…, options={...})`` in every view (PettingZoo parallel and
AEC, Gymnasium single and vector, SB3, the batch env, the core), one implementation
(``hunting_env.core.starts`` + ``scenarios.initial_state``).

Each view's first observation is the given start's; per-world starts in the vector, SB3 and
batch views; a seed with a start is deterministic; every refusal names the entry and leaves the
env exactly as it was (a clean twin's next reset equals it). Also the validate-then-mutate class
of the reset/seed paths: per-world seed lists checked whole, ``options`` not a dict refused."""

from __future__ import annotations

import copy
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from test_env_refusals import assert_same_sim

from hunting_env import hunting_v2
from hunting_env.core.config import make_config
from hunting_env.core.geometry import rotate, unit, wrap_angle
from hunting_env.core.observe import decode_obs
from hunting_env.core.sim import HuntingSim
from hunting_env.core.starts import START_KEYS, StartOptions
from hunting_env.envs.batch import HuntingBatchEnv
from hunting_env.envs.gym import PredatorsEnv, PreyEscapeEnv
from hunting_env.envs.gym_vector import PredatorsVectorEnv, PreyEscapeVectorEnv
from hunting_env.envs.sb3 import PredatorsSB3VecEnv, PreySB3VecEnv

ROBOTS = np.array([[-6.0, 0.5], [5.0, 4.0], [1.0, -7.0], [8.0, -2.0]])
START = {"robot_pos": ROBOTS, "robot_heading": [0.1, -2.0, 3.0, 1.5],
         "robot_speed": [0.0, 1.0, 3.0, 2.5], "prey_pos": [0.5, -0.25], "prey_heading": 2.0,
         "prey_speed": 1.5, "obstacles": [[3.0, -3.5, 0.6]]}
"""A full start for the default config (4 robots, 2 random obstacle slots)."""


def _expected_views(start: dict, cfg) -> dict[str, np.ndarray]:
    """Every robot's senses (SI, egocentric) of a full start, computed here from its fields."""
    pos, heading = np.asarray(start["robot_pos"], float), np.asarray(start["robot_heading"])
    prey = np.asarray(start["prey_pos"], float)
    prey_vel = start["prey_speed"] * unit(np.array(start["prey_heading"]))
    return {"speed": np.asarray(start["robot_speed"], float),
            "prey_rel": rotate(prey - pos, -heading),
            "prey_vel": rotate(np.broadcast_to(prey_vel, pos.shape), -heading)}


def _assert_views(obs: np.ndarray, start: dict, cfg) -> None:
    """Robot observations (N, D) float32 decode to the start's senses (float32 precision)."""
    view, want = decode_obs(obs, cfg), _expected_views(start, cfg)
    for name, value in want.items():
        np.testing.assert_allclose(getattr(view, name), value, rtol=1e-5, atol=1e-5,
                                   err_msg=name)


def _assert_state(state, b: int, start: dict) -> None:
    """World ``b`` of a state holds the start exactly (headings wrapped)."""
    np.testing.assert_array_equal(state.robot_pos[b], start["robot_pos"])
    np.testing.assert_array_equal(state.prey_pos[b], start["prey_pos"])
    np.testing.assert_array_equal(state.robot_speed[b], start["robot_speed"])
    assert state.prey_speed[b] == start["prey_speed"]
    np.testing.assert_array_equal(state.robot_heading[b], wrap_angle(
        np.asarray(start["robot_heading"])))
    assert state.prey_heading[b] == state.prey_heading0[b] == wrap_angle(start["prey_heading"])
    k = len(start["obstacles"])
    obs = np.concatenate((state.obstacle_pos[b], state.obstacle_radius[b][:, None]), axis=1)
    np.testing.assert_array_equal(obs[:k], start["obstacles"])
    assert (state.obstacle_radius[b, k:] == 0).all()  # the other slots are empty


def _shifted(start: dict, dx: float) -> dict:
    """The start moved by (dx, 0) m."""
    out = dict(start)
    out["robot_pos"] = np.asarray(start["robot_pos"]) + [dx, 0.0]
    out["prey_pos"] = np.asarray(start["prey_pos"]) + [dx, 0.0]
    out["obstacles"] = np.asarray(start["obstacles"]) + [dx, 0.0, 0.0]
    return out


def _batched(starts: list[dict]) -> dict[str, np.ndarray]:
    return {k: np.stack([np.asarray(s[k], float) for s in starts]) for k in START_KEYS}


# -- every view takes a start --------------------------------------------------------------------
def test_parallel_env_first_observation_is_the_start() -> None:
    env = hunting_v2.parallel_env(prey="agent")
    obs, infos = env.reset(seed=3, options=START)
    _assert_state(env.sim.state, 0, START)
    _assert_views(np.stack([obs[f"robot_{i}"] for i in range(4)]), START, env.config)
    assert env.sim.state.steps[0] == 0 and env.agents == env.possible_agents
    env.step({a: np.zeros(2) for a in env.agents})  # it runs from there


def test_aec_env_passes_the_start_through() -> None:
    env = hunting_v2.env()
    env.reset(seed=3, options=START)
    _assert_state(env.unwrapped.sim.state, 0, START)
    _assert_views(np.stack([env.observe(f"robot_{i}") for i in range(4)]), START,
                  env.unwrapped.config)


@pytest.mark.parametrize("env_id", ["hunting_env/Predators-v2", "hunting_env/PreyEscape-v2"])
def test_gym_single_envs_take_a_start_through_gym_make(env_id: str) -> None:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=4, options=START)
    batch = env.unwrapped.batch
    _assert_state(batch.sim.state, 0, START)
    if "Predators" in env_id:
        _assert_views(obs.reshape(4, -1), START, batch.cfg)
    else:  # the prey's view: each robot's position in the prey's frame
        rel = rotate(ROBOTS - START["prey_pos"], -START["prey_heading"])
        rel = rel / batch.cfg.obs_length_scale
        np.testing.assert_allclose(obs[1:21].reshape(4, 5)[:, :2], rel, rtol=1e-5, atol=1e-6)
        assert obs[0] == pytest.approx(START["prey_speed"] / batch.cfg.prey_speed)


@pytest.mark.parametrize("cls", [PredatorsVectorEnv, PreyEscapeVectorEnv])
def test_vector_env_takes_one_start_per_world(cls) -> None:
    starts = [_shifted(START, dx) for dx in (0.0, 1.0, -2.0)]
    vec = cls(3)
    vec.reset(seed=0, options=_batched(starts))
    for b, s in enumerate(starts):
        _assert_state(vec.batch.sim.state, b, s)
    if cls is PredatorsVectorEnv:
        obs, _ = vec.reset(seed=0, options=_batched(starts))
        for b, s in enumerate(starts):
            _assert_views(obs[b].reshape(4, -1), s, vec.cfg)


def test_vector_start_with_a_reset_mask_reads_only_the_reset_worlds() -> None:
    vec = PredatorsVectorEnv(3, autoreset_mode="Disabled")
    vec.reset(seed=0)
    before = vec.batch.sim.state.copy()
    starts = _batched([_shifted(START, dx) for dx in (0.0, 1.0, 2.0)])
    starts["robot_pos"][0] = np.nan  # world 0 is not reset: its row is neither read nor checked
    mask = np.array([False, True, True])
    vec.reset(options={**starts, "reset_mask": mask})
    state = vec.batch.sim.state
    for name in ("robot_pos", "prey_pos", "obstacle_radius", "robot_heading"):
        np.testing.assert_array_equal(getattr(state, name)[0], getattr(before, name)[0])
    _assert_state(state, 1, _shifted(START, 1.0))
    _assert_state(state, 2, _shifted(START, 2.0))


def test_sb3_vec_envs_take_one_dict_for_all_or_one_per_env() -> None:
    venv = PredatorsSB3VecEnv(2)  # 8 rows: 4 robots of 2 worlds
    venv.set_options(START)  # one dict for every row, as SB3 does
    obs = venv.reset()
    for b in range(2):
        _assert_state(venv.batch.sim.state, b, START)
    _assert_views(obs[:4], START, venv.cfg)
    assert venv._options == [{}] * 8  # used once, as SB3 does
    other = _shifted(START, 1.0)
    venv.set_options([START] * 4 + [other] * 4)  # per row: the rows of a world agree
    venv.reset()
    _assert_state(venv.batch.sim.state, 0, START)
    _assert_state(venv.batch.sim.state, 1, other)
    prey = PreySB3VecEnv(3)
    prey.set_options([START, {}, other])  # world 1 draws its start
    prey.seed(5)
    prey.reset()
    _assert_state(prey.batch.sim.state, 0, START)
    _assert_state(prey.batch.sim.state, 2, other)
    ref = HuntingSim(prey.cfg, 3)
    ref.reset(seed=5)
    np.testing.assert_array_equal(prey.batch.sim.state.robot_pos[1], ref.state.robot_pos[1])


def test_batch_env_takes_per_world_starts_and_a_mask() -> None:
    env = HuntingBatchEnv(num_envs=2)
    obs, _ = env.reset(seed=1, options=_batched([START, _shifted(START, -1.0)]))
    _assert_state(env.sim.state, 0, START)
    _assert_state(env.sim.state, 1, _shifted(START, -1.0))
    _assert_views(obs.robot[1], _shifted(START, -1.0), env.cfg)
    env.reset(mask=np.array([True, False]), options={"prey_pos": [[2.0, 2.0], [np.nan, 0]]})
    assert env.sim.state.prey_pos[0].tolist() == [2.0, 2.0]


def test_core_reset_takes_a_start_of_the_reset_worlds() -> None:
    sim = HuntingSim(make_config(), 3)
    sim.reset(seed=0)
    sim.reset(index=[2, 0], options={"prey_pos": [[1.0, 1.0], [-1.0, 2.0]]})
    assert sim.state.prey_pos.tolist()[0] == [-1.0, 2.0]
    assert sim.state.prey_pos.tolist()[2] == [1.0, 1.0]


# -- what follows from a start ---------------------------------------------------------------------
def test_a_seeded_start_is_deterministic_and_the_seed_draws_the_rest() -> None:
    cfg = make_config(scenario="random", n_obstacles=2)
    given = {"robot_pos": ROBOTS}
    a, b, plain = HuntingSim(cfg, 1), HuntingSim(cfg, 1), HuntingSim(cfg, 1)
    a.reset(seed=9, options={k: np.asarray(v)[None] for k, v in given.items()})
    b.reset(seed=9, options=StartOptions.single(given, cfg))
    plain.reset(seed=9)
    assert_same_sim(a, b)
    # what was not given is the seed's draw; the same draws were consumed
    assert a.state.prey_heading[0] == plain.state.prey_heading[0]
    np.testing.assert_array_equal(a.state.prey_pos, plain.state.prey_pos)
    assert a.rngs[0].bit_generator.state == plain.rngs[0].bit_generator.state
    # robot headings not given face the prey; speeds are the config's top speeds
    los = np.arctan2(*(a.state.prey_pos[0] - ROBOTS).T[::-1])
    np.testing.assert_allclose(a.state.robot_heading[0], los, atol=1e-15)
    assert (a.state.robot_speed == cfg.robot_speed).all()
    # random obstacles are placed against the given robots: clear of every body
    for k in np.flatnonzero(a.state.obstacle_radius[0] > 0):
        gap = np.hypot(*(ROBOTS - a.state.obstacle_pos[0, k]).T) - a.state.obstacle_radius[0, k]
        assert (gap > cfg.robot_radius).all()
    a.step()
    b.step()
    assert_same_sim(a, b)


def test_the_formation_latch_and_ranges_follow_the_given_start() -> None:
    cfg = make_config(n_obstacles=0)
    l0 = cfg.formation_radius
    ring = 0.99 * l0 * unit(np.arange(4) * np.pi / 2)
    ring[3] *= 3.0  # robot 3 is outside l0
    env = hunting_v2.parallel_env(n_obstacles=0)
    obs, infos = env.reset(seed=0, options={"robot_pos": ring, "prey_pos": [0.0, 0.0]})
    assert env.sim.state.in_formation[0].tolist() == [True, True, True, False]
    assert [infos[f"robot_{i}"]["in_formation"] for i in range(4)] == [1, 1, 1, 0]
    np.testing.assert_allclose(env.sim._range[0], np.hypot(*ring.T))
    assert decode_obs(obs["robot_0"], cfg).in_formation


def test_chase_robots_are_drawn_behind_a_given_prey_heading() -> None:
    cfg = make_config(scenario="chase")
    sim = HuntingSim(cfg, 1)
    for heading in (0.0, 2.5, -1.0):
        sim.reset(seed=3, options={"prey_heading": [heading]})
        assert sim.state.prey_heading[0] == heading
        rel = sim.state.robot_pos[0] - sim.state.prey_pos[0]
        behind = wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - (heading + math.pi))
        assert (np.abs(behind) <= math.pi / 4 + 1e-9).all()


def test_given_obstacles_replace_the_scenarios_and_fill_slots_in_order() -> None:
    env = hunting_v2.parallel_env(n_obstacles=3, obstacles=[(30.0, 30.0, 1.0)])
    env.reset(seed=2, options={"obstacles": [[4.0, 4.0, 1.0], [0.0, 0.0, 0.0]]})
    state = env.sim.state
    assert state.obstacle_radius[0].tolist() == [1.0, 0.0, 0.0, 0.0]  # the fixed one too
    assert state.obstacle_pos[0, 0].tolist() == [4.0, 4.0]
    env.reset(seed=2)  # without options the scenario's obstacles come back
    assert state is not env.sim.state and env.sim.state.obstacle_radius[0, 3] == 1.0


def test_the_paper_scenario_takes_a_start_too() -> None:
    env = hunting_v2.parallel_env(scenario="paper")
    env.reset(options={"prey_pos": [10.0, 12.0], "prey_heading": 1.0})
    assert env.sim.state.prey_pos[0].tolist() == [10.0, 12.0]
    np.testing.assert_array_equal(env.sim.state.robot_pos[0], [[0, 0], [0, 24], [12, 0], [12, 24]])


# -- refusals --------------------------------------------------------------------------------------
ARENA = dict(arena=(-20.0, -20.0, 20.0, 20.0), n_obstacles=1, obstacles=[(0.0, 9.0, 1.0)])
REFUSALS = {  # name: (options, error, message) for the ARENA config (4 robots, 2 slots)
    "unknown key": ({"robot_position": ROBOTS}, TypeError,
                    r"options got an unexpected key 'robot_position'; allowed: \['obstacles', "),
    "not a dict": ("x", TypeError, r"options='x' is invalid: allowed None or a dict"),
    "list of pairs": ([("prey_pos", [0, 0])], TypeError, r"options=\[.*allowed None or a dict"),
    "wrong shape": ({"robot_pos": ROBOTS[:3]}, ValueError,
                    r"options\['robot_pos'\] has shape \(3, 2\): allowed a numeric array of "
                    r"shape \(4, 2\)"),
    "scalar for a vector": ({"prey_pos": 1.0}, ValueError, r"options\['prey_pos'\] has shape"),
    "nan": ({"robot_pos": np.where([[0, 0], [0, 0], [1, 0], [0, 0]], np.nan, ROBOTS)},
            ValueError, r"options\['robot_pos'\]\[2\]=\[nan, -7.0\] is invalid: allowed finite"),
    "inf": ({"prey_heading": np.inf}, ValueError, r"options\['prey_heading'\]=inf is invalid"),
    "string": ({"prey_pos": "0, 0"}, ValueError, r"options\['prey_pos'\]='0, 0' is invalid"),
    "strings": ({"prey_pos": ["0", "0"]}, ValueError, r"options\['prey_pos'\] is invalid: .*dtype"),
    "bool": ({"robot_speed": [True] * 4}, ValueError, r"options\['robot_speed'\] is invalid"),
    "ragged": ({"robot_pos": [[0, 0], [1]]}, ValueError, r"options\['robot_pos'\] .*ragged"),
    "too fast": ({"robot_speed": [0, 1, 3.5, 0]}, ValueError,
                 r"options\['robot_speed'\]\[2\]=3.5 is invalid: allowed a speed in "
                 r"\[0, robot_speed=3.0\] m/s"),
    "negative speed": ({"prey_speed": -0.1}, ValueError, r"options\['prey_speed'\]=-0.1"),
    "negative radius": ({"obstacles": [[5, 5, 1], [6, 6, -1]]}, ValueError,
                        r"options\['obstacles'\]\[1\]: radius -1.0 is invalid"),
    "too many obstacles": ({"obstacles": [[5, 5, 1]] * 3}, ValueError,
                           r"options\['obstacles'\] has 3 obstacles: allowed at most 2"),
    "robots overlap": ({"robot_pos": [[-6, 0.5], [5, 4], [5.3, 4.2], [8, -2]]}, ValueError,
                       r"options\['robot_pos'\]\[2\]: robot 2 overlaps robot 1 \(centres "
                       r"0.36\d* m apart"),
    "robot on the prey": ({"robot_pos": ROBOTS, "prey_pos": [5.2, 4.0]}, ValueError,
                          r"options\['robot_pos'\]\[1\]: robot 1 overlaps the prey"),
    "prey on a drawn robot": ({"prey_pos": "drawn robot 0"}, ValueError,
                              r"options\['prey_pos'\]: the prey overlaps robot 0 \(drawn by the "
                              r"scenario; give options\['robot_pos'\] too\)"),
    "robot in a fixed obstacle": ({"robot_pos": [[-6, 0.5], [0.5, 8.5], [1, -7], [8, -2]]},
                                  ValueError, r"options\['robot_pos'\]\[1\]: robot 1 overlaps "
                                  r"obstacle 1 \(a fixed obstacle of the config"),
    "prey in a given obstacle": ({"prey_pos": [0.0, 0.0], "obstacles": [[0.5, 0.5, 0.5]]},
                                 ValueError, r"options\['prey_pos'\]: the prey overlaps "
                                 r"obstacle 0 \("),
    "obstacle on a drawn robot": ({"obstacles": "on drawn robot 2"}, ValueError,
                                  r"options\['obstacles'\]\[0\]: obstacle 0 overlaps robot 2 "
                                  r"\(drawn by the scenario"),
    "robot outside the arena": ({"robot_pos": [[-6, 0.5], [5, 4], [1, -19.8], [8, -2]]},
                                ValueError, r"options\['robot_pos'\]\[2\]: robot 2 at \(1, "
                                r"-19.8\) m \(radius 0.3 m\) is outside arena=\(-20.0, -20.0, "
                                r"20.0, 20.0\): allowed x in \[-19.7, 19.7\]"),
    "prey outside the arena": ({"prey_pos": [25.0, 0.0]}, ValueError,
                               r"options\['prey_pos'\]: the prey at \(25, 0\) m"),
    "obstacle outside the arena": ({"obstacles": [[19.5, 0, 1]]}, ValueError,
                                   r"options\['obstacles'\]\[0\]: obstacle 0 \(19.5, 0, 1\) m "
                                   r"is not inside arena"),
}


def _resolve(options, sim: HuntingSim, world: int = 0):
    """REFUSALS entries that depend on the drawn start (a body placed on a drawn robot)."""
    if not isinstance(options, dict):
        return options
    out = dict(options)
    if out.get("prey_pos") == "drawn robot 0":
        out["prey_pos"] = sim.state.robot_pos[world, 0] + [0.1, 0.0]
    if out.get("obstacles") == "on drawn robot 2":
        out["obstacles"] = [[*(sim.state.robot_pos[world, 2] + [0.2, 0.0]), 0.5]]
    return out


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_parallel_refusals_name_the_entry_and_change_nothing(case: str) -> None:
    options, error, message = REFUSALS[case]
    env, twin = hunting_v2.parallel_env(**ARENA), hunting_v2.parallel_env(**ARENA)
    for e in (env, twin):
        e.reset(seed=4)
        e.step({a: np.full(2, 0.3) for a in e.agents})
    probe = HuntingSim(env.config, 1)
    probe.reset(seed=11)  # the draw of the refused reset's seed
    options = _resolve(options, probe)
    if case == "unknown key":  # PettingZoo's API test resets with an unknown key: a warning
        with pytest.warns(UserWarning, match=message):
            env.reset(seed=11, options=options)
        twin.reset(seed=11)
        assert_same_sim(env.sim, twin.sim)
        return
    with pytest.raises(error, match=message):
        env.reset(seed=11, options=options)
    assert_same_sim(env.sim, twin.sim)  # the refused reset changed nothing, generators included
    np.testing.assert_equal(env.step({a: np.full(2, 0.3) for a in env.agents}),
                            twin.step({a: np.full(2, 0.3) for a in twin.agents}))
    np.testing.assert_equal(env.reset(), twin.reset())  # the next reset equals the twin's
    assert_same_sim(env.sim, twin.sim)


@pytest.mark.parametrize("case", ["unknown key", "not a dict", "nan", "robots overlap",
                                  "robot in a fixed obstacle", "robot outside the arena",
                                  "prey on a drawn robot"])
def test_gym_single_refusals_change_nothing_not_even_the_generator(case: str) -> None:
    options, error, message = REFUSALS[case]
    env, twin = PreyEscapeEnv(**ARENA), PreyEscapeEnv(**ARENA)
    env.reset(seed=4)
    twin.reset(seed=4)
    probe = HuntingSim(env.cfg, 1)
    probe.reset(seed=11)
    with pytest.raises(error, match=message):
        env.reset(seed=11, options=_resolve(options, probe))
    assert_same_sim(env.batch.sim, twin.batch.sim)
    assert env.np_random.bit_generator.state == twin.np_random.bit_generator.state
    assert env.np_random_seed == twin.np_random_seed
    assert data_equivalence(env.step(np.array([0.5, 0.1])), twin.step(np.array([0.5, 0.1])))
    assert data_equivalence(env.reset(), twin.reset())


@pytest.mark.parametrize("case", ["unknown key", "wrong shape", "nan", "robots overlap",
                                  "robot in a fixed obstacle", "obstacle on a drawn robot"])
def test_vector_refusals_name_the_world_and_change_nothing(case: str) -> None:
    options, error, message = REFUSALS[case]
    env, twin = PredatorsVectorEnv(3, **ARENA), PredatorsVectorEnv(3, **ARENA)
    env.reset(seed=4)
    twin.reset(seed=4)
    probe = HuntingSim(env.cfg, 3)
    probe.reset(seed=11)
    good = _resolve(options, probe, world=2)
    if error is ValueError and case != "wrong shape":  # the bad start in world 2 only
        full = {k: np.stack([np.asarray(START[k] if k in START and b < 2 else v, float)
                             for b in range(3)]) for k, v in good.items()}
        if "robot_pos" in full:
            full["robot_pos"][:2] = ROBOTS + [0.0, 0.5]
        message = message.replace(r"options\['robot_pos'\]", r"options\['robot_pos'\]\[2\]")
        message = message.replace(r"options\['obstacles'\]", r"options\['obstacles'\]\[2\]")
        good = full
    if case == "wrong shape":  # the leading (B,) axis is missing
        message = (r"options\['robot_pos'\] has shape \(3, 2\): allowed a numeric array of "
                   r"shape \(3, 4, 2\) \(one row per world")
    with pytest.raises(error, match=message):
        env.reset(seed=11, options=good)
    assert_same_sim(env.batch.sim, twin.batch.sim)
    assert data_equivalence(env.reset(seed=12), twin.reset(seed=12))


def test_sb3_refusals_keep_the_seed_and_options_and_change_nothing() -> None:
    env, twin = PredatorsSB3VecEnv(2, **ARENA), PredatorsSB3VecEnv(2, **ARENA)
    env.seed(4)
    twin.seed(4)
    env.reset()
    twin.reset()
    for options, error, message in [
        ("x", TypeError, r"options='x' \(set_options\) are invalid"),
        ({"robot_pos": ROBOTS[:2]}, ValueError, r"options\[0\]\['robot_pos'\] has shape \(2, 2\)"),
        ([START] * 4 + [_shifted(START, 0.5)] + [START] * 3, ValueError,
         r"options\[5\] differs from options\[4\]: the 4 rows of a world \(robots of world "
         r"1\) share its start"),
        ([{}] * 4 + [{"prey_pos": [25.0, 0]}] * 4, ValueError,
         r"options\[4\]\['prey_pos'\]: the prey at \(25, 0\) m .* outside arena"),
    ]:
        env.seed(7)
        env.set_options(options)
        with pytest.raises(error, match=message):
            env.reset()
        assert_same_sim(env.batch.sim, twin.batch.sim)
        assert env._next_seed == 7  # kept for the retry
    env.set_options(None)
    twin.seed(7)
    assert data_equivalence(env.reset(), twin.reset())
    assert_same_sim(env.batch.sim, twin.batch.sim)


@pytest.mark.parametrize("case", ["not a dict", "nan", "robots overlap", "prey on a drawn robot"])
def test_batch_refusals_change_nothing(case: str) -> None:
    options, error, message = REFUSALS[case]
    env, twin = HuntingBatchEnv(num_envs=2, **ARENA), HuntingBatchEnv(num_envs=2, **ARENA)
    env.reset(seed=4)
    twin.reset(seed=4)
    probe = HuntingSim(env.cfg, 2)
    probe.reset(seed=11)
    opts = _resolve(options, probe, world=1)
    if isinstance(opts, dict):  # one row per world; world 0's start is good
        opts = {k: np.stack([np.asarray(START[k], float) + (0 if k != "robot_pos" else 0.5),
                             np.asarray(v, float)]) for k, v in opts.items()}
        message = message.replace(r"options\['robot_pos'\]", r"options\['robot_pos'\]\[1\]")
        message = message.replace(r"options\['prey_pos'\]", r"options\['prey_pos'\]\[1\]")
    with pytest.raises(error, match=message):
        env.reset(seed=11, options=opts)
    assert_same_sim(env.sim, twin.sim)
    np.testing.assert_equal(env.reset(), twin.reset())
    assert_same_sim(env.sim, twin.sim)


# -- validate-then-mutate in the reset and seed paths --------------------------------------------
@pytest.mark.parametrize("seed", [[7, 8, 9, "x"], [7, 8, 9, 1.5], [7, 8, 9, -1], [7, 8, 9],
                                  [7, 8, 9, 10, 11], "7", {0: 1}])
def test_batch_seed_lists_are_checked_whole_before_any_world_is_reseeded(seed) -> None:
    env, twin = HuntingBatchEnv(num_envs=4), HuntingBatchEnv(num_envs=4)
    env.reset(seed=1)
    twin.reset(seed=1)
    with pytest.raises((TypeError, ValueError), match=r"seed"):
        env.reset(seed=seed)
    assert_same_sim(env.sim, twin.sim)
    np.testing.assert_equal(env.reset(), twin.reset())
    assert_same_sim(env.sim, twin.sim)


def test_batch_seed_list_with_none_continues_that_worlds_generator() -> None:
    env, twin = HuntingBatchEnv(num_envs=4), HuntingBatchEnv(num_envs=4)
    env.reset(seed=1)
    twin.reset(seed=1)
    env.reset(seed=[7, 8, 9, None])  # once re-seeded worlds 0–2, then raised a raw TypeError
    twin.reset()
    for b, s in enumerate((7, 8, 9)):
        single = HuntingSim(env.cfg, 1)
        single.reset(seed=s)
        np.testing.assert_array_equal(env.sim.state.robot_pos[b], single.state.robot_pos[0])
        assert env.sim.rngs[b].bit_generator.state == single.rngs[0].bit_generator.state
    np.testing.assert_array_equal(env.sim.state.robot_pos[3], twin.sim.state.robot_pos[3])
    assert env.sim.rngs[3].bit_generator.state == twin.sim.rngs[3].bit_generator.state


@pytest.mark.parametrize("cls", [PredatorsVectorEnv, PreyEscapeVectorEnv])
def test_vector_reset_refuses_bad_seeds_and_options_before_anything_changes(cls) -> None:
    env, twin = cls(3), cls(3)
    env.reset(seed=1)
    twin.reset(seed=1)
    for seed, options, error, message in [
        ([1, 2, None, 4], None, ValueError, r"seed has 4 entries; expected one per world"),
        ([1, "2", 3], None, TypeError, r"seed\[1\]='2' is invalid"),
        (None, "x", TypeError, r"options='x' is invalid: allowed None or a dict"),
        (None, [("reset_mask", np.ones(3, bool))], TypeError, r"options=\[.*is invalid"),
        (5, {"reset_mask": np.ones(3, bool), "prey_pos": np.zeros((2, 2))}, ValueError,
         r"options\['prey_pos'\] has shape \(2, 2\): allowed a numeric array of shape \(3, 2\)"),
    ]:
        with pytest.raises(error, match=message):
            env.reset(seed=seed, options=options)
        assert_same_sim(env.batch.sim, twin.batch.sim)
    assert data_equivalence(env.reset(seed=[3, None, 5]), twin.reset(seed=[3, None, 5]))


def test_pettingzoo_and_aec_refuse_options_that_are_not_a_dict() -> None:
    for make in (hunting_v2.parallel_env, hunting_v2.env):
        env, twin = make(), make()
        env.reset(seed=2)
        twin.reset(seed=2)
        with pytest.raises(TypeError, match=r"options='x' is invalid: allowed None or a dict"):
            env.reset(seed=3, options="x")
        assert_same_sim(env.unwrapped.sim, twin.unwrapped.sim)
        env.reset(seed=3, options={})  # an empty dict is no start
        twin.reset(seed=3)
        assert_same_sim(env.unwrapped.sim, twin.unwrapped.sim)


def test_gym_single_env_refuses_options_that_are_not_a_dict() -> None:
    env, twin = PredatorsEnv(), PredatorsEnv()
    env.reset(seed=2)
    twin.reset(seed=2)
    for bad in ("x", [("prey_pos", (0, 0))], 3):
        with pytest.raises(TypeError, match=r"options=.* is invalid: allowed None or a dict"):
            env.reset(seed=3, options=bad)
    assert_same_sim(env.batch.sim, twin.batch.sim)
    assert data_equivalence(env.reset(seed=3, options={}), twin.reset(seed=3))


def test_a_refused_first_aec_reset_leaves_the_order_enforcing_wrapper_unreset() -> None:
    env = hunting_v2.env()
    with pytest.raises(TypeError, match=r"options='x' is invalid"):
        env.reset(options="x")
    with pytest.raises(AssertionError, match=r"reset\(\) needs to be called before step"):
        env.step(np.zeros(2))  # PettingZoo's own order error, not an AttributeError
    env.reset(seed=0, options={"prey_pos": [1.0, 0.0]})
    assert env.unwrapped.sim.state.prey_pos[0].tolist() == [1.0, 0.0]


def test_a_refused_start_restores_a_continued_generator_in_a_partial_reset() -> None:
    """seed=None continues the world's generator: a start refused after the draw (the prey on
    the robot that draw placed) puts the generator back, so the retry draws the same start."""
    sim, twin = HuntingSim(make_config(), 2), HuntingSim(make_config(), 2)
    for s in (sim, twin):
        s.reset(seed=0)
        s.step()
    probe = copy.deepcopy(sim)
    probe.reset(index=[1])  # the draw the refused reset will make
    on_robot = probe.state.robot_pos[1, 0] + [0.2, 0.0]
    with pytest.raises(ValueError, match=r"options\['prey_pos'\]\[0\]: the prey overlaps "
                                         r"robot 0 \(drawn by the scenario"):
        sim.reset(index=[1], options={"prey_pos": on_robot[None]})
    assert_same_sim(sim, twin)
    sim.reset(index=[1])
    np.testing.assert_array_equal(sim.state.robot_pos[1], probe.state.robot_pos[1])
