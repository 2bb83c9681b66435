"""Opt-in multi-threaded stepping: the compiled kernels over chunks of worlds on several cores.

Every world (every robot row, for the controller) is computed alone, so splitting the batch
into chunks changes no bit of any result: a threaded step equals the serial one exactly (test:
``tests/test_threads.py``). What runs on each chunk is the serial kernel itself (physics, events,
observations, the paper's controller, the scripted prey models) — the wrappers
below only slice the batch; there is no second copy of any law.

Off by default (1 thread): a process that runs many envs (SB3's
``SubprocVecEnv``, Gymnasium's ``AsyncVectorEnv``, RLlib's env runners) already uses every core,
and more threads per process would only compete. Turn it on where one process steps a large
batch and the cores are otherwise idle — a ``HuntingBatchEnv`` or ``make_vec`` of thousands of
worlds (measured on 2 cores, ``benchmarks/bench_env.py --threads 2``: 1.3–1.7× the serial
env-steps/s at B = 4096, each kernel ≈ 2×; at B = 64, SB3 prey training's batch, the kernels
gain ≈ 20 % and the step ≈ 8 %)::

    import hunting_env
    hunting_env.set_num_threads(2)

Details:

- The threads are numba's (its threading layer: ``tbb``, ``omp`` or ``workqueue``, whichever
  this numba finds); at most ``numba.config.NUMBA_NUM_THREADS`` (the machine's cores unless the
  ``NUMBA_NUM_THREADS`` environment variable says otherwise).
- Small batches stay serial: a chunk gets at least ``MIN_WORLDS_PER_CHUNK`` worlds (a thread
  launch costs a few µs: observations of 32 worlds took 13 µs on two chunks against 10 µs
  serially, of 64 worlds 13.5 against 28 µs).
- A child forked from a process that has stepped on threads steps serially (GNU OpenMP aborts
  a child that uses the threads its parent started); threaded launches are serialised by a lock
  (numba's ``workqueue`` layer is not thread-safe).
- The threaded kernels (``kernels/parallel.py``: the chunk drivers) compile on their first use
  (cached on disk like the serial ones).

This module is the dispatcher: Python code (``world``, ``events``, ``observe``, ``guidance``,
``prey``) calls ``threads.run_*``; the kernels it dispatches import nothing of it, nor of any
Python-side module (``tests/test_layout.py``).
"""

from __future__ import annotations

import os
import threading

import numba
import numpy as np

from .kernels.events import update_events
from .kernels.guidance_rows import guidance_obs_rows
from .kernels.observe import observe
from .kernels.parallel import (
    guidance_obs_rows_chunks,
    observe_chunks,
    prey_heading_batch_chunks,
    step_physics_chunks,
    update_events_chunks,
)
from .kernels.physics import step_physics
from .kernels.prey import prey_heading_batch

MIN_WORLDS_PER_CHUNK = 32
"""A threaded kernel gives each chunk at least this many worlds (robot rows: this many × the
robots per world); smaller batches run serially."""

_threads = 1
_started_in: int | None = None  # the process that launched threads (None: not yet)
_lock = threading.Lock()


def _forked_after_start() -> bool:
    """True in a child forked from a process that had launched threaded kernels."""
    return _started_in is not None and _started_in != os.getpid()


def set_num_threads(n: int) -> None:
    """Step the compiled kernels on ``n`` threads (1 = serial, the default); see the module
    docstring. Results are bit-for-bit those of the serial kernels."""
    global _threads
    limit = numba.config.NUMBA_NUM_THREADS
    if isinstance(n, bool) or not isinstance(n, int | np.integer):
        raise TypeError(f"n={n!r} is invalid: allowed an integer from 1 to {limit} "
                        "(numba.config.NUMBA_NUM_THREADS)")
    if not 1 <= n <= limit:
        raise ValueError(f"n={n!r} is invalid: allowed an integer from 1 to {limit} "
                         "(numba.config.NUMBA_NUM_THREADS)")
    _threads = int(n)
    _bind()


def get_num_threads() -> int:
    """The number of threads the compiled kernels step on (``set_num_threads``); always 1 in a
    child forked from a process that had stepped on threads."""
    return 1 if _forked_after_start() else _threads


def chunks(worlds: int) -> int:
    """How many chunks to split ``worlds`` worlds into (1 = run the serial kernel)."""
    if _threads == 1 or _forked_after_start():
        return 1
    return max(1, min(_threads, worlds // MIN_WORLDS_PER_CHUNK))


def _threaded(serial, chunked, rows_per_world):
    """``serial(*args)`` on ``chunks(worlds)`` chunks by ``chunked`` (its last argument: the
    chunk count; worlds = the leading length of the first argument / ``rows_per_world(args)``);
    the serial kernel itself where one chunk suffices."""

    def run(*args) -> None:
        global _started_in
        n = chunks(args[0].shape[0] // rows_per_world(args))
        if n == 1:
            serial(*args)
            return
        with _lock:
            _started_in = os.getpid()
            chunked(*args, n)

    return run


def _one_row(args) -> int:
    return 1


# What the callers call (``threads.run_observe(...)`` etc., with the serial kernel's
# arguments): at 1 thread the serial dispatcher itself (no extra Python call per step), else a
# wrapper (``set_num_threads`` rebinds them). Each kernel's first argument leads with the
# worlds — one row each, or for the controller one row per robot (its argument 3: N − 1).
_RUNNERS = {
    "run_step_physics": (step_physics, step_physics_chunks, _one_row),
    "run_update_events": (update_events, update_events_chunks, _one_row),
    "run_observe": (observe, observe_chunks, _one_row),
    "run_prey_heading_batch": (prey_heading_batch, prey_heading_batch_chunks, _one_row),
    "run_guidance_obs_rows": (guidance_obs_rows, guidance_obs_rows_chunks,
                              lambda args: args[3] + 1),
}
run_step_physics, run_update_events, run_observe = step_physics, update_events, observe
run_prey_heading_batch, run_guidance_obs_rows = prey_heading_batch, guidance_obs_rows


def _bind() -> None:
    g = globals()
    for name, (serial, chunked, rows_per_world) in _RUNNERS.items():
        g[name] = serial if _threads == 1 else _threaded(serial, chunked, rows_per_world)


__all__ = ["MIN_WORLDS_PER_CHUNK", "get_num_threads", "set_num_threads"]
