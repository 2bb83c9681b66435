"""The code-free SB3 policy format (hunting_env.policies.sb3_npz): a model written there acts bit
for bit as its .zip, the shipped policies are in it, and a file that strays from it is refused."""

from __future__ import annotations

import dataclasses
import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402
from stable_baselines3 import PPO, SAC  # noqa: E402
from stable_baselines3.common.torch_layers import FlattenExtractor  # noqa: E402

from hunting_env import policies  # noqa: E402
from hunting_env.core.config import HuntingConfig  # noqa: E402
from hunting_env.policies import safe_load, sb3_npz  # noqa: E402
from hunting_env.policies.mlp import MLPPolicy  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _obs(model: Any, n: int = 4096, seed: int = 0) -> np.ndarray:
    """Observations spread over (and past) the model's observation box."""
    space = model.observation_space
    low = np.where(np.isfinite(space.low), space.low, -20.0)
    high = np.where(np.isfinite(space.high), space.high, 20.0)
    rng = np.random.default_rng(seed)
    return rng.uniform(low - 1, high + 1, size=(n, *space.shape)).astype(np.float32)


def _same_actions(a: Any, b: Any, obs: np.ndarray) -> bool:
    """Deterministic actions of ``a`` and ``b`` equal bit for bit."""
    return (a.predict(obs, deterministic=True)[0].tobytes()
            == b.predict(obs, deterministic=True)[0].tobytes())


# -- round trip --------------------------------------------------------------------------------
def test_a_trained_model_acts_bit_for_bit_as_its_zip(robot_ppo_files: dict) -> None:
    zip_safe = safe_load.load_sb3(robot_ppo_files["zip"])
    zip_sb3 = PPO.load(robot_ppo_files["zip"], device="cpu")
    npz = safe_load.load_sb3(robot_ppo_files["npz"])
    obs = _obs(npz)
    assert _same_actions(npz, zip_sb3, obs) and _same_actions(npz, zip_safe, obs)
    values = [m.policy.predict_values(m.policy.obs_to_tensor(obs)[0]).detach().numpy()
              for m in (npz, zip_sb3)]
    assert values[0].tobytes() == values[1].tobytes()
    # the actions changed in training: the file is not the initial weights
    fresh = PPO("MlpPolicy", _env(), policy_kwargs={"net_arch": [64, 64]}, seed=0,
                device="cpu")
    assert not _same_actions(npz, fresh, obs)
    for name, tensor in zip_sb3.policy.state_dict().items():
        assert torch.equal(npz.policy.state_dict()[name], tensor), name
    assert npz.observation_space == zip_sb3.observation_space
    assert npz.action_space == zip_sb3.action_space
    assert npz.robot_action == "direct" and npz.num_timesteps == zip_sb3.num_timesteps
    for key in ("n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "ent_coef",
                "vf_coef", "max_grad_norm", "normalize_advantage", "target_kl"):
        assert getattr(npz, key) == getattr(zip_sb3, key), key
    for p in (1.0, 0.3):
        assert npz.lr_schedule(p) == zip_sb3.lr_schedule(p)
        assert npz.clip_range(p) == zip_sb3.clip_range(p)


def _env(num_envs: int = 1, **cfg: Any) -> Any:
    from hunting_env.envs.sb3 import PredatorsSB3VecEnv

    return PredatorsSB3VecEnv(num_envs, HuntingConfig(scenario="random", **cfg),
                              prey="straight", seed=0)


