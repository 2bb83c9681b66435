"""The 'paper' scenario: Table 1 of the paper, the same start for every seed.

Prey at (12, 12) m with heading ``prey_heading`` (default 0 = +x), robots R1..R4 at (0, 0),
(0, 24), (12, 0), (12, 24) m. Nothing is drawn (``draws`` = 0), so every seed gives the same
episode; it needs N = 4 and places no random obstacles.
"""

from __future__ import annotations

import numpy as np

from ..config import HuntingConfig
from ..geometry import wrap_angle
from ..starts import StartOptions
from .base import Placement, Scenario, _body_gaps, _fixed_obstacles, _inside, _obstacle_gaps

PAPER_PREY = (12.0, 12.0)
PAPER_ROBOTS = ((0.0, 0.0), (0.0, 24.0), (12.0, 0.0), (12.0, 24.0))
"""Table 1 initial positions (m) of the prey and of R1..R4."""


class PaperScenario(Scenario):
    """Table 1 (see the module docstring)."""

    takes_prey_heading = True
    obstacle_note = "Table 1 has no random obstacles"

    def draws(self, cfg: HuntingConfig) -> int:
        return 0

    def check(self, cfg: HuntingConfig) -> None:
        """N = 4, no random obstacles, and the Table 1 bodies inside the arena, apart and clear
        of the fixed obstacles."""
        if cfg.n_robots != 4:
            raise ValueError(f"n_robots={cfg.n_robots!r} is invalid: allowed 4 with "
                             "scenario='paper' (Table 1)")
        super().check(cfg)
        fixed = _fixed_obstacles(cfg)
        pos = np.array((PAPER_PREY,) + PAPER_ROBOTS)
        radius = np.array([cfg.prey_radius] + [cfg.robot_radius] * len(PAPER_ROBOTS))
        if cfg.arena is not None and not _inside(pos, radius, cfg.arena).all():
            box = (*(pos - radius[:, None]).min(axis=0), *(pos + radius[:, None]).max(axis=0))
            raise ValueError(
                f"arena={cfg.arena!r} does not contain the Table 1 start (prey at {PAPER_PREY}, "
                f"robots at {PAPER_ROBOTS} m, radii {cfg.prey_radius!r} and "
                f"{cfg.robot_radius!r}): allowed an arena containing "
                f"({', '.join(f'{float(v):g}' for v in box)})")
        if (_body_gaps(pos, radius) < 0).any():
            raise ValueError(f"robot_radius={cfg.robot_radius!r} / prey_radius="
                             f"{cfg.prey_radius!r} make the Table 1 bodies overlap at the start")
        if len(fixed) and (_obstacle_gaps(pos, radius, fixed) < 0).any():
            raise ValueError(f"obstacles={cfg.obstacles!r} overlap a body of the Table 1 start "
                             f"(prey at {PAPER_PREY}, robots at {PAPER_ROBOTS} m): allowed "
                             "fixed obstacles clear of them")

    def sample(self, cfg: HuntingConfig, uniforms: np.ndarray,
               start: StartOptions | None = None) -> Placement:
        b, n = uniforms.shape[0], cfg.n_robots
        return Placement(
            prey_pos=np.broadcast_to(np.array(PAPER_PREY), (b, 2)).copy(),
            prey_heading=np.full(b, float(wrap_angle(cfg.paper_heading))),
            robot_pos=np.broadcast_to(np.array(PAPER_ROBOTS), (b, n, 2)).copy())


PAPER = PaperScenario()
"""The registered 'paper' scenario."""
