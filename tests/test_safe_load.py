"""Safe loading of SB3 .zip policies: a crafted file runs no code; real ones load as SB3's.

The shipped policies are code-free ``.npz`` files now (tests/test_safe_format.py); the ``.zip``
files here are SB3's own ``model.save``: a freshly trained tiny direct-action policy
(``robot_ppo_files``, tests/conftest.py) and the shipped residual policy saved as a ``.zip``
(a 4.5 M-step model with a linear learning-rate schedule)."""

from __future__ import annotations

import base64
import json
import os
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from hunting_env.policies import safe_load  # noqa: E402

ZIPS: dict[str, Path] = {}
"""'direct' (the fresh tiny policy) and 'residual' (the shipped one) as SB3 .zip files."""


@pytest.fixture(autouse=True, scope="module")
def _zips(robot_ppo_files: dict, tmp_path_factory: pytest.TempPathFactory) -> None:
    from hunting_env import policies

    folder = tmp_path_factory.mktemp("zips")
    policies.load("predators_residual").save(folder / "predators_residual.zip")
    ZIPS.update(direct=robot_ppo_files["zip"], residual=folder / "predators_residual.zip")


class _Payload:
    """Unpickling this creates the file ``target`` (what a crafted model file could do)."""

    def __init__(self, target: Path) -> None:
        self.target = str(target)

    def __reduce__(self):  # noqa: ANN204
        return (open, (self.target, "w"))


def _pickled(obj) -> str:
    return base64.b64encode(pickle.dumps(obj)).decode()


def _crafted(tmp_path: Path, name: str, edit) -> Path:
    """A copy of the direct robot policy's .zip whose JSON ``data`` went through ``edit``."""
    src = ZIPS["direct"]
    out = tmp_path / name
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            body = zin.read(info)
            if info.filename == "data":
                data = json.loads(body)
                edit(data)
                body = json.dumps(data).encode()
            zout.writestr(info, body)
    return out


def _obs(model, n: int = 64) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.normal(size=(n, *model.observation_space.shape)).astype(np.float32)


@pytest.mark.parametrize("name", ["direct", "residual"])
def test_real_policies_load_safely_and_act_as_sb3_load(name: str) -> None:
    from stable_baselines3 import PPO

    path = ZIPS[name]
    safe, unsafe = safe_load.load_sb3(path), PPO.load(path, device="cpu")
    obs = _obs(safe)
    np.testing.assert_array_equal(safe.predict(obs, deterministic=True)[0],
                                  unsafe.predict(obs, deterministic=True)[0])
    assert safe.observation_space == unsafe.observation_space
    assert safe.action_space == unsafe.action_space
    assert getattr(safe, "robot_action", None) == getattr(unsafe, "robot_action", None)
    assert safe.num_timesteps == unsafe.num_timesteps
    for p in (1.0, 0.4):  # the schedules are rebuilt from their printed parameters
        assert safe.lr_schedule(p) == unsafe.lr_schedule(p)
        assert safe.clip_range(p) == unsafe.clip_range(p)


def test_a_payload_in_the_policy_class_never_runs(tmp_path: Path) -> None:
    """The pickle of a known class is never loaded: the class is rebuilt from its name."""
    target = tmp_path / "pwned"

    def edit(data):
        data["policy_class"][":serialized:"] = _pickled(_Payload(target))

    evil = _crafted(tmp_path, "evil.zip", edit)
    model = safe_load.load_sb3(evil)
    assert not target.exists()
    shipped = safe_load.load_sb3(ZIPS["direct"])
    obs = _obs(model)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0],
                                  shipped.predict(obs, deterministic=True)[0])
    with pytest.raises(ValueError):  # the payload is live: SB3's own load runs it
        safe_load.load_sb3(evil, trust=True)
    assert target.exists()


@pytest.mark.parametrize("where", ["unknown_entry", "policy_kwargs", "names_a_global",
                                   "custom_class"])
def test_a_payload_elsewhere_is_refused_before_it_runs(tmp_path: Path, where: str) -> None:
    target = tmp_path / "pwned"
    payload = {":type:": "<class 'dict'>", ":serialized:": _pickled(_Payload(target))}
    key = {"unknown_entry": "evil", "names_a_global": "policy_kwargs",
           "custom_class": "policy_class"}.get(where, where)

    def edit(data):
        if where == "names_a_global":
            data[key] = {":type:": "<class 'dict'>",
                         ":serialized:": _pickled({"activation_fn": os.system})}  # no call opcode
        elif where == "custom_class":
            data[key] = {**data[key], "__module__": "evil.policies",
                         "__init__": "<function Evil.__init__ at 0x7f0>"}
        else:
            data[key] = payload

    evil = _crafted(tmp_path, "evil.zip", edit)
    with pytest.raises(ValueError) as info:
        safe_load.load_sb3(evil)
    msg = str(info.value)
    if where == "custom_class":  # not an SB3 policy: no algorithm loads it, trusted or not
        assert "evil.zip" in msg and "evil.policies.Evil" in msg
    else:
        assert isinstance(info.value, safe_load.UnsafeModelError)
        assert "evil.zip" in msg and repr(key) in msg and "--trust-pickle" in msg
    assert not target.exists()


