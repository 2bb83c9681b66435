"""Cases that were accepted without a word or diagnosed wrongly (issue 25), one class each:

- actions NumPy would misread: a masked array (its mask was ignored) is refused naming the
  agent; a torch tensor with ``requires_grad`` (torch's own error, naming nobody) is read by
  value, like any other tensor;
- SB3 ``indices`` outside the rows (answered ``[None]``-style for any row) raise
  ``IndexError`` as SB3's own VecEnvs do;
- config warnings name the user's line, not ``dataclasses.py`` or Gymnasium's registry;
- a controller worker's death is reported by its signal (SIGBUS: /dev/shm), the
  ``__main__``-guard hint only where it applies;
- ``hunting-env figures`` and ``sweep`` write through no planted symlink.
"""

from __future__ import annotations

import os
import signal
import warnings
from pathlib import Path

import numpy as np
import pytest
from test_outfiles import _plant  # symlinks planted in an output folder

from hunting_env import hunting_v2
from hunting_env.core import worker
from hunting_env.core.config import HuntingConfig
from hunting_env.envs.batch import HuntingBatchEnv


def _masked(values, mask) -> np.ma.MaskedArray:
    return np.ma.masked_array(np.asarray(values, dtype=float), mask=mask)


# -- actions: masked arrays and torch tensors ---------------------------------------------------
def test_a_masked_action_is_refused_naming_the_agent() -> None:
    env = hunting_v2.parallel_env(max_cycles=20)
    env.reset(seed=0)
    actions = {a: np.zeros(2) for a in env.agents}
    actions["robot_2"] = _masked([0.5, 0.7], [False, True])
    before = env.state().copy()
    with pytest.raises(ValueError, match=r"agent 'robot_2': actions are a masked array with 1 "
                                         r"masked entry \(at index \[1\]\); the mask would be "
                                         "ignored"):
        env.step(actions)
    assert np.array_equal(env.state(), before)  # refused before anything moved
    # the AEC conversion, the Gymnasium env and the batch env check with the same function
    aec = hunting_v2.env(max_cycles=20)
    aec.reset(seed=0)
    with pytest.raises(ValueError, match=f"agent '{aec.agent_selection}': actions are a masked"):
        aec.step(_masked([0.1, 0.2], [True, True]))
    batch = HuntingBatchEnv(None, 2, prey="agent", max_cycles=20)
    batch.reset(seed=0)
    with pytest.raises(ValueError, match=r"prey actions: actions are a masked array with 1 "
                                         r"masked entry \(at index \[\(1, 0\)\]\)"):
        batch.step(prey_actions=_masked(np.zeros((2, 2)), [[False, False], [True, False]]))
    with pytest.raises(ValueError, match="masked array"):  # np.ma.masked itself
        env.step({**actions, "robot_2": [0.5, np.ma.masked]})


def test_a_masked_array_with_nothing_masked_is_its_data() -> None:
    envs = [hunting_v2.parallel_env(max_cycles=20) for _ in range(2)]
    for env in envs:
        env.reset(seed=3)
    plain = {a: np.array([0.4, -0.2]) for a in envs[0].agents}
    masked = {a: _masked(v, [False, False]) for a, v in plain.items()}
    out = [envs[0].step(plain), envs[1].step(masked)]
    assert all(np.array_equal(out[0][0][a], out[1][0][a]) for a in plain)


