"""Exported NumPy policies (hunting_env.policies.mlp): the file format, predict(), and the
evaluation harness resolving an exported .npz like any policy."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hunting_env.baselines.evaluate import evaluate

from hunting_env.core.config import HuntingConfig
from hunting_env.core.observe import obs_size, prey_obs_layout, robot_obs_layout
from hunting_env.policies.mlp import FORMAT, MLPPolicy

CFG = HuntingConfig()
ROBOT_D = obs_size(robot_obs_layout(CFG.n_robots, CFG.obs_obstacles))
PREY_D = obs_size(prey_obs_layout(CFG.n_robots, CFG.obs_obstacles))


def _policy(obs_dim: int, side: str = "robot", output: str = "mean_log_std", seed: int = 0,
            scale: float = 1.0) -> MLPPolicy:
    rng = np.random.default_rng(seed)
    sizes = [obs_dim, 8, 8, 4 if output == "mean_log_std" else 2]
    ws = [scale * rng.standard_normal((a, b)) / np.sqrt(a) for a, b in zip(sizes[:-1], sizes[1:],
                                                                      strict=True)]
    bs = [0.1 * rng.standard_normal(b) for b in sizes[1:]]
    return MLPPolicy(ws, bs, ["tanh", "relu", "linear"], side, 2, output, {"test": True})


def test_save_load_round_trip_keeps_every_number(tmp_path: Path) -> None:
    pol = _policy(ROBOT_D)
    path = pol.save(tmp_path / "robot.npz")
    back = MLPPolicy.load(path)
    assert back.meta() == pol.meta() and back.meta()["format"] == FORMAT
    for a, b in zip(pol.weights + pol.biases, back.weights + back.biases, strict=True):
        np.testing.assert_array_equal(a, b)
    obs = np.random.default_rng(1).standard_normal((5, ROBOT_D)).astype(np.float32)
    np.testing.assert_array_equal(pol.predict(obs)[0], back.predict(obs)[0])
    # the file holds no pickled object: numpy loads it with pickling off
    with np.load(path, allow_pickle=False) as data:
        assert json.loads(str(data["meta"]))["side"] == "robot"
        assert sorted(data.files) == ["W0", "W1", "W2", "b0", "b1", "b2", "meta"]


def test_predict_is_the_clipped_mean_of_a_hand_computed_network() -> None:
    pol = _policy(ROBOT_D, scale=20.0)  # large weights: some means fall outside [-1, 1]
    obs = np.random.default_rng(2).standard_normal((64, ROBOT_D)).astype(np.float32)
    w, b = pol.weights, pol.biases
    h = np.maximum(np.tanh(obs @ w[0] + b[0]) @ w[1] + b[1], 0.0)
    mean = (h @ w[2] + b[2])[:, :2]
    assert (np.abs(mean) > 1).any()
    action, state = pol.predict(obs)
    assert state is None and action.shape == (64, 2) and action.dtype == np.float32
    np.testing.assert_allclose(action, np.clip(mean, -1, 1), rtol=1e-5, atol=1e-5)
    single, _ = pol.predict(obs[0])
    assert single.shape == (2,)
    np.testing.assert_allclose(single, action[0], rtol=1e-6)


def test_stochastic_predict_samples_around_the_mean_and_stays_in_the_box() -> None:
    pol = _policy(ROBOT_D, seed=3)
    pol.rng = np.random.default_rng(0)
    obs = np.zeros((2000, ROBOT_D), dtype=np.float32)  # one observation, repeated
    det, _ = pol.predict(obs[:1])
    sample, _ = pol.predict(obs, deterministic=False)
    assert np.all(np.abs(sample) <= 1.0) and sample.std(axis=0).min() > 0.01
    inside = np.abs(det[0]) < 0.5  # away from the clip, the sample mean is the mean
    np.testing.assert_allclose(sample.mean(axis=0)[inside], det[0][inside], atol=0.1)
    mean_only = _policy(ROBOT_D, output="mean")
    a, _ = mean_only.predict(obs[:3], deterministic=False)
    np.testing.assert_array_equal(a, mean_only.predict(obs[:3])[0])  # nothing to sample


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"side": "cat"}, "side='cat' is invalid"),
    ({"output": "softmax"}, "output='softmax' is invalid"),
    ({"activations": ["tanh", "gelu", "linear"]}, "activation 'gelu' is invalid"),
    ({"activations": ["tanh", "linear"]}, "one entry per layer"),
    ({"act_dim": 3}, "needs 6"),
])
def test_bad_construction_names_the_field(kwargs: dict, match: str) -> None:
    pol = _policy(ROBOT_D)
    args = {"weights": pol.weights, "biases": pol.biases, "activations": pol.activations,
            "side": "robot", "act_dim": 2, "output": "mean_log_std", **kwargs}
    with pytest.raises(ValueError, match=match):
        MLPPolicy(**args)


def test_bad_shapes_and_values_raise() -> None:
    pol = _policy(ROBOT_D)
    with pytest.raises(ValueError, match="layer 1: W1 takes"):
        MLPPolicy([pol.weights[0], pol.weights[0], pol.weights[2]], pol.biases,
                  pol.activations, "robot")
    bad = [w.copy() for w in pol.weights]
    bad[1][0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN or inf"):
        MLPPolicy(bad, pol.biases, pol.activations, "robot")
    with pytest.raises(ValueError, match=rf"takes \({ROBOT_D},\)"):
        pol.predict(np.zeros((3, ROBOT_D + 1)))


def test_load_refuses_other_files(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="is not a file"):
        MLPPolicy.load(tmp_path / "missing.npz")
    np.savez(tmp_path / "plain.npz", x=np.zeros(3))
    with pytest.raises(ValueError, match="no 'meta' entry"):
        MLPPolicy.load(tmp_path / "plain.npz")
    np.savez(tmp_path / "future.npz", meta=np.array(json.dumps({"format": FORMAT,
                                                                "version": 99})))
    with pytest.raises(ValueError, match="version 99"):
        MLPPolicy.load(tmp_path / "future.npz")
    with pytest.raises(ValueError, match="ending in .npz"):
        _policy(ROBOT_D).save(tmp_path / "robot.zip")


def _arrays(pol: MLPPolicy) -> dict[str, np.ndarray]:
    arrays = {"meta": np.array(json.dumps(pol.meta()))}
    for i, (w, b) in enumerate(zip(pol.weights, pol.biases, strict=True)):
        arrays[f"W{i}"], arrays[f"b{i}"] = w, b
    return arrays


@pytest.mark.parametrize("entry, value, match", [
    ("W1", lambda w: w.astype(np.complex64) + 1j, r"W1 has dtype complex64 \(complex: the "
                                                  r"imaginary part would be dropped\)"),
    ("b0", lambda b: b.astype(str), r"b0 has dtype <U\d+ \(strings\)"),
    ("W0", lambda w: w.astype(object), r"entry 'W0' is an object array"),
    ("meta", lambda m: np.array("{not json"), r"entry 'meta' is not JSON"),
    ("meta", lambda m: np.array("[1, 2]"), r"entry 'meta' holds a JSON list"),
    ("meta", lambda m: np.zeros(3), r"entry 'meta' has dtype float64"),
    ("meta", lambda m: np.array(json.dumps({"format": FORMAT, "version": 1})),
     r"'meta' entry lacks \['side'"),
])
def test_load_names_the_file_and_the_bad_entry(tmp_path: Path, entry: str, value, match: str
                                               ) -> None:
    """Every damaged entry fails with the file's name and the entry's, not a NumPy/json error;
    complex weights are refused, never cast (which would drop the imaginary part)."""
    arrays = _arrays(_policy(ROBOT_D))
    arrays[entry] = value(arrays[entry])
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    with pytest.raises(ValueError, match=match) as info:
        MLPPolicy.load(path)
    assert str(path) in str(info.value)


def test_construction_refuses_complex_weights() -> None:
    ws = [np.ones((ROBOT_D, 2)) * (1 + 1j)]
    with pytest.raises(ValueError, match="W0 has dtype complex128"):
        MLPPolicy(ws, [np.zeros(2)], ["linear"], "robot", output="mean")


def test_cli_refuses_complex_weights_in_one_line(tmp_path: Path, capsys) -> None:
    from hunting_env.cli import main

    arrays = _arrays(_policy(ROBOT_D))
    arrays["W0"] = arrays["W0"] + 0.5j
    np.savez(tmp_path / "c.npz", **arrays)
    rc = main(["evaluate", "--no-progress", "--predators", str(tmp_path / "c.npz"),
               "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "c.npz" in err[0] and "complex" in err[0]


def test_evaluate_resolves_exported_files_for_both_sides(tmp_path: Path) -> None:
    robot = _policy(ROBOT_D).save(tmp_path / "robot.npz")
    prey = _policy(PREY_D, side="prey").save(tmp_path / "prey.npz")
    report = evaluate(predators=[str(robot), "deviated"], prey=[str(prey)],
                      scenarios=["random"], episodes=3, out=None, progress=False)
    rows = {r["predator"]: r for r in report["results"]}
    assert set(rows) == {"robot", "deviated"} and {r["prey"] for r in rows.values()} == {"prey"}
    assert all(r["episodes"] == 3 and 0 <= r["enclosure_rate"] <= 1 for r in rows.values())
    # the learned robots act: their paths differ from the paper's controller's
    assert rows["robot"]["path_length_mean"] != rows["deviated"]["path_length_mean"]


def test_evaluate_refuses_a_file_of_the_other_side_or_size(tmp_path: Path) -> None:
    robot = _policy(ROBOT_D).save(tmp_path / "robot.npz")
    with pytest.raises(ValueError, match="exported for the robot side"):
        evaluate(predators=["deviated"], prey=[str(robot)], scenarios=["random"], episodes=1,
                 out=None, progress=False)
    small = _policy(ROBOT_D - 4).save(tmp_path / "small.npz")
    with pytest.raises(ValueError, match="shape"):
        evaluate(predators=[str(small)], prey=["straight"], scenarios=["random"], episodes=1,
                 out=None, progress=False)
