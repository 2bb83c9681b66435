"""The extension point: a registered scenario family and scripted prey run in every view.

Runs the functions of ``examples/custom_prey_and_scenario.py`` (which registers 'zigzag' and
'ambush' on import) and checks what registration promises: the built-ins are registry entries,
user parameters are checked, names cannot be taken twice, and a configuration naming a user
prey pickles and resolves in a spawned process that imports the registering module.
"""

from __future__ import annotations

import math
import multiprocessing
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

from hunting_env import registry
from hunting_env.core.config import (
    CONFIG_RULES,
    PREY_MODELS,
    SCENARIOS,
    Param,
    Real,
    Registered,
    make_config,
)
from hunting_env.core.scenarios import Placement, Scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def example():
    """The example module, imported once (its import registers 'zigzag' and 'ambush')."""
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))
    import custom_prey_and_scenario

    return custom_prey_and_scenario


def test_the_builtins_are_registry_entries():
    assert registry.prey.builtin_names() == PREY_MODELS
    assert registry.scenarios.builtin_names() == SCENARIOS == ("random", "chase", "paper")
    from hunting_env.core.kernels.prey import PREY_CODES

    for name in PREY_MODELS:
        entry = registry.prey.entry(name)
        assert entry.builtin and entry.meta["compiled"] == name and name in PREY_CODES
    for name in SCENARIOS:
        assert isinstance(registry.scenarios.get(name), Scenario)
    assert CONFIG_RULES["prey"] == Registered(registry.prey)
    assert CONFIG_RULES["scenario"] == Registered(registry.scenarios)


def test_a_registered_prey_and_scenario_run_alike_in_three_views(example):
    cfg = make_config(**example.EXAMPLE)
    assert not cfg.builtin_prey
    assert cfg.prey_params == (("amplitude", 0.6), ("period", 1.5))  # defaults filled in
    assert cfg.params["scenario"] == {"ambush_range": 9.0, "spread": math.pi / 3}
    pz = example.pettingzoo_episode(seed=3)
    np.testing.assert_allclose(pz["start_ranges"], 9.0, rtol=0, atol=1e-9)  # the scenario's
    batch, core = example.batch_episode(seed=3), example.rollout_episode(seed=3)
    # One simulator under every view: the same prey, step for step.
    assert pz["steps"] == batch["steps"] == core["steps"]
    np.testing.assert_array_equal(pz["headings"], batch["headings"])
    np.testing.assert_array_equal(batch["headings"], core["headings"])
    assert pz["swings"] >= 4  # it zigzags: a swing about every period / 2 = 0.75 s
    other = example.pettingzoo_episode(seed=4)
    assert not np.array_equal(other["headings"][:5], pz["headings"][:5])  # drawn from the seed


def test_a_registered_prey_is_the_external_predictor_path(example):
    """prey='zigzag' (the simulator runs it) equals passing the same predictor as prey=obj
    (the env runs it): one implementation, PolicyRunner."""
    from hunting_env.envs.batch import HuntingBatchEnv

    kw = {k: v for k, v in example.EXAMPLE.items() if k not in ("prey", "prey_params")}
    cfg = make_config(**example.EXAMPLE)
    by_name = HuntingBatchEnv(num_envs=3, autoreset=False, **example.EXAMPLE)
    by_obj = HuntingBatchEnv(num_envs=3, autoreset=False, prey=example.make_zigzag(cfg), **kw)
    by_name.reset(seed=11)
    by_obj.reset(seed=11)
    for _ in range(40):
        by_name.step()
        by_obj.step()
        np.testing.assert_array_equal(by_name.sim.state.prey_pos, by_obj.sim.state.prey_pos)
    assert by_name.prey_kind == "scripted" and by_obj.prey_kind == "policy"


def test_core_run_episodes_and_a_partial_reset_run_the_registered_prey(example):
    from hunting_env.baselines.evaluate import run_episodes as evaluate_episodes

    from hunting_env.core.rollout import run_episodes
    from hunting_env.core.sim import HuntingSim

    cfg = make_config(**example.EXAMPLE)
    run = run_episodes(cfg, 3, seed=5, record_first=True)
    assert len(run.records) == 3 and run.env_steps > 0
    ev = evaluate_episodes(cfg, 3, seed=5)  # the evaluation's runner: the same episodes
    assert [r["steps"] for r in ev.records] == [r["steps"] for r in run.records]
    np.testing.assert_array_equal(ev.trajectory.prey_pos, run.trajectory.prey_pos)
    sim = HuntingSim(cfg, 2)
    sim.reset(seed=0)
    for _ in range(5):
        sim.step()
    runner = sim._prey_runner
    assert runner is not None and not runner.episode_start.any()
    sim.reset(seed=9, index=[1])
    assert runner.episode_start.tolist() == [False, True]  # SB3's episode_start rule


def test_the_renderer_draws_a_registered_prey(example):
    from hunting_env import hunting_v2

    env = hunting_v2.parallel_env(render_mode="rgb_array", **example.EXAMPLE)
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0
    env.close()


