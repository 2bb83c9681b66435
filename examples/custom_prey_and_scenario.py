"""Register a scripted prey ('zigzag') and a scenario family ('ambush'), then run them.

Run it (from the repository root)::

    python examples/custom_prey_and_scenario.py

It prints, for one seeded PettingZoo episode, every robot's start range from the prey (all
``ambush_range``: the scenario placed them) and how often the zigzag prey swung its heading
(about one swing per ``period / 2``), then the same episode's outcome through the batch env
and the core rollout (equal: every view runs the same simulator). ``docs/extending.md``
explains each piece; ``tests/test_extending.py`` runs these functions.

Registration happens when this module is imported — the rule for names a spawned process
(SubprocVecEnv, ``multiprocessing`` with 'spawn', RLlib runners) must resolve: put the
``register_*`` calls in an importable module of your package, and import it before building
configurations there.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hunting_env import registry
from hunting_env.core.config import HuntingConfig, Param, Real
from hunting_env.core.observe import prey_obs_layout
from hunting_env.core.scenarios import Placement, Scenario
from hunting_env.core.starts import StartOptions


# -- a scripted prey: a factory cfg -> object with SB3's predict() ------------------------------
class Zigzag:
    """Flee the robots' centroid, swinging ±``amplitude`` about that direction every half
    ``period`` s. Observations are the prey's rows (B, Dp) (``prey_obs_layout``: robots'
    prey-egocentric x, y (÷ obs_length_scale), vx, vy, in_formation); actions (B, 2) are its
    desired velocity in its own frame as a fraction of prey_speed."""

    def __init__(self, cfg: HuntingConfig) -> None:
        p = cfg.params["prey"]  # checked and completed with defaults by the config
        self.half_steps = max(1, round(p["period"] / 2 / cfg.dt))
        self.amplitude = p["amplitude"]
        self.robots = prey_obs_layout(cfg.n_robots, cfg.obs_obstacles)["robots"]

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, np.ndarray]:
        obs = np.asarray(observation, dtype=np.float64)
        steps = np.zeros(len(obs), dtype=np.int64) if state is None else state.copy()
        if episode_start is not None:
            steps[np.asarray(episode_start, dtype=bool)] = 0  # SB3's recurrent-state rule
        rel = obs[:, self.robots].reshape(len(obs), -1, 5)[:, :, :2]  # robots' x, y
        away = np.arctan2(-rel[:, :, 1].mean(axis=1), -rel[:, :, 0].mean(axis=1))
        swing = np.where((steps // self.half_steps) % 2 == 0, 1.0, -1.0)
        angle = away + swing * self.amplitude
        return np.stack([np.cos(angle), np.sin(angle)], axis=1), steps + 1


def make_zigzag(cfg: HuntingConfig) -> Zigzag:
    """The registered factory: called once per simulator with its configuration."""
    return Zigzag(cfg)


# -- a scenario family: draws / sample / check ---------------------------------------------------
class Ambush(Scenario):
    """The robots lie in wait on an arc ``ambush_range`` m ahead of the prey, spread over
    ±``spread`` rad about its heading; the prey starts at the origin (the arena's centre) with
    a heading drawn from the seed. Uniforms per reset: 1 (the heading) + N (each robot's bearing
    jitter, a quarter of its slot either way) — each world's start from its own row only."""

    params = {"ambush_range": Param(Real(2.0, 50.0, "m"), 8.0, "robots' range from the prey"),
              "spread": Param(Real(0.1, math.pi, "rad"), math.pi / 3, "half-width of the arc")}

    def draws(self, cfg: HuntingConfig) -> int:
        return 1 + cfg.n_robots

    def check(self, cfg: HuntingConfig) -> None:
        super().check(cfg)  # n_obstacles / prey_heading refused, fixed obstacles in the arena
        p, n, d = cfg.params["scenario"], cfg.n_robots, cfg.robot_radius
        slot = 2 * p["spread"] / n
        gap = 2 * p["ambush_range"] * math.sin(min(slot / 2, math.pi) / 2)  # worst jitter
        if n > 1 and gap < 2 * d + 0.1:
            raise ValueError(
                f"scenario_params['ambush_range']={p['ambush_range']!r} is invalid: allowed a "
                f"range at which {n} robots of radius {d:g} m fit on the ±{p['spread']:.3g} rad "
                f"arc ({gap:.3g} m apart, {2 * d + 0.1:.3g} m needed)")
        if cfg.arena is not None:
            x0, y0, x1, y1 = cfg.arena
            room = min(x1 - x0, y1 - y0) / 2 - d
            if p["ambush_range"] > room:
                raise ValueError(
                    f"scenario_params['ambush_range']={p['ambush_range']!r} is invalid: allowed "
                    f"at most {room:g} m in arena={cfg.arena!r}")

    def sample(self, cfg: HuntingConfig, uniforms: np.ndarray,
               start: StartOptions | None = None) -> Placement:
        p, n, b = cfg.params["scenario"], cfg.n_robots, len(uniforms)
        centre = (np.zeros(2) if cfg.arena is None
                  else np.array([cfg.arena[0] + cfg.arena[2], cfg.arena[1] + cfg.arena[3]]) / 2)
        heading = -math.pi + 2 * math.pi * uniforms[:, 0]
        slot = 2 * p["spread"] / n
        offsets = -p["spread"] + (np.arange(n) + 0.5) * slot  # (N,)
        bearing = heading[:, None] + offsets + (uniforms[:, 1:] - 0.5) * slot / 2  # (B, N)
        robots = centre + p["ambush_range"] * np.stack([np.cos(bearing), np.sin(bearing)], -1)
        return Placement(prey_pos=np.tile(centre, (b, 1)), prey_heading=heading,
                         robot_pos=robots)


registry.register_prey("zigzag", make_zigzag, description="flees, swinging ±amplitude",
                       params={"period": Param(Real(0.2, 100.0, "s"), 2.0, "swing period"),
                               "amplitude": Param(Real(0.0, math.pi / 2, "rad"), 0.6,
                                                  "swing either side")})
registry.register_scenario("ambush", Ambush(), description="robots waiting ahead of the prey")

EXAMPLE = dict(scenario="ambush", scenario_params={"ambush_range": 9.0}, prey="zigzag",
               prey_params={"period": 1.5}, n_robots=4, max_cycles=300)
"""The settings the functions below run (PettingZoo / config keywords)."""


# -- running them in three views -----------------------------------------------------------------
def swings(headings: np.ndarray) -> int:
    """How often the prey's turn direction changed sign (headings (T,) rad)."""
    turn = np.sign(np.angle(np.exp(1j * np.diff(headings))))
    turn = turn[turn != 0]
    return int(np.count_nonzero(turn[1:] != turn[:-1]))


def pettingzoo_episode(seed: int = 0) -> dict[str, Any]:
    """One episode in the PettingZoo env (``hunting_v2.parallel_env``), the robots driven by
    ``baselines``' deviated pursuit (the paper's controller as a policy): the start ranges, the
    prey's swings, the steps and whether the robots captured it."""
    from hunting_env.baselines.controllers import DeviatedPursuit

    from hunting_env import hunting_v2

    env = hunting_v2.parallel_env(**EXAMPLE)  # the ParallelEnv; its prey: cfg.prey = 'zigzag'
    robots = DeviatedPursuit(env.config)
    obs, _ = env.reset(seed=seed)
    sim = env.sim
    s = sim.state
    ranges = np.hypot(*(s.robot_pos[0] - s.prey_pos[0]).T)
    names = [a for a in env.agents if a.startswith("robot")]
    state, start = None, np.ones(len(names), dtype=bool)
    headings, steps, captured = [float(s.prey_heading[0])], 0, False
    while env.agents:
        act, state = robots.predict(np.stack([obs[a] for a in names]), state, start)
        start[:] = False
        obs, _, term, trunc, _ = env.step(dict(zip(names, act, strict=True)))
        headings.append(float(sim.state.prey_heading[0]))
        steps += 1
        captured = any(term.values())
        if captured or any(trunc.values()):
            break
    env.close()
    return {"start_ranges": ranges, "swings": swings(np.array(headings)), "steps": steps,
            "captured": captured, "headings": np.array(headings)}


def batch_episode(seed: int = 0) -> dict[str, Any]:
    """The same episode in ``HuntingBatchEnv`` (the paper's controller inside the env)."""
    from hunting_env.envs.batch import HuntingBatchEnv

    env = HuntingBatchEnv(num_envs=1, autoreset=False, **EXAMPLE)
    env.reset(seed=seed)
    headings, steps = [float(env.sim.state.prey_heading[0])], 0
    while True:
        _, _, terminated, truncated, _ = env.step()
        headings.append(float(env.sim.state.prey_heading[0]))
        steps += 1
        if terminated[0] or truncated[0]:
            return {"swings": swings(np.array(headings)), "steps": steps,
                    "captured": bool(terminated[0]), "headings": np.array(headings)}


def rollout_episode(seed: int = 0) -> dict[str, Any]:
    """The same episode through the core (``hunting_env.core.rollout.run_scripted``)."""
    from hunting_env.core.config import make_config
    from hunting_env.core.rollout import run_scripted

    traj = run_scripted(make_config(**EXAMPLE), seed=seed)  # its first row is the start
    return {"swings": swings(traj.prey_heading), "steps": len(traj.time) - 1,
            "captured": bool(traj.metrics["enclosed"]), "headings": traj.prey_heading}


def episode_in_this_process(cfg: HuntingConfig, seed: int = 0) -> dict[str, Any]:
    """``rollout_episode``'s figures for ``cfg`` in whatever process calls it: a spawned one
    resolves 'zigzag' and 'ambush' because unpickling this function imports this module."""
    from hunting_env.core.rollout import run_scripted

    traj = run_scripted(cfg, seed=seed)
    return {"steps": len(traj.time) - 1, "prey_heading": traj.prey_heading,
            "captured": bool(traj.metrics["enclosed"])}


def main() -> None:
    ep = pettingzoo_episode(seed=0)
    print("registered prey:", registry.prey.names())
    print("registered scenarios:", registry.scenarios.names())
    print("ambush start ranges (m):", np.round(ep["start_ranges"], 6).tolist())
    print(f"PettingZoo: {ep['steps']} steps, {ep['swings']} swings, captured={ep['captured']}")
    b, r = batch_episode(seed=0), rollout_episode(seed=0)
    print(f"batch env:  {b['steps']} steps, {b['swings']} swings, captured={b['captured']}")
    print(f"rollout:    {r['steps']} steps, {r['swings']} swings")


if __name__ == "__main__":
    main()
