"""``robot_action='shielded'``: a learner's direct command through the robust rule's separation
filter (safe-RL shielding). Random and adversarial commands that give robot–robot and
robot–obstacle contacts as direct actions give none shielded; a command the filter passes is
the direct action bit for bit; a zero command stays still unless something is already too
near; the choice is validated and wired through the views that know ``robot_action``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hunting_env.core.config import ROBOT_ACTIONS, HuntingConfig
from hunting_env.core.observe import robot_obs_layout
from hunting_env.core.sim import HuntingSim

# Each case gives robot–robot and robot–obstacle contacts under both policies as direct
# actions (asserted below); walls in three of them (a robot pressed into a wall slides along it:
# the filter must keep it off the wall to keep its neighbours safe).
CASES = {
    "chase, 6 robots, 4 obstacles, arena": HuntingConfig(
        scenario="chase", n_robots=6, n_obstacles=4, prey="turn", arena=(0.0, 0.0, 40.0, 40.0)),
    "9 robots, 8 obstacles seen, arena": HuntingConfig(
        n_robots=9, n_obstacles=8, obs_obstacles=8, capture="contact",
        arena=(0.0, 0.0, 30.0, 30.0)),
    "chase, 9 robots, small arena, rule 'none'": HuntingConfig(
        scenario="chase", n_robots=9, n_obstacles=6, obs_obstacles=6, capture="contact",
        arena=(0.0, 0.0, 20.0, 20.0)).replace(avoidance="none"),
    "chase, 6 robots, open plane, rule 'paper'": HuntingConfig(
        scenario="chase", n_robots=6, n_obstacles=4, prey="apollonius").replace(
            avoidance="paper"),
}
BATCH = 32


def _adversarial(sim: HuntingSim) -> np.ndarray:
    """Every robot at full speed straight at the nearest thing it observes (another robot or an
    obstacle, by surface gap): the worst a learner can do from its own view."""
    cfg = sim.cfg
    lay = robot_obs_layout(cfg.n_robots, cfg.obs_obstacles)
    obs = sim.robot_obs.astype(np.float64)
    b, n, _ = obs.shape
    big_l, d = cfg.obs_length_scale, cfg.robot_radius
    ot = obs[..., lay["others"]].reshape(b, n, n - 1, 6)
    ob = obs[..., lay["obstacles"]].reshape(b, n, cfg.obs_obstacles, 4)
    rel = np.concatenate([ot[..., :2], ob[..., :2]], axis=2) * big_l
    gap = np.concatenate([np.hypot(ot[..., 0], ot[..., 1]) * big_l - 2 * d,
                          np.where(ob[..., 3] > 0.5,
                                   (np.hypot(ob[..., 0], ob[..., 1]) - ob[..., 2]) * big_l - d,
                                   np.inf)], axis=2)
    k = np.argmin(gap, axis=2)[..., None, None]
    target = np.take_along_axis(rel, np.repeat(k, 2, axis=-1), axis=2)[:, :, 0]
    return (target / np.maximum(np.hypot(target[..., 0], target[..., 1]), 1e-9)[..., None]
            ).astype(np.float32)


def _contacts(cfg: HuntingConfig, policy: str, seed: int = 0) -> dict[str, float]:
    """``cfg.max_cycles`` steps of a batch, each world reset when its episode ends:
    robot–robot and robot–obstacle contact onsets (the metrics' counts) of every episode,
    summed, and the smallest separation and obstacle clearance (m) seen."""
    sim = HuntingSim(cfg, BATCH)
    sim.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = {"robot": 0, "obstacle": 0, "separation": math.inf, "clearance": math.inf}
    for _ in range(cfg.max_cycles):
        act = (rng.uniform(-1.0, 1.0, (BATCH, cfg.n_robots, 2)).astype(np.float32)
               if policy == "random" else _adversarial(sim))
        sim.step(act)
        done = np.flatnonzero(sim.done)
        if done.size:
            _fold(out, sim, done)
            sim.reset(index=done)
    _fold(out, sim, np.arange(BATCH))  # the episodes under way (just reset ones: no contact)
    return out


def _fold(out: dict[str, float], sim: HuntingSim, worlds: np.ndarray) -> None:
    m = sim.metrics
    out["robot"] += int(m.robot_collisions[worlds].sum())
    out["obstacle"] += int(m.obstacle_collisions[worlds].sum())
    out["separation"] = min(out["separation"], float(m.min_separation[worlds].min()))
    out["clearance"] = min(out["clearance"], float(m.min_obstacle_clearance[worlds].min()))


def _toward(sim: HuntingSim, world: np.ndarray) -> np.ndarray:
    """Actions (B, N, 2) float32 asking for the world-frame velocities ``world`` (B, N, 2)
    (fractions of robot_speed) from the robots' current headings."""
    assert sim.state is not None
    c, s = np.cos(sim.state.robot_heading), np.sin(sim.state.robot_heading)
    wx, wy = world[..., 0], world[..., 1]
    return np.stack((c * wx + s * wy, -s * wx + c * wy), axis=-1).astype(np.float32)


@pytest.mark.parametrize("policy", ["random", "adversarial"])
@pytest.mark.parametrize("name", list(CASES))
def test_shielded_commands_make_no_contact_where_direct_ones_do(name: str, policy: str) -> None:
    """32 seeded worlds, one whole episode each: the same kind of commands touch robots and
    obstacles as direct actions and touch nothing shielded (every pair stays ≥ 2d apart, every
    robot ≥ d from every obstacle surface), under every avoidance rule."""
    cfg = CASES[name]
    direct = _contacts(cfg.replace(robot_action="direct"), policy)
    shielded = _contacts(cfg.replace(robot_action="shielded"), policy)
    assert direct["robot"] > 0 and direct["obstacle"] > 0, direct  # the commands are unsafe
    assert shielded["robot"] == 0 and shielded["obstacle"] == 0, shielded
    assert shielded["separation"] >= 2 * cfg.robot_radius, shielded
    assert shielded["clearance"] >= cfg.robot_radius, shielded


def test_a_robot_pressed_into_a_wall_does_not_slide_into_its_neighbour() -> None:
    """The case the walls are in the filter for: robot 1, 5 cm off the wall y = 30, drives up
    into it and left toward robot 0, which drives up and right toward it. The wall turns the
    blocked part of robot 1's motion into sliding along it — a motion a filter that does not
    know the wall never checked — into robot 0. Direct, they touch; shielded, the pair stays
    ≥ 2d apart and robot 1 stays off the wall."""
    arena = (0.0, 0.0, 30.0, 30.0)
    cfg = HuntingConfig(n_robots=2, n_obstacles=0, capture="contact", arena=arena)
    d = cfg.robot_radius
    start = {"robot_pos": [[[14.5, 29.0], [15.3, 30.0 - d - 0.05]]],
             "robot_heading": [[0.0, math.pi]], "robot_speed": [[0.0, 0.0]],
             "prey_pos": [[5.0, 5.0]], "prey_heading": [0.0], "prey_speed": [0.0]}
    world = np.array([[[0.5, 0.5], [-0.7, 0.7]]])
    for mode, touches in (("direct", True), ("shielded", False)):
        sim = HuntingSim(cfg.replace(robot_action=mode), 1)
        sim.reset(seed=0, options=start)
        high = -math.inf
        for _ in range(8):
            sim.step(_toward(sim, world))
            assert sim.state is not None
            high = max(high, float(sim.state.robot_pos[0, 1, 1]))
        assert (sim.metrics.robot_collisions[0] > 0) == touches, mode
    assert high < arena[3] - d  # held off the wall, never on it
    assert sim.metrics.min_separation[0] >= 2 * d


def test_a_zero_command_stays_still_and_backs_off_only_from_a_too_near_robot() -> None:
    """A zero command is the filter's zero: robots far from everything do not move at all; two
    robots started 1 cm closer than the filter's margin (2d + 2 cm) are moved apart — by the
    filter, not into anything — and then stay still."""
    cfg = HuntingConfig(n_robots=3, n_obstacles=1, capture="contact", robot_action="shielded")
    d = cfg.robot_radius
    start = {"robot_pos": [[[0.0, 0.0], [2 * d + 0.01, 0.0], [0.0, 6.0]]],
             "robot_heading": [[0.0, 0.0, 0.0]], "robot_speed": [[0.0, 0.0, 0.0]],
             "prey_pos": [[20.0, 20.0]], "prey_heading": [0.0], "prey_speed": [0.0],
             "obstacles": [[[-3.0, 6.0, 1.0]]]}
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0, options=start)
    assert sim.state is not None
    far = sim.state.robot_pos[0, 2].copy()
    zero = np.zeros((1, 3, 2), np.float32)
    act = sim.shielded_actions(zero)
    assert np.array_equal(act[0, 2], [0.0, 0.0])  # nothing near: the zero command itself
    assert act[0, 0, 0] < 0 < act[0, 1, 0]  # the near pair: apart, along their line
    assert np.all(np.abs(act[0, :2, 1]) < 1e-6)
    # The filter reads float32 views: 0.61 m / L = 0.061 is rounded to ≈ 4e-9, 4e-8 m.
    tol = 1e-7
    sim.step(zero)
    p = sim.state.robot_pos[0]
    assert np.linalg.norm(p[0] - p[1]) >= 2 * d + 0.02 - tol  # back at the margin
    for _ in range(5):
        before = sim.state.robot_pos.copy()
        sim.step(zero)
        assert np.abs(sim.state.robot_pos - before).max() < tol  # then still
    assert np.array_equal(sim.state.robot_pos[0, 2], far)
    assert sim.metrics.robot_collisions[0] == 0 and sim.metrics.obstacle_collisions[0] == 0


