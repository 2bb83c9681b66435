"""Train the prey to escape: PPO (or SAC) against the paper's controller or a given predator policy.

::

    hunting-env train prey                          # default: 6 M steps, ≈ 10 min on 2 cores
    hunting-env train prey --algo sac --total-timesteps 100000
    hunting-env train prey --predators runs/predators_ppo_seed0/best.zip   # or: residual
    hunting-env train prey --resume runs/prey_ppo_seed0 --total-timesteps 8000000

The learner is the prey of ``PreySB3VecEnv`` (one row per world, ``num_envs`` worlds batched in
one process); the robots are the core's built-in paper controller, or any policy with SB3's
``predict()`` over robot observations (``--predators PATH.zip`` / ``PATH.npz``: a
parameter-shared PPO from ``train predators``). The prey's reward (``hunting_env.core.rewards``):
+reward_time per step survived, −reward_enclose when the enclosure holds (which ends the
episode), −reward_capture on the first robot contact; max_cycles steps truncate. Every step
survived pays and the enclosure penalty is discounted by how late it comes, so surviving longer
is what pays.

The periodic evaluation (the harness's ``run_episodes``: ``eval_episodes`` random scenarios, plus
the paper's Table 1 scenario) keeps ``best.zip`` by the longest survival — the mean time to
enclosure with episodes never enclosed counted at max_cycles·dt — in the worse of the two
scenarios, then the lowest enclosure rate.

``--total-timesteps`` is the run's target total: ``--resume`` trains on from the checkpoint's
step count up to it (by default, to the target the run was started with).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, ClassVar, Literal

from hunting_env.core.config import SCENARIOS, HuntingConfig

from .args import (
    ALGOS,
    CONTROLLER_ONLY_FIELDS,
    RESUME_MAY_CHANGE,
    ROBOT_REWARD_FIELDS,
    TrainArgs,
    check,
    ignored_by_prey_model,
    is_policy_file,
    parse_train_args,
    saved_robot_action,
    shipped,
)
from .evaluation import evaluate_matchup, prey_score, robots_config
from .models import fit, load_policy
from .runs import prepare_run_dir


@dataclasses.dataclass
class PreyArgs(TrainArgs):
    """Train the prey (PPO or SAC) against the paper's controller or a predator policy."""

    total_timesteps: int = 6_000_000
    """Target total of samples (one per world per step); ≈ 10 min at ≈ 10k/s."""
    algo: Literal["ppo", "sac"] = "ppo"
    """Algorithm."""
    num_envs: int = 64
    """Parallel worlds in the batched vector env (one process)."""
    n_steps: int = 128
    """PPO rollout length per world (samples per update = n_steps × num_envs)."""
    gamma: float = 0.995
    """Discount factor per env step (dt = 0.1 s): a 20 s horizon, the scale of an escape."""
    eval_freq: int = 250_000
    """Evaluate every this many timesteps (0 = only at the end)."""
    eval_paper: bool = True
    """Also evaluate in Table 1; best.zip then survives longest in the worse of the two."""
    predators: str = ""
    """Robot policy (.zip/.npz from `train predators`, or residual); empty = the paper's."""
    scenario: str = "random"
    """Training scenario: 'random' (seeded placements, 2 obstacles), 'chase' or 'paper'."""
    controller_process: bool = False
    """Robots' controller in a 2nd process, on another core (same results; not with --predators)."""

    resume_may_change: ClassVar[frozenset[str]] = RESUME_MAY_CHANGE | {"controller_process"}
    learner_side: ClassVar[str] = "prey"
    """A resumed run may also switch the controller process (timing only: the same results)."""

    @classmethod
    def allowed_algos(cls) -> tuple[str, ...]:
        return ALGOS

    def validate(self) -> None:
        # before the base class builds the HuntingConfig, so the error names --scenario
        check(self.scenario in SCENARIOS, "scenario", f"one of {SCENARIOS}", self.scenario)
        if self.predators:
            self.predators = shipped(self.predators, "robot")
            check(is_policy_file(self.predators),
                  "predators", "empty (the paper's controller), a shipped robot policy "
                  "(residual) or an existing SB3 model (.zip or code-free .npz)",
                  self.predators)
        check(not (self.controller_process and self.predators), "controller_process",
              "False with --predators (the worker runs the paper's controller)",
              self.controller_process)
        super().validate()
        if self.eval_paper and self.scenario != "paper":
            check(self.hunting_config().n_robots == 4, "eval_paper",
                  "True only with n_robots=4 (Table 1 has four robots); pass --no-eval-paper",
                  self.eval_paper)

    def base_config(self) -> HuntingConfig:
        return HuntingConfig(scenario=self.scenario, n_robots=4)

    def ignored_config(self) -> dict[str, str]:
        out = super().ignored_config()
        out["prey"] = "the prey is the policy being trained"
        out.update(ignored_by_prey_model("learned"))
        out.update({k: "it weighs a robot reward term; the prey's reward uses reward_time, "
                    "reward_enclose and reward_capture" for k in ROBOT_REWARD_FIELDS})
        mode = (saved_robot_action(self.predators) if self.predators
                else "residual")  # no --predators: the paper's controller reads them all
        if mode != "residual":  # a shielded policy's safety filter reads robust_step
            out.update({k: "the robots are the --predators policy, not the paper's controller"
                        for k in CONTROLLER_ONLY_FIELDS
                        if not (mode == "shielded" and k == "robust_step")})
        return out

    def default_name(self) -> str:
        return f"prey_{self.algo}_seed{self.seed}"

    def robot_policy(self) -> Any:
        """The robots' predictor (None: the paper's controller runs in the core)."""
        return (load_policy(self.predators, self.device, self.trust_pickle) if self.predators
                else None)


def make_env(args: PreyArgs, seed: int, robot_policy: Any) -> Any:
    from hunting_env.envs.sb3 import PreySB3VecEnv

    return PreySB3VecEnv(config=robots_config(args.hunting_config(), robot_policy),
                         num_envs=args.num_envs, seed=seed, robot_policy=robot_policy,
                         controller_process=args.controller_process)


def train(args: PreyArgs, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run (or resume) one training; returns the run folder, the timing, the last and the best
    evaluation."""
    robots = args.robot_policy()
    cfg = robots_config(args.hunting_config(), robots)
    run_dir = prepare_run_dir(args, "prey", extra)

    def evaluate(model: Any) -> dict[str, float]:
        out = evaluate_matchup(cfg, args.eval_episodes, args.eval_seed, robot_policy=robots,
                               prey_policy=model)
        if args.eval_paper and cfg.scenario != "paper":
            # Table 1 has no randomness: one episode is the whole scenario
            paper = evaluate_matchup(cfg.replace(scenario="paper", n_obstacles=None), 1,
                                     args.eval_seed, robot_policy=robots, prey_policy=model)
            out.update({f"paper_{k}": v for k, v in paper.items()})
        return out

    env = make_env(args, args.env_seed(), robots)
    try:
        return {"mode": "prey", **fit(args, env, run_dir, evaluate, prey_score, "prey")}
    finally:
        env.close()  # stops the controller process (--controller-process)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_train_args(PreyArgs, argv, "hunting-env train prey")
    out = train(args, {"command": ["hunting-env", "train", "prey", *(argv or [])]})
    from .report import print_run

    print_run(out, "prey")
    return 130 if out["timing"]["interrupted"] else 0
