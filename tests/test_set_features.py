"""hunting_env.policies.features: the permutation-invariant, any-N predators policy
(``RobotSetFeatures``, ``for_n_robots``), its training option (``train predators --features
set``) and its evaluation at every N (``hunting-env evaluate``, the benchmark's cell plan)."""

from __future__ import annotations

import csv
import dataclasses
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402
from gymnasium import spaces  # noqa: E402
from hunting_env.baselines import evaluate as ev  # noqa: E402
from hunting_env.train import models, predators  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402

from hunting_env.core.config import HuntingConfig  # noqa: E402
from hunting_env.core.observe import (  # noqa: E402
    OBSTACLE_FEATURES,
    OTHER_FEATURES,
    obs_size,
    robot_obs_layout,
)
from hunting_env.envs.sb3 import PredatorsSB3VecEnv  # noqa: E402
from hunting_env.policies import safe_load  # noqa: E402
from hunting_env.policies.features import (  # noqa: E402
    RobotSetFeatures,
    for_n_robots,
    is_any_n,
    n_robots_from_obs,
)

# 3 obstacle slots, 2 obstacles: every observation has an absent slot (its mask is exercised)
CFG = HuntingConfig(scenario="random", n_robots=4, n_obstacles=2, obs_obstacles=3)
SET_KWARGS = {"n_obstacle_slots": CFG.obs_obstacles, "other_hidden": [32, 32],
              "obstacle_hidden": [16, 16]}
# Float tolerance of the invariance: the max is exact under permutation, but the mean sums
# the others (≤ 7) in another order, which moves it by a few float32 ulps (≈ 1e-7 relative on
# features of order 1); through the policy's two 64-unit tanh layers that stays well below
# 1e-6 on an action (a bug, a slot read in order, moves actions by ≈ 1e-2: see the MLP check).
ATOL = 1e-6


def _env(cfg: HuntingConfig, seed: int = 0, num_envs: int = 3) -> PredatorsSB3VecEnv:
    return PredatorsSB3VecEnv(config=cfg, num_envs=num_envs, seed=seed, prey="straight")


def _obs(cfg: HuntingConfig, seed: int = 0, steps: int = 5) -> np.ndarray:
    """Robot observations (rows, D) a few steps into seeded episodes (robots moving)."""
    env = _env(cfg, seed)
    obs = env.reset()
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-1, 1, (env.num_envs, 2)).astype(np.float32))
    return obs


def _set_model(cfg: HuntingConfig = CFG, seed: int = 0, **kwargs: Any) -> PPO:
    pk = {"features_extractor_class": RobotSetFeatures,
          "features_extractor_kwargs": {**SET_KWARGS, **kwargs}}
    return PPO("MlpPolicy", _env(cfg), policy_kwargs=pk, n_steps=16, batch_size=48, seed=seed,
               device="cpu")


def _act(predictor: Any, obs: np.ndarray) -> np.ndarray:
    return predictor.predict(obs, deterministic=True)[0]


def _permuted(obs: np.ndarray, cfg: HuntingConfig, rng: np.random.Generator) -> np.ndarray:
    """``obs`` with each row's other robots and its obstacle slots in a random order."""
    lay = robot_obs_layout(cfg.n_robots, cfg.obs_obstacles)
    out = obs.copy()
    for row in out:
        others = row[lay["others"]].reshape(cfg.n_robots - 1, OTHER_FEATURES)
        row[lay["others"]] = others[rng.permutation(len(others))].ravel()
        slots = row[lay["obstacles"]].reshape(cfg.obs_obstacles, OBSTACLE_FEATURES)
        row[lay["obstacles"]] = slots[rng.permutation(len(slots))].ravel()
    return out


