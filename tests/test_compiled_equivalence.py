"""The compiled controller and prey models equal the NumPy laws they replaced (issue 11).

The NumPy implementations of core/guidance.py and core/prey.py are gone; what they computed is
kept in ``tests/data/compiled_reference.npz``, made by ``tests/data/make_compiled_reference.py``
(its docstring says how: NumPy's AVX-512 loops off, so that both sides call the C library's
atan2, asin and pow). Inputs are regenerated here from the script's seeds and checked against the
SHA-256 stored with the outputs, so the comparison is always on the same inputs.

Tolerances: the kernels evaluate the same formulas in the same order, so with the same libm
every view, prey heading and trajectory is bitwise equal (measured); the assertions allow
≤ 1e-12 for commands, headings and float memory (another libm may round an atan2 differently),
discrete outputs (modes, sides, partners, seen) exactly. Trajectories: positions ≤ 1e-12 over
the first 50 steps, then their events — every robot's mode at every step, each episode's end and
termination, the times of enclosure, contact and l0 — exactly over whole episodes, collision
counts exactly, lengths to 1e-9 m; except for the repulsive prey, whose 1/r³ repulsion is
chaotic (an ulp of its heading grows to 0.3 m of path in 600 steps pinned in an arena,
measured): only its episode ends, modes and capture times are compared.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from hunting_env.core.guidance import (
    closing_robots,
    guidance_actions,
    guidance_step,
    paper_command,
    safety_filter,
)
from hunting_env.core.observe import decode_obs
from hunting_env.core.prey import prey_heading_command
from hunting_env.core.sim import HuntingSim, clip_unit_disc, velocity_to_action
from hunting_env.core.state import MODE_NAMES, GuidanceMemory, WorldState

_SCRIPT = Path(__file__).with_name("data") / "make_compiled_reference.py"
_spec = importlib.util.spec_from_file_location("make_compiled_reference", _SCRIPT)
mk = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mk)
REF = np.load(mk.FIXTURE, allow_pickle=False)
EVENT_METRICS = ("enclosed", "captured", "time_to_enclose", "time_to_contact", "time_to_l0")
COUNT_METRICS = ("robot_collisions", "obstacle_collisions")
CHAOTIC_PREY = ("repulsive",)


def _v1(cfg):
    """The reference's configuration with the laws it pinned: v2's switches added after the
    fixture was recorded turned off — the prey's surface-avoidance layer
    (``prey_avoid_surfaces``) and its keeping off the robots (``prey_avoid_robots``), the
    controller's wall sensing, keeping off the prey, the trapping ring (they change the arena
    runs, the filter near the prey, N = 3 rings) and the ring's obstacle arcs (rings beside an
    obstacle); off = the laws exactly as recorded."""
    return cfg.replace(prey_avoid_surfaces=False, prey_avoid_robots=False, sense_walls=False,
                       keep_off_prey=False, trap_ring=False, obstacle_arcs=False)


def _records(kind: str) -> dict[str, dict[str, np.ndarray]]:
    return mk.unpack(REF, kind)


VIEWS, PREY, TRAJECTORIES = _records("views"), _records("prey"), _records("trajectories")


def _view_configs():
    return [(key, _v1(cfg)) for key, cfg in mk.view_configs()]


def _memory_equal(key: str, got: GuidanceMemory, ref: dict[str, np.ndarray]) -> None:
    for f in fields(GuidanceMemory):
        g, r = np.asarray(getattr(got, f.name)), ref[f"mem_{f.name}"]
        if r.dtype.kind == "f":
            np.testing.assert_allclose(g, r, rtol=0, atol=1e-12, err_msg=f"{key} {f.name}")
        else:
            np.testing.assert_array_equal(g, r, err_msg=f"{key} {f.name}")


def test_views_cover_every_mode_and_enough_rows():
    assert set(VIEWS) == {key for key, _ in _view_configs()}  # N = 1 included
    modes = np.concatenate([r["mem_mode"] for r in VIEWS.values()])
    assert modes.size >= 10_000
    counts = np.bincount(modes, minlength=len(MODE_NAMES))
    assert (counts > 100).all(), dict(zip(MODE_NAMES, counts.tolist(), strict=True))
    sides = np.concatenate([r["mem_avoid_side"] for r in VIEWS.values()])
    assert (sides == 1).sum() > 100 and (sides == -1).sum() > 100
    seen = np.concatenate([r["mem_prey_seen"] for r in VIEWS.values()])
    rate = np.concatenate([r["mem_prey_turn_rate"] for r in VIEWS.values()])
    assert (seen == 1).sum() > 1000 and (np.abs(rate) > 0.1).sum() > 1000
    # N = 1: the 6 contact configurations × 130 rows (v2 refuses enclosure with N < 3, so the
    # N = 1 enclosure views went; the controller's N = 1 law is the contact one)
    one = sum(r["cmd"].shape[0] for k, r in VIEWS.items() if k.startswith("view/n1/"))
    assert one >= 6 * mk.VIEW_ROWS


def test_contact_views_reach_the_closing_phase():
    """The contact-capture views exercise the final phase (all robots closing, and the lowest
    index alone where N robots do not fit around the prey)."""
    closing = {}
    for key, cfg in _view_configs():
        if cfg.capture == "contact":
            obs, _, _ = mk.view_inputs(key, cfg)
            closing[cfg.n_robots] = closing.get(cfg.n_robots, 0) + int(
                closing_robots(decode_obs(obs, cfg), cfg).sum())
    assert all(closing[n] > 20 for n in (1, 2, 3, 4, 8)), closing


def test_guidance_step_equals_the_numpy_laws_on_random_views():
    rows = bitwise = 0
    for key, cfg in _view_configs():
        ref = VIEWS[key]
        obs, mem, alpha = mk.view_inputs(key, cfg)
        assert mk.digest(obs, alpha, *mk.memory_arrays(mem)) == str(ref["inputs_sha256"]), (
            f"{key}: the regenerated inputs differ from those the fixture was made from")
        cmd, new = guidance_step(decode_obs(obs, cfg), mem, alpha, cfg)
        np.testing.assert_allclose(cmd, ref["cmd"], rtol=0, atol=1e-12, err_msg=key)
        _memory_equal(key, new, ref)
        rows += cmd.shape[0]
        bitwise += int((cmd == ref["cmd"]).all(axis=1).sum())
    assert rows >= 10_000
    assert bitwise > 0.9 * rows  # all with the same libm (measured); most with any


def test_fused_observation_path_equals_guidance_step():
    """guidance_actions (observations → actions in one kernel) = decode_obs → guidance_step →
    velocity_to_action, and the memory is the same."""
    for key, cfg in _view_configs():
        obs, mem, alpha = mk.view_inputs(key, cfg)
        act, act64, new = guidance_actions(obs, mem, alpha, cfg)
        cmd, ref_mem = guidance_step(decode_obs(obs, cfg), mem, alpha, cfg)
        np.testing.assert_array_equal(act, velocity_to_action(cmd, cfg.robot_speed), key)
        np.testing.assert_array_equal(act64, clip_unit_disc(act.astype(np.float64)), key)
        for f in fields(GuidanceMemory):
            np.testing.assert_array_equal(getattr(new, f.name), getattr(ref_mem, f.name))


def test_fused_residual_path_equals_the_split_controller():
    """guidance_actions with a residual (robot_action='residual', fused) = paper_command → the
    residual added (each scaled back onto the unit disc, the sum capped at vi) →
    safety_filter → velocity_to_action; a zero residual row is the controller's own action."""
    rng = np.random.default_rng(4)
    for key, cfg in _view_configs():
        obs, mem, alpha = mk.view_inputs(key, cfg)
        res = rng.uniform(-1.5, 1.5, (obs.shape[0], 2)) * (rng.random((obs.shape[0], 1)) < 0.8)
        act, act64, new = guidance_actions(obs, mem, alpha, cfg, residual=res)
        view = decode_obs(obs, cfg)
        cmd, ref_mem = paper_command(view, mem, alpha, cfg)
        vi = cfg.robot_speed
        r = clip_unit_disc(res) * vi
        moved = (r != 0).any(axis=-1)
        cmd[moved] = clip_unit_disc((cmd[moved] + r[moved]) / vi) * vi
        np.testing.assert_array_equal(act, velocity_to_action(safety_filter(view, cmd, cfg), vi),
                                      key)
        np.testing.assert_array_equal(act64, clip_unit_disc(act.astype(np.float64)), key)
        plain, _, _ = guidance_actions(obs, mem, alpha, cfg)
        np.testing.assert_array_equal(act[~moved], plain[~moved], key)
        for f in fields(GuidanceMemory):
            np.testing.assert_array_equal(getattr(new, f.name), getattr(ref_mem, f.name))


