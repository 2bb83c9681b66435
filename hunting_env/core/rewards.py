"""Per-robot reward terms and the prey's reward, with weights from the config.

Robot terms (each reported separately in infos):

- ``progress``: w_progress · (reduction of max(r − l0, 0)) / (vi·dt): about +1 per step at full
  speed straight at the prey.
- ``formation``: w_formation per step while the robot is in formation mode.
- ``enclose``: w_enclose to every robot on the step the containment has held for
  hold_time_required (the prey is enclosed: team outcome; once per episode).
- ``capture``: w_capture to the robot that touches the prey first (the earliest contact time
  within the step, found on the swept paths; robots touching at the same instant share it).
- ``collision``: −w_collision per robot–robot contact onset this robot is part of (a pass that
  touches and leaves within one step counts).
- ``obstacle``: −w_obstacle per obstacle contact onset.
- ``time``: −w_time per step.

The prey receives ``survive`` +w_time per step, ``enclosed`` −w_enclose on the step it becomes
enclosed and ``captured`` −w_capture on the first contact. The terms are computed in the
compiled event pass (``kernels.events.update_events``); this module names and weighs them.
"""

from __future__ import annotations

import numpy as np

from .config import HuntingConfig
from .kernels.events import sum_rows

ROBOT_TERMS = ("progress", "formation", "enclose", "capture", "collision", "obstacle", "time")
PREY_TERMS = ("survive", "enclosed", "captured")


def robot_weights(cfg: HuntingConfig) -> np.ndarray:
    """Weights of ROBOT_TERMS as the compiled step uses them (progress per m of range)."""
    return np.array([cfg.reward_progress / (cfg.robot_speed * cfg.dt), cfg.reward_formation,
                     cfg.reward_enclose, cfg.reward_capture, cfg.reward_collision,
                     cfg.reward_obstacle, cfg.reward_time])


def prey_weights(cfg: HuntingConfig) -> np.ndarray:
    """Weights of PREY_TERMS."""
    return np.array([cfg.reward_time, cfg.reward_enclose, cfg.reward_capture])


def split_terms(terms: np.ndarray, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """{name: terms[..., k]} views of a (..., len(names)) array of reward terms."""
    return {name: terms[..., k] for k, name in enumerate(names)}


def reward_sum(terms: np.ndarray) -> np.ndarray:
    """The rewards (...) of reward terms (..., K): each row's terms added in their order
    (``ROBOT_TERMS``/``PREY_TERMS``), the same for a world whatever the batch size — the
    arithmetic of the compiled step's own rewards (``StepEvents.robot_reward``)."""
    rows = np.ascontiguousarray(terms, dtype=np.float64).reshape(-1, terms.shape[-1])
    out = np.empty(rows.shape[0])
    sum_rows(rows, out)
    return out.reshape(terms.shape[:-1])