# -- the extractor ------------------------------------------------------------------------------
def test_policies_import_without_torch() -> None:
    """``hunting_env.policies`` (shipped names, the NumPy format) needs no torch; only
    ``hunting_env.policies.features`` imports it."""
    code = ("import sys; sys.modules['torch'] = None\n"
            "import hunting_env.policies, hunting_env.policies.mlp\n"
            "assert 'hunting_env.policies.features' not in sys.modules\n"
            "try:\n    import hunting_env.policies.features\nexcept ImportError:\n"
            "    print('needs torch')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "needs torch"


def test_permuting_the_other_robots_and_obstacle_slots_leaves_the_action_unchanged() -> None:
    cfg = CFG.replace(n_robots=6)
    model = _set_model(cfg, seed=1)
    obs = _obs(cfg, seed=2)
    lay = robot_obs_layout(cfg.n_robots, cfg.obs_obstacles)
    present = obs[:, lay["obstacles"]].reshape(len(obs), -1, OBSTACLE_FEATURES)[..., 3]
    assert (present.sum(axis=1) == 2).all()  # 2 obstacles seen, one absent slot per row
    perm = _permuted(obs, cfg, np.random.default_rng(3))
    assert not np.array_equal(perm, obs)
    np.testing.assert_allclose(_act(model, perm), _act(model, obs), rtol=0, atol=ATOL)
    with torch.no_grad():
        f, fp = (model.policy.extract_features(torch.as_tensor(o), model.policy.features_extractor)
                 for o in (obs, perm))
    np.testing.assert_allclose(fp.numpy(), f.numpy(), rtol=0, atol=ATOL)
    # the same permutation does move a flat MLP's actions: it reads the robots by their slot
    mlp = PPO("MlpPolicy", _env(cfg), n_steps=16, batch_size=48, seed=1, device="cpu")
    assert np.abs(_act(mlp, perm) - _act(mlp, obs)).max() > 1e-3


def test_an_absent_obstacle_slot_is_masked_out() -> None:
    """Whatever an absent slot (present = 0) holds, the features are the same; with no obstacle
    present the pooled obstacle part is 0 and the 'any present' feature is 0."""
    model = _set_model()
    obs = _obs(CFG, seed=4)
    lay = robot_obs_layout(CFG.n_robots, CFG.obs_obstacles)
    slots = obs[:, lay["obstacles"]].reshape(len(obs), -1, OBSTACLE_FEATURES)
    absent = slots[..., 3] < 0.5
    noisy = slots.copy()
    noisy[absent, :3] = np.random.default_rng(5).uniform(-3, 3, (int(absent.sum()), 3))
    changed = obs.copy()
    changed[:, lay["obstacles"]] = noisy.reshape(len(obs), -1)
    ext = model.policy.features_extractor
    with torch.no_grad():
        f, fc = ext(torch.as_tensor(obs)), ext(torch.as_tensor(changed))
        none = obs.copy()
        none[:, lay["obstacles"]] = 0.0
        fn = ext(torch.as_tensor(none))
    np.testing.assert_array_equal(fc.numpy(), f.numpy())
    tail = 2 * 16 + 1  # the pooled obstacle part (mean, max of 16) and 'any present'
    assert (f[:, -1] == 1).all() and torch.count_nonzero(f[:, -tail:-1]) > 0
    assert torch.count_nonzero(fn[:, -tail:]) == 0


def test_a_team_seen_twice_over_gives_the_same_features() -> None:
    """Mean and max pool: an N = 7 observation whose 6 others are an N = 4 observation's 3
    others, each twice, gives the N = 4 features exactly (the pooled part does not grow with
    N, as a sum would)."""
    model = _set_model()
    obs4 = _obs(CFG, seed=6)
    cfg7 = CFG.replace(n_robots=7)
    lay4, lay7 = (robot_obs_layout(c.n_robots, c.obs_obstacles) for c in (CFG, cfg7))
    obs7 = np.zeros((len(obs4), obs_size(lay7)), np.float32)
    for name, sl in lay4.items():
        if name != "others":
            obs7[:, lay7[name]] = obs4[:, sl]
    obs7[:, lay7["others"]] = np.concatenate([obs4[:, lay4["others"]]] * 2, axis=1)
    p7 = for_n_robots(model, cfg7)
    with torch.no_grad():
        f4 = model.policy.features_extractor(torch.as_tensor(obs4))
        f7 = p7.features_extractor(torch.as_tensor(obs7))
    np.testing.assert_allclose(f7.numpy(), f4.numpy(), rtol=0, atol=ATOL)
    np.testing.assert_allclose(_act(p7, obs7), _act(model, obs4), rtol=0, atol=ATOL)


@pytest.mark.parametrize("n", [3, 4, 6, 8])
def test_the_same_weights_run_at_every_n(n: int) -> None:
    model = _set_model()
    cfg = CFG.replace(n_robots=n)
    policy = for_n_robots(model, cfg)
    d = obs_size(robot_obs_layout(n, cfg.obs_obstacles))
    assert policy.observation_space.shape == (d,) and policy.features_extractor.n_robots == n
    assert is_any_n(policy) and policy.robot_action == "direct"
    mine, theirs = policy.state_dict(), model.policy.state_dict()
    assert mine.keys() == theirs.keys()
    assert all(torch.equal(mine[k], theirs[k]) for k in mine)
    obs = _obs(cfg, seed=n)
    assert obs.shape == (3 * n, d)
    action = _act(policy, obs)
    assert action.shape == (3 * n, 2) and np.all(np.abs(action) <= 1)
    if n == CFG.n_robots:  # the training N: the model's own actions, exactly
        np.testing.assert_array_equal(action, _act(model, obs))
    else:  # the trained network cannot take them
        with pytest.raises(ValueError):
            model.predict(obs, deterministic=True)


def test_the_obstacle_slots_may_change_too() -> None:
    """A config gives K as well (the obstacles are pooled): the same weights at K = 5; a Box
    target keeps the model's K."""
    model = _set_model()
    cfg = CFG.replace(n_robots=5, obs_obstacles=5, n_obstacles=4)
    policy = for_n_robots(model, cfg)
    assert policy.features_extractor.n_obstacle_slots == 5
    assert _act(policy, _obs(cfg)).shape == (15, 2)
    box = spaces.Box(-1, 1, (obs_size(robot_obs_layout(6, CFG.obs_obstacles)),), np.float32)
    assert for_n_robots(model, box).features_extractor.n_robots == 6


def test_a_flat_policy_or_wrong_weights_are_refused() -> None:
    mlp = PPO("MlpPolicy", _env(CFG), n_steps=16, batch_size=48, device="cpu")
    with pytest.raises(ValueError, match="FlattenExtractor.*--features set"):
        for_n_robots(mlp, CFG.replace(n_robots=6))
    same = for_n_robots(mlp, CFG)  # its own N: the same weights, the same actions
    obs = _obs(CFG)
    np.testing.assert_array_equal(_act(same, obs), _act(mlp, obs))
    # kwargs that no longer describe the weights: the strict load names the mismatch
    model = _set_model()
    model.policy.features_extractor_kwargs = {**SET_KWARGS, "other_hidden": [16, 16]}
    with pytest.raises(ValueError, match="weights do not fit.*size mismatch"):
        for_n_robots(model, CFG.replace(n_robots=6))
    with pytest.raises(TypeError, match="model_or_policy"):
        for_n_robots(object(), CFG)
    with pytest.raises(TypeError, match="target"):
        for_n_robots(model, 6)


def test_bad_constructor_arguments_are_refused() -> None:
    box = spaces.Box(-1, 1, (obs_size(robot_obs_layout(4, 2)),), np.float32)
    RobotSetFeatures(box, n_obstacle_slots=2)
    with pytest.raises(ValueError, match="observation size .* n_obstacle_slots=3"):
        RobotSetFeatures(box, n_obstacle_slots=3)  # 35 = 9 + 4·3 + 14: no whole N
    with pytest.raises(ValueError, match="n_obstacle_slots"):
        RobotSetFeatures(box, n_obstacle_slots=-1)
    with pytest.raises(ValueError, match="other_hidden"):
        RobotSetFeatures(box, other_hidden=[])
    with pytest.raises(TypeError, match="obstacle_hidden"):
        RobotSetFeatures(box, obstacle_hidden=16)
    assert [n_robots_from_obs(obs_size(robot_obs_layout(n, 2)), 2) for n in (2, 3, 8)] == [2, 3, 8]


# -- training and evaluation ---------------------------------------------------------------------
TINY = ["--num-envs", "2", "--n-steps", "32", "--batch-size", "64", "--n-epochs", "1",
        "--eval-freq", "1024", "--eval-episodes", "2", "--no-progress-bar", "--no-tensorboard",
        "--prey", "straight", "--config", "max_cycles=40"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run of ``train predators --features set`` (N = 4, 2048 robot-steps: 8 updates)."""
    runs = tmp_path_factory.mktemp("runs")
    assert predators.main([*TINY, "--features", "set", "--total-timesteps", "2048",
                           "--runs-dir", str(runs), "--name", "s"]) == 0
    return runs / "s"


def test_default_features_are_the_flat_mlp() -> None:
    args = predators.PredatorArgs(total_timesteps=64, progress_bar=False, tensorboard=False)
    assert args.features == "mlp" and args.features_kwargs() == {}
    with pytest.raises(ValueError, match="features"):
        predators.PredatorArgs(features="attention")


def test_features_set_trains_a_policy_that_runs_at_another_n(trained: Path) -> None:
    record = json.loads((trained / "args.json").read_text())
    assert record["args"]["features"] == "set"
    model = safe_load.load_sb3(trained / "last.zip")  # no pickle runs: the class is allowed
    ext = model.policy.features_extractor
    assert type(ext) is RobotSetFeatures and ext.n_robots == 4
    assert model.policy.features_extractor_kwargs == {"n_obstacle_slots": 2,
                                                     "other_hidden": [32, 32],
                                                     "obstacle_hidden": [16, 16]}
    assert model.num_timesteps == 2048
    # it learned: its weights moved from the seeded initial ones
    args = predators.PredatorArgs(runs_dir=str(trained.parent), name="init", features="set",
                                  prey="straight", total_timesteps=64, progress_bar=False,
                                  tensorboard=False)
    init = models.make_model(args, predators.make_env(args, 0, None), trained.parent / "init")
    moved = [k for k, v in init.policy.state_dict().items()
             if not torch.equal(v, model.policy.state_dict()[k])]
    assert any(k.startswith("features_extractor.other_net") for k in moved)
    cfg4 = HuntingConfig(scenario="random", n_robots=4, prey="straight")
    obs4 = _obs(cfg4)
    np.testing.assert_array_equal(_act(for_n_robots(model, cfg4), obs4), _act(model, obs4))
    six = for_n_robots(model, cfg4.replace(n_robots=6))
    assert _act(six, _obs(cfg4.replace(n_robots=6))).shape == (18, 2)


def test_evaluate_runs_a_set_policy_on_a_cell_of_another_n(trained: Path, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]
                                                            ) -> None:
    """``hunting-env evaluate`` runs the N = 4 set policy on random-n3-fast (N = 3) instead of
    skipping it, and its episodes there are those of the weights rebuilt for N = 3."""
    from hunting_env.cli import main

    rc = main(["evaluate", "--no-progress", "--predators", f"set={trained / 'last.zip'}",
               "--prey", "straight", "--scenarios", "random", "random-n3-fast", "--episodes",
               "2", "--max-cycles", "30", "--no-plots", "--no-gif", "--out",
               str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 0 and "skipped" not in err, err
    report = json.loads((tmp_path / "o" / "results.json").read_text())
    assert report["settings"]["skipped"] == []
    assert {(r["predator"], r["scenario"]) for r in report["results"]} == {
        ("set", "random"), ("set", "random-n3-fast")}
    with open(tmp_path / "o" / "episodes.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["scenario"] == "random-n3-fast"]
    model = safe_load.load_sb3(trained / "last.zip")
    cfg3 = ev.scenario_config("random-n3-fast", max_cycles=30).replace(prey="straight")
    batch = ev.run_episodes(cfg3, 2, 0, robot_policy=for_n_robots(model, cfg3))
    assert [float(r["min_separation"]) for r in rows] == pytest.approx(
        [r["min_separation"] for r in batch.records], rel=1e-9)


def test_the_cell_plan_keeps_a_set_policy_at_every_n() -> None:
    """The benchmark and evaluate plan (``plan_cells``): a set policy fits cells of N = 3–8,
    each run by the weights rebuilt for its N; a flat policy of N = 4 only fits N = 4."""
    from hunting_env.baselines.evaluate.run import plan_cells, side_robot_policy

    cfgs = {f"n{n}": CFG.replace(n_robots=n) for n in (3, 4, 5, 6, 7, 8)}
    model = _set_model()
    side = ev.resolve_predator(model, CFG, "set", configs=list(cfgs.values()))
    mlp = ev.resolve_predator(PPO("MlpPolicy", _env(CFG), n_steps=16, batch_size=48,
                                  device="cpu"), CFG, "mlp", configs=list(cfgs.values()))
    prey = ev.resolve_prey("straight", CFG)
    combos, notes = plan_cells([side, mlp], [prey], list(cfgs), cfgs, None)
    assert {(p.label, s) for p, _, s in combos} == {
        *(("set", s) for s in cfgs), ("mlp", "n4")}
    assert len(notes) == 5 and all("'mlp'" in n for n in notes)
    for name, cfg in cfgs.items():
        policy = side_robot_policy(side, cfg, 0)
        assert policy.features_extractor.n_robots == cfg.n_robots, name
        assert side_robot_policy(side, cfg, 1) is policy  # built once per N


def test_the_example_reports_one_policy_at_every_n(trained: Path) -> None:
    """``examples/set_policy_any_n.py``: one row per N and predator, the policy's rows those
    of its weights rebuilt for that N (the N = 6 row equals a direct run)."""
    import importlib.util

    from hunting_env.train.evaluation import evaluate_matchup

    path = Path(__file__).resolve().parents[1] / "examples" / "set_policy_any_n.py"
    spec = importlib.util.spec_from_file_location("set_policy_any_n", path)
    assert spec is not None and spec.loader is not None
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    model = safe_load.load_sb3(trained / "last.zip")
    rows = example.report_any_n(model, (3, 6, 8), episodes=2, prey="straight", max_cycles=20)
    assert [(r["N"], r["predators"]) for r in rows] == [
        (n, who) for n in (3, 6, 8) for who in ("policy", "paper controller")]
    cfg6 = HuntingConfig(scenario="random", prey="straight", max_cycles=20, n_robots=6)
    direct = evaluate_matchup(cfg6, 2, 10_000, robot_policy=for_n_robots(model, cfg6))
    assert {k: rows[2][k] for k in direct} == pytest.approx(direct, nan_ok=True)
    assert example.markdown(rows).count("\n") == 2 + len(rows) - 1


def test_init_carries_set_weights_to_a_run_of_another_n(trained: Path) -> None:
    """``--init`` from the N = 4 set policy into an N = 6 run loads every weight exactly (the
    shapes do not depend on N); a flat policy's ``--init`` into it is refused."""
    args = predators.PredatorArgs(runs_dir=str(trained.parent), name="n6", features="set",
                                  prey="straight", total_timesteps=64, progress_bar=False,
                                  tensorboard=False, init=str(trained / "last.zip"),
                                  config=("n_robots=6",))
    model = models.make_model(args, predators.make_env(args, 0, None), trained.parent / "n6")
    assert model.observation_space.shape == (obs_size(robot_obs_layout(6, 2)),)
    saved = safe_load.load_sb3(trained / "last.zip").policy.state_dict()
    assert all(torch.equal(v, saved[k]) for k, v in model.policy.state_dict().items())
    flat = PPO("MlpPolicy", _env(HuntingConfig(n_robots=6)), n_steps=16, batch_size=48,
               device="cpu")
    flat.save(trained.parent / "flat6.zip")
    bad = dataclasses.replace(args, init=str(trained.parent / "flat6.zip"))
    with pytest.raises(ValueError, match="--init.*--features set"):
        models.make_model(bad, predators.make_env(bad, 0, None), trained.parent / "n6")
