"""baselines.strong_prey.InterceptionPrey: the predictor's contract (shapes, dtypes, bounds,
determinism, refusals), that it acts on its own observation only, its geometry on constructed
cases, the capture rule's ring size, wall handling, and one paired check against the strongest
built-in prey that could fail."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hunting_env.baselines.evaluate import run_episodes, scenario_config
from hunting_env.baselines.strong_prey import (
    InterceptionMemory,
    InterceptionPrey,
    make_strong_prey,
    ring_needs,
)
from test_capture_v2 import place, ring  # the one start-placing helper

from hunting_env.core.config import PREY_MODELS, HuntingConfig
from hunting_env.core.events import enclosure_condition
from hunting_env.core.observe import observe_prey
from hunting_env.core.sim import HuntingSim


def prey_obs(prey: InterceptionPrey, robots, obstacles=()) -> np.ndarray:
    """A prey observation (Dp,) with robots at ``robots`` (N, 2) m and obstacles
    ``(x, y, radius)`` m, all in the prey's frame (x ahead, y left), at full speed."""
    cfg, lay = prey.config, prey.layout
    o = np.zeros(prey.obs_size)
    o[lay["self_speed"]] = 1.0
    r = np.zeros((cfg.n_robots, 5))
    r[:, :2] = np.asarray(robots, float) / cfg.obs_length_scale
    o[lay["robots"]] = r.ravel()
    ob = np.zeros((cfg.obs_obstacles, 4))
    for k, (x, y, rad) in enumerate(obstacles):
        ob[k] = (x / cfg.obs_length_scale, y / cfg.obs_length_scale,
                 rad / cfg.obs_length_scale, 1.0)
    o[lay["obstacles"]] = ob.ravel()
    return o


def heading_of(action: np.ndarray) -> float:
    return math.degrees(math.atan2(float(action[1]), float(action[0])))


@pytest.fixture(scope="module")
def fast_obs() -> tuple[HuntingConfig, np.ndarray]:
    """Prey observations (B, Dp) float32 of 12 random-fast worlds."""
    cfg = scenario_config("random-fast")
    sim = HuntingSim(cfg, 12)
    sim.reset(seed=3)
    return cfg, observe_prey(sim.state, cfg).astype(np.float32)


def test_shapes_dtypes_and_bounds(fast_obs):
    cfg, obs = fast_obs
    prey = make_strong_prey(cfg)
    act, state = prey.predict(obs)
    assert act.shape == (12, 2) and act.dtype == np.float32
    assert np.allclose(np.hypot(act[:, 0], act[:, 1]), 1.0, atol=1e-6)  # full speed
    assert isinstance(state, InterceptionMemory) and state.valid.shape == (12,)
    one, _ = prey.predict(obs[5])
    assert one.shape == (2,) and one.dtype == np.float32
    assert np.array_equal(one, act[5])
    stacked, _ = prey.predict(obs.reshape(3, 4, -1))
    assert stacked.shape == (3, 4, 2) and np.array_equal(stacked.reshape(12, 2), act)


def test_deterministic_and_row_independent(fast_obs):
    """Each row's action is a function of that row alone: the same on a second call, from a
    second instance, and after permuting the batch (no hidden coupling between worlds)."""
    cfg, obs = fast_obs
    a1, _ = InterceptionPrey(cfg).predict(obs)
    a2, _ = InterceptionPrey.from_config(cfg).predict(obs, deterministic=False)
    assert np.array_equal(a1, a2)
    perm = np.random.default_rng(0).permutation(len(obs))
    a3, _ = InterceptionPrey(cfg).predict(obs[perm])
    assert np.array_equal(a3, a1[perm])


def test_ignores_robot_velocities_and_formation_flags(fast_obs):
    """Documented worst case: robots may turn at once, so only their positions count."""
    cfg, obs = fast_obs
    prey = InterceptionPrey(cfg)
    other = obs.copy()
    r = other[:, prey.layout["robots"]].reshape(len(obs), cfg.n_robots, 5)
    r[..., 2:5] = np.random.default_rng(1).uniform(-1, 1, r[..., 2:5].shape)
    other[:, prey.layout["robots"]] = r.reshape(len(obs), -1)
    assert np.array_equal(prey.predict(obs)[0], prey.predict(other)[0])