def test_a_torch_tensor_with_requires_grad_is_read_by_value() -> None:
    """Chosen: accepted (detached, copied to the CPU), not refused: a CPU tensor without
    autograd was always accepted (NumPy reads it through ``__array__``), and the values are
    the same with ``requires_grad`` or on a GPU; the simulator is NumPy, so no gradient could
    flow through a step anyway. Before, torch raised its own ``RuntimeError`` naming no agent."""
    torch = pytest.importorskip("torch")
    envs = [hunting_v2.parallel_env(max_cycles=20) for _ in range(3)]
    for env in envs:
        env.reset(seed=1)
    values = {a: [0.3 + 0.1 * i, -0.5] for i, a in enumerate(envs[0].agents)}
    plain = {a: np.array(v) for a, v in values.items()}
    grad = {a: torch.tensor(v, dtype=torch.float64, requires_grad=True)
            for a, v in values.items()}
    half = {a: torch.tensor(v, dtype=torch.float64).to(torch.bfloat16) for a, v in values.items()}
    outs = [envs[0].step(plain), envs[1].step(grad), envs[2].step(half)]
    assert all(np.array_equal(outs[0][0][a], outs[1][0][a]) for a in plain)
    assert all(np.array_equal(outs[0][1][a], outs[1][1][a]) for a in plain)
    assert all(t.requires_grad and t.grad is None for t in grad.values())  # untouched
    assert np.isfinite(outs[2][0]["robot_0"]).all()  # bfloat16: NumPy has no such dtype
    gym = pytest.importorskip("gymnasium")
    import hunting_env  # noqa: F401  (registers the ids)

    single = gym.make("hunting_env/PreyEscape-v2", max_cycles=20)
    single.reset(seed=0)
    single.step(torch.zeros(2, requires_grad=True))  # the Gymnasium view: no torch error


# -- SB3 indices ----------------------------------------------------------------------------------
def test_sb3_indices_outside_the_rows_raise_index_error_as_sb3_does() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from hunting_env.envs.sb3 import PreySB3VecEnv

    venv = PreySB3VecEnv(num_envs=3, max_cycles=9)
    dummy = DummyVecEnv([lambda: Monitor(_TinyEnv())] * 3)
    for env in (dummy, venv):  # SB3's own behaviour first, then the adapter's
        with pytest.raises(IndexError):
            env.get_attr("render_mode", indices=[5])
        with pytest.raises(IndexError):
            env.set_attr("render_mode", None, indices=[0, 3])
        with pytest.raises(IndexError):
            env.env_method("close", indices=5)
        with pytest.raises(IndexError):
            env.env_is_wrapped(Monitor, indices=[-4])
        assert env.get_attr("render_mode", indices=[-1, 0]) == [None, None]
        assert env.env_method("close", indices=[]) == []
    with pytest.raises(IndexError, match=r"indices: row 5 is out of range: this PreySB3VecEnv "
                                         r"has 3 rows \(0 to 2\)"):
        venv.get_attr("cfg", indices=[5])
    calls = []
    venv.batch.touch = lambda: calls.append(1)  # a method of the shared batched env
    with pytest.raises(IndexError):
        venv.env_method("touch", indices=[0, 7])
    assert calls == []  # refused before the call (it would act on every world)
    assert venv.env_method("touch", indices=[]) == [] and calls == []
    assert venv.env_method("touch", indices=[1, 2]) == [None, None] and calls == [1]
    with pytest.raises(TypeError, match=r"indices: 1.5 is not a row index"):
        venv.get_attr("cfg", indices=[1.5])
    venv.set_attr("autoreset", False, indices=[])  # no rows: nothing set (as SB3)
    assert venv.batch.autoreset is not False
    venv.close()


class _TinyEnv:
    """The smallest Gymnasium env, for SB3's DummyVecEnv."""

    def __new__(cls):
        import gymnasium as gym

        class Tiny(gym.Env):
            observation_space = gym.spaces.Box(-1, 1, (1,))
            action_space = gym.spaces.Box(-1, 1, (1,))

            def reset(self, seed=None, options=None):
                return np.zeros(1, np.float32), {}

            def step(self, action):
                return np.zeros(1, np.float32), 0.0, True, False, {}

        return Tiny()


