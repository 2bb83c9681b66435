"""hunting_env.baselines.evaluate: the evaluation harness (``hunting-env evaluate``)."""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hunting_env.baselines import evaluate as ev
from hunting_env.baselines.controllers import (
    DeviatedPursuit,
    RandomPolicy,
    register_preset,
)

from hunting_env import policies, registry
from hunting_env.core import make_config
from hunting_env.core.rollout import run_scripted

SHIPPED_ROBOT = policies.path("predators_residual")
"""The shipped predator policy (an SB3 PPO model in the code-free .npz format, N = 4 robots)."""


# -- confidence intervals -------------------------------------------------------------------------
@pytest.mark.parametrize("k,n,lo,hi", [
    # Newcombe (1998), Stat. Med. 17:857, Table I, method 3 (Wilson score, no correction)
    (81, 263, 0.2553, 0.3662),
    (15, 148, 0.0624, 0.1605),
    (0, 20, 0.0, 0.1611),
    (1, 29, 0.0061, 0.1718),
])
def test_wilson_interval_matches_published_values(k, n, lo, hi):
    got = ev.wilson_interval(k, n)
    assert got[0] == pytest.approx(lo, abs=1e-4) and got[1] == pytest.approx(hi, abs=1e-4)


@pytest.mark.parametrize("k,n", [(3, 10), (50, 100), (99, 100)])
def test_wilson_bounds_solve_the_score_equation(k, n):
    """Each bound p solves |k/n − p| = z·sqrt(p(1 − p)/n) (the interval's definition)."""
    z = 1.959963984540054
    p_hat = k / n
    for p in ev.wilson_interval(k, n):
        assert abs(p_hat - p) == pytest.approx(z * math.sqrt(p * (1 - p) / n), rel=1e-9)


def test_wilson_edge_cases_and_errors():
    assert all(math.isnan(x) for x in ev.wilson_interval(0, 0))
    assert ev.wilson_interval(10, 10)[1] == 1.0
    with pytest.raises(ValueError, match="successes"):
        ev.wilson_interval(5, 3)
    with pytest.raises(ValueError, match="confidence"):
        ev.wilson_interval(1, 3, confidence=1.5)


def test_bootstrap_interval():
    x = np.random.default_rng(1).normal(10.0, 1.0, size=400)
    lo, hi = ev.bootstrap_mean_interval(x)
    assert lo < x.mean() < hi
    # normal theory: half-width ≈ 1.96 σ/√n = 0.098
    assert (hi - lo) / 2 == pytest.approx(1.96 / 20, rel=0.15)
    assert ev.bootstrap_mean_interval(x) == (lo, hi)  # seeded: reproducible
    assert ev.bootstrap_mean_interval([2.0, 2.0, 2.0]) == (2.0, 2.0)
    assert all(math.isnan(v) for v in ev.bootstrap_mean_interval([1.0]))


# -- episodes stop at their own end -------------------------------------------------------------
def test_run_episodes_reads_each_episode_at_its_end():
    """The batch keeps stepping finished worlds, but each episode's record is its own end:
    equal to a single scripted run stopped at termination (seed + b)."""
    cfg = make_config(scenario="random", prey="turn", max_cycles=400)
    batch = ev.run_episodes(cfg, 4, seed=20)
    assert [r["seed"] for r in batch.records] == [20, 21, 22, 23]
    for b, rec in enumerate(batch.records):
        single = run_scripted(cfg, seed=20 + b)
        assert rec["steps"] == len(single) - 1
        for key, value in single.metrics.items():
            np.testing.assert_equal(rec[key], value)
    assert len({r["steps"] for r in batch.records}) > 1  # they really ended at different steps
    assert len(batch.trajectory) == batch.records[0]["steps"] + 1


def test_paper_scenario_is_deterministic():
    """Why one episode suffices there: every seed gives the same episode."""
    cfg = make_config(scenario="paper", prey="apollonius")
    recs = ev.run_episodes(cfg, 3, seed=0).records
    for r in recs[1:]:
        np.testing.assert_equal({k: v for k, v in r.items() if k != "seed"},
                                {k: v for k, v in recs[0].items() if k != "seed"})


def test_policy_predators_match_named_controller():
    """A policy run through PolicyRunner gives the same records as the built-in controller."""
    cfg = make_config(scenario="random", max_cycles=300)
    builtin = ev.run_episodes(cfg, 3, seed=1)
    policy = ev.run_episodes(cfg, 3, seed=1, robot_policy=DeviatedPursuit(cfg))
    for a, b in zip(builtin.records, policy.records, strict=True):
        np.testing.assert_equal(a, b)