def test_refuses_bad_input(fast_obs):
    cfg, obs = fast_obs
    prey = InterceptionPrey(cfg)
    with pytest.raises(ValueError,
                       match=r"observation shape \(12, 32\) is wrong; expected \(\.\.\., 33\)"):
        prey.predict(obs[:, :-1])
    with pytest.raises(ValueError, match="observation shape"):
        prey.predict(np.float32(1.0))
    bad = obs.copy()
    bad[2, 3] = np.nan
    with pytest.raises(ValueError, match="NaN or infinite"):
        prey.predict(bad)
    with pytest.raises(TypeError, match="config must be a HuntingConfig"):
        InterceptionPrey("random-fast")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="headings=3 is invalid"):
        InterceptionPrey(cfg, headings=3)
    with pytest.raises(ValueError, match=r"needed=5 is invalid: allowed an integer in \[1, "):
        InterceptionPrey(cfg, needed=5)
    with pytest.raises(TypeError, match="state must be the InterceptionMemory"):
        prey.predict(obs, state=(1, 2))
    _, state = prey.predict(obs)
    with pytest.raises(ValueError, match="state holds 12 rows, the observation 3"):
        prey.predict(obs[:3], state=state)


def test_geometry_of_constructed_cases():
    """Robots all behind, the last one dead behind: keep going. All ahead: turn around. One
    robot still far off while three are close: flee the far one (the ring waits for it), not
    the near ones. An obstacle dead ahead with the team behind: the prey does not run into
    it."""
    cfg = scenario_config("random-fast")  # m = 4: the ring needs every robot
    prey = InterceptionPrey(cfg)
    act = lambda robots, obstacles=(): prey.predict(prey_obs(prey, robots, obstacles))[0]  # noqa: E731
    assert heading_of(act([(-6, 0.5), (-6, -0.5), (-5, 1), (-9, 0)])) == 0.0
    assert abs(heading_of(act([(6, 0.5), (6, -0.5), (5, 1), (9, 0)]))) > 150
    # three robots around at 2-3 m, the fourth 12 m off to the left-behind: run away from it
    far = np.array([-8.0, 9.0])
    h = heading_of(act([(2, -2), (-2, -2), (0, 2.5), far]))
    away = math.degrees(math.atan2(-far[1], -far[0]))
    assert abs((h - away + 180) % 360 - 180) < 30
    blocked = act([(-6, 0.5), (-6, -0.5), (-5, 1), (-9, 0)], obstacles=[(2.0, 0.0, 0.8)])
    assert abs(heading_of(blocked)) > 10


@pytest.mark.parametrize(("vp", "m"), [(2.0, 3), (2.7, 4)])
def test_ring_needs_matches_the_capture_rule(vp, m):
    """``ring_needs`` is the fewest robots whose regular l0 ring the core's capture test
    counts as trapped (m − 1 robots at l0, the m-th 20 m away, are not)."""
    cfg = HuntingConfig(n_obstacles=0, prey_speed=vp, n_robots=6)
    assert ring_needs(cfg) == m
    assert ring_needs(cfg.replace(n_robots=m - 1 if m > 3 else 3)) == (m - 1 if m > 3 else 3)
    l0 = cfg.formation_radius
    far = np.array([[20.0, 0.0]])
    for robots, trapped in ((ring(m, l0, phase=0.1), True),
                            (np.concatenate([ring(m - 1, l0, phase=0.1), far]), False)):
        sim = place(cfg, robots)
        assert bool(enclosure_condition(sim.state, sim.cfg)[0]) is trapped, trapped


def test_recovers_its_world_heading_from_the_walls():
    """In an arena the prey's world heading (needed to place the walls, given in world axes)
    comes from the last step's displacement: it matches the simulator's, and it is unknown on
    an episode's first step."""
    cfg = HuntingConfig(arena=(-20.0, -20.0, 20.0, 20.0), n_obstacles=0, prey_heading=None)
    prey = InterceptionPrey(cfg)
    sim = HuntingSim(cfg, 6)
    sim.reset(seed=11)
    state = None
    start = np.ones(6, bool)
    for step in range(4):
        obs = observe_prey(sim.state, cfg)
        scale = cfg.obs_length_scale
        memory = prey._memory(state, 6, (6,), start)
        est = prey._world_heading(obs[:, prey.layout["walls"]] * scale, memory)
        if step == 0:
            assert np.all(np.isnan(est))
        else:
            err = np.angle(np.exp(1j * (est - sim.state.prey_heading)))
            assert np.max(np.abs(err)) < 1e-6
        act, state = prey.predict(obs, state=state, episode_start=start)
        start = np.zeros(6, bool)
        sim.step(None, act)


