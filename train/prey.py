"""Train the prey to escape: PPO (or SAC) against the paper's controller or a given predator policy.

::

    hunting-env train prey                                  # default run (≈ 20 min on 2 cores)
    hunting-env train prey --algo sac --total-timesteps 100000
    hunting-env train prey --predators runs/predators_ppo_seed0/best.zip
    hunting-env train prey --resume runs/prey_ppo_seed0/last.zip --total-timesteps 100000

The learner is the prey of ``PreySB3VecEnv`` (one row per world, ``num_envs`` worlds batched in
one process); the robots are the core's built-in paper controller, or any policy with SB3's
``predict()`` over robot observations (``--predators PATH.zip``: a parameter-shared PPO from
``train predators``). The prey's reward (``hunting_env.core.rewards``): +reward_time per step
survived, −reward_enclose when the enclosure holds (which ends the episode); max_cycles steps
truncate.

The periodic evaluation (the harness's ``run_episodes``: ``eval_episodes`` random scenarios, plus
the paper's Table 1 scenario) keeps ``best.zip`` by the longest survival — the mean time to
enclosure with episodes never enclosed counted at max_cycles·dt — in the worse of the two
scenarios, then the lowest enclosure rate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hunting_env.core.config import SCENARIOS, HuntingConfig

from .common import (
    ALGOS,
    HuntingEvalCallback,
    TimedVecEnv,
    TrainArgs,
    _check,
    evaluate_matchup,
    learn,
    make_model,
    parse_args,
    prepare_run_dir,
    prey_score,
)


@dataclasses.dataclass
class PreyArgs(TrainArgs):
    """Train the prey (PPO or SAC) against the paper's controller or a predator policy."""

    total_timesteps: int = 6_000_000
    """Training samples to collect (one per world per step); ≈ 8.5 min at ≈ 12,000 steps/s."""
    num_envs: int = 64
    """Parallel worlds in the batched vector env (one process)."""
    n_steps: int = 128
    """PPO rollout length per world (samples per update = n_steps × num_envs)."""
    gamma: float = 0.995
    """Discount factor per env step (dt = 0.1 s): a 20 s horizon, the scale of an escape."""
    eval_freq: int = 250_000
    """Evaluate every this many timesteps (0 = never; best.zip then is last.zip)."""
    eval_paper: bool = True
    """Also evaluate on the paper's Table 1 scenario (one episode); best.zip is then the model
    with the longest survival in the worse of the two scenarios."""
    predators: str = ""
    """Robot policy (.zip from `train predators`) to escape; empty = the paper's controller."""
    scenario: str = "random"
    """Training scenario: 'random' (seeded placements, 2 obstacles) or 'paper' (Table 1)."""

    @classmethod
    def allowed_algos(cls) -> tuple[str, ...]:
        return ALGOS

    def validate(self) -> None:
        # before the base class builds the HuntingConfig, so the error names --scenario
        _check(self.scenario in SCENARIOS, "scenario", f"one of {SCENARIOS}", self.scenario)
        super().validate()
        if self.eval_paper and self.scenario != "paper":
            _check(self.hunting_config().n_robots == 4, "eval_paper",
                   "True only with n_robots=4 (Table 1 has four robots); pass --no-eval-paper",
                   self.eval_paper)
        if self.predators:
            _check(self.predators.endswith(".zip") and Path(self.predators).is_file(),
                   "predators", "empty (the paper's controller) or an existing SB3 .zip",
                   self.predators)

    def base_config(self) -> HuntingConfig:
        return HuntingConfig(scenario=self.scenario, n_robots=4)

    def default_name(self) -> str:
        return f"prey_{self.algo}_seed{self.seed}"


def load_policy(path: str, device: str = "cpu") -> Any:
    """A saved SB3 model (PPO or SAC, by trying both) as a predictor."""
    from stable_baselines3 import PPO, SAC

    errors = []
    for cls in (PPO, SAC):
        try:
            return cls.load(path, device=device)
        except Exception as exc:  # noqa: BLE001 - the other class may fit; report both below
            errors.append(f"{cls.__name__}: {exc}")
    raise ValueError(f"cannot load {path!r} as a PPO or SAC model: {'; '.join(errors)}")


def make_env(args: PreyArgs, seed: int, robot_policy: Any) -> Any:
    from hunting_env.vector import PreySB3VecEnv

    return PreySB3VecEnv(config=args.hunting_config(), num_envs=args.num_envs, seed=seed,
                         robot_policy=robot_policy)


def train(args: PreyArgs, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run one training; returns the run folder, the final evaluation and timing."""
    run_dir = prepare_run_dir(args, "prey", extra)
    robots = load_policy(args.predators, args.device) if args.predators else None
    cfg = args.hunting_config()
    env = TimedVecEnv(make_env(args, args.seed, robots))
    model = make_model(args, env, run_dir)

    def evaluate(model: Any) -> dict[str, float]:
        out = evaluate_matchup(cfg, args.eval_episodes, args.eval_seed, robot_policy=robots,
                               prey_policy=model)
        if args.eval_paper and cfg.scenario != "paper":
            # Table 1 has no randomness: one episode is the whole scenario
            paper = evaluate_matchup(cfg.replace(scenario="paper", n_obstacles=None), 1,
                                     args.eval_seed, robot_policy=robots, prey_policy=model)
            out.update({f"paper_{k}": v for k, v in paper.items()})
        return out

    callback = HuntingEvalCallback(evaluate, prey_score, args.eval_freq, run_dir, args.verbose)
    timing = learn(model, args, run_dir, [callback], "prey")
    return {"run_dir": str(run_dir), "timing": timing,
            "evaluation": callback.history[-1] if callback.history else None}


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(PreyArgs, argv, "hunting-env train prey", PreyArgs.__doc__ or "")
    out = train(args, {"command": ["hunting-env", "train", "prey", *(argv or [])]})
    print(f"run folder: {out['run_dir']}")
    print(f"timing: {out['timing']}")
    if out["evaluation"]:
        print(f"final evaluation: {out['evaluation']}")
    return 0
