"""Training scripts: argument parsing, run folders, tiny smoke runs, resume, shipped policies."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO, SAC  # noqa: E402

from hunting_env.core.config import HuntingConfig  # noqa: E402
from hunting_env.core.observe import obs_size, prey_obs_layout, robot_obs_layout  # noqa: E402
from train import cli, common, predators, prey, selfplay  # noqa: E402

POLICIES = Path(__file__).resolve().parents[1] / "baselines" / "policies"
CFG = HuntingConfig()
PREY_D = obs_size(prey_obs_layout(CFG.n_robots, CFG.obs_obstacles))
ROBOT_D = obs_size(robot_obs_layout(CFG.n_robots, CFG.obs_obstacles))
# Tiny budgets: short episodes so resets, evaluations and checkpoints all happen in ~1 s.
TINY = ["--num-envs", "2", "--n-steps", "32", "--batch-size", "32", "--n-epochs", "1",
        "--net-arch", "8", "--eval-freq", "64", "--eval-episodes", "2", "--no-progress-bar",
        "--config", "max_cycles=40"]


def _tiny(tmp_path: Path, *extra: str) -> list[str]:
    return [*TINY, "--runs-dir", str(tmp_path), *extra]


# -- arguments ---------------------------------------------------------------------------------
def test_args_are_generated_from_documented_fields() -> None:
    args = common.parse_args(prey.PreyArgs, ["--total-timesteps", "123", "--net-arch", "16", "8",
                                             "--no-tensorboard", "--algo", "sac",
                                             "--config", "prey_speed=2.5", "scenario=paper"],
                             "p", "d")
    assert args.total_timesteps == 123 and args.net_arch == (16, 8)
    assert args.tensorboard is False and args.algo == "sac"
    cfg = args.hunting_config()
    assert cfg.prey_speed == 2.5 and cfg.scenario == "paper"
    docs = common.field_docs(prey.PreyArgs)
    # every field is documented, base class and subclass alike
    missing = [f for f in prey.PreyArgs.__dataclass_fields__ if not docs.get(f)]
    assert missing == []
    assert "Robot policy" in docs["predators"]
    help_text = common.build_parser(prey.PreyArgs, "p", "d").format_help()
    assert "--total-timesteps" in help_text and "Training samples to collect" in help_text
    # a subclass re-documents an inherited field
    assert "per side per round" in common.field_docs(selfplay.SelfPlayArgs)["total_timesteps"]


@pytest.mark.parametrize("cls, kwargs, names", [
    (prey.PreyArgs, {"algo": "dqn"}, ["--algo", "ppo", "sac"]),
    (predators.PredatorArgs, {"algo": "sac"}, ["--algo", "ppo"]),
    (predators.PredatorArgs, {"prey": "wolf"}, ["--prey", "apollonius"]),
    (prey.PreyArgs, {"predators": "nope.zip"}, ["--predators", ".zip"]),
    (prey.PreyArgs, {"num_envs": 0}, ["--num-envs", ">= 1"]),
    (prey.PreyArgs, {"gamma": 1.5}, ["--gamma", "(0, 1]"]),
    (prey.PreyArgs, {"net_arch": ()}, ["--net-arch"]),
    (prey.PreyArgs, {"resume": "missing.zip"}, ["--resume", "checkpoint"]),
    (prey.PreyArgs, {"device": "tpu"}, ["--device", "cpu"]),
    (prey.PreyArgs, {"config": ("bogus=1",)}, ["--config", "bogus"]),
    (prey.PreyArgs, {"config": ("prey_speed=-1",)}, ["--config", "prey_speed"]),
    (prey.PreyArgs, {"config": ("novalue",)}, ["key=value"]),
    (prey.PreyArgs, {"scenario": "maze"}, ["--scenario", "paper"]),
    (predators.PredatorArgs, {"shaping": -1.0}, ["--shaping", ">= 0"]),
    (selfplay.SelfPlayArgs, {"rounds": 0}, ["--rounds", ">= 1"]),
    (selfplay.SelfPlayArgs, {"robots_start": "none.zip"}, ["--robots-start", ".zip"]),
    (selfplay.SelfPlayArgs, {"prey": "wolf"}, ["--prey", "apollonius"]),
    (prey.PreyArgs, {"lr_schedule": "cosine"}, ["--lr-schedule", "linear"]),
])
def test_bad_arguments_raise_clear_errors(cls: type, kwargs: dict, names: list[str]) -> None:
    with pytest.raises(ValueError) as err:
        cls(**kwargs)
    for name in names:
        assert name in str(err.value)


def test_cli_dispatch(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["wolves"]) == 2
    assert "unknown mode 'wolves'" in capsys.readouterr().err
    assert cli.main([]) == 0
    assert "selfplay" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        cli.main(["predators", "--help"])
    assert exc.value.code == 0
    assert "--prey" in capsys.readouterr().out


# -- smoke runs --------------------------------------------------------------------------------
def _record(run: Path) -> dict:
    return json.loads((run / "args.json").read_text())


def test_prey_smoke_run_resume_and_refusal(tmp_path: Path) -> None:
    assert prey.main(_tiny(tmp_path, "--total-timesteps", "128", "--name", "p")) == 0
    run = tmp_path / "p"
    rec = _record(run)
    assert rec["args"]["total_timesteps"] == 128 and rec["config"]["max_cycles"] == 40
    assert rec["command"][:3] == ["hunting-env", "train", "prey"] and "--name" in rec["command"]
    assert {"python", "numpy", "torch", "stable_baselines3", "gymnasium", "pettingzoo",
            "hunting_env"} <= set(rec["versions"])
    for name in ("last.zip", "best.zip", "evaluations.json", "timing.json"):
        assert (run / name).is_file(), name
    assert any((run / "tb").rglob("events.out.tfevents.*"))
    evals = json.loads((run / "evaluations.json").read_text())
    assert evals[-1]["timesteps"] == 128 and 0.0 <= evals[-1]["enclosure_rate"] <= 1.0
    model = PPO.load(run / "last.zip", device="cpu")
    action, _ = model.predict(np.zeros(PREY_D, dtype=np.float32), deterministic=True)
    assert action.shape == (2,)
    before = model.num_timesteps
    assert before == 128

    # the same run folder again is refused, naming the ways out
    with pytest.raises(FileExistsError, match="--overwrite"):
        prey.main(_tiny(tmp_path, "--total-timesteps", "64", "--name", "p"))

    prey.main(_tiny(tmp_path, "--total-timesteps", "64", "--name", "p",
                    "--resume", str(run / "last.zip")))
    after = PPO.load(run / "last.zip", device="cpu").num_timesteps
    assert after > before and after == 192
    rec = _record(run)
    assert rec["args"]["resume"].endswith("last.zip") and len(rec["previous_segments"]) == 1


def test_prey_sac_smoke(tmp_path: Path) -> None:
    prey.main(_tiny(tmp_path, "--algo", "sac", "--total-timesteps", "96", "--batch-size", "16",
                    "--name", "s", "--export", str(tmp_path / "exported.zip")))
    assert SAC.load(tmp_path / "s" / "last.zip", device="cpu").num_timesteps == 96
    # the export is the best evaluated model (evaluations at 64 and at the end, 96)
    model = SAC.load(tmp_path / "exported.zip", device="cpu")
    best = [e for e in json.loads((tmp_path / "s" / "evaluations.json").read_text())
            if e["best"]][-1]
    assert model.num_timesteps == best["timesteps"]
    action, _ = model.predict(np.zeros((3, PREY_D), dtype=np.float32))
    assert action.shape == (3, 2) and np.all(np.abs(action) <= 1)


def test_predators_smoke_run(tmp_path: Path) -> None:
    predators.main(_tiny(tmp_path, "--total-timesteps", "256", "--prey", "straight",
                         "--name", "r"))
    run = tmp_path / "r"
    assert _record(run)["config"]["prey"] == "straight"
    model = PPO.load(run / "best.zip", device="cpu")
    action, _ = model.predict(np.zeros((4, ROBOT_D), dtype=np.float32))
    assert action.shape == (4, 2)
    # one row per robot per world: 2 worlds × 4 robots = 8 samples per step
    last = PPO.load(run / "last.zip", device="cpu")
    assert last.n_envs == 8 and last.num_timesteps == 256


def test_predators_against_a_learned_prey_and_selfplay(tmp_path: Path) -> None:
    out = selfplay.train(selfplay.SelfPlayArgs(
        runs_dir=str(tmp_path), name="sp", rounds=2, total_timesteps=128, num_envs=2, n_steps=32,
        batch_size=32, n_epochs=1, net_arch=(8,), eval_freq=0, eval_episodes=2,
        progress_bar=False, tensorboard=False, config=("max_cycles=40",)))
    run = Path(out["run_dir"])
    rows = json.loads((run / "selfplay.json").read_text())
    assert [r["round"] for r in rows] == [0, 1]
    for key in selfplay.MATCHUPS:
        assert 0.0 <= rows[-1][key]["enclosure_rate"] <= 1.0
    assert (run / "selfplay.png").stat().st_size > 1000
    # each side's model carried over: round 1 continued round 0's step count
    for side in ("prey", "predators"):
        steps = [PPO.load(run / f"round{k}_{side}" / "last.zip").num_timesteps for k in (0, 1)]
        assert steps[1] > steps[0] >= 128, side
    # round 1's robots trained against round 0's prey policy (a .zip, not a scripted name)
    assert _record(run / "round1_predators")["args"]["prey"].endswith("round0_prey/last.zip")


# -- shipped policies --------------------------------------------------------------------------
def _shipped(name: str) -> Path:
    path = POLICIES / name
    if not path.exists():
        pytest.skip(f"{path} not shipped yet (train it with the default command)")
    assert path.stat().st_size <= 2 * 1024 * 1024
    return path


def test_shipped_prey_outlasts_every_scripted_prey() -> None:
    """The claim in the report, on 16 random scenarios against the paper's controller."""
    from baselines.evaluate import evaluate

    path = _shipped("prey_ppo.zip")
    scripted = ["straight", "sinusoid", "turn", "apollonius", "repulsive", "gap"]
    report = evaluate(predators=["deviated"], prey=[*scripted, str(path)], scenarios=["random"],
                      episodes=16, seed=0, out=None, gif=False, plots=False, progress=False)
    rows = {r["prey"]: r for r in report["results"]}
    learned = rows[path.stem]
    assert learned["episodes"] == 16
    for name in scripted:
        # survival time, with episodes never enclosed counted at the full episode length
        assert learned["episode_time_mean"] > rows[name]["episode_time_mean"], name
        assert learned["enclosure_rate"] <= rows[name]["enclosure_rate"], name