def test_a_wall_ahead_turns_it_once_its_heading_is_known():
    """Prey 1 m from the x_max wall, heading +x, the team behind (the last robot dead behind,
    which alone would mean "keep going"): on an episode's first step the world heading is
    unknown and the walls are ignored (documented); once a step's displacement gives the
    heading, the run into the wall is cut and the prey turns away from it."""
    cfg = HuntingConfig(arena=(-12.0, -12.0, 12.0, 12.0), n_obstacles=0, prey_speed=2.7)
    prey = InterceptionPrey(cfg)
    team = [(-6, 0.5), (-6, -0.5), (-5, 1), (-9, 0)]
    obs = prey_obs(prey, team)
    scale = cfg.obs_length_scale
    obs[prey.layout["walls"]] = np.array([23.0, 1.0, 12.0, 12.0]) / scale
    first, _ = prey.predict(obs)
    assert heading_of(first) == 0.0
    before = InterceptionMemory(walls=np.array([[22.73, 1.27, 12.0, 12.0]]), turn=np.zeros(1),
                                valid=np.ones(1, bool))
    turned, _ = prey.predict(obs[None], state=before)
    assert abs(heading_of(turned[0])) > 45


def test_walls_keep_it_off_them_in_a_small_arena():
    """Walls are barriers: in a 24 m arena the prey is in contact with a wall on far fewer
    steps than the same prey with its wall handling switched off (20 worlds, up to 30 s).

    The robots run v1's open-plane law (``sense_walls=False``): the measure is the prey's own
    wall handling, and robots that sense walls pin a prey to a wall sooner, which shortens the
    episodes of the prey without wall handling and so the share it spends on walls (measured:
    0.134 against 0.222 with them; 0.158 against 0.361 without)."""
    cfg = HuntingConfig(arena=(-12.0, -12.0, 12.0, 12.0), n_obstacles=0, prey_heading=None,
                        max_cycles=300).replace(sense_walls=False)
    lo, hi = np.array(cfg.arena[:2]), np.array(cfg.arena[2:])
    share = {}
    for walls in (True, False):
        prey, state, start = InterceptionPrey(cfg), None, np.ones(20, bool)
        if not walls:
            prey._world_heading = lambda w, m: None  # type: ignore[method-assign]
        sim = HuntingSim(cfg, 20)
        sim.reset(seed=5)
        touching = live_steps = 0
        while not sim.done.all():
            act, state = prey.predict(observe_prey(sim.state, cfg), state=state,
                                      episode_start=start)
            start = np.zeros(20, bool)
            live = ~sim.done
            sim.step(None, act)
            p = sim.state.prey_pos
            clear = np.min(np.minimum(p - lo, hi - p), axis=1) - cfg.prey_radius
            touching += int(np.sum(live & (clear < 1e-6)))
            live_steps += int(live.sum())
        share[walls] = touching / live_steps
    assert share[True] < 0.6 * share[False], share


PAIRED_SEEDS = 40
"""random-fast vs deviated on seeds 7000–7039. Measured when written: the strong prey is
enclosed in 25 % of these episodes (survival 58.2 s); every built-in prey in 100 % (the best
survival, straight, 38.5 s)."""


def test_beats_the_strongest_built_in_prey_at_vp_0_9():
    cfg = scenario_config("random-fast")
    enclosed = {}
    for model in PREY_MODELS:
        batch = run_episodes(cfg.replace(prey=model), PAIRED_SEEDS, 7000)
        enclosed[model] = np.mean([r["enclosed"] for r in batch.records])
    batch = run_episodes(cfg, PAIRED_SEEDS, 7000, prey_policy=make_strong_prey(cfg))
    strong = np.mean([r["enclosed"] for r in batch.records])
    best = min(enclosed.values())
    assert strong <= best - 0.4, (strong, enclosed)


def test_registered_as_interception_and_runs_by_name_in_the_core():
    """``prey='interception'`` (hunting_env.registry) is the very predictor the factory makes,
    run by the simulator itself: the same episodes as passing it as ``prey_policy``."""
    from hunting_env import registry

    entry = registry.prey.entry("interception")
    assert not entry.builtin and entry.meta["shipped"]
    cfg = scenario_config("random-fast").replace(max_cycles=150)
    by_name = run_episodes(cfg.replace(prey="interception"), 4, seed=7000)
    by_object = run_episodes(cfg, 4, seed=7000, prey_policy=make_strong_prey(cfg))
    np.testing.assert_array_equal(by_name.trajectory.prey_pos, by_object.trajectory.prey_pos)
    assert [r["steps"] for r in by_name.records] == [r["steps"] for r in by_object.records]