@pytest.mark.parametrize(("overrides", "match"), [
    (dict(prey_params={"period": 0.0}), r"^prey_params\['period'\]=0.0 is invalid: allowed a "
                                        r"real number in \[0.2, 100\] s"),
    (dict(prey_params={"speed": 1.0}), r"^prey_params=\{'speed': 1.0\} is invalid: 'speed' is "
                                       r"not a parameter of prey 'zigzag'"),
    (dict(prey="straight", prey_params={"period": 1.0}), r"prey 'straight' takes no parameters"),
    (dict(scenario_params={"ambush_range": 1.0}), r"^scenario_params\['ambush_range'\]=1.0 is "
                                                  r"invalid"),
    (dict(n_robots=16, scenario_params={"ambush_range": 2.0, "spread": 0.2}),
     r"^scenario_params\['ambush_range'\]=2.0 is invalid: allowed a range at which 16 robots"),
    (dict(n_obstacles=2), r"^n_obstacles=2 is ignored by scenario='ambush' \(it places no "
                          r"random obstacles\)"),
    (dict(prey_heading=0.5), r"^prey_heading=0.5 is ignored by scenario='ambush'"),
])
def test_bad_user_settings_are_refused_naming_the_field(example, overrides, match):
    with pytest.raises(ValueError, match=match):
        make_config(**{**example.EXAMPLE, **overrides})


def test_unknown_names_list_the_registered_ones(example):
    with pytest.raises(ValueError, match=r"^prey='zigzagg' is invalid: allowed a registered prey "
                                         r"name, one of \(.*'breakout', 'interception', 'zigzag'"):
        make_config(prey="zigzagg")
    with pytest.raises(ValueError, match=r"^scenario='ambushh' is invalid: .*'ambush'"):
        make_config(scenario="ambushh")
    with pytest.raises(TypeError, match=r"^prey_params='abc' is invalid"):
        make_config(prey_params="abc")


def test_names_cannot_be_taken_twice(example):
    with pytest.raises(ValueError, match="prey 'zigzag' is already registered"):
        registry.register_prey("zigzag", example.make_zigzag)
    with pytest.raises(ValueError, match="scenario 'random' is already registered"):
        registry.register_scenario("random", example.Ambush())
    with pytest.raises(ValueError, match="prey name 'agent' is reserved"):
        registry.register_prey("agent", example.make_zigzag)


class _Overlapping(Scenario):
    """Every robot on the prey: refused when the world starts."""

    def draws(self, cfg):
        return 0

    def sample(self, cfg, uniforms, start=None):
        b, n = len(uniforms), cfg.n_robots
        return Placement(np.zeros((b, 2)), np.zeros(b), np.zeros((b, n, 2)))


def _not_a_predictor(cfg):
    return object()


def test_a_bad_scenario_or_prey_is_refused_clearly():
    from hunting_env.core.sim import HuntingSim

    registry.register_scenario("test-overlapping", _Overlapping())
    registry.register_prey("test-no-predict", _not_a_predictor)
    with pytest.raises(ValueError, match=r"^scenario 'test-overlapping': sample\(\) placed world "
                                         r"0 with two bodies overlapping"):
        HuntingSim(make_config(scenario="test-overlapping"), 1).reset(seed=0)
    with pytest.raises(TypeError, match=r"prey 'test-no-predict': its factory returned object"):
        HuntingSim(make_config(prey="test-no-predict"), 1)


def test_declared_params_use_the_config_rules():
    registry.register_prey("test-params", _not_a_predictor,
                           params={"gain": Param(Real(0.0, 2.0, "1/s"), 1.0)})
    assert make_config(prey="test-params").prey_params == (("gain", 1.0),)
    assert make_config(prey="test-params", prey_params=[("gain", np.float32(0.5))]
                       ).prey_params == (("gain", 0.5),)
    with pytest.raises(ValueError, match=r"^prey_params\['gain'\]=3.0 is invalid: allowed a real "
                                         r"number in \[0, 2\] 1/s"):
        make_config(prey="test-params", prey_params={"gain": 3.0})


def test_a_config_with_a_user_prey_pickles_and_resolves_in_a_spawned_process(example):
    cfg = make_config(**example.EXAMPLE)
    assert pickle.loads(pickle.dumps(cfg)) == cfg
    here = example.episode_in_this_process(cfg, seed=2)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:  # unpickling the function imports the registering module
        there = pool.apply(example.episode_in_this_process, (cfg, 2))
    assert there["steps"] == here["steps"]
    np.testing.assert_array_equal(there["prey_heading"], here["prey_heading"])


class _Coupled(Scenario):
    """Breaks the seeding contract: every world reads the batch's mean uniform."""

    def draws(self, cfg):
        return 1

    def sample(self, cfg, uniforms, start=None):
        b, n = len(uniforms), cfg.n_robots
        heading = np.full(b, float(uniforms.mean()))
        ring = 12.0 * np.stack([np.cos(np.arange(n) * 2 * np.pi / n),
                                np.sin(np.arange(n) * 2 * np.pi / n)], -1)
        return Placement(np.zeros((b, 2)), heading, np.broadcast_to(ring, (b, n, 2)))


