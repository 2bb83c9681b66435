"""The robots' controller in a second process (``controller_process=True``,
``hunting_env.core.worker``): its answers are the steps' own, bit for bit; anything that changes
the simulator between two steps makes the step compute its own; a dead worker costs a warning,
never a result; ``close()`` frees the process and its shared memory."""

from __future__ import annotations

import contextlib
import os
import signal
from multiprocessing import shared_memory
from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode
from test_env_refusals import assert_same_sim  # the whole simulator, bit for bit

pytest.importorskip("stable_baselines3")

from hunting_env.core.sim import HuntingSim  # noqa: E402
from hunting_env.envs.batch import HuntingBatchEnv  # noqa: E402
from hunting_env.envs.sb3 import PreySB3VecEnv  # noqa: E402

B = 12


def _ready(sim: HuntingSim) -> object:
    """The simulator's worker, once it takes jobs (a spawned interpreter loading the kernel)."""
    worker = sim.controller_worker
    assert worker.wait_ready(120.0), "the controller process failed to start"
    return worker


def _count_local(sim: HuntingSim) -> list[int]:
    """Count the steps that run the controller in this process (not the worker's answer)."""
    calls = [0]
    own = sim._controller

    def counted(*args, **kwargs):
        calls[0] += 1
        return own(*args, **kwargs)

    sim._controller = counted
    return calls


def _step_both(envs, actions):
    outs = []
    for env in envs:
        env.step_async(actions)
        outs.append(env.step_wait())
    return outs


def _assert_same(outs) -> None:
    """Two SB3 steps' (obs, rewards, dones, infos) equal, exactly: all but Monitor's wall-clock
    ``episode["t"]``."""
    def timeless(out):
        obs, rewards, dones, infos = out
        return obs, rewards, dones, [{k: {**v, "t": 0} if k == "episode" else v
                                      for k, v in info.items()} for info in infos]

    assert data_equivalence(timeless(outs[0]), timeless(outs[1]), exact=True)


def _assert_same_sim(envs) -> None:
    assert_same_sim(*(env.batch.sim for env in envs))


@contextlib.contextmanager
def _pair(seed: int):
    """(a reference env and one with the controller process, both reset; its worker, ready)."""
    envs = [PreySB3VecEnv(num_envs=B, seed=seed, controller_process=flag) for flag in (False, True)]
    try:
        worker = _ready(envs[1].batch.sim)
        for env in envs:
            env.reset()
        yield envs, worker
    finally:
        for env in envs:
            env.close()


def test_worker_answers_every_step_with_the_steps_own_results():
    with _pair(5) as (envs, worker):
        local = _count_local(envs[1].batch.sim)
        rng = np.random.default_rng(0)
        ended = 0
        for k in range(250):
            outs = _step_both(envs, rng.uniform(-1, 1, (B, 2)).astype(np.float32))
            _assert_same(outs)
            ended += int(outs[0][2].sum())
            if k == 100:  # anything that changes the simulator between two steps
                for env in envs:
                    env.batch.sim.alpha = np.full((B, 4), 0.3)
            if k == 180:
                for env in envs:
                    env.batch.reset(mask=np.arange(B) % 3 == 0)
        _assert_same_sim(envs)
        assert ended > 0  # episode ends and their same-step resets were among the steps
        # every step took the worker's answer but the one after the new alpha (its job was
        # started on the old one; a reset starts a new job)
        assert local[0] == 1
        assert not worker.failed


