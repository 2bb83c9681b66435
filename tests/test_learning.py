"""Learning from scratch (issue 24): a short ``train predators --robot-action shielded
--features set`` run improves on its own start, through the project's trainer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from hunting_env.train import predators  # noqa: E402

from hunting_env.core.config import HuntingConfig  # noqa: E402
from hunting_env.envs.sb3 import PredatorsSB3VecEnv  # noqa: E402
from hunting_env.policies import safe_load  # noqa: E402

RUN = ["--robot-action", "shielded", "--features", "set", "--prey", "straight",
       "--num-envs", "8", "--n-steps", "64", "--batch-size", "512", "--n-epochs", "5",
       "--eval-freq", "0", "--eval-episodes", "2", "--no-progress-bar", "--no-tensorboard",
       "--lr-schedule", "constant", "--log-std-init", "-1.0", "--seed", "0"]
ONE_UPDATE = 8 * 4 * 64  # worlds × robots × n_steps: one PPO rollout


def _mean_reward(path: Path, steps: int = 150) -> float:
    """Mean per-robot, per-step env reward of the saved policy (deterministic actions) over
    16 seeded worlds of the training world, held apart from the training seeds."""
    cfg = HuntingConfig(scenario="random", prey="straight", robot_action="shielded")
    env = PredatorsSB3VecEnv(config=cfg, num_envs=16, seed=50_000)
    model = safe_load.load_sb3(path)
    obs, total = env.reset(), 0.0
    for _ in range(steps):
        act, _ = model.predict(obs, deterministic=True)
        obs, reward, _, _ = env.step(act)
        total += float(np.mean(reward))
    return total / steps


@pytest.mark.slow
def test_a_short_shielded_set_run_improves_on_its_start(tmp_path: Path) -> None:
    """40 updates (≈ 82 k robot-steps, ≈ 15 s) against its first update, the same seed: the
    mean reward per step (mostly the progress term: about +1 per step at full speed straight
    at the prey) must rise by at least 0.1 — a tenth of full-speed progress. Measured when this
    was written: −0.34 at the start (its random-weight actions lose ground on a straight prey),
    +0.06 after 40 updates, a rise of 0.40."""
    runs = tmp_path / "runs"
    for name, steps in (("start", ONE_UPDATE), ("trained", 40 * ONE_UPDATE)):
        assert predators.main([*RUN, "--total-timesteps", str(steps), "--runs-dir", str(runs),
                               "--name", name]) == 0
    start, trained = (_mean_reward(runs / n / "last.zip") for n in ("start", "trained"))
    assert trained > start + 0.1, (start, trained)


@pytest.mark.parametrize("n", [3, 6, 8])
def test_the_shipped_shielded_policy_runs_at_any_n_without_contacts(n: int) -> None:
    """``predators_shielded`` (trained at N = 4) loads by name from its code-free file, runs at
    N = 3, 6 and 8 through ``for_n_robots``, and — its commands passing the safety filter —
    no episode has a robot–robot or robot–obstacle contact (8 worlds, 4 obstacles, 300 steps:
    the shield is what holds this, not the training)."""
    from hunting_env.train.evaluation import evaluate_matchup

    from hunting_env import policies
    from hunting_env.policies.features import for_n_robots

    model = policies.load("shielded", "robot")
    assert policies.SHIPPED["predators_shielded"]["robot_action"] == "shielded"
    cfg = HuntingConfig(scenario="random", prey="apollonius", n_robots=n, n_obstacles=4,
                        robot_action="shielded", max_cycles=300)
    m = evaluate_matchup(cfg, 8, 7000, robot_policy=for_n_robots(model, cfg))
    assert m["episodes"] == 8
    assert m["robot_contact_rate"] == 0.0 and m["obstacle_contact_rate"] == 0.0, m


def test_evaluate_runs_the_shipped_shielded_policy_at_n3(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    """The shipped ``.npz`` (the code-free format) is run at every N like a set ``.zip``:
    ``hunting-env evaluate --predators shielded`` on random-n3-fast (N = 3) runs, not skips."""
    import json

    from hunting_env.cli import main

    rc = main(["evaluate", "--no-progress", "--predators", "shielded", "--prey", "straight",
               "--scenarios", "random-n3-fast", "--episodes", "2", "--max-cycles", "30",
               "--no-plots", "--no-gif", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 0 and "skipped" not in err, err
    report = json.loads((tmp_path / "o" / "results.json").read_text())
    assert report["settings"]["skipped"] == []
    assert [(r["predator"], r["scenario"]) for r in report["results"]] == [
        ("shielded", "random-n3-fast")]
