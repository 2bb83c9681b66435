"""Measure what a learned prey does against the paper's controller (README, *learned prey*).

Runs ``--episodes`` seeded random scenarios (episode b seeded ``--seed + b``, as
``hunting-env evaluate`` does) with the prey driven by the policy (deterministic) and, for
comparison, by a scripted model, and prints per-step statistics over every step of every
episode (speed, turn rate, clearance to obstacle surfaces, range to the nearest robot) and
where the prey is when the containment that ends the episode starts; ``--json`` writes them::

    python docs/prey_describe.py baselines/policies/prey_ppo.npz --compare straight
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from hunting_env.core.config import HuntingConfig
from hunting_env.core.sim import HuntingSim
from hunting_env.envs.predictors import PolicyRunner


def run(cfg: HuntingConfig, episodes: int, seed: int, prey: Any) -> dict[str, Any]:
    """Per-step samples of every episode until its end, and each episode's end state."""
    sim = HuntingSim(cfg, episodes)
    sim.reset(seed=seed)
    runner = None if prey is None else PolicyRunner(prey, episodes, True)
    alive = np.ones(episodes, dtype=bool)
    start = sim.state.prey_pos.copy()
    speed, turn, flip, clear, near, start_dist = [], [], [], [], [], []
    last_turn = np.zeros(episodes)
    end: list[dict[str, float]] = [{} for _ in range(episodes)]
    heading = sim.state.prey_heading.copy()
    while alive.any():
        out = sim.step(None, None if runner is None else runner(sim.prey_obs))
        s = sim.state
        signed = np.angle(np.exp(1j * (s.prey_heading - heading))) / cfg.dt  # rad/s
        d_turn = np.abs(signed)
        # the turn reverses: left after right or right after left (both clearly turning)
        reversed_ = (signed * last_turn < 0) & (d_turn > 0.1) & (np.abs(last_turn) > 0.1)
        last_turn, heading = signed, s.prey_heading.copy()
        gap = s.obstacle_pos - s.prey_pos[:, None, :]
        surface = np.linalg.norm(gap, axis=-1) - s.obstacle_radius - cfg.prey_radius
        clearance = surface.min(axis=1) if surface.shape[1] else np.full(episodes, np.inf)
        rng = np.linalg.norm(s.robot_pos - s.prey_pos[:, None, :], axis=-1)
        idx = np.flatnonzero(alive)
        speed.append(s.prey_speed[idx])
        turn.append(d_turn[idx])
        flip.append(reversed_[idx])
        clear.append(clearance[idx])
        near.append(rng[idx].min(axis=1))
        start_dist.append(np.linalg.norm(s.prey_pos[idx] - start[idx], axis=1))
        ended = (out.terminated | out.truncated) & alive
        for b in np.flatnonzero(ended):
            rec = sim.metrics.summary(int(b))
            end[b] = {"enclosed": rec["enclosed"], "time_to_enclose": rec["time_to_enclose"],
                      "longest_contained": rec["longest_contained"],
                      "captured": rec["captured"], "clearance": float(clearance[b]),
                      "mean_robot_range": float(rng[b].mean()),
                      "from_start": float(np.linalg.norm(s.prey_pos[b] - start[b])),
                      "end_time": float(s.time[b])}
        alive &= ~ended
    return {"speed": np.concatenate(speed), "turn": np.concatenate(turn),
            "flip": np.concatenate(flip),
            "clearance": np.concatenate(clear), "nearest_robot": np.concatenate(near),
            "from_start": np.concatenate(start_dist), "end": end}


