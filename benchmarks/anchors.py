"""Anchor benchmarks: MPE2 and VMAS ``simple_tag`` throughput on this machine.

Measures three reference rates that ``hunting_env`` is compared against:

1. ``mpe2_parallel_steps_per_s``: MPE2 ``simple_tag`` ``parallel_env`` (1 good
   agent, 4 adversaries, 2 obstacles, continuous actions), one env, random
   actions drawn from a pool pre-sampled outside the timed loop; env-steps/s.
2. ``mpe2_step_render_per_s``: the same env with ``render_mode="rgb_array"``,
   one ``step()`` plus one ``render()`` per iteration; frames/s. The frame
   shape is recorded too (MPE2 renders 700x700x3).
3. ``vmas_steps_per_s``: VMAS ``simple_tag`` on CPU, ``num_envs`` batched
   envs (default 4096), random actions from pre-generated torch tensors;
   env-steps/s = num_envs * steps / seconds. torch threads left at default.

Each measurement warms up, then times with ``time.perf_counter`` for at least
``--seconds`` of wall time. ``simple_tag`` is the newest ``simple_tag_v*`` module the installed
mpe2 has (mpe2 1.2 ships ``simple_tag_v4``; 1.1 had ``simple_tag_v3``; the scenario is the
same). ``bench_env.py`` runs each of these in its own process, alternated with ours.

The anchors install with the ``[bench]`` extra (torch first: the CPU build)::

    pip install torch==2.13.0 && pip install -e ".[bench]"
    python benchmarks/anchors.py --seconds 5 --json benchmarks/anchors_results.json
    python benchmarks/anchors.py --smoke     # a fraction of a second: do they still run?
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections.abc import Callable
from importlib.metadata import version
from typing import Any

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

POOL_SIZE = 1024
WARMUP_STEPS = 50
CHECK_EVERY = 64  # iterations between clock checks (MPE2 loops; VMAS checks each step)

_info: dict[str, Any] = {}


def simple_tag_module() -> Any:
    """The newest ``mpe2.simple_tag_v*`` module installed (ImportError naming what is missing
    when mpe2 has none)."""
    import importlib
    import pkgutil

    import mpe2

    names = sorted((m.name for m in pkgutil.iter_modules(mpe2.__path__)
                    if m.name.startswith("simple_tag_v")), key=lambda n: int(n.rsplit("v", 1)[1]))
    if not names:
        raise ImportError(f"mpe2 {version('mpe2')} has no simple_tag_v* module")
    _info["mpe2_module"] = names[-1]
    return importlib.import_module(f"mpe2.{names[-1]}")


def _make_mpe2(render_mode: str | None = None) -> Any:
    return simple_tag_module().parallel_env(
        num_good=1,
        num_adversaries=4,
        num_obstacles=2,
        continuous_actions=True,
        max_cycles=10**9,
        render_mode=render_mode,
    )


def _action_pool(env: Any, size: int) -> list[dict[str, Any]]:
    """Pre-sample ``size`` joint actions from the env's action spaces."""
    spaces = {a: env.action_space(a) for a in env.possible_agents}
    for i, space in enumerate(spaces.values()):
        space.seed(i)
    return [{a: s.sample() for a, s in spaces.items()} for _ in range(size)]


def _timed_loop(
    body: Callable[[int], None], seconds: float, check_every: int = CHECK_EVERY
) -> tuple[int, float]:
    """Call ``body(i)`` repeatedly for at least ``seconds``; return (n, elapsed)."""
    n = 0
    t0 = time.perf_counter()
    while True:
        for _ in range(check_every):
            body(n)
            n += 1
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            return n, elapsed


def mpe2_parallel_steps_per_s(seconds: float = 5.0) -> float:
    """Env-steps/s of one MPE2 simple_tag parallel env, no rendering."""
    env = _make_mpe2()
    env.reset(seed=0)
    pool = _action_pool(env, POOL_SIZE)
    for i in range(WARMUP_STEPS):
        env.step(pool[i % POOL_SIZE])

    def body(i: int) -> None:
        env.step(pool[i % POOL_SIZE])

    n, elapsed = _timed_loop(body, seconds)
    env.close()
    return n / elapsed


def mpe2_step_render_per_s(seconds: float = 5.0) -> float:
    """Frames/s of MPE2 simple_tag with step() + render() (rgb_array)."""
    env = _make_mpe2(render_mode="rgb_array")
    env.reset(seed=0)
    pool = _action_pool(env, POOL_SIZE)
    frame = None
    for i in range(WARMUP_STEPS):
        env.step(pool[i % POOL_SIZE])
        frame = env.render()
    if frame is not None:
        _info["mpe2_frame_shape"] = list(frame.shape)
        _info["mpe2_frame_dtype"] = str(frame.dtype)

    def body(i: int) -> None:
        env.step(pool[i % POOL_SIZE])
        env.render()

    n, elapsed = _timed_loop(body, seconds)
    env.close()
    return n / elapsed


def vmas_steps_per_s(num_envs: int = 4096, seconds: float = 5.0) -> float:
    """Env-steps/s (num_envs * steps / s) of batched VMAS simple_tag on CPU."""
    import torch
    import vmas

    _info["torch_num_threads"] = torch.get_num_threads()
    env = vmas.make_env(
        "simple_tag",
        num_envs=num_envs,
        device="cpu",
        continuous_actions=True,
        seed=0,
        num_good_agents=1,
        num_adversaries=4,
        num_landmarks=2,
    )
    env.reset()
    pool_size = 16  # 16 joint actions x 5 agents x 4096 x 2 floats is ~2.6 MB
    pool = [env.get_random_actions() for _ in range(pool_size)]
    for i in range(max(1, min(WARMUP_STEPS // 5, int(seconds * 20)))):
        env.step(pool[i % pool_size])

    def body(i: int) -> None:
        env.step(pool[i % pool_size])

    with torch.no_grad():
        n, elapsed = _timed_loop(body, seconds, check_every=1)
    _info["vmas_steps_timed"] = n
    return num_envs * n / elapsed


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="per measurement")
    parser.add_argument("--num-envs", type=int, default=4096, help="VMAS batch size")
    parser.add_argument("--json", type=str, default=None, help="write results here")
    parser.add_argument("--smoke", action="store_true",
                        help="check that every anchor runs (tiny batch, 0.05 s each)")
    args = parser.parse_args(argv)
    if args.smoke:
        args.seconds, args.num_envs = 0.05, 64

    rates = {
        "mpe2_parallel_steps_per_s": mpe2_parallel_steps_per_s(args.seconds),
        "mpe2_step_render_frames_per_s": mpe2_step_render_per_s(args.seconds),
        f"vmas_b{args.num_envs}_env_steps_per_s": vmas_steps_per_s(args.num_envs, args.seconds),
    }
    packages = ("mpe2", "pettingzoo", "pygame-ce", "vmas", "torch", "numpy")
    versions = {p: version(p) for p in packages}
    result = {
        "rates": rates,
        "info": _info,
        "versions": versions,
        "seconds_per_measurement": args.seconds,
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "machine": platform.machine(),
    }

    print(f"{'measurement':<36} {'rate':>14}")
    print("-" * 51)
    for name, rate in rates.items():
        print(f"{name:<36} {rate:>14,.0f}")
    print("-" * 51)
    for key, val in _info.items():
        print(f"{key}: {val}")
    print("versions: " + ", ".join(f"{k}={v}" for k, v in versions.items()))

    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)
            fh.write("\n")
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