@pytest.mark.parametrize("settings", [dict(), dict(scenario="chase", n_obstacles=2),
                                      dict(scenario="paper"), dict(obstacles=((30.0, 0, 1.0),)),
                                      "example"])
def test_check_scenario_passes_the_builtins_and_the_example(example, settings):
    from hunting_env.core.scenarios import check_scenario

    check_scenario(make_config(**(example.EXAMPLE if settings == "example" else settings)))


def test_check_scenario_finds_a_world_that_reads_other_rows():
    from hunting_env.core.scenarios import check_scenario

    registry.register_scenario("test-coupled", _Coupled())
    with pytest.raises(AssertionError, match=r"world 0's prey_heading in a batch of 6 differs"):
        check_scenario(make_config(scenario="test-coupled"))


def test_the_gymnasium_and_sb3_predators_views_run_a_registered_prey(example):
    from hunting_env.envs.batch import HuntingBatchEnv
    from hunting_env.envs.gym import PredatorsEnv
    from hunting_env.envs.gym_vector import PredatorsVectorEnv
    from hunting_env.envs.sb3 import PredatorsSB3VecEnv

    kw = {k: v for k, v in example.EXAMPLE.items() if k != "prey"}
    gym_env = PredatorsEnv(prey="zigzag", **kw)
    batch = HuntingBatchEnv(num_envs=1, autoreset=False, **example.EXAMPLE)
    gym_env.reset(seed=21)
    batch.reset(seed=21)
    n = batch.cfg.n_robots
    for _ in range(30):  # the robots stand still; the prey zigzags away
        gym_env.step(np.zeros(n * 2, dtype=np.float32).reshape(gym_env.action_space.shape))
        batch.step(np.zeros((1, n, 2)))
        np.testing.assert_array_equal(gym_env.batch.sim.state.prey_pos, batch.sim.state.prey_pos)
    gvec = PredatorsVectorEnv(num_envs=2, prey="zigzag", **kw)  # checked with its prey_params
    assert gvec.cfg.params["prey"]["period"] == 1.5 and gvec.cfg.prey == "zigzag"
    gvec.close()
    vec = PredatorsSB3VecEnv(num_envs=2, prey="zigzag", seed=0, **kw)
    assert vec.batch.cfg.prey == "zigzag"
    vec.reset()
    headings = []
    for _ in range(30):
        vec.step(np.zeros((vec.num_envs,) + vec.action_space.shape, dtype=np.float32))
        headings.append(vec.batch.sim.state.prey_heading.copy())
    assert example.swings(np.array(headings)[:, 0]) >= 2
    vec.close()
    gym_env.close()


def test_the_controller_process_runs_beside_a_registered_prey(example):
    """The robots' controller in a second process (``controller_process=True``) needs no
    registry look-up there; the episode equals the one-process run."""
    from hunting_env.envs.batch import HuntingBatchEnv

    one = HuntingBatchEnv(num_envs=2, autoreset=False, **example.EXAMPLE)
    two = HuntingBatchEnv(num_envs=2, autoreset=False, controller_process=True,
                          **example.EXAMPLE)
    try:
        one.reset(seed=8)
        two.reset(seed=8)
        for _ in range(15):
            one.step()
            two.step()
        np.testing.assert_array_equal(one.sim.state.robot_pos, two.sim.state.robot_pos)
        np.testing.assert_array_equal(one.sim.state.prey_pos, two.sim.state.prey_pos)
    finally:
        two.close()
        one.close()


def test_evaluate_runs_a_registered_prey_by_name(example, tmp_path):
    """``hunting-env evaluate --import MODULE --prey NAME``: the registered prey is a prey name
    like the built-ins, and runs the very episodes the core rollout runs."""
    from hunting_env.baselines.evaluate import evaluate
    from hunting_env.baselines.evaluate.cli import main

    from hunting_env.core.rollout import run_episodes

    report = evaluate(predators=["deviated"], prey=["zigzag"], scenarios=["random-free"],
                      episodes=3, out=None, gif=False, plots=False, progress=False)
    (row,) = report["results"]
    assert row["prey"] == "zigzag"
    cfg = make_config(scenario="random", n_obstacles=0, prey="zigzag")
    ref = run_episodes(cfg, 3, seed=0)
    assert row["episode_time_mean"] == pytest.approx(
        np.mean([r["steps"] for r in ref.records]) * cfg.dt)
    rc = main(["--import", "custom_prey_and_scenario", "--predators", "deviated", "--prey",
               "zigzag", "--scenarios", "random-free", "--episodes", "2", "--no-plots",
               "--no-gif", "--out", str(tmp_path / "ev")])
    assert rc == 0 and (tmp_path / "ev" / "results.json").is_file()
    with pytest.raises(ValueError, match="'zigzag'"):  # the refusal lists the registered ones
        evaluate(predators=["deviated"], prey=["zigzga"], scenarios=["random-free"],
                 episodes=1, out=None, gif=False, plots=False, progress=False)