# -- config warnings ----------------------------------------------------------------------------
def test_config_warnings_name_the_callers_line() -> None:
    gym = pytest.importorskip("gymnasium")
    import hunting_env  # noqa: F401

    here = os.path.abspath(__file__)
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        HuntingConfig(prey_speed=5.0)
        HuntingConfig().replace(prey_speed=5.0)  # through dataclasses.replace
        hunting_v2.parallel_env(prey_speed=5.0)  # through the view
        HuntingBatchEnv(None, 2, max_cycles=5)  # the other warning (hold > max_cycles)
        gym.make("hunting_env/Predators-v2", prey_speed=5.0)  # through Gymnasium's registry
    config = [w for w in got if issubclass(w.category, UserWarning)
              and ("robot_speed" in str(w.message) or "max_cycles" in str(w.message))]
    assert len(config) >= 5
    assert {(os.path.abspath(w.filename)) for w in config} == {here}, \
        [(w.filename, w.lineno) for w in config]


# -- the controller worker's death --------------------------------------------------------------
def test_a_worker_death_is_reported_by_its_signal() -> None:
    death = worker.death
    bus = death(-signal.SIGBUS, ready=False)
    assert bus.startswith("died before it was ready, killed by SIGBUS (exit code -7)")
    assert "/dev/shm" in bus and "__main__" not in bus
    assert "SIGBUS" in death(-signal.SIGBUS, ready=True) and "before" not in death(-7, True)
    assert "OOM" in death(-signal.SIGKILL, ready=True)
    # the guard hint only for an error in the new process before it was ready (a script)
    assert "__main__" in death(1, ready=False)
    assert "__main__" not in death(1, ready=True) and "__main__" not in death(3, ready=False)


@pytest.mark.skipif(not hasattr(signal, "SIGBUS"), reason="needs SIGBUS")
def test_a_worker_killed_by_sigbus_says_so() -> None:
    """The death simulated: the worker killed by SIGBUS (what a full /dev/shm does to it)
    before it was ready — before, the warning blamed a missing ``__main__`` guard."""
    cfg = HuntingConfig()
    w = worker.ControllerWorker(cfg, 2, 35)
    try:
        os.kill(w.pid, signal.SIGBUS)  # long before a spawned interpreter is ready
        w._proc.join(30)
        with pytest.warns(RuntimeWarning) as got:
            assert not w.ready
        text = str(got[0].message)
        assert "died before it was ready, killed by SIGBUS (exit code -7): shared memory " \
               "exhausted? Its block lives in /dev/shm" in text
        assert "__main__" not in text
        assert os.path.abspath(got[0].filename) == os.path.abspath(__file__)
        assert w.failed
    finally:
        w.close()


# -- symlink-safe figures and sweep -------------------------------------------------------------
def test_figures_and_sweep_write_through_no_planted_link(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from hunting_env.analysis import figures, sweep

    out = tmp_path / "fig"
    names = ["events.md", "fig5_paths.png", "fig6_headings.png"]
    victim = _plant(out, names, tmp_path)
    assert figures.main(["--out", str(out), "--no-compare", "--dpi", "40"]) == 0
    assert victim.read_text() == "precious"
    for name in names:
        assert (out / name).is_file() and not (out / name).is_symlink()
    assert (out / "fig5_paths.png").read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in out.iterdir()) == sorted(names)  # no temporary file left

    out = tmp_path / "sweep"
    names = ["sweep.md", "sweep.json", "sweep_obstacles0.png"]
    _plant(out, names, tmp_path)
    assert sweep.main(["--episodes", "1", "--obstacles", "0", "--prey", "straight", "--rules",
                       "robust", "--max-cycles", "30", "--out", str(out)]) in (0, 1)
    assert victim.read_text() == "precious"
    for name in names:
        assert (out / name).is_file() and not (out / name).is_symlink()
    assert sorted(p.name for p in out.iterdir()) == sorted(names)


# -- pictures -------------------------------------------------------------------------------------
def _row(pred: str, prey: str, scen: str, tte: float) -> dict:
    row = {"predator": pred, "prey": prey, "scenario": scen, "time_to_enclose_mean": tte,
           "time_to_enclose_mean_ci_low": tte - 0.5, "time_to_enclose_mean_ci_high": tte + 0.5,
           "min_obstacle_clearance_mean": 1.0}
    for key in ("enclosure_rate", "robot_collision_episode_rate",
                "obstacle_collision_episode_rate"):
        row |= {key: 0.5, f"{key}_ci_low": 0.4, f"{key}_ci_high": 0.6}
    return row


