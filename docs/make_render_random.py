"""Regenerate ``docs/render_random.png`` (the README's first picture): one seeded random
scenario drawn by ``hunting_env.render`` at two instants side by side — mid-episode (the first
instant with the most controller modes on screen) and the last, enclosed one::

    python docs/make_render_random.py          # needs the [render] extra (imageio)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hunting_env.core.config import HuntingConfig
from hunting_env.core.rollout import run_scripted
from hunting_env.render import render_trajectory

PREY, SEED, SIZE = "apollonius", 6, 560  # a seed whose robots meet obstacles and each other


def main() -> None:
    import imageio.v3 as iio

    traj = run_scripted(HuntingConfig(scenario="random", prey=PREY), seed=SEED)
    mid = int(np.argmax([len(np.unique(m)) for m in traj.mode]))
    tte = traj.metrics["time_to_enclose"]
    frames = [render_trajectory(traj, SIZE, SIZE, trail=None, instants=[t],
                                title=f"random scenario, seed {SEED}, {PREY} prey: {what}")[0]
              for t, what in ((mid, "mid-episode"),
                              (-1, f"enclosed from {tte:.1f} s, held 1 s: the end"))]
    out = Path(__file__).with_name("render_random.png")
    iio.imwrite(out, np.concatenate(frames, axis=1))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