def test_prey_heading_command_equals_the_numpy_laws():
    worlds = 0
    for key, cfg, m in mk.prey_configs():
        cfg = _v1(cfg)
        ref = PREY[key]
        state = mk.prey_inputs(key, cfg, m)
        assert mk.digest(*(getattr(state, f.name) for f in fields(WorldState))) == str(
            ref["inputs_sha256"]), f"{key}: the regenerated inputs differ"
        got = prey_heading_command(state, cfg)
        err = np.abs(np.pi - np.mod(np.pi - (got - ref["heading"]), 2 * np.pi))
        assert err.max() <= 1e-12, (key, float(err.max()))
        worlds += got.size
    assert worlds >= 10_000


TRAJECTORY_CONFIGS = {key: _v1(cfg) for key, cfg in mk.trajectory_configs()}


@pytest.mark.parametrize("key", list(TRAJECTORY_CONFIGS))
def test_trajectories_equal_the_numpy_laws(key):
    """Every prey × avoidance rule × scenario, N = 1 included (and the other tracking laws),
    closed loop from the recorded initial states."""
    cfg = TRAJECTORY_CONFIGS[key]
    ref = TRAJECTORIES[key]
    start = {name: ref[f"state0_{name}"] for name in mk.STATE_FIELDS}
    got = mk.run_trajectory(HuntingSim(cfg, mk.trajectory_batch(cfg)), start)
    np.testing.assert_array_equal(got["end_step"], ref["end_step"])
    np.testing.assert_array_equal(got["terminated"], ref["terminated"])
    np.testing.assert_array_equal(got["modes"], ref["modes"])
    np.testing.assert_allclose(got["pos"], ref["pos"], rtol=0, atol=1e-12)
    for name in (k for k in ref if k.startswith("metric_")):
        g, r, metric = got[name], ref[name], name[len("metric_"):]
        if metric in EVENT_METRICS:
            np.testing.assert_array_equal(g, r, err_msg=name)
        elif cfg.prey in CHAOTIC_PREY:
            continue
        elif metric in COUNT_METRICS:
            np.testing.assert_array_equal(g, r, err_msg=name)
        else:
            np.testing.assert_allclose(g, r, rtol=0, atol=1e-9, err_msg=name)