def test_shipped_predators_load_and_run() -> None:
    from baselines.evaluate import evaluate

    path = _shipped("predators_ppo.zip")
    model = PPO.load(path, device="cpu")
    action, _ = model.predict(np.zeros((8, ROBOT_D), dtype=np.float32), deterministic=True)
    assert action.shape == (8, 2)
    report = evaluate(predators=[str(path)], prey=["apollonius"], scenarios=["random"],
                      episodes=4, seed=0, out=None, gif=False, plots=False, progress=False)
    row = report["results"][0]
    assert row["episodes"] == 4 and 0.0 <= row["enclosure_rate"] <= 1.0
    assert row["path_length_mean"] > 1.0  # the robots move


def test_formation_shaping_penalty_is_zero_at_enclosure_and_largest_outside() -> None:
    from hunting_env.core.sim import HuntingSim
    from hunting_env.vector import PredatorsSB3VecEnv

    cfg = HuntingConfig(scenario="random", prey="straight")
    shaping = predators.FormationShaping(PredatorsSB3VecEnv(1, cfg, prey="straight"), cfg, 0.1)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=3)
    # nobody in formation at the start: the largest penalty, N
    assert np.all(shaping.penalty(sim.robot_obs[0]) == cfg.n_robots)
    while True:
        out = sim.step()  # the paper's controller
        if out.terminated[0]:
            break
        assert not out.truncated[0]
    # enclosure holds: within ε_r = 0.1 m of l0 = 2 m and ε_g = 5° of 90° on both sides
    end = shaping.penalty(sim.robot_obs[0])
    assert np.all(end <= 0.1 / 2 + (5 + 5) / (2 * 90) + 1e-6)