@pytest.mark.parametrize("box", [False, True])
def test_a_command_the_filter_passes_is_the_direct_action_bit_for_bit(box: bool) -> None:
    """One robot, no obstacle, no arena: nothing is ever near, so a whole episode of random
    commands — inside the unit disc, or anywhere in the action box (longer ones are scaled
    back) — gives the direct actions' world, observations and rewards bit for bit."""
    cfg = HuntingConfig(n_robots=1, n_obstacles=0, capture="contact", prey="straight")
    direct, shielded = HuntingSim(cfg, 8), HuntingSim(cfg.replace(robot_action="shielded"), 8)
    direct.reset(seed=3)
    shielded.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(200):
        act = rng.uniform(-1.0, 1.0, (8, 1, 2)).astype(np.float32)
        if not box:
            act /= np.maximum(1.0, np.hypot(act[..., 0], act[..., 1]))[..., None]
        a, b = direct.step(act), shielded.step(act)
        assert direct.state is not None and shielded.state is not None
        assert np.array_equal(direct.state.robot_pos, shielded.state.robot_pos)
        assert np.array_equal(direct.state.robot_heading, shielded.state.robot_heading)
        assert np.array_equal(direct.robot_obs, shielded.robot_obs)
        assert np.array_equal(a.robot_reward, b.robot_reward)
        assert np.array_equal(direct.memory.mode, shielded.memory.mode)  # −1: not the script's