def test_comparison_rows_have_their_own_slots_and_time_axes() -> None:
    """A row of one prey fills its panels (before: 8 slots, 7 empty) and its times get their
    own axis (before: one axis per column, 0–50 s for every row)."""
    pytest.importorskip("matplotlib")
    from hunting_env.baselines import evaluate as ev

    preys = ["straight", "sinusoid", "turn", "apollonius", "repulsive", "gap", "jink",
             "breakout"]
    rows = [_row(p, q, "random", 10.0 + k) for k, q in enumerate(preys) for p in ("a", "b")]
    rows += [_row(p, "breakout", "random-faster", 45.0) for p in ("a", "b")]
    rows += [_row(p, "breakout", "random-n3-fast", 12.0 + j) for j, p in enumerate("ab")]
    fig = ev.plot_comparison(rows)
    axes = np.array(fig.axes).reshape(3, 4)
    assert axes[0, 0].get_xlim() == (-0.5, 7.5)
    for r in (1, 2):
        for ax in axes[r]:
            assert ax.get_xlim() == (-0.5, 0.5)  # one prey: one slot, the whole panel
    tops = [axes[r, 1].get_ylim()[1] for r in range(3)]
    assert tops[1] > 45 and 13.5 < tops[2] < 20 and 17.5 < tops[0] < 25  # each row its own
    assert all(axes[r, 0].get_ylim() == (0, 1.05) for r in range(3))  # rates: one 0–1 scale


def test_trajectories_show_every_scenario() -> None:
    """Episode 0 of each predator × scenario: the run's first prey where the scenario ran
    it, else the scenario's first (before: scenarios without the first prey were left out)."""
    from hunting_env.baselines import evaluate as ev

    cells = {s: ev.DEFAULT_CELLS[s] for s in ev.DEFAULT_CELLS}
    trajs = {(p, q, s): object() for s, qs in cells.items() for q in qs for p in ("a", "b")}
    sample, first = ev.trajectory_sample(trajs)
    assert first == next(iter(trajs))[1]
    assert {k[2] for k in sample} == set(cells)  # every scenario
    for s, qs in cells.items():
        want = first if first in qs else qs[0]
        assert {k for k in sample if k[2] == s} == {("a", want, s), ("b", want, s)}


@pytest.mark.skipif(not hasattr(os, "posix_fallocate"), reason="needs posix_fallocate")
def test_a_full_dev_shm_is_a_warning_before_the_worker_starts(monkeypatch) -> None:
    """/dev/shm full (simulated: posix_fallocate fails with ENOSPC): the shared block is
    reserved before the worker starts, so no process can die of SIGBUS later (the parent
    neither); the env warns at the user's line and steps with its own controller."""
    import errno

    from hunting_env.core.sim import HuntingSim

    def full(fd, offset, length):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "posix_fallocate", full)
    with pytest.warns(RuntimeWarning) as got:
        env = HuntingBatchEnv(None, 3, prey="agent", controller_process=True)
    text = str(got[0].message)
    assert "controller process was not started" in text and "No space left" in text
    assert "/dev/shm" in text and os.path.abspath(got[0].filename) == os.path.abspath(__file__)
    w = env.sim.controller_worker
    assert w.failed and not w.ready and w.pid is None
    ref = HuntingSim(env.cfg, 3)
    env.reset(seed=2)
    ref.reset(seed=2)
    for _ in range(5):
        prey = np.full((3, 2), 0.3)
        a, *_ = env.step(prey_actions=prey)
        ref.step(prey_actions=prey)
    assert np.array_equal(env.sim.state.robot_pos, ref.state.robot_pos)
    env.close()
