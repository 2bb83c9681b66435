"""Scoring a model during training: one match-up with the evaluation harness, and each side's
score for keeping ``best.zip`` (nothing here imports Stable-Baselines3)."""

from __future__ import annotations

from typing import Any

import numpy as np

from hunting_env.core.config import HuntingConfig


def robots_config(cfg: HuntingConfig, robots: Any) -> HuntingConfig:
    """``cfg`` with the ``robot_action`` that the robot policy ``robots`` was trained with (its
    ``robot_action`` attribute: 'residual' policies add to the paper's command, 'shielded' ones
    pass through its safety filter); unchanged for None (the built-in controller)."""
    mode = getattr(robots, "robot_action", "direct") if robots is not None else cfg.robot_action
    return cfg if mode == cfg.robot_action else cfg.replace(robot_action=mode)


def censored_time(summary_times: np.ndarray, cfg: HuntingConfig) -> np.ndarray:
    """Times to enclose (s) with episodes never enclosed counted at the episode length
    max_cycles·dt (the prey survived at least that long)."""
    t = np.asarray(summary_times, dtype=float)
    return np.where(np.isfinite(t), t, cfg.max_cycles * cfg.dt)


def evaluate_matchup(cfg: HuntingConfig, n_episodes: int, seed: int, robot_policy: Any = None,
                     prey_policy: Any = None, deterministic: bool = True) -> dict[str, float]:
    """Score one match-up with the evaluation harness (``baselines.evaluate.run_episodes`` and
    ``summarize``): ``n_episodes`` episodes as one core batch, episode b seeded ``seed + b``.

    ``robot_policy``: predictor over robot observation rows (None = the paper's controller
    ``cfg.controller``); ``prey_policy``: predictor over prey observations (None = the scripted
    ``cfg.prey``).

    Returns ``enclosure_rate`` (fraction enclosed within max_cycles), ``time_to_enclose`` (mean
    over enclosed episodes, s; nan if none), ``censored_time_to_enclose`` (mean with episodes
    never enclosed counted at max_cycles·dt, s: the prey's survival time), ``capture_rate``
    (any robot–prey contact), ``collisions`` (robot–robot contact onsets per episode),
    ``robot_contact_rate`` and ``obstacle_contact_rate`` (fractions of episodes with a
    robot–robot / robot–obstacle contact) and ``episodes``.
    """
    from hunting_env.baselines.evaluate import run_episodes, summarize

    batch = run_episodes(cfg, n_episodes, seed, robot_policy=robot_policy,
                         prey_policy=prey_policy, deterministic=deterministic)
    s = summarize(batch.records, cfg)
    times = np.array([r["time_to_enclose"] for r in batch.records], dtype=float)
    return {
        "episodes": len(batch.records),
        "enclosure_rate": float(s["enclosure_rate"]),
        "time_to_enclose": float(s["time_to_enclose_mean"]),
        "censored_time_to_enclose": float(censored_time(times, cfg).mean()),
        "capture_rate": float(s["capture_rate"]),
        "collisions": float(s["robot_collisions_mean"]),
        "robot_contact_rate": float(s["robot_collision_episode_rate"]),
        "obstacle_contact_rate": float(s["obstacle_collision_episode_rate"]),
    }


def prey_score(metrics: dict[str, float]) -> tuple[float, float]:
    """Higher is better for the prey: a longer survival — the mean time to enclosure with
    episodes never enclosed counted at the episode length, so fewer enclosures count too — in
    the worst of the evaluated scenarios (``paper_*`` keys: the paper's scenario, when
    evaluated), then fewer enclosures."""
    times = [metrics["censored_time_to_enclose"]]
    if "paper_censored_time_to_enclose" in metrics:
        times.append(metrics["paper_censored_time_to_enclose"])
    return (min(times), -metrics["enclosure_rate"])


def predators_score(metrics: dict[str, float]) -> tuple[float, float, float]:
    """Higher is better for the robots: more enclosures less the episodes with a robot–robot or
    robot–obstacle contact (the paper's controller encloses without any: a contact costs as
    much as a missed enclosure), then a shorter (censored) time, then fewer robot–robot
    collisions (the tie-break while nothing is enclosed yet)."""
    return (metrics["enclosure_rate"] - metrics.get("robot_contact_rate", 0.0)
            - metrics.get("obstacle_contact_rate", 0.0),
            -metrics["censored_time_to_enclose"], -metrics["collisions"])


__all__ = ["censored_time", "robots_config", "evaluate_matchup", "predators_score", "prey_score"]