def stats(cfg: HuntingConfig, r: dict[str, Any]) -> dict[str, float]:
    end = r["end"]
    tte = np.array([e["time_to_enclose"] for e in end], dtype=float)
    q = lambda x, p: float(np.percentile(x, p))  # noqa: E731
    return {
        "episodes": len(end),
        "enclosed": float(np.mean([e["enclosed"] for e in end])),
        "time_to_enclose_mean_s": float(np.nanmean(tte)) if np.isfinite(tte).any() else None,
        "touched": float(np.mean([e["captured"] for e in end])),
        "longest_contained_max_s": float(max(e["longest_contained"] for e in end)),
        # v1's capture test: a containment held for enclose_hold_time ends the episode
        "contained_past_hold_not_enclosed": int(sum(
            e["longest_contained"] >= cfg.enclose_hold_time and not e["enclosed"] for e in end)),
        "speed_mean_mps": float(r["speed"].mean()),
        "speed_median_mps": q(r["speed"], 50),
        "share_at_full_speed": float(np.mean(r["speed"] >= 0.95 * cfg.prey_speed)),
        "turn_rate_mean_degps": float(np.degrees(r["turn"].mean())),
        "share_at_turn_limit": float(np.mean(r["turn"] >= 0.95 * cfg.prey_turn_rate)),
        "share_turn_reverses": float(np.mean(r["flip"])),
        "net_speed_at_enclosure_mps": float(np.median(
            [e["from_start"] / e["end_time"] for e in end])),
        "obstacle_clearance_median_m": q(r["clearance"], 50),
        "obstacle_clearance_p10_m": q(r["clearance"], 10),
        "share_within_0.5m_of_obstacle": float(np.mean(r["clearance"] < 0.5)),
        "nearest_robot_median_m": q(r["nearest_robot"], 50),
        "from_start_median_m": q(r["from_start"], 50),
        "at_enclosure_clearance_median_m": q([e["clearance"] for e in end], 50),
        "at_enclosure_share_within_1m_of_obstacle": float(
            np.mean([e["clearance"] < 1.0 for e in end])),
        "at_enclosure_from_start_median_m": q([e["from_start"] for e in end], 50),
        "at_enclosure_robot_range_median_m": q([e["mean_robot_range"] for e in end], 50),
    }


def plot(cfg: HuntingConfig, policy: Any, other: str, seed: int, path: str) -> None:
    """Paths of episodes seed … seed+2 (the policy and the scripted ``other`` prey), and the
    policy's heading (deg, relative to its start) over the first 6 s of episode ``seed``."""
    from hunting_env.baselines.evaluate import plot_trajectories, run_episodes
    from matplotlib.figure import Figure

    trajs = {}
    for k in range(3):
        for label, c, prey in (("learned prey", cfg, policy),
                               (f"{other} prey", cfg.replace(prey=other), None)):
            b = run_episodes(c, 1, seed + k, prey_policy=prey)
            trajs[(label, "paper controller", f"seed {seed + k}")] = b.trajectory
    fig = plot_trajectories(trajs, "Random scenarios: the learned prey vs a scripted one")
    fig.savefig(path, dpi=90, bbox_inches="tight")
    traj = trajs[("learned prey", "paper controller", f"seed {seed}")]
    steps = int(round(6.0 / cfg.dt)) + 1
    head = np.degrees(np.unwrap(traj.prey_heading[:steps]) - traj.prey_heading[0])
    fig = Figure(figsize=(6, 2.6), layout="constrained")
    ax = fig.subplots()
    ax.plot(traj.time[:steps], head, ".-", ms=3)
    ax.set(xlabel="time (s)", ylabel="heading − start (deg)",
           title=f"Learned prey, seed {seed}: heading every step (dt = {cfg.dt:g} s)")
    ax.grid(alpha=0.3)
    fig.savefig(path.replace(".png", "_heading.png"), dpi=100)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("policy", help="prey policy (.npz or SB3 .zip)")
    p.add_argument("--compare", nargs="*", default=["straight"], help="scripted prey")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", default="", help="also write the statistics here")
    p.add_argument("--paths", default="", help="write a PNG: paths of episodes 0-2, policy vs "
                   "the first --compare prey, and the policy's heading over the first 6 s")
    a = p.parse_args()
    from hunting_env.policies.safe_load import load_sb3  # no code from the file runs

    cfg = HuntingConfig(scenario="random")
    out = {a.policy: stats(cfg, run(cfg, a.episodes, a.seed, load_sb3(a.policy)))}
    for name in a.compare:
        c = cfg.replace(prey=name)
        out[name] = stats(c, run(c, a.episodes, a.seed, None))
    print(json.dumps(out, indent=1))
    if a.paths:
        plot(cfg, load_sb3(a.policy), a.compare[0] if a.compare else "straight",
             a.seed, a.paths)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