def test_a_stale_answer_is_not_used():
    """A job started before the simulator changed is dropped: the step computes its own."""
    env = HuntingBatchEnv(num_envs=4, prey="agent", controller_process=True)
    ref = HuntingBatchEnv(num_envs=4, prey="agent")
    try:
        _ready(env.sim)
        for e in (env, ref):
            e.reset(seed=1)
        local = _count_local(env.sim)
        prey = np.zeros((4, 2))
        env.step(prey_actions=prey), ref.step(prey_actions=prey)
        assert local[0] == 0
        env.sim.alpha = ref.sim.alpha = np.full((4, 4), -0.2)  # after the job was submitted
        a, b = env.step(prey_actions=prey), ref.step(prey_actions=prey)
        assert local[0] == 1  # the stale answer was dropped
        assert np.array_equal(a[0].prey, b[0].prey) and np.array_equal(env.mode, ref.mode)
        assert_same_sim(env.sim, ref.sim)
    finally:
        env.close()


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED])
def test_other_autoreset_modes_step_the_same(mode):
    """Next-step autoreset (ended worlds reset inside the next call) and none (reset(mask=…)
    between calls) with the worker equal the reference."""
    envs = [HuntingBatchEnv(num_envs=6, prey="agent", autoreset=mode, controller_process=flag)
            for flag in (False, True)]
    try:
        _ready(envs[1].sim)
        for env in envs:
            env.reset(seed=4)
        local = _count_local(envs[1].sim)
        rng = np.random.default_rng(2)
        ended = 0
        for _ in range(200):
            prey = rng.uniform(-1, 1, (6, 2))
            outs = [env.step(prey_actions=prey) for env in envs]
            (o0, r0, te0, tr0, _), (o1, r1, te1, tr1, _) = outs
            assert np.array_equal(o0.prey, o1.prey) and np.array_equal(r0.prey, r1.prey)
            assert np.array_equal(te0, te1) and np.array_equal(tr0, tr1)
            done = te0 | tr0
            ended += int(done.sum())
            if mode is AutoresetMode.DISABLED and done.any():
                for env in envs:
                    env.reset(mask=done)
        assert ended > 0
        assert_same_sim(envs[0].sim, envs[1].sim)
        assert local[0] == 0  # every step took the worker's answer
    finally:
        envs[1].close()


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="kills the worker with SIGKILL")
def test_a_dead_worker_warns_once_and_the_steps_go_on_with_the_same_results():
    with _pair(9) as (envs, worker):
        rng = np.random.default_rng(1)
        for _ in range(5):
            _assert_same(_step_both(envs, rng.uniform(-1, 1, (B, 2)).astype(np.float32)))
        os.kill(worker.pid, signal.SIGKILL)
        worker._proc.join(10)
        with pytest.warns(RuntimeWarning, match="controller process died"):
            # the first step may take the answer the worker gave before it died; the next
            # one's job finds it gone
            for _ in range(2):
                _assert_same(_step_both(envs, rng.uniform(-1, 1, (B, 2)).astype(np.float32)))
        assert worker.failed and not worker.ready
        local = _count_local(envs[1].batch.sim)
        for _ in range(5):  # no further warning: it is given up once
            _assert_same(_step_both(envs, rng.uniform(-1, 1, (B, 2)).astype(np.float32)))
        assert local[0] == 5
        _assert_same_sim(envs)


def test_close_stops_the_process_and_frees_its_shared_memory():
    env = PreySB3VecEnv(num_envs=2, seed=0, controller_process=True)
    worker = _ready(env.batch.sim)
    name = worker._shm.name
    proc = worker._proc
    env.close()
    assert not proc.is_alive() and proc.exitcode == 0  # it stopped when asked (not killed)
    with pytest.raises(FileNotFoundError):
        shared_memory.SharedMemory(name=name)
    env.close()  # twice: nothing left to do


def test_controller_process_is_checked():
    with pytest.raises(TypeError, match=r"controller_process='yes' is invalid: allowed True or "
                                        r"False \(got str\)"):
        HuntingBatchEnv(num_envs=2, controller_process="yes")
    with pytest.raises(ValueError, match="controller_process=True is invalid with a "
                                         "robot_policy"):
        HuntingBatchEnv(num_envs=2, robot_policy=_Zero(), controller_process=True)
    sim = HuntingSim(HuntingBatchEnv(num_envs=1).cfg)
    assert sim.controller_worker is None  # off by default: nothing is started


def test_train_prey_flag_is_checked_and_may_change_on_resume():
    from hunting_env.train.args import check_resume
    from hunting_env.train.prey import PreyArgs

    zip_path = (Path(__file__).resolve().parents[1] / "baselines" / "policies"
                / "predators_residual.npz")
    with pytest.raises(ValueError, match=r"--controller-process=True is invalid: allowed False "
                                         r"with --predators"):
        PreyArgs(controller_process=True, predators=str(zip_path))
    check_resume(PreyArgs(), PreyArgs(controller_process=True))  # timing only: allowed
    with pytest.raises(ValueError, match="--seed=1 is invalid"):
        check_resume(PreyArgs(), PreyArgs(seed=1))  # (what a resume still refuses)


class _Zero:
    def predict(self, obs, deterministic=True):
        return np.zeros((len(obs), 2), np.float32), None
