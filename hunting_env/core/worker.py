"""The paper's controller for the next step, computed in a second process (opt-in).

A scripted robot's action depends only on the state its step starts from, never on what the
learner (the prey) does in that step. So the robots' controller of step t + 1 can run as soon as
step t has ended, while the learner's policy is still choosing its action for t + 1.
``ControllerWorker`` runs it on another core:

- after every step and reset, the batch (``HuntingBatchEnv(controller_process=True)``) hands the
  robots' observations, their controller memory and their deviation angles to a worker
  process, through shared memory (:meth:`ControllerWorker.submit`);
- the next step takes the worker's actions and new memory (:meth:`ControllerWorker.take`)
  instead of computing them. It is the same compiled kernel on a bit-for-bit copy of the same
  inputs, so the results are the same bits; anything that changed the simulator in between
  (a reset, new ``alpha``) makes the step compute its own.

Timing, not results, is what the worker changes, and only where the caller does other work
between two steps (training: the policy's forward pass and the rollout bookkeeping). A
wake-up costs tens of µs on a virtual machine, so the worker busy-waits for its next job for
up to ``SPIN_SECONDS`` after each one (a core at 100 % while a rollout is being collected),
and sleeps when none comes (PPO's update phase, evaluations). On Linux it is pinned to the
last CPU the parent may use: unpinned, it saved env time but no wall time (README,
Performance).

If the worker dies or stops answering, the step warns once and computes the actions itself
from then on (the same results).
"""

from __future__ import annotations

import errno
import multiprocessing
import os
import signal
import sys
import time
import warnings
import weakref
from multiprocessing import shared_memory
from typing import Any

import numpy as np

from ._stack import user_stacklevel
from .state import GuidanceMemory

SPIN_SECONDS = 0.02
"""How long the worker busy-waits for its next job before it sleeps (s)."""
ANSWER_SECONDS = 10.0
"""How long a step waits for the worker's answer before it computes the actions itself (s)."""
_FIELDS = tuple((name, dtype) for name, (_, dtype) in GuidanceMemory.FRESH.items())
_STOP = 0  # index of the stop flag in the shared "flags" array


