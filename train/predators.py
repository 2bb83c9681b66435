"""Train the robots: one parameter-shared PPO policy driving every robot from its own observation.

::

    hunting-env train predators                             # default: 12 M robot-steps, ≈ 14 min
    hunting-env train predators --prey repulsive
    hunting-env train predators --prey runs/prey_ppo_seed0/best.zip
    hunting-env train predators --resume runs/predators_ppo_seed0

``PredatorsSB3VecEnv`` gives SB3 one row per robot per world (``num_envs × n_robots`` rows, row
``env * N + i``), so one network learns from every robot's experience and, like the paper's
controller, acts on each robot's local view only (decentralized execution). The prey is a
scripted model (default ``apollonius``, the smartest) or any policy with SB3's ``predict()`` over
prey observations (``--prey PATH.zip``). Each robot's reward is its own reward terms
(``hunting_env.core.rewards``: progress to the l0 circle, formation, the team's enclosure bonus,
collision and time penalties).

The periodic evaluation keeps ``best.zip`` by the highest enclosure rate, then the shortest time
to enclose (episodes never enclosed count at max_cycles·dt).

``--total-timesteps`` is the run's target total: ``--resume`` trains on from the checkpoint's
step count up to it (by default, to the target the run was started with).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

from hunting_env.core.config import PREY_MODELS, ROBOT_ACTIONS, SCENARIOS, HuntingConfig
from hunting_env.core.observe import robot_obs_layout

from .args import CONTROLLER_ONLY_FIELDS, TrainArgs, check, ignored_by_prey_model, parse_train_args
from .evaluation import evaluate_matchup, predators_score
from .models import fit, load_policy
from .runs import prepare_run_dir


@dataclasses.dataclass
class PredatorArgs(TrainArgs):
    """Train the robots (parameter-shared PPO) against a scripted or a learned prey."""

    total_timesteps: int = 12_000_000
    """Target total of samples (one per robot per world per step); ≈ 14 min at ≈ 14k/s."""
    algo: Literal["ppo"] = "ppo"
    """Algorithm."""
    lr_schedule: Literal["constant", "linear"] = "linear"
    """'linear' decays the learning rate to 0 at --total-timesteps (a steadier final policy)."""
    num_envs: int = 16
    """Parallel worlds in the batched vector env (rows = num_envs × n_robots = 64)."""
    n_steps: int = 128
    """PPO rollout length per row (samples per update = n_steps × num_envs × n_robots)."""
    eval_freq: int = 1_000_000
    """Evaluate every this many timesteps (0 = only at the end)."""
    prey: str = "apollonius"
    """Prey: straight, sinusoid, turn, apollonius, repulsive, gap, or a prey policy .zip."""
    scenario: str = "random"
    """Training scenario: 'random' (seeded placements, 2 obstacles), 'chase' or 'paper'."""
    shaping: float = 0.3
    """Weight w of the dense formation penalty added in training (FormationShaping; 0 = off)."""
    robot_action: Literal["direct", "residual"] = "direct"
    """'residual': actions add to the paper controller's command, before its safety filter."""

    def validate(self) -> None:
        # before the base class builds the HuntingConfig, so the error names --scenario
        check(self.robot_action in ROBOT_ACTIONS, "robot_action", f"one of {ROBOT_ACTIONS}",
              self.robot_action)
        check(self.scenario in SCENARIOS, "scenario", f"one of {SCENARIOS}", self.scenario)
        check(self.prey in PREY_MODELS or (self.prey.endswith(".zip")
                                           and Path(self.prey).is_file()),
              "prey", f"one of {PREY_MODELS} or an existing prey policy .zip", self.prey)
        super().validate()
        check(isinstance(self.shaping, (int, float)) and math.isfinite(self.shaping)
              and self.shaping >= 0, "shaping", "a finite number >= 0", self.shaping)

    def base_config(self) -> HuntingConfig:
        scripted = self.prey if self.prey in PREY_MODELS else "straight"
        return HuntingConfig(scenario=self.scenario, n_robots=4, prey=scripted,
                             robot_action=self.robot_action)

    def ignored_config(self) -> dict[str, str]:
        out = super().ignored_config()
        out["prey"] = "set it with --prey"
        out["robot_action"] = "set it with --robot-action"
        out.update(ignored_by_prey_model(self.prey if self.prey in PREY_MODELS else "learned"))
        if self.robot_action == "direct":  # residual actions add to the controller's command
            out.update({k: "the robots are the policy being trained, not the paper's controller "
                        "(it runs under --robot-action residual)" for k in CONTROLLER_ONLY_FIELDS})
        return out

    def model_attributes(self) -> dict[str, Any]:
        return {"robot_action": self.robot_action}

    def default_name(self) -> str:
        return f"predators_{self.algo}_seed{self.seed}"

    def prey_policy(self) -> Any:
        """The prey predictor (None for a scripted prey: the config's model runs in the core)."""
        return None if self.prey in PREY_MODELS else load_policy(self.prey, self.device)