def test_a_clear_command_passes_and_a_colliding_one_is_changed() -> None:
    """Four robots in the open: a row the filter has nothing near returns its own action (as
    float32); a robot sent at full speed into a robot 5 cm beyond contact is slowed toward it."""
    cfg = HuntingConfig(n_robots=4, n_obstacles=0, capture="contact", robot_action="shielded")
    d = cfg.robot_radius
    start = {"robot_pos": [[[0.0, 0.0], [2 * d + 0.05, 0.0], [10.0, 10.0], [-10.0, 10.0]]],
             "robot_heading": [[0.0, 0.0, 0.0, 0.0]], "robot_speed": [[0.0] * 4],
             "prey_pos": [[30.0, 30.0]], "prey_heading": [0.0], "prey_speed": [0.0]}
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0, options=start)
    cmd = np.array([[[1.0, 0.0], [0.0, 0.0], [0.3, -0.4], [-0.6, 0.8]]], np.float32)
    act = sim.shielded_actions(cmd)
    assert act.dtype == np.float32
    assert np.array_equal(act[0, 2:], cmd[0, 2:])  # nothing near them: passed as given
    # robot 0's closing speed toward robot 1 is capped at (gap − ε)/(2 dt): (0.05 − 0.02)/0.2
    assert act[0, 0, 0] * cfg.robot_speed == pytest.approx(0.15, abs=1e-6)