def test_the_file_is_numbers_and_json(robot_ppo_files: dict) -> None:
    with np.load(robot_ppo_files["npz"], allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        params = {k: data[k] for k in data.files if k != "meta"}
    assert meta["format"] == sb3_npz.FORMAT and meta["version"] == 1
    assert meta["algorithm"] == "PPO" and meta["side"] == "robot"
    assert meta["policy_class"] == "stable_baselines3.common.policies:ActorCriticPolicy"
    assert meta["policy_kwargs"]["net_arch"] == [64, 64]
    assert meta["policy_kwargs"]["activation_fn"] == "Tanh"
    assert meta["source"] == {"made_by": "tests/conftest.py"}
    model = robot_ppo_files["model"]
    assert sorted(params) == sorted("param/" + k for k in model.policy.state_dict())
    assert all(a.dtype == np.float32 for a in params.values())
    with zipfile.ZipFile(robot_ppo_files["npz"]) as zf:  # no pickle anywhere in it
        for name in zf.namelist():
            assert b"\x80\x04" not in zf.read(name)[:2] and name.endswith(".npy")


def test_sac_round_trip(tmp_path: Path) -> None:
    from hunting_env.envs.sb3 import PreySB3VecEnv

    env = PreySB3VecEnv(config=HuntingConfig(scenario="random"), num_envs=1, seed=0)
    model = SAC("MlpPolicy", env, buffer_size=64, learning_starts=8, batch_size=8,
                policy_kwargs={"net_arch": [16]}, seed=0, device="cpu")
    model.learn(16)
    path = sb3_npz.export_sb3(model, tmp_path / "sac.npz", "prey")
    model.save(tmp_path / "sac.zip")
    back, ref = safe_load.load_sb3(path), SAC.load(tmp_path / "sac.zip", device="cpu")
    assert type(back) is SAC and back.train_freq == ref.train_freq
    assert back.ent_coef == ref.ent_coef and back.target_entropy == ref.target_entropy
    assert _same_actions(back, ref, _obs(back))
    env.close()


def test_a_loaded_model_learns_on(robot_ppo_files: dict) -> None:
    """The settings in the file rebuild a model that trains (an --init start, or learn())."""
    env = _env()
    model = sb3_npz.load(robot_ppo_files["npz"], env=env)
    assert model.n_envs == env.num_envs and model.n_steps == 16
    model.learn(64, reset_num_timesteps=False)
    assert model.num_timesteps == 128
    env.close()


# -- refusals ----------------------------------------------------------------------------------
def _arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def _rewrite(src: Path, dst: Path, meta_edit: Any = None, **arrays: Any) -> Path:
    """``src`` with its meta passed through ``meta_edit`` and ``arrays`` put in (None: removed)."""
    out = _arrays(src)
    meta = json.loads(str(out["meta"]))
    if meta_edit is not None:
        meta_edit(meta)
    out["meta"] = np.array(json.dumps(meta))
    for key, value in arrays.items():
        if value is None:
            out.pop(key.replace("__", "/"))
        else:
            out[key.replace("__", "/")] = value
    np.savez(dst, **out)
    return dst


class _Payload:
    def __init__(self, target: Path) -> None:
        self.target = str(target)

    def __reduce__(self):  # noqa: ANN204
        return (open, (self.target, "w"))


W = "param__action_net__weight"
"""``param/action_net.weight`` as a keyword (``__`` for ``/``; the dot is written below)."""


def _set(meta: dict, path: str, value: Any) -> None:
    *parents, last = path.split(".")
    for p in parents:
        meta = meta[p]
    meta[last] = value


CASES = {
    "unknown class": (lambda m: _set(m, "policy_class", "evil.policies:Evil"), {},
                      "meta.policy_class"),
    "unknown activation": (lambda m: _set(m, "policy_kwargs.activation_fn", "os:system"), {},
                           "meta.policy_kwargs.activation_fn"),
    "unknown extractor": (lambda m: _set(m, "policy_kwargs.features_extractor_class",
                                         "evil:Extractor"), {},
                          "meta.policy_kwargs.features_extractor_class"),
    "unknown policy argument": (lambda m: _set(m, "policy_kwargs.payload", "x"), {},
                                "meta.policy_kwargs.payload"),
    "unknown meta key": (lambda m: _set(m, "exec", "print(1)"), {}, "'meta'"),
    "lambda schedule": (lambda m: _set(m, "hyperparameters.learning_rate", "lambda p: p"), {},
                        "meta.hyperparameters.learning_rate"),
    "not a Box": (lambda m: _set(m, "action_space", {"type": "Discrete", "n": 3}), {},
                  "meta.action_space"),
    "unknown entry": (None, {"extra": np.zeros(3, np.float32)}, "'extra'"),
    "float64 tensor": (None, {"param__log_std": np.zeros(2)}, "'param/log_std'"),
    "integer tensor": (None, {"param__log_std": np.zeros(2, np.int32)}, "'param/log_std'"),
    "wrong shape": (None, {"param__log_std": np.zeros(3, np.float32)}, "'param/log_std'"),
    "missing tensor": (None, {"param__log_std": None}, "'param/log_std'"),
    "unknown tensor": (None, {"param__evil": np.zeros(2, np.float32)}, "'param/evil'"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_file_off_the_format_is_refused_naming_file_and_entry(
        case: str, robot_ppo_files: dict, tmp_path: Path) -> None:
    edit, arrays, entry = CASES[case]
    bad = _rewrite(robot_ppo_files["npz"], tmp_path / "bad.npz", edit, **arrays)
    with pytest.raises(ValueError) as info:
        sb3_npz.load(bad)
    assert str(bad) in str(info.value) and entry in str(info.value), str(info.value)


def test_an_object_array_is_never_unpickled(robot_ppo_files: dict, tmp_path: Path) -> None:
    target = tmp_path / "pwned"
    out = _arrays(robot_ppo_files["npz"])
    evil = np.empty(1, dtype=object)
    evil[0] = _Payload(target)
    np.savez(tmp_path / "evil.npz", **{**out, "param/log_std": evil})
    with pytest.raises(ValueError, match=r"evil.npz.*'param/log_std' is an object array"):
        safe_load.load_sb3(tmp_path / "evil.npz")
    # a pickled meta: refused too
    np.savez(tmp_path / "evil_meta.npz", **{**out, "meta": evil})
    with pytest.raises(ValueError, match=r"evil_meta.npz.*'meta' is an object array"):
        sb3_npz.read(tmp_path / "evil_meta.npz")
    assert not target.exists()
    assert pickle.dumps(_Payload(target))  # the payload was a live one


def test_bad_json_and_foreign_files_are_refused(robot_ppo_files: dict, tmp_path: Path) -> None:
    out = _arrays(robot_ppo_files["npz"])
    np.savez(tmp_path / "json.npz", **{**out, "meta": np.array("{not json")})
    with pytest.raises(ValueError, match=r"json.npz.*'meta' is not JSON"):
        sb3_npz.load(tmp_path / "json.npz")
    (tmp_path / "cut.npz").write_bytes(robot_ppo_files["npz"].read_bytes()[:500])
    with pytest.raises(ValueError, match=r"cut.npz"):
        sb3_npz.load(tmp_path / "cut.npz")
    mlp = MLPPolicy([np.zeros((35, 4), np.float32)], [np.zeros(4, np.float32)], ["linear"],
                    "robot").save(tmp_path / "mlp.npz")
    with pytest.raises(ValueError, match=r"mlp.npz.*'hunting_env.mlp_policy'.*MLPPolicy.load"):
        safe_load.load_sb3(mlp)
    assert not sb3_npz.is_sb3_npz(mlp) and sb3_npz.is_sb3_npz(robot_ppo_files["npz"])


def test_a_registered_extractor_loads_and_an_unregistered_one_is_refused(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The allow-list hook (safe_load.FEATURES_EXTRACTORS) another module adds its class to."""
    env = _env()
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=16, device="cpu",
                policy_kwargs={"net_arch": [8], "features_extractor_class": _Extractor})
    with pytest.raises(ValueError, match="features_extractor_class=.*_Extractor.*allowed"):
        sb3_npz.export_sb3(model, tmp_path / "x.npz", "robot")
    monkeypatch.setitem(safe_load.FEATURES_EXTRACTORS,
                        f"{_Extractor.__module__}:{_Extractor.__qualname__}", "a test's")
    path = sb3_npz.export_sb3(model, tmp_path / "x.npz", "robot")
    back = sb3_npz.load(path)
    assert type(back.policy.features_extractor) is _Extractor
    assert _same_actions(back, model, _obs(model, 256))
    monkeypatch.delitem(safe_load.FEATURES_EXTRACTORS,
                        f"{_Extractor.__module__}:{_Extractor.__qualname__}")
    with pytest.raises(ValueError, match="x.npz.*meta.policy_kwargs.features_extractor_class"):
        sb3_npz.load(path)
    env.close()


class _Extractor(FlattenExtractor):
    """A features extractor of this module (another class than SB3's default)."""


def test_export_refuses_what_needs_code(tmp_path: Path) -> None:
    env = _env()
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=16, device="cpu",
                learning_rate=lambda p: 3e-4 * p, policy_kwargs={"net_arch": [8]})
    with pytest.raises(ValueError, match="learning_rate=.*allowed a number or SB3's"):
        sb3_npz.export_sb3(model, tmp_path / "x.npz", "robot")
    with pytest.raises(ValueError, match="ending in .npz"):
        sb3_npz.export_sb3(model, tmp_path / "x.zip", "robot")
    with pytest.raises(ValueError, match="side='wolf' is invalid"):
        sb3_npz.export_sb3(PPO("MlpPolicy", env, n_steps=16, batch_size=16, device="cpu"),
                           tmp_path / "x.npz", "wolf")
    env.close()


def test_robot_action_is_checked_against_the_env() -> None:
    path = policies.path("residual", "robot")
    env = _env()  # robot_action='direct'
    with pytest.raises(ValueError, match=r"predators_residual.npz.*robot_action='residual'"):
        safe_load.load_sb3(path, env=env)
    model = safe_load.load_sb3(path)
    with pytest.raises(ValueError, match="robot_action='residual'"):
        safe_load.check_robot_action(model, "direct", path.name)
    safe_load.check_robot_action(model, "residual", path.name)
    assert safe_load.saved_attributes(path)["robot_action"] == "residual"
    env.close()


# -- the shipped files ---------------------------------------------------------------------------
def test_shipped_policies_are_code_free_files() -> None:
    folder = policies.path("residual", "robot").parent
    assert sorted(p.name for p in folder.iterdir() if p.is_file()) == sorted(
        f"{n}.npz" for n in policies.SHIPPED)
    assert "predators_ppo" not in policies.SHIPPED  # unsafe: no longer shipped (issue 24)
    for name, info in policies.SHIPPED.items():
        with np.load(policies.path(name), allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            assert all(data[k].dtype == np.float32 for k in data.files if k != "meta")
        assert meta["format"] == sb3_npz.FORMAT and meta["side"] == info["side"]
        assert meta["robot_action"] == info["robot_action"]
        model = policies.load(name)
        assert getattr(model, "robot_action", "direct") == info["robot_action"]


# -- the trainers --------------------------------------------------------------------------------
def test_init_from_an_npz_starts_from_its_weights(robot_ppo_files: dict, tmp_path: Path) -> None:
    from hunting_env.train import models, predators

    kwargs = {"runs_dir": str(tmp_path), "num_envs": 1, "n_steps": 16, "batch_size": 32,
              "n_epochs": 1, "net_arch": (64, 64), "eval_freq": 0, "eval_episodes": 1,
              "progress_bar": False, "tensorboard": False, "config": ("max_cycles=40",),
              "prey": "straight", "total_timesteps": 64}
    args = predators.PredatorArgs(**kwargs, name="i", init=str(robot_ppo_files["npz"]),
                                  export=str(tmp_path / "out.npz"))
    model = models.make_model(args, predators.make_env(args, 0, None), tmp_path / "i")
    assert model.num_timesteps == 0
    for name, value in robot_ppo_files["model"].policy.state_dict().items():
        assert torch.equal(model.policy.state_dict()[name], value), name
    out = predators.train(args)
    assert Path(out["run_dir"], "last.zip").is_file()
    # --export PATH.npz: the code-free file of the run's chosen model (best.zip: evaluated at
    # the end), acting as its .zip
    exported = safe_load.load_sb3(tmp_path / "out.npz")
    best = safe_load.load_sb3(Path(out["run_dir"]) / "best.zip")
    assert _same_actions(exported, best, _obs(best))
    assert sb3_npz.read_meta(tmp_path / "out.npz")["source"] == {"run": "i",
                                                                   "checkpoint": "best.zip"}
    # other weights: refused naming the option; a prey's file or another algorithm too
    bad = dataclasses.replace(args, net_arch=(16,))
    with pytest.raises(ValueError, match="--init.*--net-arch 16.*param/"):
        models.make_model(bad, predators.make_env(bad, 0, None), tmp_path / "b")
    with pytest.raises(ValueError, match="--init=.*a robot policy.*prey observations"):
        predators.PredatorArgs(**kwargs, init=str(policies.path("prey_ppo")))
    with pytest.raises(ValueError, match="--export=.*PATH.npz"):
        predators.PredatorArgs(**kwargs, export=str(tmp_path / "out.pt"))


def test_trainers_take_npz_opponents(robot_ppo_files: dict) -> None:
    from hunting_env.train import predators, prey, selfplay

    direct = str(robot_ppo_files["npz"])
    assert prey.PreyArgs(predators=direct).robot_policy().robot_action == "direct"
    with pytest.raises(ValueError, match="--config tracking=.*--predators"):
        prey.PreyArgs(predators=direct, config=("tracking='pure'",))
    assert predators.PredatorArgs(prey="ppo").prey_policy() is not None
    assert selfplay.SelfPlayArgs(robots_start=direct).robots_start == direct
    with pytest.raises(ValueError, match="--robots-start=.*direct robot policy"):
        selfplay.SelfPlayArgs(robots_start="residual")


def test_evaluate_cli_runs_shipped_npz_by_name(capsys: pytest.CaptureFixture,
                                              tmp_path: Path) -> None:
    from hunting_env.cli import main

    rc = main(["evaluate", "--predators", "residual", "--prey", "ppo", "--scenarios", "paper",
               "--episodes", "1", "--no-gif", "--no-plots", "--no-progress",
               "--out", str(tmp_path)])
    assert rc == 0
    assert "residual" in capsys.readouterr().out


def test_convert_cli_writes_a_file_acting_as_the_zip(robot_ppo_files: dict, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture) -> None:
    from hunting_env.policies import convert

    out = tmp_path / "converted.npz"
    assert convert.main([str(robot_ppo_files["zip"]), str(out), "--side", "robot"]) == 0
    assert "converted.npz" in capsys.readouterr().out
    model, ref = sb3_npz.load(out), PPO.load(robot_ppo_files["zip"], device="cpu")
    assert _same_actions(model, ref, _obs(ref))
    source = sb3_npz.read_meta(out)["source"]
    assert source["converted_from"] == "robot.zip" and len(source["sha256"]) == 64
