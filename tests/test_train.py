"""Training scripts: argument parsing, run folders, tiny smoke runs, resume, shipped policies."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402
from hunting_env.train import args as train_args  # noqa: E402
from hunting_env.train import callbacks, cli, common, models, predators, prey, selfplay  # noqa: E402
from stable_baselines3 import PPO, SAC  # noqa: E402

from hunting_env.core.config import HuntingConfig  # noqa: E402
from hunting_env.core.observe import obs_size, prey_obs_layout, robot_obs_layout  # noqa: E402
from hunting_env.policies import safe_load  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
POLICIES = ROOT / "baselines" / "policies"
CFG = HuntingConfig()
PREY_D = obs_size(prey_obs_layout(CFG.n_robots, CFG.obs_obstacles))
ROBOT_D = obs_size(robot_obs_layout(CFG.n_robots, CFG.obs_obstacles))
# Tiny budgets: short episodes so resets, evaluations and checkpoints all happen in ~1 s.
TINY = ["--num-envs", "2", "--n-steps", "32", "--batch-size", "32", "--n-epochs", "1",
        "--net-arch", "8", "--eval-freq", "64", "--eval-episodes", "2", "--no-progress-bar",
        "--config", "max_cycles=40"]


def _tiny(tmp_path: Path, *extra: str) -> list[str]:
    return [*TINY, "--runs-dir", str(tmp_path), *extra]


def _kwargs(tmp_path: Path) -> dict[str, Any]:
    """TINY as dataclass arguments."""
    return {"runs_dir": str(tmp_path), "num_envs": 2, "n_steps": 32, "batch_size": 32,
            "n_epochs": 1, "net_arch": (8,), "eval_freq": 64, "eval_episodes": 2,
            "progress_bar": False, "tensorboard": False, "config": ("max_cycles=40",)}


# -- arguments ---------------------------------------------------------------------------------
def _field_docs(cls: type) -> dict[str, str]:
    """The docstring under each dataclass field of ``cls`` and its bases."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        body = ast.parse(textwrap.dedent(inspect.getsource(klass))).body[0].body
        for node, nxt in zip(body, body[1:], strict=False):
            if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                    and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)):
                docs[node.target.id] = nxt.value.value
    return docs