def test_a_pickled_schedule_is_never_run(tmp_path: Path) -> None:
    """A schedule that does not rebuild (a closure, as SB3 < 2.6 saved them; here a payload):
    a model loaded to act gets a constant 0 in its place (PPO rebuilds lr_schedule from
    learning_rate anyway; only the optimizer reads it) and acts as the shipped one; a model
    loaded to learn on (--resume) is refused."""
    target = tmp_path / "pwned"
    evil = _crafted(tmp_path, "evil.zip", lambda d: d.update(lr_schedule={
        ":type:": "<class 'function'>", ":serialized:": _pickled(_Payload(target))}))
    model = safe_load.load_sb3(evil)
    assert not target.exists()
    shipped = safe_load.load_sb3(ZIPS["direct"])
    obs = _obs(model)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0],
                                  shipped.predict(obs, deterministic=True)[0])
    with pytest.raises(safe_load.UnsafeModelError, match="'lr_schedule'.*--trust-pickle"):
        safe_load.load_sb3(evil, training=True)
    assert not target.exists()


def test_evaluate_cli_refuses_a_crafted_zip_in_one_line(tmp_path: Path, capsys) -> None:
    from hunting_env.cli import main

    target = tmp_path / "pwned"
    evil = _crafted(tmp_path, "evil.zip", lambda d: d.update(
        evil={":type:": "<class 'x'>", ":serialized:": _pickled(_Payload(target))}))
    rc = main(["evaluate", "--no-progress", "--prey", str(evil), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "'evil'" in err[0] and "--trust-pickle" in err[0]
    assert not target.exists()


def test_train_loaders_refuse_a_crafted_zip(tmp_path: Path) -> None:
    from hunting_env.train.models import load_policy

    target = tmp_path / "pwned"
    evil = _crafted(tmp_path, "evil.zip", lambda d: d.update(
        evil={":type:": "<class 'x'>", ":serialized:": _pickled(_Payload(target))}))
    with pytest.raises(safe_load.UnsafeModelError, match="evil"):
        load_policy(str(evil))
    assert not target.exists()


@pytest.mark.parametrize("algo", ["SAC", "TD3", "A2C"])
def test_other_algorithms_load_safely_like_sb3(tmp_path: Path, algo: str) -> None:
    import gymnasium as gym
    import stable_baselines3 as sb3
    import torch

    class Dummy(gym.Env):
        observation_space = gym.spaces.Box(-np.inf, np.inf, (7,), np.float32)
        action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    cls = getattr(sb3, algo)
    kw = {"buffer_size": 64} if algo in ("SAC", "TD3") else {"n_steps": 8}
    cls("MlpPolicy", Dummy(), device="cpu", policy_kwargs={"activation_fn": torch.nn.ReLU},
        **kw).save(tmp_path / "m")
    safe, unsafe = safe_load.load_sb3(tmp_path / "m.zip"), cls.load(tmp_path / "m.zip")
    obs = _obs(safe)
    np.testing.assert_array_equal(safe.predict(obs, deterministic=True)[0],
                                  unsafe.predict(obs, deterministic=True)[0])
    assert safe.policy_kwargs["activation_fn"] is torch.nn.ReLU


def test_a_residual_policy_on_a_direct_predators_env_is_refused() -> None:
    from hunting_env.envs.sb3 import PredatorsSB3VecEnv

    path = ZIPS["residual"]
    with pytest.raises(ValueError, match=r"predators_residual.zip.*robot_action='residual'.*"
                                         r"robot_action='direct'"):
        safe_load.load_sb3(path, env=PredatorsSB3VecEnv(2))
    model = safe_load.load_sb3(path, env=PredatorsSB3VecEnv(2, robot_action="residual"))
    assert model.robot_action == "residual"


def test_robot_action_mismatch_names_both() -> None:
    model = safe_load.load_sb3(ZIPS["residual"])
    with pytest.raises(ValueError, match=r"robot_action='residual'.*robot_action='direct'"):
        safe_load.check_robot_action(model, "direct", "predators_residual.zip")
    safe_load.check_robot_action(model, "residual", "predators_residual.zip")


def test_an_unknown_saved_robot_action_is_refused_before_any_episode(tmp_path: Path) -> None:
    from hunting_env.baselines import evaluate as ev

    odd = _crafted(tmp_path, "odd.zip", lambda d: d.update(robot_action="sideways"))
    with pytest.raises(ValueError, match=r"'.*odd.zip' has robot_action='sideways': allowed"):
        ev.prepare_evaluation(predators=[str(odd)], prey=["straight"], scenarios=["paper"],
                              out=None)