_PURE = """
import sys, numpy as np
from hunting_env.core.config import make_config
from hunting_env.core.sim import HuntingSim
cfg = make_config(**eval(sys.argv[1]))
sim = HuntingSim(cfg, 3)
sim.reset(seed=0)
rows = []
for _ in range(25):
    out = sim.step()
    rows.append(np.concatenate([sim.robot_obs.ravel(), sim.prey_obs.ravel(),
                                sim.state.robot_pos.ravel(), out.robot_reward.ravel(),
                                out.prey_reward.ravel()]).astype(np.float64))
np.save(sys.argv[2], np.array(rows))
"""


@pytest.mark.parametrize("config", [
    {"scenario": "random", "prey": "apollonius"},
    {"scenario": "chase", "prey": "jink", "avoidance": "paper"},
    {"scenario": "paper", "prey": "sinusoid", "tracking": "pure", "capture": "contact"},
])
def test_the_kernels_run_as_python_with_the_jit_disabled_bit_for_bit(tmp_path: Path,
                                                                      config: dict) -> None:
    """``NUMBA_DISABLE_JIT=1`` (numba's way to debug kernels as Python) runs the simulator, and
    its results are the compiled kernels' bit for bit (both call the same libm; no fast-math):
    25 steps of 3 worlds, the paper's controller and a scripted prey."""
    results = {}
    for jit in ("0", "1"):
        env = {**os.environ, "NUMBA_DISABLE_JIT": jit}
        out = tmp_path / f"jit{jit}.npy"
        subprocess.run([sys.executable, "-c", _PURE, repr(config), str(out)], env=env,
                       capture_output=True, text=True, timeout=300, check=True)
        results[jit] = np.load(out)
    assert results["0"].shape == results["1"].shape and results["0"].size > 1000
    np.testing.assert_array_equal(results["1"], results["0"])