# -- the harness end to end ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("evaluate")
    report = ev.evaluate(predators=["deviated", "random"], prey=["straight"],
                         scenarios=["paper", "random"], episodes=5, seed=0, out=out,
                         max_cycles=250, progress=False)
    return out, report


def test_evaluate_writes_documented_files(tiny):
    out, report = tiny
    for name in ("results.json", "results.csv", "episodes.csv", "comparison.png",
                 "trajectories.png", "episode.gif"):
        assert (out / name).is_file(), name
    for png in ("comparison.png", "trajectories.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import imageio.v3 as iio

    frames = iio.imread(out / "episode.gif", index=None)
    assert frames.ndim == 4 and frames.shape[0] > 10 and frames.shape[-1] in (3, 4)
    assert not np.array_equal(frames[0], frames[-1])  # the episode moves

    data = json.loads((out / "results.json").read_text())
    assert set(data) == {"settings", "timing", "results", "files"}
    assert data["timing"]["episodes_per_s"] > 0
    assert len(data["results"]) == 4  # 2 predators × 1 prey × 2 scenarios
    documented = {"predator", "prey", "scenario", "episodes", "deterministic", "seed",
                  "enclosure_rate", "enclosure_rate_ci_low", "enclosure_rate_ci_high",
                  "capture_rate", "time_to_enclose_mean", "time_to_enclose_median",
                  "enclosed_episodes", "min_separation_mean", "min_separation_worst",
                  "robot_collisions_mean", "robot_collision_episode_rate",
                  "obstacle_collisions_mean", "obstacle_collision_episode_rate",
                  "min_obstacle_clearance_mean", "min_obstacle_clearance_worst",
                  "path_length_mean", "episode_time_mean"}
    for row in data["results"]:
        assert documented <= set(row)
    with (out / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 and documented <= set(rows[0])
    assert [r["predator"] for r in rows] == [r["predator"] for r in data["results"]]
    with (out / "episodes.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 1 + 5 + 5 + 5  # paper deviated: 1 (exact)
    for path in data["files"].values():
        assert Path(path).is_file()


def test_evaluate_values_are_plausible(tiny):
    _, report = tiny
    res = {(r["predator"], r["scenario"]): r for r in report["results"]}
    paper = res[("deviated", "paper")]
    assert paper["deterministic"] and paper["episodes"] == 1
    assert paper["enclosure_rate"] == 1.0
    assert math.isnan(paper["enclosure_rate_ci_low"])  # one exact episode: no interval
    assert 10.0 < paper["time_to_enclose_mean"] < 25.0  # s
    assert paper["robot_collisions_mean"] == 0.0
    assert paper["min_separation_worst"] > 2 * 0.3  # robust rule: never touching (2d)
    assert math.isnan(paper["min_obstacle_clearance_mean"])  # no obstacles there
    rnd = res[("deviated", "random")]
    assert rnd["episodes"] == 5 and not rnd["deterministic"]
    assert rnd["enclosure_rate"] >= 0.8
    assert rnd["enclosure_rate_ci_low"] <= rnd["enclosure_rate"] <= rnd["enclosure_rate_ci_high"]
    assert rnd["min_obstacle_clearance_worst"] > 0.3  # never inside an obstacle (d = 0.3 m)
    for scen in ("paper", "random"):
        r = res[("random", scen)]
        assert r["episodes"] == 5  # random predators are not deterministic: all episodes run
        assert r["enclosure_rate"] == 0.0 and r["enclosed_episodes"] == 0
        assert r["enclosure_rate_ci_high"] == pytest.approx(ev.wilson_interval(0, 5)[1])
        assert math.isnan(r["time_to_enclose_mean"])
        assert r["episode_time_mean"] == pytest.approx(250 * 0.1)  # truncated at max_cycles
    table = ev.markdown_table(report["results"])
    assert table.count("\n") == 1 + len(report["results"])
    assert "| deviated | straight | paper | 1 | 1.00 |" in table


def test_bad_names_raise_listing_allowed(tmp_path):
    with pytest.raises(ValueError, match=r"controller='deviatd' is invalid: allowed 'deviated', "
                                         r"'deviated-paper', .*'random'"):
        ev.evaluate(predators=["deviatd"], out=None)
    with pytest.raises(ValueError, match="allowed one of .*apollonius"):
        ev.evaluate(prey=["wolf"], out=None)
    with pytest.raises(ValueError, match="allowed one of .*random-free"):
        ev.evaluate(scenarios=["forest"], out=None)
    with pytest.raises(ValueError, match="no such file"):
        ev.evaluate(predators=[str(tmp_path / "missing.zip")], out=None)


def test_cli_bad_name_exits_2_with_message(capsys, no_episodes):
    rc, err = _cli(["--prey", "wolf", "--out", "unused"], capsys)
    assert rc == 2
    assert "wolf" in _one_line(err) and "apollonius" in err


def test_cli_runs_and_prints_table(tmp_path, capsys):
    from hunting_env.cli import main

    assert main(["evaluate", "--predators", "pure", "--prey", "turn", "--scenarios", "paper",
                 "--out", str(tmp_path), "--no-gif", "--no-plots", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "| pure | turn | paper | 1 | 1.00 |" in out and str(tmp_path) in out
    assert json.loads((tmp_path / "results.json").read_text())["results"][0]["prey"] == "turn"
    assert not (tmp_path / "episode.gif").exists()


def test_sb3_zip_policies(tmp_path):
    """A .zip predator is loaded and run over robot rows; a wrong-shaped one is refused."""
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3 import PPO

    from hunting_env.core.observe import obs_size, robot_obs_layout

    class Dummy(gym.Env):
        def __init__(self, d: int) -> None:
            self.observation_space = gym.spaces.Box(-np.inf, np.inf, (d,), np.float32)
            self.action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    cfg = make_config(scenario="random")
    d = obs_size(robot_obs_layout(cfg.n_robots, cfg.obs_obstacles))
    PPO("MlpPolicy", Dummy(d), n_steps=8, batch_size=8, device="cpu").save(tmp_path / "pred")
    PPO("MlpPolicy", Dummy(d + 1), n_steps=8, batch_size=8, device="cpu").save(tmp_path / "bad")
    report = ev.evaluate(predators=[str(tmp_path / "pred.zip")], prey=["straight"],
                         scenarios=["paper"], episodes=2, max_cycles=30, out=None)
    row = report["results"][0]
    assert row["predator"] == "pred" and row["episodes"] == 1  # deterministic predict()
    assert row["path_length_mean"] > 0
    with pytest.raises(ValueError, match=r"shape \(\d+,\)"):
        ev.evaluate(predators=[str(tmp_path / "bad.zip")], scenarios=["paper"], out=None)



# -- refusals: one line, before any episode -------------------------------------------------------
@pytest.fixture
def no_episodes(monkeypatch):
    """Fail the test if an episode runs: every refusal below must come before the first."""
    def boom(*args, **kwargs):
        raise AssertionError("an episode ran before the input was refused")

    monkeypatch.setattr(ev.run, "run_batch", boom)  # the core's batch runner, as run.py calls it


def _cli(argv, capsys) -> tuple[int, str]:
    from hunting_env.cli import main

    try:
        rc = main(["evaluate", "--no-progress", *argv])
    except SystemExit as exc:  # argparse's own refusals
        rc = exc.code
    err = capsys.readouterr().err
    return rc, err


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err  # one clear line, no traceback
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def bad_files(tmp_path, request):
    pytest.importorskip("stable_baselines3")
    data = request.getfixturevalue("robot_ppo_files")["zip"].read_bytes()  # an SB3 .zip
    (tmp_path / "truncated.zip").write_bytes(data[: len(data) // 2])
    (tmp_path / "tail_cut.zip").write_bytes(data[: len(data) - 100])
    (tmp_path / "noise.zip").write_bytes(bytes(range(256)) * 4)
    import zipfile

    with zipfile.ZipFile(tmp_path / "other.zip", "w") as z:
        z.writestr("readme.txt", "not a model")
    (tmp_path / "afile").write_text("x")
    return tmp_path


@pytest.mark.parametrize("name", ["truncated.zip", "tail_cut.zip", "noise.zip", "other.zip"])
def test_damaged_or_foreign_zip_is_refused_in_one_line(name, bad_files, no_episodes, capsys):
    pytest.importorskip("stable_baselines3")
    for side in ("--predators", "--prey"):
        rc, err = _cli([side, str(bad_files / name), "--out", str(bad_files / "out")], capsys)
        line = _one_line(err)
        assert rc == 2 and name in line and "not a readable Stable-Baselines3 model" in line
    assert not (bad_files / "out").exists()  # refused before the output folder was made


def test_wrong_algorithm_zip_is_refused(tmp_path, no_episodes, capsys):
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3 import DQN

    DQN("MlpPolicy", gym.make("CartPole-v1"), buffer_size=64, learning_starts=0,
        device="cpu").save(tmp_path / "dqn")
    rc, err = _cli(["--predators", str(tmp_path / "dqn.zip"), "--out", str(tmp_path / "o")],
                   capsys)
    line = _one_line(err)
    assert rc == 2 and "DQN" in line and "PPO" in line and "SAC" in line


def test_a_fifo_or_socket_policy_says_what_it_is(tmp_path, no_episodes, capsys):
    import socket

    os.mkfifo(tmp_path / "pipe.zip")
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(tmp_path / "sock.npz"))
    try:
        for name, kind in (("pipe.zip", "a named pipe (FIFO)"), ("sock.npz", "a socket")):
            rc, err = _cli(["--predators", str(tmp_path / name), "--out", str(tmp_path / "o")],
                           capsys)
            line = _one_line(err)
            assert rc == 2 and name in line and kind in line and "no such file" not in line
    finally:
        sock.close()


def test_missing_policy_paths_are_refused(tmp_path, no_episodes, capsys):
    for spec, words in ((tmp_path / "nope.zip", "no such file"),
                        (tmp_path / "runs" / "best", "no such file"),
                        (tmp_path, "is a folder")):
        rc, err = _cli(["--predators", str(spec), "--out", str(tmp_path / "o")], capsys)
        line = _one_line(err)
        assert rc == 2 and words in line and str(spec) in line


def test_unusable_out_is_refused_before_any_episode(bad_files, no_episodes, capsys, monkeypatch):
    args = ["--predators", "pure", "--prey", "turn", "--scenarios", "paper"]
    rc, err = _cli([*args, "--out", str(bad_files / "afile")], capsys)
    assert rc == 2 and "is a file" in _one_line(err)
    rc, err = _cli([*args, "--out", str(bad_files / "afile" / "sub")], capsys)
    assert rc == 2 and "cannot be written" in _one_line(err)
    (bad_files / "taken" / "results.json").mkdir(parents=True)
    rc, err = _cli([*args, "--out", str(bad_files / "taken")], capsys)
    assert rc == 2 and "'results.json'" in _one_line(err)

    def read_only(*a, **k):  # a read-only folder (chmod does not stop root, so simulate it)
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "TemporaryFile", read_only)
    rc, err = _cli([*args, "--out", str(bad_files / "ro")], capsys)
    line = _one_line(err)
    assert rc == 2 and "cannot be written (Permission denied)" in line


def test_bad_numbers_are_one_line(tmp_path, no_episodes, capsys):
    for argv, words in ((["--seed", "-5"], "--seed=-5"), (["--episodes", "0"], "--episodes=0"),
                        (["--max-cycles", "1e3"], "--max-cycles"),
                        (["--prey", "wolf"], "wolf")):
        rc, err = _cli([*argv, "--out", str(tmp_path)], capsys)
        assert rc == 2 and words in _one_line(err)
    with pytest.raises(ValueError, match="seed=-1"):
        ev.evaluate(seed=-1, out=None)
    with pytest.raises(ValueError, match="episodes=True"):
        ev.evaluate(episodes=True, out=None)


# -- labels ---------------------------------------------------------------------------------------
def test_split_label():
    assert ev.split_label("mine=runs/a/best.zip") == ("mine", "runs/a/best.zip")
    assert ev.split_label("fast=pure") == ("fast", "pure")
    assert ev.split_label("runs/x=1/best.zip") == (None, "runs/x=1/best.zip")  # '=' in a folder
    assert ev.split_label("deviated") == (None, "deviated")
    with pytest.raises(ValueError, match="nothing after '='"):
        ev.split_label("mine=")


def test_split_label_keeps_an_existing_file_whole(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("lr=3e-4.zip").write_bytes(b"")
    assert ev.split_label("lr=3e-4.zip") == (None, "lr=3e-4.zip")


def test_default_labels_tell_same_named_files_apart():
    assert ev.default_labels([(None, "runs/a/best.zip")]) == ["best"]
    assert ev.default_labels([(None, "runs/a/best.zip"), (None, "runs/b/best.zip"),
                              (None, "deviated")]) == ["a/best", "b/best", "deviated"]
    assert ev.default_labels([(None, "x/a/best.zip"), (None, "y/a/best.zip"),
                              (None, "z/c/last.zip")]) == ["x/a/best", "y/a/best", "last"]
    assert ev.default_labels([(None, "runs/deviated.zip"), (None, "deviated")]) == [
        "runs/deviated", "deviated"]
    assert ev.default_labels([("mine", "a/best.zip"), (None, "b/best.zip")]) == ["mine", "best"]
    same = ev.default_labels([(None, "a/best.zip"), (None, "a/best.zip")])
    assert same[0] == same[1]  # the same file twice stays a repeat (refused by evaluate)


def test_cli_labels_name_policies(tmp_path, capsys):
    from hunting_env.cli import main

    assert main(["evaluate", "--predators", "fast=collision_course", "slow=pure", "--prey",
                 "turn", "--scenarios", "paper", "--out", str(tmp_path), "--no-gif",
                 "--no-plots", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "| fast | turn | paper |" in out and "| slow | turn | paper |" in out
    rows = json.loads((tmp_path / "results.json").read_text())["results"]
    assert [r["predator"] for r in rows] == ["fast", "slow"]
    with pytest.raises(ValueError, match="repeat"):
        ev.evaluate(predators=["x=pure", "x=deviated"], out=None)


def test_two_zips_with_one_file_name_side_by_side(tmp_path):
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3 import A2C, PPO, SAC

    from hunting_env.core.observe import obs_size, robot_obs_layout

    cfg = make_config(scenario="paper")
    d = obs_size(robot_obs_layout(cfg.n_robots, cfg.obs_obstacles))

    class Dummy(gym.Env):
        observation_space = gym.spaces.Box(-np.inf, np.inf, (d,), np.float32)
        action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    for folder, algo in (("a", PPO), ("b", A2C), ("c", SAC)):
        (tmp_path / folder).mkdir()
        kw = {"buffer_size": 64} if algo is SAC else {"n_steps": 8}
        kw |= {"batch_size": 8} if algo is PPO else {}
        algo("MlpPolicy", Dummy(), device="cpu", **kw).save(tmp_path / folder / "best")
    specs = [str(tmp_path / f / "best.zip") for f in "abc"]
    report = ev.evaluate(predators=specs, prey=["straight"], scenarios=["paper"], episodes=1,
                         max_cycles=10, out=None)
    assert [r["predator"] for r in report["results"]] == ["a/best", "b/best", "c/best"]


# -- missing extras -------------------------------------------------------------------------------
def test_missing_sb3_for_a_zip_names_the_install_command(tmp_path, monkeypatch, capsys):
    (tmp_path / "p.zip").write_bytes(b"")
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # as if not installed
    rc, err = _cli(["--predators", str(tmp_path / "p.zip"), "--out", str(tmp_path)], capsys)
    line = _one_line(err)
    assert rc == 2 and 'pip install "hunting-env[train]"' in line and "stable-baselines3" in line


def test_missing_matplotlib_or_imageio_is_refused_before_running(tmp_path, monkeypatch, capsys,
                                                                   no_episodes):
    args = ["--predators", "pure", "--prey", "turn", "--scenarios", "paper", "--out",
            str(tmp_path)]
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    rc, err = _cli(args, capsys)
    line = _one_line(err)
    assert rc == 2 and 'pip install "hunting-env[render]"' in line and "--no-plots" in line
    assert "--no-gif" not in line  # imageio is there: the GIF can be written
    monkeypatch.setitem(sys.modules, "imageio", None)
    rc, err = _cli(args, capsys)
    line = _one_line(err)  # both at once: one retry suffices
    assert rc == 2 and "comparison.png and trajectories.png and episode.gif" in line
    assert line.endswith("--no-plots --no-gif")
    rc, err = _cli([*args, "--no-plots"], capsys)
    line = _one_line(err)
    assert rc == 2 and 'pip install "hunting-env[render]"' in line and "--no-gif" in line


def test_evaluate_runs_without_tqdm(tmp_path, monkeypatch, capsys):
    """tqdm (the progress bar) is a convenience of the [train] extra, not a need of evaluate."""
    from hunting_env.cli import main

    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    assert main(["evaluate", "--predators", "pure", "--prey", "turn", "--scenarios", "paper",
                 "--out", str(tmp_path), "--no-gif", "--no-plots"]) == 0
    assert "| pure | turn | paper | 1 | 1.00 |" in capsys.readouterr().out


# -- output ---------------------------------------------------------------------------------------
def test_table_headers_are_explained(tiny):
    _, report = tiny
    head = ev.markdown_table(report["results"]).splitlines()[0]
    cols = [c.strip() for c in head.strip("|").split("|")]
    assert cols[3:] == list(ev.TABLE_COLUMNS)
    notes = ev.table_notes()
    assert "enclosed episodes only" in notes and "not robot–robot" in notes


def test_comparison_tolerates_an_interval_an_ulp_off_the_mean(tiny):
    """A bootstrap interval of equal values can sit a rounding error above the mean."""
    _, report = tiny
    rows = [dict(r) for r in report["results"]]
    r = next(r for r in rows if np.isfinite(r["time_to_enclose_mean"]) and not r["deterministic"])
    r["time_to_enclose_mean_ci_low"] = r["time_to_enclose_mean"] + 1e-12
    fig = ev.plot_comparison(rows)
    assert len(fig.axes) >= 3


def test_damaged_or_missing_exported_policy_is_one_line(tmp_path, no_episodes, capsys):
    (tmp_path / "cut.npz").write_bytes(b"PK\x03\x04" + bytes(200))  # a zip header, then nothing
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    for spec, words in ((tmp_path / "cut.npz", "not a readable exported policy"),
                        (tmp_path / "none.npz", "no such file")):
        rc, err = _cli(["--predators", str(spec), "--out", str(tmp_path / "o")], capsys)
        line = _one_line(err)
        assert rc == 2 and words in line and str(spec) in line
    assert ev.default_labels([(None, "a/pol.npz"), (None, "b/pol.npz")]) == ["a/pol", "b/pol"]


def test_the_timing_line_names_the_compilation_of_a_first_run():
    t = {"wall_s": 50.5, "episodes": 168, "episodes_per_s": 3.3, "env_steps_per_s": 708.0,
         "compile_s": 48.6, "total_wall_s": 50.6}
    assert "(48.6 s of it compiling the kernels" in ev.timing_line(t)
    assert "compiling" not in ev.timing_line({**t, "compile_s": 0.0})
    assert ev.timing_line({**t, "compile_s": 0.0}).startswith("168 episodes in 50.5 s: 3.3 ")


def test_results_json_times_the_run_and_its_compilation(tiny):
    out, report = tiny
    timing = json.loads((out / "results.json").read_text())["timing"]
    assert set(timing) == {"wall_s", "episodes", "episodes_per_s", "env_steps",
                           "env_steps_per_s", "compile_s", "total_wall_s"}
    assert 0.0 <= timing["compile_s"] <= timing["wall_s"]


# -- cells a policy cannot run: found before the first episode, skipped with a note ------------
def test_fixed_n_policies_skip_the_cells_of_another_n_before_running(tmp_path, capsys):
    """A policy for N = 4 robots (SB3's and NumPy's .npz) on every default scenario: the N = 3 cell
    is skipped with one note line each, before the first episode, and the run finishes."""
    pytest.importorskip("stable_baselines3")
    from hunting_env.policies.mlp import MLPPolicy

    zip_path = SHIPPED_ROBOT
    d = ev.load_sb3(zip_path).observation_space.shape[0]
    MLPPolicy([np.zeros((d, 2))], [np.zeros(2)], ["linear"], "robot", output="mean").save(
        tmp_path / "n4.npz")
    rc, err = _cli(["--predators", str(zip_path), str(tmp_path / "n4.npz"), "--prey", "straight",
                    "--episodes", "1", "--max-cycles", "5", "--no-plots", "--no-gif",
                    "--out", str(tmp_path / "o")], capsys)
    notes = [line for line in err.splitlines() if line.strip()]
    assert rc == 0 and "Traceback" not in err
    assert len(notes) == 2 and all("note: skipped predator" in n and "'random-n3-fast'" in n
                                   and "N = 3" in n for n in notes), err
    report = json.loads((tmp_path / "o" / "results.json").read_text())
    ran = {(r["predator"], r["scenario"]) for r in report["results"]}
    assert ("predators_residual", "random-n3-fast") not in ran
    assert ("n4", "random-n3-fast") not in ran
    assert ("predators_residual", "random") in ran and ("n4", "paper") in ran
    assert len(report["settings"]["skipped"]) == 2


def test_a_policy_that_fits_no_scenario_is_refused(tmp_path, no_episodes, capsys):
    pytest.importorskip("stable_baselines3")
    zip_path = SHIPPED_ROBOT
    rc, err = _cli(["--predators", str(zip_path), "--scenarios", "random-n3-fast",
                    "--out", str(tmp_path / "o")], capsys)
    line = _one_line(err)
    assert rc == 2 and "predators_residual" in line and "observations of shape" in line


@pytest.mark.parametrize("flag, expect", [([], 1), (["--torch-threads", "2"], 2)])
def test_torch_threads_are_capped_like_training(tmp_path, capsys, flag, expect):
    torch = pytest.importorskip("torch")
    before = torch.get_num_threads()
    torch.set_num_threads(3)
    try:
        rc, err = _cli(["--predators", str(SHIPPED_ROBOT), "--prey", "straight",
                        "--scenarios", "paper", "--max-cycles", "5", "--no-plots", "--no-gif",
                        "--out", str(tmp_path / "o"), *flag], capsys)
        assert rc == 0, err
        assert torch.get_num_threads() == expect
    finally:
        torch.set_num_threads(before)


def test_torch_threads_refuses_a_negative_count(tmp_path, no_episodes, capsys):
    rc, err = _cli(["--torch-threads", "-1", "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and "--torch-threads=-1" in _one_line(err)


def test_the_timing_line_names_no_figures_it_did_not_draw():
    t = {"episodes": 4, "wall_s": 2.0, "episodes_per_s": 2.0, "env_steps_per_s": 100.0,
         "compile_s": 0.0}
    assert "with" not in ev.timing_line(t) and "figures" not in ev.timing_line(t)  # out=None
    line = ev.timing_line({**t, "total_wall_s": 2.5})  # --no-plots writes the files all the same
    assert line.endswith("(with writing the output files: 2.5 s)") and "figures" not in line


# -- controllers by name: the registry -----------------------------------------------------------
def _register_once(name: str, target, **kw) -> None:
    """Register ``name`` unless this process already did (names are forever)."""
    if name not in registry.controllers:
        registry.register_controller(name, target, **kw)


def _metrics(rows, predator):
    """The rows of ``predator`` without its label, by (prey, scenario)."""
    return {(r["prey"], r["scenario"]): {k: v for k, v in r.items() if k != "predator"}
            for r in rows if r["predator"] == predator}


def test_the_builtin_controllers_are_registered_presets():
    assert registry.controllers.builtin_names() == (
        "deviated", "deviated-paper", "deviated-none", "pure", "pure-paper", "collision_course",
        "collision_course-paper", "random", "encircle")
    assert set(registry.controllers.builtin_names()) <= set(ev.PREDATORS)
    assert ev.PREDATORS["pure-paper"] == "pure pursuit (α=0), the paper's avoidance rule"
    side = ev.resolve_predator("collision_course-paper", make_config())
    assert side.controller is not None and side.make_controller is None  # the compiled path
    assert (side.controller.tracking, side.controller.avoidance) == ("collision_course", "paper")


def test_a_registered_factory_runs_by_name_on_each_scenarios_config():
    """A user's ``cfg -> predictor`` factory, named in ``evaluate``: built on each scenario's
    config (N = 3 on random-n3-fast) and run through PolicyRunner, it gives exactly the
    records of the compiled controller it reproduces."""
    seen = []

    def make(cfg):
        seen.append(cfg.n_robots)
        return DeviatedPursuit(cfg)

    _register_once("test-deviated-factory", make, description="DeviatedPursuit(cfg)")
    assert ev.PREDATORS["test-deviated-factory"] == "DeviatedPursuit(cfg)"  # a live view
    rows = ev.evaluate(predators=["deviated", "test-deviated-factory"], prey=["breakout"],
                       scenarios=["paper", "random", "random-n3-fast"], episodes=3,
                       max_cycles=150, out=None, progress=False)["results"]
    np.testing.assert_equal(_metrics(rows, "test-deviated-factory"), _metrics(rows, "deviated"))
    assert {r["episodes"] for r in rows if r["scenario"] == "paper"} == {1}  # deterministic
    assert 3 in seen and 4 in seen


def test_a_seeded_nondeterministic_factory_gets_the_evaluation_seed():
    """``seeded=True``: called ``factory(cfg, seed)``; ``deterministic=False``: every episode
    runs on the paper scenario too — as the built-in ``random`` does."""
    _register_once("test-random", lambda cfg, seed: RandomPolicy(seed), seeded=True,
                   deterministic=False)
    rows = ev.evaluate(predators=["random", "test-random"], prey=["straight"],
                       scenarios=["paper"], episodes=3, seed=7, max_cycles=40, out=None,
                       progress=False)["results"]
    np.testing.assert_equal(_metrics(rows, "test-random"), _metrics(rows, "random"))
    assert rows[1]["episodes"] == 3 and not rows[1]["deterministic"]


def test_a_registered_preset_runs_on_the_compiled_controller():
    if "test-pure" not in registry.controllers:
        register_preset("test-pure", tracking="pure", avoidance="robust")
    side = ev.resolve_predator("test-pure", make_config())
    assert side.controller == ev.resolve_predator("pure", make_config()).controller
    with pytest.raises(ValueError, match="tracking"):
        register_preset("test-bad-preset", tracking="sideways")
    assert "test-bad-preset" not in registry.controllers  # refused before it was registered


def test_registered_names_are_refused_twice_and_unknown_ones_listed():
    with pytest.raises(ValueError, match="'deviated' is already registered"):
        registry.register_controller("deviated", lambda cfg: DeviatedPursuit(cfg))
    _register_once("test-listed", lambda cfg: DeviatedPursuit(cfg))
    with pytest.raises(ValueError, match="'test-listed' is already registered"):
        registry.register_controller("test-listed", lambda cfg: DeviatedPursuit(cfg))
    with pytest.raises(ValueError, match=r"controller='nope' is invalid: allowed 'deviated', .*"
                                         r"'random', .*'test-listed'.*or a shipped policy"):
        ev.evaluate(predators=["nope"], out=None)


def test_a_factory_that_returns_no_predictor_is_refused_before_any_episode(no_episodes):
    _register_once("test-not-a-policy", lambda cfg: object())
    with pytest.raises(TypeError, match="'test-not-a-policy'.*not an object with predict"):
        ev.evaluate(predators=["test-not-a-policy"], prey=["straight"], scenarios=["paper"],
                    out=None)


def test_cli_imports_the_module_that_registers_a_controller(tmp_path, monkeypatch, capsys):
    """``--import MODULE``: a module in the current folder registers a controller, which
    ``--predators`` then names; a module that is not there is one line and status 2."""
    (tmp_path / "my_hunting_ctl.py").write_text(textwrap.dedent('''
        from hunting_env import registry
        from hunting_env.baselines.controllers import PurePursuit

        registry.register_controller("test-cli-pure", "my_hunting_ctl:make",
                                     description="pure pursuit from observations")

        def make(cfg):
            return PurePursuit(cfg)
    '''))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", os.getcwd())])
    monkeypatch.delitem(sys.modules, "my_hunting_ctl", raising=False)
    if "test-cli-pure" in registry.controllers:  # a second run in this process
        pytest.skip("test-cli-pure is registered already (names are forever)")
    from hunting_env.cli import main

    assert main(["evaluate", "--import", "my_hunting_ctl", "--predators", "test-cli-pure",
                 "pure", "--prey", "turn", "--scenarios", "paper", "--out", str(tmp_path / "o"),
                 "--no-gif", "--no-plots", "--no-progress"]) == 0
    rows = json.loads((tmp_path / "o" / "results.json").read_text())["results"]
    assert [r["predator"] for r in rows] == ["test-cli-pure", "pure"]
    np.testing.assert_equal(_metrics(rows, "test-cli-pure"), _metrics(rows, "pure"))
    capsys.readouterr()
    rc, err = _cli(["--import", "no_such_hunting_module", "--out", str(tmp_path / "o")], capsys)
    line = _one_line(err)
    assert rc == 2 and "--import no_such_hunting_module" in line and "ModuleNotFoundError" in line


def test_from_hunting_env_import_registry_is_the_extension_point():
    """In a fresh process (nothing imported yet), ``from hunting_env import registry`` is
    hunting_env's registry, not Gymnasium's (which hunting_env imports to register its ids)."""
    import subprocess

    code = ("from hunting_env import registry; import gymnasium as gym; "
            "assert registry.__name__ == 'hunting_env.registry', registry; "
            "assert 'hunting_env/Predators-v2' in gym.registry")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_a_lazy_controller_whose_module_is_missing_is_one_line(tmp_path, no_episodes, capsys):
    _register_once("test-missing-module", "no_such_hunting_pkg.ctl:make")
    rc, err = _cli(["--predators", "test-missing-module", "--out", str(tmp_path / "o")], capsys)
    line = _one_line(err)
    assert rc == 2 and "'no_such_hunting_pkg.ctl:make', which cannot be imported" in line
