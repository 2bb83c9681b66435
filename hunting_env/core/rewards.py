"""Per-robot reward terms and the prey's reward, with weights from the config.

Robot terms (each reported separately in infos):

- ``progress``: w_progress · (reduction of max(r − l0, 0)) / (vi·dt): about +1 per step at full
  speed straight at the prey.
- ``formation``: w_formation per step while the robot is in formation mode.
- ``enclose``: w_enclose to every robot on the step the enclosure becomes held (team outcome).
- ``capture``: w_capture to the robot that touches the prey first.
- ``collision``: −w_collision per robot–robot contact onset this robot is part of.
- ``obstacle``: −w_obstacle per obstacle contact onset.
- ``time``: −w_time per step.

The prey receives +w_time per step, −w_enclose when enclosed, −w_capture when touched and
−w_obstacle per obstacle touch of its own (never: the physics keeps it out; kept at zero).
"""

from __future__ import annotations

import numpy as np

from .config import HuntingConfig
from .events import StepEvents
from .state import WorldState

ROBOT_TERMS = ("progress", "formation", "enclose", "capture", "collision", "obstacle", "time")
PREY_TERMS = ("survive", "enclosed", "captured")


def robot_reward_terms(state: WorldState, ev: StepEvents, cfg: HuntingConfig
                       ) -> dict[str, np.ndarray]:
    """Each term (B, N) for every robot."""
    l0 = cfg.formation_radius
    before = np.maximum(ev.range_before - l0, 0.0)
    after = np.maximum(ev.range_after - l0, 0.0)
    shape = ev.range_after.shape
    first_toucher = ev.contact & ev.first_contact[:, None]
    return {
        "progress": cfg.reward_progress * (before - after) / (cfg.robot_speed * cfg.dt),
        "formation": cfg.reward_formation * state.in_formation.astype(float),
        "enclose": cfg.reward_enclose * np.broadcast_to(ev.enclosed[:, None], shape).astype(float),
        "capture": cfg.reward_capture * first_toucher.astype(float),
        "collision": -cfg.reward_collision * ev.robot_onsets.astype(float),
        "obstacle": -cfg.reward_obstacle * ev.obstacle_onsets.astype(float),
        "time": np.full(shape, -cfg.reward_time),
    }


def prey_reward_terms(ev: StepEvents, cfg: HuntingConfig) -> dict[str, np.ndarray]:
    """Each term (B,) for the prey."""
    b = ev.enclosed.shape[0]
    return {
        "survive": np.full(b, cfg.reward_time),
        "enclosed": -cfg.reward_enclose * ev.enclosed.astype(float),
        "captured": -cfg.reward_capture * ev.first_contact.astype(float),
    }


def total(terms: dict[str, np.ndarray]) -> np.ndarray:
    return sum(terms.values())  # type: ignore[return-value]