class FormationShaping(VecEnvWrapper):
    """Adds a dense formation penalty to each robot row's reward, in training only.

    Per step, a robot in formation mode pays ``w·(radius error + gap error)``, with the radius
    error ``min(|ρ − l0|, l0) / l0`` ∈ [0, 1] and the gap error
    ``(|g₊ − 2π/N| + |g₋ − 2π/N|) / (2·2π/N)`` ∈ [0, N − 1] (g₊, g₋: the angular gaps to the
    nearest robots in formation, 2π when there is none) — the two quantities of the enclosure
    condition (spec §5); a robot outside formation mode pays the most, ``w·N``. Neither error
    is capped below its maximum, so moving toward an even spacing always pays. It is read from
    the robot's own observation (decentralized, like the policy).

    Why: the env's reward pays for the approach (progress) and for the held enclosure, but
    nothing in between, and random exploration almost never holds all four robots within
    0.1 m and 5° of the circle for 1 s. The penalty is ≤ 0 and stops when the episode
    terminates, so ending it by an enclosure is always preferred (a positive per-step bonus
    would pay the robots to keep the prey *almost* enclosed). Evaluation never sees it (the
    harness scores the enclosure itself).
    """

    def __init__(self, venv: Any, cfg: HuntingConfig, weight: float) -> None:
        super().__init__(venv)
        lay = robot_obs_layout(cfg.n_robots, cfg.obs_obstacles)
        self._range = lay["prey_range"].start
        self._formation = lay["self_in_formation"].start
        self._gaps = lay["formation_gaps"]
        self.cfg, self.weight = cfg, float(weight)

    def penalty(self, obs: np.ndarray) -> np.ndarray:
        """The per-step penalty (rows,) ≥ 0 for robot observations (rows, D), before w."""
        cfg = self.cfg
        l0, spacing = cfg.formation_radius, 2 * math.pi / cfg.n_robots
        rho = obs[:, self._range] * cfg.obs_length_scale
        gaps = obs[:, self._gaps] * (2 * math.pi)
        r_err = np.minimum(np.abs(rho - l0), l0) / l0
        g_err = np.abs(gaps - spacing).sum(axis=1) / (2 * spacing)
        return np.where(obs[:, self._formation] > 0.5, r_err + g_err, float(cfg.n_robots))

    def reset(self) -> np.ndarray:
        return self.venv.reset()

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        after = obs
        if dones.any():  # the state this step reached is the terminal one, not the reset one
            after = obs.copy()
            for row in np.flatnonzero(dones):
                after[row] = infos[row]["terminal_observation"]
        shaped = rewards - self.weight * self.penalty(after)
        return obs, shaped.astype(np.float32), dones, infos


def make_env(args: PredatorArgs, seed: int, prey_policy: Any) -> Any:
    from hunting_env.vector import PredatorsSB3VecEnv

    cfg = args.hunting_config()
    prey = cfg.prey if prey_policy is None else prey_policy
    return PredatorsSB3VecEnv(config=cfg, num_envs=args.num_envs, seed=seed, prey=prey)


def train(args: PredatorArgs, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run (or resume) one training; returns the run folder, the timing, the last and the best
    evaluation."""
    prey = args.prey_policy()
    cfg = args.hunting_config()
    run_dir = prepare_run_dir(args, "predators", extra)
    env = make_env(args, args.env_seed(), prey)
    if args.shaping > 0:
        env = FormationShaping(env, cfg, args.shaping)

    def evaluate(model: Any) -> dict[str, float]:
        return evaluate_matchup(cfg, args.eval_episodes, args.eval_seed, robot_policy=model,
                                prey_policy=prey)

    return {"mode": "predators",
            **fit(args, env, run_dir, evaluate, predators_score, "predators")}


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_train_args(PredatorArgs, argv, "hunting-env train predators")
    out = train(args, {"command": ["hunting-env", "train", "predators", *(argv or [])]})
    from .report import print_run

    print_run(out, "predators")
    return 130 if out["timing"]["interrupted"] else 0