def _layout(b: int, n: int, d: int, w: int = 0
            ) -> tuple[list[tuple[str, tuple[int, ...], Any, int]], int]:
    """The named arrays in the shared block: (name, shape, dtype, byte offset), and its size;
    ``w`` the walls each robot senses from its pose (4 in an arena with
    ``controller.sense_walls`` and no ``observe_walls``, else 0: ``guidance.state_walls_read``)."""
    spec: list[tuple[str, tuple[int, ...], Any]] = [
        ("flags", (1,), np.int64), ("obs", (b, n, d), np.float32), ("alpha", (b * n,), np.float64),
        ("walls", (b, n, w, 2), np.float64)]
    spec += [("in_" + name, (b, n), dtype) for name, dtype in _FIELDS]
    spec += [("act", (b, n, 2), np.float32), ("act64", (b, n, 2), np.float64)]
    spec += [("out_" + name, (b, n), dtype) for name, dtype in _FIELDS]
    layout, offset = [], 0
    for name, shape, dtype in spec:
        layout.append((name, shape, dtype, offset))
        offset += -(-int(np.prod(shape)) * np.dtype(dtype).itemsize // 64) * 64  # cache lines
    return layout, offset


def _arrays(buf: Any, layout: list) -> dict[str, np.ndarray]:
    return {name: np.ndarray(shape, dtype, buf, offset) for name, shape, dtype, offset in layout}


def _memory(v: dict[str, np.ndarray], side: str) -> GuidanceMemory:
    """The controller memory block ``side`` ('in_' or 'out_') of the shared arrays ``v``."""
    return GuidanceMemory(**{name: v[side + name] for name, _ in _FIELDS})


def _spin(sem: Any, seconds: float) -> bool:
    """Acquire ``sem`` without sleeping (``sem_trywait``: no system call while nothing is
    posted, and a memory barrier) for up to ``seconds``; False if it was not posted by then."""
    until = time.perf_counter() + seconds
    while True:
        for _ in range(1000):
            if sem.acquire(False):
                return True
        if time.perf_counter() >= until:
            return False


def _serve(shm_name: str, layout: list, cfg: Any, go: Any, done: Any, ready: Any) -> None:
    """The worker process: answer every job (``go``) with the controller's outputs (``done``)
    until the stop flag is set or the parent is gone."""
    allowed = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else set()
    if len(allowed) > 1:
        os.sched_setaffinity(0, {max(allowed)})
    from .guidance import obs_controller

    shm = shared_memory.SharedMemory(name=shm_name)  # registered once: the parent's tracker
    try:
        v = _arrays(shm.buf, layout)
        guide = obs_controller(cfg)
        memory, answer = _memory(v, "in_"), _memory(v, "out_")
        walls = v["walls"] if v["walls"].shape[2] else None
        guide(v["obs"], memory, v["alpha"], None, None, walls)  # compiled before the first job
        ready.set()
        parent = multiprocessing.parent_process()
        while True:
            got = _spin(go, SPIN_SECONDS)
            while not got:  # asleep until the next job
                got = go.acquire(timeout=0.5)
                if not got and parent is not None and not parent.is_alive():
                    return
            if v["flags"][_STOP]:
                return
            act, act64, new = guide(v["obs"], memory, v["alpha"], None, None, walls)
            v["act"][...], v["act64"][...] = act, act64
            answer.put(slice(None), new)
            done.release()
    finally:
        v = memory = answer = None  # the views into the block go before it closes
        shm.close()


def _shut(owner: int, proc: Any, shm: Any, views: dict[str, np.ndarray], go: Any) -> None:
    """Stop the worker and free the shared block (``ControllerWorker.close``, or at exit); only
    in the process that started it (not in a fork of it)."""
    if os.getpid() != owner:
        return
    if proc.is_alive():
        views["flags"][_STOP] = 1
        go.release()
        proc.join(2.0)
        if proc.is_alive():
            proc.kill()
            proc.join()
    views.clear()  # the arrays into the block go before it closes
    shm.close()
    shm.unlink()


def _reserve(shm: Any, size: int) -> None:
    """Allocate the pages of the shared block ``shm`` of ``size`` bytes now
    (``posix_fallocate``), so that a full /dev/shm is an ``OSError`` here, before the worker
    starts — not a SIGBUS later in whichever process first touches a page that cannot be
    backed (the parent's own step included). Where the platform has no ``posix_fallocate`` or
    the file system refuses it for another reason than space, the block is used as before."""
    fd = getattr(shm, "_fd", -1)  # POSIX shared memory's file descriptor
    if fd < 0 or not hasattr(os, "posix_fallocate"):
        return
    try:
        os.posix_fallocate(fd, 0, size)
    except OSError as exc:
        if exc.errno in (errno.ENOSPC, errno.ENOMEM, errno.EFBIG):
            raise


def death(exitcode: int | None, ready: bool) -> str:
    """What the end of a worker that exited with ``exitcode`` (``Process.exitcode``: negative =
    killed by that signal) says, for the warning: the signal by name and its usual cause, and
    the ``__main__``-guard hint only where it can apply (an error in the new process before
    it was ``ready``, while the main module is a script the spawned process imports)."""
    if exitcode is None:
        return "died (its exit code is unknown)"
    when = "" if ready else " before it was ready"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        why = {"SIGBUS": ": shared memory exhausted? Its block lives in /dev/shm (`df -h "
                         "/dev/shm`; in a container raise --shm-size)",
               "SIGKILL": ": out of memory? (the kernel's OOM killer sends SIGKILL)",
               "SIGSEGV": ": a crash in compiled code"}.get(name, "")
        return f"died{when}, killed by {name} (exit code {exitcode}){why}"
    text = f"exited with code {exitcode}{when}"
    main = sys.modules.get("__main__")
    if exitcode == 1 and not ready and getattr(main, "__file__", None):
        text += (" (an error in the new process: its traceback is on stderr. If it says "
                 "'bootstrapping phase', the script that starts one needs an "
                 "`if __name__ == \"__main__\":` guard: the process imports the script's "
                 "module)")
    return text


class ControllerWorker:
    """A second process running the paper's controller of ``cfg`` for B = ``batch_size``
    worlds of robot observations of size ``obs_size`` (see the module docstring).

    :meth:`submit` starts a job on the current inputs, tagged with a ``key``; :meth:`take`
    returns its (actions float32, actions float64, new memory) if the key still matches —
    else None, and the caller computes them. Not thread-safe: one caller."""

    def __init__(self, cfg: Any, batch_size: int, obs_size: int) -> None:
        ctx = multiprocessing.get_context("spawn")  # no fork of a process holding threads
        from .guidance import state_walls_read  # (imported when used, as in _serve)
        from .kernels.observe import N_WALLS

        sensed = N_WALLS if state_walls_read(cfg) else 0
        self.walls_sensed = sensed > 0
        """Whether the jobs carry the robots' state-sensed walls (an arena, ``sense_walls``,
        no ``observe_walls``: with it the controller reads the walls in the observations)."""
        layout, size = _layout(batch_size, cfg.n_robots, obs_size, sensed)
        self._shm = shared_memory.SharedMemory(create=True, size=size)
        self._key: Any = None  # the job in flight (None: none)
        self._is_ready = False
        self.failed = False
        """True once the worker died, stopped answering, could not start or was closed (the
        steps compute their own)."""
        self._proc: Any = None
        try:
            _reserve(self._shm, size)
        except OSError as exc:  # /dev/shm full: no worker (not a SIGBUS later)
            self._shm.close()
            self._shm.unlink()
            self._finalizer = weakref.finalize(self, lambda: None)
            self._give_up(f"was not started: its {size} bytes of shared memory could not be "
                          f"reserved ({exc.strerror}): shared memory exhausted? The block "
                          "lives in /dev/shm (`df -h /dev/shm`; in a container raise "
                          "--shm-size)")
            return
        self._v = _arrays(self._shm.buf, layout)
        self._v["flags"][:] = 0
        self._go, self._done, self._ready = ctx.Semaphore(0), ctx.Semaphore(0), ctx.Event()
        self._proc = ctx.Process(target=_serve, name="hunting_env controller",
                                 args=(self._shm.name, layout, cfg, self._go, self._done,
                                       self._ready), daemon=True)
        self._proc.start()
        self._finalizer = weakref.finalize(self, _shut, os.getpid(), self._proc, self._shm,
                                           self._v, self._go)

    @property
    def ready(self) -> bool:
        """The worker has loaded its kernel and takes jobs (before that, steps compute their
        own actions)."""
        if self._is_ready or self.failed:
            return self._is_ready and not self.failed
        if self._ready.is_set():
            self._is_ready = True  # (the event's check takes a lock: once is enough)
            return True
        if not self._proc.is_alive():  # it never got ready: say why once, then carry on
            self._proc.join(1.0)  # (the exit code is set once it is reaped)
            self._give_up(death(self._proc.exitcode, ready=False))
        return False

    def submit(self, obs: np.ndarray, memory: GuidanceMemory, alpha_rows: np.ndarray,
               key: Any, walls: np.ndarray | None = None) -> None:
        """Start the job on robot observations ``obs`` (B, N, D) float32, ``memory`` and
        ``alpha_rows`` (B·N,) rad, and the state-sensed ``walls`` (B, N, 4, 2) m
        (``guidance.state_walls_read``; None otherwise: the observations' own, if any), tagged
        ``key`` (a job still in flight is waited for and dropped). Nothing happens before the
        worker is :attr:`ready`."""
        if self._key is not None:
            self._answer()
        if not self.ready:
            return
        self._v["obs"][...] = obs
        self._v["alpha"][...] = alpha_rows
        if walls is not None:
            self._v["walls"][...] = walls
        _memory(self._v, "in_").put(slice(None), memory)  # (no lasting views: see _shut)
        self._key = key
        self._go.release()

    def take(self, key: Any) -> tuple[np.ndarray, np.ndarray, GuidanceMemory] | None:
        """The answer of the job tagged ``key``: (actions (B, N, 2) float32, the same in
        float64, new memory), fresh arrays; None if no such job is in flight or it failed."""
        if self._key is None:
            return None
        matches = self._key == key
        if not self._answer() or not matches:
            return None
        return self._v["act"].copy(), self._v["act64"].copy(), _memory(self._v, "out_").copy()

    def _answer(self) -> bool:
        """Wait for the job in flight; False (and the worker given up) if it does not answer."""
        self._key = None
        deadline = time.perf_counter() + ANSWER_SECONDS
        while not _spin(self._done, 0.05):
            if not self._proc.is_alive() or time.perf_counter() >= deadline:
                if self._proc.is_alive():
                    self._give_up(f"did not answer within {ANSWER_SECONDS:g} s")
                else:
                    self._proc.join(1.0)
                    self._give_up(death(self._proc.exitcode, ready=True))
                return False
        return True

    def _give_up(self, what: str) -> None:
        warnings.warn(f"hunting_env: the controller process {what}; the steps compute the "
                      "robots' actions themselves from now on (the same results)",
                      RuntimeWarning, stacklevel=user_stacklevel())
        self.close()

    def wait_ready(self, timeout: float) -> bool:
        """Wait up to ``timeout`` s for the worker to be :attr:`ready` (a spawned interpreter
        loading the kernel: ≈ 1.3 s); False if it is not by then or it failed."""
        deadline = time.monotonic() + timeout
        while not self.ready:
            if self.failed or time.monotonic() >= deadline:
                return False
            time.sleep(0.02)
        return True

    @property
    def pid(self) -> int | None:
        """The worker's process id (None if it was not started)."""
        return None if self._proc is None else self._proc.pid

    def close(self) -> None:
        """Stop the worker and free its shared memory (idempotent)."""
        self._key = None
        self.failed = True
        self._finalizer()