def _help(cls: type, capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as exc:
        train_args.parse_args(cls, ["--help"], "p")
    assert exc.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("cls", [prey.PreyArgs, predators.PredatorArgs, selfplay.SelfPlayArgs])
def test_help_documents_every_option(cls: type, capsys: pytest.CaptureFixture[str]) -> None:
    text = _help(cls, capsys)
    squeezed = re.sub(r"[\s│]", "", text)  # tyro wraps lines inside a box
    docs = _field_docs(cls)
    for f in dataclasses.fields(cls):
        assert "--" + f.name.replace("_", "-") in text, f.name
        doc = docs.get(f.name, "")
        assert doc and "\n" not in doc, f"{f.name}: one-line docstring expected (tyro's help)"
        assert re.sub(r"\s", "", doc) in squeezed, f.name
    assert "Target total" in text  # --total-timesteps says what it counts
    assert train_args.help_text(cls, "p") == text
    assert common.build_parser(cls, "p").format_help() == text  # what train.rllib's tests use


def test_args_parse_types_flags_and_repeated_config() -> None:
    args = train_args.parse_args(prey.PreyArgs, [
        "--total-timesteps", "123", "--net-arch", "16", "8", "--no-tensorboard", "--algo", "sac",
        "--config", "prey_speed=2.5", "--seed", "3", "--config", "n_obstacles=3",
        "max_cycles=50"], "p")
    assert args.total_timesteps == 123 and args.net_arch == (16, 8) and args.seed == 3
    assert args.tensorboard is False and args.algo == "sac"
    # every --config occurrence counts, not only the last one
    assert args.config == ("prey_speed=2.5", "n_obstacles=3", "max_cycles=50")
    cfg = args.hunting_config()
    assert (cfg.prey_speed, cfg.n_obstacles, cfg.max_cycles) == (2.5, 3, 50)
    assert train_args.merge_repeated(["--config=a=1", "--x", "2", "--config", "b=2"]) == [
        "--x", "2", "--config", "a=1", "b=2"]


@pytest.mark.parametrize("cls, kwargs, names", [
    (prey.PreyArgs, {"algo": "dqn"}, ["--algo", "ppo", "sac"]),
    (predators.PredatorArgs, {"algo": "sac"}, ["--algo", "ppo"]),
    (predators.PredatorArgs, {"prey": "wolf"}, ["--prey", "apollonius"]),
    (prey.PreyArgs, {"predators": "nope.zip"}, ["--predators", ".zip"]),
    (prey.PreyArgs, {"num_envs": 0}, ["--num-envs", ">= 1"]),
    (prey.PreyArgs, {"gamma": 1.5}, ["--gamma", "(0, 1]"]),
    (prey.PreyArgs, {"net_arch": ()}, ["--net-arch"]),
    (prey.PreyArgs, {"resume": "missing"}, ["--resume", "run folder"]),
    (prey.PreyArgs, {"init": "missing.zip"}, ["--init", ".zip"]),
    (prey.PreyArgs, {"device": "tpu"}, ["--device", "cpu"]),
    (prey.PreyArgs, {"config": ("bogus=1",)}, ["--config", "bogus", "no such setting"]),
    (prey.PreyArgs, {"config": ("prey_sped=1",)}, ["did you mean prey_speed"]),
    (prey.PreyArgs, {"config": ("prey_speed=-1",)}, ["--config", "prey_speed"]),
    (prey.PreyArgs, {"config": ("novalue",)}, ["key=value"]),
    (prey.PreyArgs, {"config": ("max_cycles=5", "max_cycles=6")}, ["max_cycles", "twice"]),
    (prey.PreyArgs, {"scenario": "maze"}, ["--scenario", "paper"]),
    (predators.PredatorArgs, {"shaping": -1.0}, ["--shaping", ">= 0"]),
    (selfplay.SelfPlayArgs, {"rounds": 0}, ["--rounds", ">= 1"]),
    (selfplay.SelfPlayArgs, {"robots_start": "none.zip"}, ["--robots-start", ".zip"]),
    (selfplay.SelfPlayArgs, {"prey": "wolf"}, ["--prey", "apollonius"]),
    (selfplay.SelfPlayArgs, {"prey_refs": ("wolf",)}, ["--prey-refs", "straight"]),
    (prey.PreyArgs, {"lr_schedule": "cosine"}, ["--lr-schedule", "linear"]),
])
def test_bad_arguments_raise_clear_errors(cls: type, kwargs: dict, names: list[str]) -> None:
    with pytest.raises(ValueError) as err:
        cls(**kwargs)
    for name in names:
        assert name in str(err.value)


@pytest.mark.parametrize("cls, kwargs, key, why", [
    # the prey trainer's prey is the policy: the scripted prey and its parameters do nothing
    (prey.PreyArgs, {}, "prey", "being trained"),
    (prey.PreyArgs, {}, "apollonius_headings", "does not read"),
    (prey.PreyArgs, {}, "reward_formation", "robot reward"),
    (prey.PreyArgs, {"predators": "PREDATORS"}, "tracking", "--predators"),
    (prey.PreyArgs, {}, "scenario", "--scenario"),
    (predators.PredatorArgs, {}, "prey", "--prey"),
    (predators.PredatorArgs, {"prey": "apollonius"}, "sinusoid_amplitude", "does not read"),
    (predators.PredatorArgs, {}, "avoidance", "policy being trained"),
    (selfplay.SelfPlayArgs, {}, "prey", "--prey"),
])
def test_ignored_config_keys_are_errors(cls: type, kwargs: dict, key: str, why: str,
                                        request: pytest.FixtureRequest) -> None:
    if kwargs.get("predators") == "PREDATORS":  # a direct robot policy (conftest.py)
        kwargs = {"predators": str(request.getfixturevalue("robot_ppo_files")["npz"])}
    with pytest.raises(ValueError, match=f"--config {key}=.*{re.escape(why)}"):
        cls(**kwargs, config=(f"{key}=1",))


def test_keys_the_trainer_reads_are_allowed() -> None:
    assert prey.PreyArgs(config=("tracking='pure'", "prey_speed=2.5")).hunting_config(
    ).controller.tracking == "pure"  # the paper's robots read it
    assert predators.PredatorArgs(prey="sinusoid", config=("sinusoid_amplitude=0.3",)
                                  ).hunting_config().sinusoid_amplitude == 0.3


def test_cli_dispatch(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["wolves"]) == 2
    assert "unknown mode 'wolves'" in capsys.readouterr().err
    assert cli.main([]) == 0
    assert "selfplay" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        cli.main(["predators", "--help"])
    assert exc.value.code == 0
    assert "--prey" in capsys.readouterr().out


def test_cli_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # a parse or validation error: tyro's message, exit status 2, no traceback
    with pytest.raises(SystemExit) as exc:
        cli.main(["prey", "--num-envs", "0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--num-envs=0 is invalid" in err and "Traceback" not in err
    # a set-up refusal: one line
    assert cli.main(["prey", "--resume", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("hunting-env train prey: error: --resume")


def test_missing_extra_names_the_install_command(monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    def missing(name: str) -> None:
        raise ModuleNotFoundError("No module named 'stable_baselines3'", name="stable_baselines3")

    monkeypatch.setattr(cli.importlib, "import_module", missing)
    assert cli.main(["prey"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("hunting-env train needs stable-baselines3 (the [train] extra)")
    assert 'pip install "hunting-env[train]"' in err

    def broken(name: str) -> None:  # an unrelated import error is not disguised
        raise ModuleNotFoundError("No module named 'hunting_env.nope'", name="hunting_env.nope")

    monkeypatch.setattr(cli.importlib, "import_module", broken)
    with pytest.raises(ModuleNotFoundError):
        cli.main(["prey"])


# -- runs, resume, Ctrl-C ----------------------------------------------------------------------
def _record(run: Path) -> dict:
    return json.loads((run / "args.json").read_text())


def _evaluations(run: Path) -> list[dict]:
    return json.loads((run / "evaluations.json").read_text())


def _steps(path: Path) -> int:
    return PPO.load(path, device="cpu").num_timesteps


def test_prey_run_folder_resume_and_refusal(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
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
    assert _evaluations(run)[-1]["timesteps"] == 128
    model = PPO.load(run / "last.zip", device="cpu")
    action, _ = model.predict(np.zeros(PREY_D, dtype=np.float32), deterministic=True)
    assert action.shape == (2,) and model.num_timesteps == 128
    out = capsys.readouterr().out
    assert "enclosure rate" in out and "128 of 128" in out  # the result table

    # the same run folder again is refused, naming the ways out
    assert cli.main(["prey", *_tiny(tmp_path, "--total-timesteps", "64", "--name", "p")]) == 2
    err = capsys.readouterr().err
    assert "--overwrite" in err and "--resume" in err and "Traceback" not in err
    # --total-timesteps is the target total: a finished run needs a larger one
    with pytest.raises(SystemExit):
        cli.main(["prey", "--resume", str(run)])
    assert re.search(r"--total-timesteps=128 is invalid: allowed more than\s+the 128 steps",
                     capsys.readouterr().err)
    # a resumed run may not change what the checkpoint fixes
    assert cli.main(["prey", "--resume", str(run), "--total-timesteps", "256",
                     "--learning-rate", "0.1"]) == 2
    assert "--learning-rate=0.1 is invalid: allowed 0.0003" in capsys.readouterr().err

    # the run folder is enough: every other argument comes from its args.json
    assert prey.main(["--resume", str(run), "--total-timesteps", "256"]) == 0
    assert _steps(run / "last.zip") == 256
    rec = _record(run)
    assert rec["args"]["resume"] == str(run) and len(rec["previous_segments"]) == 1
    assert rec["args"]["num_envs"] == 2 and rec["config"]["max_cycles"] == 40
    steps = [e["timesteps"] for e in _evaluations(run)]
    assert steps == [64, 128, 192, 256]  # one schedule (every 64) across the two segments


def test_resume_from_best_drops_the_later_evaluations(tmp_path: Path) -> None:
    assert prey.main(_tiny(tmp_path, "--total-timesteps", "256", "--name", "b")) == 0
    run = tmp_path / "b"
    best = [e for e in _evaluations(run) if e["best"]][-1]["timesteps"]
    assert _steps(run / "best.zip") == best
    assert prey.main(["--resume", str(run / "best.zip"), "--total-timesteps", "320"]) == 0
    # the first segment's evaluations after best.zip's step are replaced by the second's
    steps = [e["timesteps"] for e in _evaluations(run)]
    assert steps == list(range(64, 321, 64)) and _steps(run / "last.zip") == 320


class _StopAt(callbacks.Interrupt):
    """Ctrl-C (a real SIGINT to this process) once the step count reaches ``at``."""

    at = 96

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.at and not self.requested:
            signal.raise_signal(signal.SIGINT)  # the installed handler, not KeyboardInterrupt
        return super()._on_step()


def test_ctrl_c_saves_last_zip_and_resume_continues(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(models, "Interrupt", _StopAt)
    before = signal.getsignal(signal.SIGINT)
    assert prey.main(_tiny(tmp_path, "--total-timesteps", "640", "--name", "c")) == 130
    run = tmp_path / "c"
    timing = json.loads((run / "timing.json").read_text())
    assert timing["interrupted"] is True and timing["timesteps"] == _steps(run / "last.zip")
    # stopped in the rollout 64..128: last.zip counts the 64 samples learned from
    assert timing["timesteps"] == 64
    evals = [e["timesteps"] for e in _evaluations(run)]
    assert evals == [64]  # no extra evaluation on Ctrl-C
    assert signal.getsignal(signal.SIGINT) is before  # the handler is restored

    monkeypatch.setattr(models, "Interrupt", callbacks.Interrupt)
    assert prey.main(["--resume", str(run)]) == 0  # to the recorded target, 640
    timing = json.loads((run / "timing.json").read_text())
    assert timing["interrupted"] is False and timing["timesteps"] == 640
    evals = [e["timesteps"] for e in _evaluations(run)]
    assert evals == list(range(64, 641, 64))


def test_sigint_to_a_training_process(tmp_path: Path) -> None:
    """A real Ctrl-C: the process saves last.zip, says how to resume and exits with 130."""
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "hunting_env.train.cli", "prey",
         *_tiny(tmp_path, "--total-timesteps", "10000000", "--name", "s")],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    evals = tmp_path / "s" / "evaluations.json"
    deadline = time.monotonic() + 120
    while not evals.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, out
    assert "resume with: hunting-env train prey --resume" in out and "Traceback" not in out
    timing = json.loads((tmp_path / "s" / "timing.json").read_text())
    assert timing["interrupted"] and timing["timesteps"] == _steps(tmp_path / "s" / "last.zip")
    assert not list((tmp_path / "s").glob(".*tmp*"))  # no half-written file left


def test_progress_bar_ends_at_the_real_total(tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    bars: list[callbacks.RichProgress] = []

    class Recording(callbacks.RichProgress):
        def _on_training_end(self) -> None:
            bars.append(self)
            super()._on_training_end()

    monkeypatch.setattr(models, "RichProgress", Recording)
    # 100 is no whole number of rollouts (2 worlds × 32 steps): PPO goes on to 128
    prey.main(_tiny(tmp_path, "--total-timesteps", "100", "--name", "g", "--progress-bar"))
    (bar,) = bars
    task = bar.progress.tasks[0]
    assert task.total == task.completed == 128 == _steps(tmp_path / "g" / "last.zip")


def test_prey_sac_smoke(tmp_path: Path) -> None:
    prey.main(_tiny(tmp_path, "--algo", "sac", "--total-timesteps", "96", "--batch-size", "16",
                    "--name", "s", "--export", str(tmp_path / "exported.zip")))
    assert SAC.load(tmp_path / "s" / "last.zip", device="cpu").num_timesteps == 96
    # the export is the best evaluated model (evaluations at 64 and at the end, 96)
    model = SAC.load(tmp_path / "exported.zip", device="cpu")
    best = [e for e in _evaluations(tmp_path / "s") if e["best"]][-1]
    assert model.num_timesteps == best["timesteps"]
    action, _ = model.predict(np.zeros((3, PREY_D), dtype=np.float32))
    assert action.shape == (3, 2) and np.all(np.abs(action) <= 1)


def test_predators_smoke_run_and_init(tmp_path: Path) -> None:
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
    # --init: a new run from those weights, counting from 0
    args = predators.PredatorArgs(**{**_kwargs(tmp_path), "name": "i", "prey": "straight",
                                     "init": str(run / "last.zip"), "total_timesteps": 64})
    model = models.make_model(args, predators.make_env(args, 0, None), tmp_path / "i")
    assert model.num_timesteps == 0
    for name, value in last.policy.state_dict().items():
        assert torch.equal(model.policy.state_dict()[name], value), name
    bad = dataclasses.replace(args, net_arch=(16,))
    with pytest.raises(ValueError, match="--init.*--net-arch 16"):
        models.make_model(bad, predators.make_env(bad, 0, None), tmp_path / "i")


def test_selfplay_rounds_and_resume(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    kwargs = {**_kwargs(tmp_path), "name": "sp", "rounds": 2, "total_timesteps": 128,
              "eval_freq": 0}
    # Ctrl-C in round 1's robots: round 0 is kept, the rounds stop

    class StopEarly(_StopAt):
        at = 8  # the first step (8 rows): nothing learned yet, last.zip holds the init weights

    calls: list[str] = []
    real_train = predators.train

    def counting(args: Any, extra: Any = None) -> Any:
        calls.append(args.name)
        if args.name == "round1_predators" and not args.resume:
            monkeypatch.setattr(models, "Interrupt", StopEarly)
        else:
            monkeypatch.setattr(models, "Interrupt", callbacks.Interrupt)
        return real_train(args, extra)

    monkeypatch.setattr(selfplay.predators_mod, "train", counting)
    out = selfplay.train(selfplay.SelfPlayArgs(**kwargs))
    run = Path(out["run_dir"])
    assert out["interrupted"] and [r["round"] for r in out["rounds"]] == [0]
    # round 1's robots start from round 0's frozen model (best.zip: weights; steps from 0) and
    # face the pool: the scripted references and round 0's prey
    rec = _record(run / "round1_predators")["args"]
    assert rec["init"].endswith("round0_predators/best.zip")
    assert rec["prey_pool"] == ["apollonius", "straight", str(run / "round0_prey" / "best.zip")]
    assert _record(run / "round0_predators")["args"]["prey_pool"] == ["apollonius", "straight"]
    assert _record(run / "round0_prey")["args"]["robot_pool"] == [
        "paper", str(run / "round0_predators" / "best.zip")]
    round0 = (run / "round0_prey" / "last.zip").stat().st_mtime_ns

    out = selfplay.train(selfplay.SelfPlayArgs(**{**kwargs, "resume": str(run)}))
    rows = json.loads((run / "selfplay.json").read_text())
    assert not out["interrupted"] and [r["round"] for r in rows] == [0, 1]
    assert calls == ["round0_predators", "round1_predators", "round1_predators"]
    assert _record(run / "round1_predators")["args"]["resume"]  # the interrupted side resumed
    assert (run / "round0_prey" / "last.zip").stat().st_mtime_ns == round0  # finished: kept
    # the pools grow by one frozen policy of the other side per round
    assert [len(r["prey_pool"]) for r in rows] == [2, 3]
    assert [len(r["robot_pool"]) for r in rows] == [2, 3]
    assert rows[1]["robot_pool"][1] == rows[0]["robots"]
    for key in selfplay.MATCHUPS:
        assert 0.0 <= rows[-1][key]["enclosure_rate"] <= 1.0
    assert (run / "selfplay.png").stat().st_size > 1000
    # whole rollouts: 2 worlds × 32 steps for the prey, × 4 robots for the predators
    assert _steps(run / "round1_prey" / "last.zip") == 128
    assert _steps(run / "round1_predators" / "last.zip") == 256

    # the cross-play matrix: every robot side against every prey side, on the same episodes
    matrix = json.loads((run / "crossplay.json").read_text())
    assert matrix["robots"] == ["paper", "round0", "round1"]
    assert matrix["prey"] == ["apollonius", "straight", "round0", "round1"]
    assert len(matrix["cells"]) == 12
    for metric in ("enclosure_rate", "censored_time_to_enclose"):
        grid = np.array(matrix[metric])
        assert grid.shape == (3, 4) and np.isfinite(grid).all()
    assert rows[1]["paper_vs_prey"] == matrix["cells"]["paper vs round1"]
    assert set(matrix["not_worse"]["robots"]) == {"apollonius", "straight"}
    assert matrix["not_worse"]["prey"]["paper"]["from"] == "round0"
    assert isinstance(matrix["not_worse"]["ok"], bool)


def test_selfplay_without_pool_faces_the_latest_and_starts_in_the_matrix(tmp_path: Path) -> None:
    first = selfplay.train(selfplay.SelfPlayArgs(**{**_kwargs(tmp_path), "name": "a",
                                                     "rounds": 1, "total_timesteps": 64,
                                                     "eval_freq": 0, "plot": False}))
    r0 = first["rounds"][0]
    out = selfplay.train(selfplay.SelfPlayArgs(
        **{**_kwargs(tmp_path), "name": "b", "rounds": 1, "total_timesteps": 64, "eval_freq": 0,
           "pool": False, "freeze": "last", "prey_refs": (), "robots_start": r0["robots"],
           "prey_start": r0["prey"], "plot": False}))
    run = Path(out["run_dir"])
    rec = _record(run / "round0_predators")["args"]
    assert rec["prey"] == r0["prey"] and "prey_pool" not in rec  # the plain trainer
    assert _record(run / "round0_prey")["args"]["predators"] == str(
        run / "round0_predators" / "last.zip")
    assert out["rounds"][0]["prey"].endswith("round0_prey/last.zip")
    matrix = out["crossplay"]
    assert matrix["robots"] == ["paper", "start", "round0"]
    assert matrix["prey"] == ["apollonius", "start", "round0"]
    assert matrix["not_worse"]["prey"]["paper"]["from"] == "start"
    assert matrix["cells"]["start vs round0"]["episodes"] == 2


def test_opponent_pool_splits_worlds_among_its_members() -> None:
    from hunting_env.baselines.controllers import DeviatedPursuit, ScriptedPrey
    from hunting_env.baselines.evaluate import run_episodes

    cfg = HuntingConfig(scenario="random", max_cycles=60)
    # two copies of the paper's controller, each on half the worlds: the built-in robots bit
    # for bit (each member keeps its own memory; robot i of a world gets its own α)
    pool = selfplay.OpponentPool([DeviatedPursuit(cfg), DeviatedPursuit(cfg)], cfg.n_robots)
    ours = run_episodes(cfg, 5, 3, robot_policy=pool).records
    built_in = run_episodes(cfg, 5, 3).records
    for a, b in zip(ours, built_in, strict=True):
        assert a["time_to_enclose"] == b["time_to_enclose"] or (
            np.isnan(a["time_to_enclose"]) and np.isnan(b["time_to_enclose"]))
        assert a["path_length"] == b["path_length"]
    # routing: world b to member b mod 3, each member's action on its own rows
    prey_pool = selfplay.OpponentPool([ScriptedPrey("straight", cfg), ScriptedPrey("gap", cfg),
                                       ScriptedPrey("apollonius", cfg)], 1)
    assert prey_pool.member_of_rows(7).tolist() == [0, 1, 2, 0, 1, 2, 0]
    obs = np.random.default_rng(0).uniform(-1, 1, (7, PREY_D)).astype(np.float32)
    action, state = prey_pool.predict(obs)
    assert len(state) == 3 and action.shape == (7, 2)
    for k, member in enumerate(prey_pool.members):
        alone, _ = member.predict(obs[k::3])
        np.testing.assert_array_equal(action[k::3], alone)
    with pytest.raises(ValueError, match="whole worlds"):
        pool.predict(np.zeros((6, ROBOT_D), dtype=np.float32))


# -- shipped policies --------------------------------------------------------------------------
def _shipped(name: str) -> Path:
    path = POLICIES / name
    if not path.exists():
        pytest.skip(f"{path} not shipped yet (train it with the default command)")
    assert path.stat().st_size <= 2 * 1024 * 1024
    return path


def test_shipped_prey_outlasts_every_scripted_prey() -> None:
    """The claim in the report, on 16 random scenarios against the paper's controller."""
    from hunting_env.baselines.evaluate import evaluate

    from hunting_env.core.config import PREY_MODELS

    path = _shipped("prey_ppo.npz")
    scripted = list(PREY_MODELS)  # the v1 hard prey (jink, breakout) included
    report = evaluate(predators=["deviated"], prey=[*scripted, str(path)], scenarios=["random"],
                      episodes=16, seed=0, out=None, gif=False, plots=False, progress=False)
    rows = {r["prey"]: r for r in report["results"]}
    learned = rows[path.stem]
    assert learned["episodes"] == 16
    for name in scripted:
        # survival time, with episodes never enclosed counted at the full episode length
        assert learned["episode_time_mean"] > rows[name]["episode_time_mean"], name
        assert learned["enclosure_rate"] <= rows[name]["enclosure_rate"], name


def test_shipped_prey_survives_under_the_v1_capture_test() -> None:
    """Whatever the shipped prey does, a containment held for enclose_hold_time ends the
    episode: no episode has a longer containment that was not counted as an enclosure."""
    from hunting_env.baselines.evaluate import run_episodes

    cfg = HuntingConfig(scenario="random")
    model = safe_load.load_sb3(_shipped("prey_ppo.npz"))
    records = run_episodes(cfg, 16, 0, prey_policy=model).records
    for r in records:
        if r["longest_contained"] >= cfg.enclose_hold_time:
            assert r["enclosed"], r["seed"]
        else:
            assert not r["enclosed"], r["seed"]


def test_shipped_residual_predators_beat_the_paper_without_contact() -> None:
    """The shipped residual policy (README: 100 episodes per prey) on 16 random episodes: it
    runs in residual mode, encloses every one like the paper's controller, sooner on the same
    seeds, with no robot–robot or robot–obstacle contact."""
    from hunting_env.baselines.evaluate import evaluate

    path = _shipped("predators_residual.npz")
    assert safe_load.load_sb3(path).robot_action == "residual"
    report = evaluate(predators=["deviated", str(path)], prey=["apollonius", "straight"],
                      scenarios=["random"], episodes=16, seed=0, out=None, gif=False,
                      plots=False, progress=False)
    rows = {(r["predator"], r["prey"]): r for r in report["results"]}
    for prey_name in ("apollonius", "straight"):
        paper, learned = rows[("deviated", prey_name)], rows[("predators_residual", prey_name)]
        assert learned["enclosure_rate"] == paper["enclosure_rate"] == 1.0, prey_name
        assert learned["time_to_enclose_mean"] < paper["time_to_enclose_mean"], prey_name
        assert learned["robot_collision_episode_rate"] == 0.0, prey_name
        assert learned["obstacle_collision_episode_rate"] == 0.0, prey_name


def test_formation_shaping_penalty_is_zero_at_enclosure_and_largest_outside() -> None:
    from hunting_env.core.sim import HuntingSim
    from hunting_env.envs.sb3 import PredatorsSB3VecEnv

    cfg = HuntingConfig(scenario="random", prey="straight")
    shaping = predators.FormationShaping(PredatorsSB3VecEnv(1, cfg, prey="straight"), cfg, 0.1)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=3)
    # nobody in formation at the start: the largest penalty, N
    assert np.all(shaping.penalty(sim.robot_obs[0]) == cfg.n_robots)
    while True:
        out = sim.step()  # the paper's controller (stepping on past the capture)
        if np.isfinite(sim.metrics.time_to_formation[0]):
            break
        assert not out.truncated[0]
    # the formation test holds: within ε_r = 0.1 m of l0 = 2 m and ε_g = 5° of 90° both sides
    end = shaping.penalty(sim.robot_obs[0])
    assert np.all(end <= 0.1 / 2 + (5 + 5) / (2 * 90) + 1e-6)


def test_residual_predators_say_so_in_the_model(tmp_path: Path) -> None:
    from hunting_env.baselines.evaluate import resolve_predator

    predators.main(_tiny(tmp_path, "--total-timesteps", "256", "--prey", "straight",
                         "--name", "res", "--robot-action", "residual", "--log-std-init", "-2",
                         "--config", "tracking='pure'"))  # the controller's settings count now
    run = tmp_path / "res"
    assert _record(run)["config"]["robot_action"] == "residual"
    model = PPO.load(run / "last.zip", device="cpu")
    assert model.robot_action == "residual"
    assert float(model.policy.log_std.detach().mean()) == pytest.approx(-2, abs=0.1)
    side = resolve_predator(str(run / "last.zip"), HuntingConfig())
    assert side.robot_action == "residual"
    with pytest.raises(ValueError, match="--config robot_action=.*--robot-action"):
        predators.PredatorArgs(config=("robot_action='residual'",))
    # self-play trains direct robots: a residual start is refused before any round runs
    with pytest.raises(ValueError, match="--robots-start=.*direct robot policy"):
        selfplay.SelfPlayArgs(robots_start=str(run / "last.zip"))


def test_init_from_a_policy_of_the_other_robot_action_is_refused(robot_ppo_files: dict
                                                                 ) -> None:
    """A residual policy's weights under direct actions (or the reverse) are refused up front,
    naming both (read from the file's JSON: a .zip's data, an .npz's meta); direct and
    shielded ones start each other."""
    shipped = Path(predators.__file__).parent.parent / "baselines" / "policies"
    with pytest.raises(ValueError, match=r"--init=.*--robot-action direct.*--robot-action "
                                         r"residual"):
        predators.PredatorArgs(init=str(shipped / "predators_residual.npz"))
    for direct in (robot_ppo_files["npz"], robot_ppo_files["zip"]):
        with pytest.raises(ValueError, match=r"--init=.*--robot-action residual.*--robot-"
                                             r"action direct"):
            predators.PredatorArgs(init=str(direct), robot_action="residual")
    predators.PredatorArgs(init=str(shipped / "predators_residual.npz"),
                           robot_action="residual")  # the same: accepted
    # direct and shielded actions mean the same command: either starts the other
    predators.PredatorArgs(init=str(robot_ppo_files["npz"]), robot_action="shielded")
    predators.PredatorArgs(init=str(shipped / "predators_shielded.npz"), robot_action="direct")
    with pytest.raises(ValueError, match=r"--init=.*--robot-action residual.*--robot-"
                                         r"action shielded"):
        predators.PredatorArgs(init=str(shipped / "predators_shielded.npz"),
                               robot_action="residual")


def test_mixed_prey_env_is_its_parts_side_by_side(tmp_path: Path) -> None:
    from hunting_env.envs.sb3 import PredatorsSB3VecEnv

    args = predators.PredatorArgs(**{**_kwargs(tmp_path), "num_envs": 3, "prey": "apollonius",
                                     "mix_prey": ("straight",), "robot_action": "residual"})
    mixed = predators.make_env(args, 5, None)
    # worlds split 2 + 1; part j's worlds are seeded after the worlds of the parts before it
    assert [p.batch.num_envs for p in mixed.parts] == [2, 1]
    assert [p.cfg.prey for p in mixed.parts] == ["apollonius", "straight"]
    cfg = args.hunting_config()
    alone = [PredatorsSB3VecEnv(config=cfg, num_envs=2, seed=5, prey="apollonius"),
             PredatorsSB3VecEnv(config=cfg, num_envs=1, seed=7, prey="straight")]
    assert mixed.num_envs == 12
    np.testing.assert_array_equal(mixed.reset(), np.concatenate([e.reset() for e in alone]))
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(45):  # past max_cycles=40: the autoreset rows too
        act = rng.uniform(-1, 1, (12, 2)).astype(np.float32)
        mixed.step_async(act)
        obs, rew, done, infos = mixed.step_wait()
        parts = []
        for e, a in zip(alone, (act[:8], act[8:]), strict=True):
            e.step_async(a)
            parts.append(e.step_wait())
        np.testing.assert_array_equal(obs, np.concatenate([p[0] for p in parts]))
        np.testing.assert_array_equal(rew, np.concatenate([p[1] for p in parts]))
        np.testing.assert_array_equal(done, np.concatenate([p[2] for p in parts]))
        assert len(infos) == 12
        ended += sum("terminal_observation" in i for i in infos)
    assert ended >= 12  # every world's first episode ended within 45 steps
    # seed(s) numbers every world once
    assert mixed.seed(100) == [100, 100, 100, 100, 101, 101, 101, 101, 102, 102, 102, 102]
    assert mixed.get_attr("cfg", [0, 11])[1].prey == "straight"
    # the evaluation scores the mean over the prey, each prey's own metrics kept
    metrics = predators.evaluate_all_prey(args, cfg, None, None)
    for key in ("enclosure_rate", "censored_time_to_enclose"):
        assert metrics[key] == pytest.approx((metrics[f"apollonius_{key}"]
                                              + metrics[f"straight_{key}"]) / 2)
    assert metrics["episodes"] == 4


def test_mix_prey_arguments() -> None:
    with pytest.raises(ValueError, match="--mix-prey"):
        predators.PredatorArgs(mix_prey=("wolf",))
    with pytest.raises(ValueError, match="--mix-prey"):
        predators.PredatorArgs(prey="straight", mix_prey=("straight",))
    with pytest.raises(ValueError, match="--num-envs"):
        predators.PredatorArgs(num_envs=1, mix_prey=("straight",))
    # a field only one of the prey reads is allowed once that prey is trained against
    with pytest.raises(ValueError, match="does not read"):
        predators.PredatorArgs(prey="apollonius", config=("turn_rate=0.3",))
    predators.PredatorArgs(prey="apollonius", mix_prey=("turn",), config=("turn_rate=0.3",))


def test_mixed_prey_env_reads_indices_as_sb3_does(tmp_path: Path) -> None:
    """``MixedPreyVecEnv``'s ``get_attr``/``env_method``/``env_is_wrapped`` read ``indices`` as
    SB3's own VecEnvs do: a negative row counts from the end (it used to map to part 0), a row
    out of range raises ``IndexError``, and ``indices=[]`` calls no part's method."""
    args = predators.PredatorArgs(**{**_kwargs(tmp_path), "num_envs": 3, "prey": "apollonius",
                                     "mix_prey": ("straight",)})
    mixed = predators.make_env(args, 5, None)
    assert mixed.num_envs == 12  # rows 0–7: apollonius, 8–11: straight
    prey_of = [c.prey for c in mixed.get_attr("cfg")]
    assert prey_of == ["apollonius"] * 8 + ["straight"] * 4
    assert mixed.get_attr("cfg", indices=[-1])[0].prey == "straight"
    assert mixed.get_attr("cfg", indices=-12)[0].prey == "apollonius"
    for bad in ([12], [-13]):
        with pytest.raises(IndexError, match="out of range"):
            mixed.get_attr("cfg", indices=bad)
    calls = []
    for p in mixed.parts:
        p.batch.ping = lambda p=p: calls.append(p.cfg.prey) or p.cfg.prey
    assert mixed.env_method("ping", indices=[]) == [] and calls == []
    assert mixed.env_method("ping", indices=[9]) == ["straight"] and calls == ["straight"]
    mixed.close()
