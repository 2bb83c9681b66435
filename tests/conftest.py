"""pytest configuration shared by the suite."""

from __future__ import annotations

import pytest


def pytest_sessionstart(session: pytest.Session) -> None:
    """One line before the tests on numba's kernel cache: with an empty cache the first tests
    compile the kernels (about a minute on 2 cores), which would otherwise look like a hang.
    Written through the terminal reporter, so it shows under ``-q`` too (pytest's own
    ``pytest_report_header`` lines do not)."""
    from hunting_env.core._kernel_cache import cache_state

    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        reporter.write_line(f"hunting_env: {cache_state()}")


@pytest.fixture(scope="session")
def robot_ppo_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """A freshly trained tiny direct-action PPO robot policy (N = 4, one update, so its weights
    are no longer the initial ones), saved both ways: ``zip`` (SB3's ``model.save``) and ``npz``
    (the code-free ``hunting_env.policies.sb3_npz`` format); ``model`` is the model itself.
    The shipped files are a residual robot policy and a prey: the tests that need a direct robot
    policy, or an SB3 ``.zip`` to tamper with, use these."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from hunting_env.core.config import HuntingConfig
    from hunting_env.envs.sb3 import PredatorsSB3VecEnv
    from hunting_env.policies import sb3_npz

    folder = tmp_path_factory.mktemp("robot_ppo")
    env = PredatorsSB3VecEnv(1, HuntingConfig(scenario="random"), prey="straight", seed=0)
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=32, n_epochs=1, seed=0,
                policy_kwargs={"net_arch": [64, 64]}, device="cpu")
    model.learn(64)
    model.robot_action = "direct"
    model.save(folder / "robot.zip")
    sb3_npz.export_sb3(model, folder / "robot.npz", "robot", {"made_by": "tests/conftest.py"})
    env.close()
    return {"zip": folder / "robot.zip", "npz": folder / "robot.npz", "model": model}
