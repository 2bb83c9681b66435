"""The controller senses arena walls (``controller.sense_walls``, v2's default; issue 22).

Constructed starts (``reset(options=...)``): a prey pressed into a wall is enclosed by a ring
spread over the free side, with no robot touching a wall or another robot; the paper's
open-plane law (``sense_walls=False``, v1's controller) leaves the robots pressed into the wall
beside the prey and never encloses it. Away from the walls nothing changes, bit for bit, and
the controller worker computes the same bits as the simulator in an arena.
"""

from __future__ import annotations

import numpy as np
import pytest

from hunting_env.core.config import make_config
from hunting_env.core.sim import HuntingSim

HALF = 12.0
ARENA = (-HALF, -HALF, HALF, HALF)
# Four robots west of a prey driven east into the x = 12 m wall (it stays pressed there).
PINNED = {"robot_pos": [[[0.0, 3.0], [0.0, -3.0], [-2.0, 0.0], [1.0, 6.0]]],
          "prey_pos": [[11.0, 0.5]], "prey_heading": [0.0]}


def _pinned_run(sense: bool, steps: int = 600) -> dict:
    # A prey that presses into the wall (as a learned prey may): the straight model without
    # its surface-avoidance layer.
    cfg = make_config(n_robots=4, formation_radius=2.0, prey="straight", arena=ARENA,
                      sense_walls=sense, max_cycles=steps, prey_avoid_surfaces=False)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0, options=PINNED)
    clearance = np.inf
    for _ in range(steps):
        out = sim.step()
        x = sim.state.robot_pos[0]
        gaps = np.concatenate([HALF - x[:, 0], x[:, 0] + HALF, HALF - x[:, 1], x[:, 1] + HALF])
        clearance = min(clearance, float(gaps.min()) - cfg.robot_radius)
        if out.terminated[0] or out.truncated[0]:
            break
    rel = sim.state.robot_pos[0] - sim.state.prey_pos[0]
    return {"summary": sim.metrics.summary(0), "clearance": clearance,
            "bearing": np.arctan2(rel[:, 1], rel[:, 0]), "range": np.hypot(rel[:, 0], rel[:, 1]),
            "prey_x": float(sim.state.prey_pos[0, 0]), "l0": cfg.formation_radius}


def test_a_prey_pressed_into_a_wall_is_enclosed_by_a_ring_on_the_free_side() -> None:
    got = _pinned_run(True)
    m = got["summary"]
    assert got["prey_x"] == pytest.approx(HALF - 0.3, abs=1e-9)  # pressed into the wall
    assert m["enclosed"] and m["time_to_enclose"] < 10.0
    assert m["robot_collisions"] == 0 and m["wall_collisions"] == 0 and not m["captured"]
    # Every robot on the ring's free side (the wall is at bearing 0 from the prey) …
    assert (np.abs(got["bearing"]) > np.pi / 2).all(), np.degrees(got["bearing"])
    # … on the l0 ring, and never touching a wall (d + margin is kept off the wall).
    np.testing.assert_allclose(got["range"], got["l0"], atol=0.1)
    assert got["clearance"] > 0.1


def test_without_wall_sensing_the_ring_presses_into_the_wall_and_never_encloses() -> None:
    got = _pinned_run(False)
    assert not got["summary"]["enclosed"]
    assert got["clearance"] < 1e-9 and got["summary"]["wall_collisions"] > 0  # on the wall
    assert (np.abs(got["bearing"]) < np.pi * 0.65).any()  # some beside the prey, at the wall


def _trajectory(cfg, steps: int) -> np.ndarray:
    sim = HuntingSim(cfg, 3)
    sim.reset(seed=4)
    pos = []
    for _ in range(steps):
        sim.step()
        pos.append(np.concatenate([sim.state.robot_pos.ravel(), sim.state.prey_pos.ravel()]))
    return np.array(pos)


@pytest.mark.parametrize("prey", ["straight", "apollonius"])
def test_away_from_the_walls_sensing_changes_nothing_bit_for_bit(prey: str) -> None:
    """A 400 m arena: no wall within reach of the ring or one step, so the sensed walls leave
    every command as the open-plane law gives it."""
    big = (-200.0, -200.0, 200.0, 200.0)
    base = dict(n_robots=5, n_obstacles=2, prey=prey, arena=big)
    on = _trajectory(make_config(**base, sense_walls=True), 150)
    off = _trajectory(make_config(**base, sense_walls=False), 150)
    np.testing.assert_array_equal(on, off)


@pytest.mark.parametrize("observed", [False, True])
def test_the_controller_worker_senses_the_same_walls(observed: bool) -> None:
    """``controller_process=True`` in a small arena (walls within reach from the start): every
    step takes the worker's answer, and it is the simulator's own, bit for bit — the walls
    sensed from the state travel with the job, or (``observe_walls``) the worker reads the
    walls in the observations and its jobs carry none."""
    pytest.importorskip("stable_baselines3")
    from test_controller_worker import _assert_same, _count_local, _ready, _step_both
    from test_env_refusals import assert_same_sim

    from hunting_env.envs.sb3 import PreySB3VecEnv

    kw = dict(num_envs=6, seed=3, arena=(-5.0, -5.0, 5.0, 5.0), n_obstacles=0,
              observe_walls=observed)
    envs = [PreySB3VecEnv(**kw, controller_process=flag) for flag in (False, True)]
    try:
        _ready(envs[1].batch.sim)
        for env in envs:
            env.reset()
        local = _count_local(envs[1].batch.sim)
        rng = np.random.default_rng(0)
        for _ in range(120):
            _assert_same(_step_both(envs, rng.uniform(-1, 1, (6, 2)).astype(np.float32)))
        assert_same_sim(*(env.batch.sim for env in envs))
        assert local[0] == 0
        assert envs[1].batch.sim.controller_worker.walls_sensed is not observed
    finally:
        for env in envs:
            env.close()


def test_sense_walls_takes_a_bool_only() -> None:
    with pytest.raises(TypeError, match="sense_walls=1 is invalid: allowed True or False"):
        make_config(sense_walls=1)
    with pytest.raises(TypeError, match="sense_walls='False'"):
        make_config(sense_walls="False")
    assert make_config(sense_walls=np.bool_(False)).controller.sense_walls is False
