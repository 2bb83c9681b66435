"""Renderer throughput: frames/s of ``Renderer.render`` at 700×700 on the paper scenario.

- ``render``: ``Renderer.render`` alone on the paper scenario's recorded episode with 100-instant
  trails (snapshots built beforehand, cycled), the figure to compare with the ≥ 1,500 frames/s
  target;
- ``step+render``: one paper-controller step of a single world + ``snapshot`` + render (no
  trails), the loop an env in ``render_mode="rgb_array"`` runs; MPE2's step+render measured
  362 frames/s on this machine (``benchmarks/anchors_results.json``);
- ``--compare-pygame``: the same scene drawn with pygame's C primitives onto a cached background
  surface and converted to an (H, W, 3) array, the alternative this renderer was measured against.

Wall-clock and process-CPU rates are both printed: on a shared machine the CPU rate is the
steadier one. Run by hand::

    python benchmarks/bench_render.py --seconds 3
    python benchmarks/bench_render.py --smoke     # a fraction of a second: does it still run?
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable

import numpy as np

from hunting_env.core.config import HuntingConfig
from hunting_env.core.rollout import run_scripted, snapshot
from hunting_env.core.sim import HuntingSim
from hunting_env.render import (
    MODE_COLOURS,
    PREY_COLOUR,
    PREY_TRAIL_COLOUR,
    RING_COLOUR,
    TRAIL_COLOUR,
    Renderer,
    camera_bounds,
)


def rate(step: Callable[[], object], seconds: float) -> tuple[float, float]:
    """(wall, CPU) calls/s of ``step`` over about ``seconds`` s, after a short warm-up."""
    for _ in range(20):
        step()
    n, w0, c0 = 0, time.perf_counter(), time.process_time()
    while True:
        step()
        n += 1
        if n % 16 == 0 and time.perf_counter() - w0 >= seconds:
            break
    return n / (time.perf_counter() - w0), n / max(time.process_time() - c0, 1e-9)


def bench_render(seconds: float, size: int, trail: int) -> tuple[float, float]:
    cfg = HuntingConfig()
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    renderer = Renderer(size, size, bounds=camera_bounds(cfg, sim.state))
    traj = run_scripted(cfg, seed=0)
    snaps = [traj.snapshot(t, trail) for t in range(len(traj))]
    k = iter(range(10**12))
    return rate(lambda: renderer.render(snaps[next(k) % len(snaps)]), seconds)


def bench_step_render(seconds: float, size: int) -> tuple[float, float]:
    cfg = HuntingConfig()
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    box = {"r": Renderer(size, size, bounds=camera_bounds(cfg, sim.state))}

    def step() -> np.ndarray:
        out = sim.step()
        if out.terminated[0] or out.truncated[0]:
            sim.reset(seed=0)
            box["r"] = Renderer(size, size, bounds=camera_bounds(cfg, sim.state))
        return box["r"].render(snapshot(sim.state, cfg, mode=sim.memory.mode[0]))

    return rate(step, seconds)


def bench_pygame(seconds: float, size: int, trail: int) -> tuple[float, float]:
    """The same scene with pygame.draw onto a cached background, then to a NumPy frame."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    cfg = HuntingConfig()
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    renderer = Renderer(size, size, bounds=camera_bounds(cfg, sim.state))
    traj = run_scripted(cfg, seed=0)
    snaps = [traj.snapshot(t, trail) for t in range(len(traj))]
    bg = renderer.render(snaps[0])  # any frame will do as the background's pixel content
    background = pygame.image.frombuffer(bg.tobytes(), (size, size), "RGB").copy()
    surface = background.copy()
    rr = max(cfg.robot_radius * renderer.scale, 3.0)
    k = iter(range(10**12))

    def draw() -> np.ndarray:
        s = snaps[next(k) % len(snaps)]
        surface.blit(background, (0, 0))
        rt = renderer.world_to_pixel(s.robot_trail)
        if len(rt) > 1:
            for i in range(rt.shape[1]):
                pygame.draw.lines(surface, TRAIL_COLOUR, False, rt[:, i].tolist(), 2)
            pygame.draw.lines(surface, PREY_TRAIL_COLOUR, False,
                              renderer.world_to_pixel(s.prey_trail).tolist(), 2)
        pc = renderer.world_to_pixel(s.prey_pos).tolist()
        pygame.draw.circle(surface, RING_COLOUR, pc, cfg.formation_radius * renderer.scale, 1)
        for (u, v), m, h in zip(renderer.world_to_pixel(s.robot_pos).tolist(), s.mode,
                                s.robot_heading, strict=True):
            pygame.draw.circle(surface, MODE_COLOURS[int(m)], (u, v), rr)
            pygame.draw.line(surface, (25, 25, 25), (u, v),
                             (u + 2 * rr * np.cos(h), v - 2 * rr * np.sin(h)))
        pygame.draw.circle(surface, PREY_COLOUR, pc, rr)
        raw = pygame.image.tobytes(surface, "RGB")
        return np.frombuffer(raw, np.uint8).reshape(size, size, 3).copy()

    return rate(draw, seconds)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=3.0, help="seconds per measurement")
    p.add_argument("--size", type=int, default=700, help="frame width = height (px)")
    p.add_argument("--trail", type=int, default=100, help="trail length (instants)")
    p.add_argument("--compare-pygame", action="store_true",
                   help="also time the pygame C-drawing alternative")
    p.add_argument("--json", help="also write the figures to this JSON file")
    p.add_argument("--smoke", action="store_true",
                   help="every measurement, a fraction of a second each (pygame included)")
    a = p.parse_args(argv)
    if a.smoke:
        a.seconds, a.compare_pygame = 0.02, True
    results = {}
    w, c = bench_render(a.seconds, a.size, a.trail)
    results["render_frames_per_s"] = {"wall": w, "cpu": c}
    print(f"render {a.size}x{a.size}, paper scenario, trail {a.trail}: "
          f"{w:,.0f} frames/s wall, {c:,.0f} frames/s CPU")
    w, c = bench_step_render(a.seconds, a.size)
    results["step_render_frames_per_s"] = {"wall": w, "cpu": c}
    print(f"sim step + snapshot + render (B=1, paper controller): "
          f"{w:,.0f} frames/s wall, {c:,.0f} frames/s CPU   (MPE2: see bench_env.py)")
    if a.compare_pygame:
        w, c = bench_pygame(a.seconds, a.size, a.trail)
        results["pygame_draw_frames_per_s"] = {"wall": w, "cpu": c}
        print(f"pygame.draw + tobytes, same scene: {w:,.0f} frames/s wall, "
              f"{c:,.0f} frames/s CPU")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"results": results, "size": a.size, "trail": a.trail,
                       "seconds": a.seconds, "cpu_count": os.cpu_count()}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