def test_a_control_delay_delays_the_shielded_command() -> None:
    """Realism composes as for the other modes: the filter judges the command on the views of
    the step it is decided in, and the delay FIFO holds the filtered command. Two robots at rest
    5 cm beyond contact drive at each other at full speed: with one step of delay the first
    step keeps them at rest (their start velocity) and the second moves them exactly as the
    undelayed shielded step did (their filtered commands), where direct commands make them
    touch."""
    d = 0.3
    cfg = HuntingConfig(n_robots=2, n_obstacles=0, capture="contact", robot_action="shielded")
    start = {"robot_pos": [[[0.0, 0.0], [2 * d + 0.05, 0.0]]], "robot_heading": [[0.0, math.pi]],
             "robot_speed": [[0.0, 0.0]], "prey_pos": [[20.0, 20.0]], "prey_heading": [0.0],
             "prey_speed": [0.0]}
    charge = np.array([[[1.0, 0.0], [1.0, 0.0]]], np.float32)  # each straight ahead
    zero = np.zeros_like(charge)
    now, later = HuntingSim(cfg, 1), HuntingSim(cfg.replace(control_delay_steps=1), 1)
    raw = HuntingSim(cfg.replace(control_delay_steps=1, robot_action="direct"), 1)
    for sim in (now, later, raw):
        sim.reset(seed=0, options=start)
    assert later.state is not None and now.state is not None and raw.state is not None
    at_rest = later.state.robot_pos.copy()
    now.step(charge)
    later.step(charge)
    raw.step(charge)
    assert np.array_equal(later.state.robot_pos, at_rest)
    later.step(zero)
    raw.step(zero)
    np.testing.assert_allclose(later.state.robot_pos, now.state.robot_pos, rtol=0, atol=1e-12)
    assert later.metrics.robot_collisions[0] == 0 and raw.metrics.robot_collisions[0] > 0


def test_robot_action_choice_is_validated() -> None:
    assert ROBOT_ACTIONS == ("direct", "residual", "shielded")
    assert HuntingConfig(robot_action="shielded").robot_action == "shielded"
    with pytest.raises(ValueError, match=r"robot_action='shield' is invalid: allowed one of "
                                         r"\('direct', 'residual', 'shielded'\)"):
        HuntingConfig(robot_action="shield")


def test_shielded_actions_refuses_observations_of_another_batch() -> None:
    sim = HuntingSim(HuntingConfig(robot_action="shielded"), 2)
    sim.reset(seed=0)
    with pytest.raises(ValueError, match="obs has shape"):
        sim.shielded_actions(np.zeros((1, 4, 2)), obs=sim.robot_obs[:1])


def test_the_views_and_trainers_know_shielded() -> None:
    """The env views take the mode from the config; the trainer's --robot-action takes it and
    saves it with the model; a shielded policy is refused on a direct env, naming both."""
    from hunting_env.train.predators import PredatorArgs

    from hunting_env.envs.pettingzoo import HuntingEnv
    from hunting_env.policies.safe_load import check_robot_action

    env = HuntingEnv(robot_action="shielded", n_obstacles=2)
    env.reset(seed=0)
    assert env.sim.cfg.robot_action == "shielded"
    args = PredatorArgs(robot_action="shielded")
    assert args.hunting_config().robot_action == "shielded"
    assert args.model_attributes() == {"robot_action": "shielded"}
    ignored = args.ignored_config()
    assert "robust_step" not in ignored and "avoid_range" in ignored  # the filter's grid

    class Saved:
        robot_action = "shielded"

    with pytest.raises(ValueError, match=r"robot_action='shielded'.*robot_action='direct'"):
        check_robot_action(Saved(), "direct", "policy.zip")


def test_wall_vectors_are_each_walls_nearest_point_in_the_robots_frame() -> None:
    """A robot at (1, 2) m facing +y in the arena (0, 0)–(10, 10): the walls x = 0, x = 10,
    y = 0, y = 10 are 1 m to its left, 9 m to its right, 2 m behind and 8 m ahead; in a batch,
    each robot's own; None without an arena."""
    from hunting_env.core.guidance import wall_vectors

    pos = np.array([[[1.0, 2.0], [5.0, 5.0]]])
    heading = np.array([[math.pi / 2, 0.0]])
    w = wall_vectors(pos, heading, (0.0, 0.0, 10.0, 10.0))
    assert w is not None and w.shape == (1, 2, 4, 2)
    np.testing.assert_allclose(w[0, 0], [[0.0, 1.0], [0.0, -9.0], [-2.0, 0.0], [8.0, 0.0]],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(w[0, 1], [[-5.0, 0.0], [5.0, 0.0], [0.0, -5.0], [0.0, 5.0]],
                               rtol=0, atol=1e-12)
    assert wall_vectors(pos, heading, None) is None
