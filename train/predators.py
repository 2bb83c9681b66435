"""Train the robots: one parameter-shared PPO policy driving every robot from its own observation.

::

    hunting-env train predators                             # default: 12 M robot-steps, ≈ 14 min
    hunting-env train predators --prey repulsive
    hunting-env train predators --prey runs/prey_ppo_seed0/best.zip
    hunting-env train predators --prey apollonius --mix-prey straight   # half the worlds each
    hunting-env train predators --resume runs/predators_ppo_seed0

``PredatorsSB3VecEnv`` gives SB3 one row per robot per world (``num_envs × n_robots`` rows, row
``env * N + i``), so one network learns from every robot's experience and, like the paper's
controller, acts on each robot's local view only (decentralized execution). The prey is a
scripted model (default ``apollonius``, the smartest) or any policy with SB3's ``predict()`` over
prey observations (``--prey PATH.zip``); ``--mix-prey`` adds scripted prey models, the worlds
split evenly between them (:class:`MixedPreyVecEnv`), and the periodic evaluation then scores
the mean over every prey trained against. Each robot's reward is its own reward terms
(``hunting_env.core.rewards``: progress to the l0 circle, formation, the team's enclosure bonus,
collision and time penalties).

The periodic evaluation keeps ``best.zip`` by ``evaluation.predators_score``: the enclosure rate
less the episodes with a robot–robot or robot–obstacle contact, then the shortest time to enclose
(episodes never enclosed count at max_cycles·dt).

``--robot-action residual`` trains a correction added to the paper controller's command, before
its safety filter (``HuntingConfig.robot_action``); ``--robot-action shielded`` trains direct
commands (each robot from its own view, no paper controller) passed through that safety filter,
so no robot–robot or robot–obstacle contact happens while it learns. The shipped
``predators_residual`` (an ``.npz``), faster than the paper's controller with no contact, came
from the env's reward reweighted for speed in training only (``--config reward_formation=0
reward_time=0.1 reward_capture=0``; the README's training section has the command and the
runs).

``--features set`` reads the other robots and the obstacles as sets
(``hunting_env.policies.features.RobotSetFeatures``: a shared network per robot and per
obstacle, pooled by mean and max), so the trained policy runs at any N
(``features.for_n_robots``; ``hunting-env evaluate`` and ``benchmark`` run it on every cell,
whatever its N). The default ``mlp`` is SB3's MlpPolicy over the flat observation, for the N
trained on only.

``--total-timesteps`` is the run's target total: ``--resume`` trains on from the checkpoint's
step count up to it (by default, to the target the run was started with).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, ClassVar, Literal

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from hunting_env.core.config import PREY_MODELS, ROBOT_ACTIONS, SCENARIOS, HuntingConfig
from hunting_env.core.observe import robot_obs_layout
from hunting_env.envs.sb3 import vec_rows

from .args import (
    CONTROLLER_ONLY_FIELDS,
    TrainArgs,
    check,
    ignored_by_prey_model,
    is_policy_file,
    parse_train_args,
    shipped,
)
from .evaluation import evaluate_matchup, predators_score
from .models import fit, load_policy
from .runs import prepare_run_dir

FEATURES = ("mlp", "set")
"""``--features``: SB3's flat MlpPolicy input (one N), or the set extractor (any N)."""
SET_OTHER_HIDDEN = (32, 32)
"""``--features set``: the layer sizes of φ, the network shared by every other robot."""
SET_OBSTACLE_HIDDEN = (16, 16)
"""``--features set``: the layer sizes of ψ, the network shared by every obstacle slot."""


@dataclasses.dataclass
class PredatorArgs(TrainArgs):
    """Train the robots (parameter-shared PPO) against a scripted or a learned prey."""

    learner_side: ClassVar[str] = "robot"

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
    """Prey: straight, sinusoid, turn, apollonius, repulsive, gap, or a prey policy .zip/.npz."""
    scenario: str = "random"
    """Training scenario: 'random' (seeded placements, 2 obstacles), 'chase' or 'paper'."""
    mix_prey: tuple[str, ...] = ()
    """More scripted prey to train against: the worlds split evenly between --prey and these."""
    shaping: float = 0.3
    """Weight w of the dense formation penalty added in training (FormationShaping; 0 = off)."""
    robot_action: Literal["direct", "residual", "shielded"] = "direct"
    """'residual': added to the paper controller's command; 'shielded': through its filter."""
    features: Literal["mlp", "set"] = "mlp"
    """'set': the other robots and obstacles pooled (RobotSetFeatures): one policy for any N."""

    def validate(self) -> None:
        # before the base class builds the HuntingConfig, so the error names --scenario
        check(self.robot_action in ROBOT_ACTIONS, "robot_action", f"one of {ROBOT_ACTIONS}",
              self.robot_action)
        check(self.scenario in SCENARIOS, "scenario", f"one of {SCENARIOS}", self.scenario)
        check(self.features in FEATURES, "features", f"one of {FEATURES}", self.features)
        if self.prey not in PREY_MODELS:
            self.prey = shipped(self.prey, "prey")
        check(self.prey in PREY_MODELS or is_policy_file(self.prey),
              "prey", f"one of {PREY_MODELS}, a shipped prey policy (ppo) or an existing prey "
              "policy (.zip or code-free .npz)", self.prey)
        self.mix_prey = tuple(self.mix_prey)
        check(all(name in PREY_MODELS for name in self.mix_prey), "mix_prey",
              f"scripted prey models among {PREY_MODELS}", self.mix_prey)
        check(len(set(self.all_prey())) == len(self.all_prey()), "mix_prey",
              "prey models other than --prey and each other", self.mix_prey)
        check(self.num_envs >= len(self.all_prey()), "num_envs",
              f"at least one world per prey ({len(self.all_prey())})", self.num_envs)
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
        # a prey-model field is ignored when no prey trained against reads it
        per_prey = [ignored_by_prey_model(p if p in PREY_MODELS else "learned")
                    for p in self.all_prey()]
        out.update({k: v for k, v in per_prey[0].items() if all(k in d for d in per_prey)})
        if self.robot_action != "residual":  # residual actions add to the controller's command
            out.update({k: "the robots are the policy being trained, not the paper's controller "
                        "(it runs under --robot-action residual)" for k in CONTROLLER_ONLY_FIELDS
                        if k not in self._filter_fields()})
        return out

    def _filter_fields(self) -> tuple[str, ...]:
        """Controller fields the shielded robots' safety filter reads (its candidate headings:
        ``robust_step``); none for direct robots."""
        return ("robust_step",) if self.robot_action == "shielded" else ()

    def model_attributes(self) -> dict[str, Any]:
        return {"robot_action": self.robot_action}

    def features_kwargs(self) -> dict[str, Any]:
        """``--features set``: ``hunting_env.policies.features.RobotSetFeatures`` with every
        argument written out (plain JSON: the saved model says its whole extractor, whatever
        the class's defaults become), K = the world's ``obs_obstacles``; ``mlp``: none (SB3's
        flat extractor, as before)."""
        if self.features == "mlp":
            return {}
        from hunting_env.policies.features import RobotSetFeatures

        return {"features_extractor_class": RobotSetFeatures,
                "features_extractor_kwargs": {
                    "n_obstacle_slots": self.hunting_config().obs_obstacles,
                    "other_hidden": list(SET_OTHER_HIDDEN),
                    "obstacle_hidden": list(SET_OBSTACLE_HIDDEN)}}

    def default_name(self) -> str:
        return f"predators_{self.algo}_seed{self.seed}"

    def all_prey(self) -> tuple[str, ...]:
        """--prey then the --mix-prey models: every prey the run trains against."""
        return (self.prey, *self.mix_prey)

    def prey_policy(self) -> Any:
        """The prey predictor (None for a scripted prey: the config's model runs in the core)."""
        return None if self.prey in PREY_MODELS else load_policy(self.prey, self.device,
                                                                 self.trust_pickle)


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


class MixedPreyVecEnv(VecEnv):
    """Several :class:`~hunting_env.envs.sb3.PredatorsSB3VecEnv` (one per prey model) as one SB3
    ``VecEnv``: their rows one after the other (part 0's rows first), the actions split the
    same way. ``seed(s)`` seeds part j's worlds from ``s`` plus the worlds of the parts before
    it, so no two worlds share a seed. Attributes and methods act on every part."""

    def __init__(self, parts: Sequence[Any]) -> None:
        self.parts = list(parts)
        self._rows = np.cumsum([0, *(p.num_envs for p in self.parts)])
        self._worlds = np.cumsum([0, *(p.batch.num_envs for p in self.parts)])
        first = self.parts[0]
        super().__init__(int(self._rows[-1]), first.observation_space, first.action_space)

    def seed(self, seed: int | None = None) -> list[int | None]:
        if seed is None:
            seed = int(np.random.default_rng().integers(0, np.iinfo(np.uint32).max // 2))
        return [s for p, w in zip(self.parts, self._worlds[:-1], strict=True)
                for s in p.seed(seed + int(w))]

    def reset(self) -> np.ndarray:
        obs = np.concatenate([p.reset() for p in self.parts])
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        for p, a, b in zip(self.parts, self._rows[:-1], self._rows[1:], strict=True):
            p.step_async(actions[a:b])

    def step_wait(self) -> Any:
        outs = [p.step_wait() for p in self.parts]
        return (np.concatenate([o[0] for o in outs]), np.concatenate([o[1] for o in outs]),
                np.concatenate([o[2] for o in outs]), [i for o in outs for i in o[3]])

    def close(self) -> None:
        for p in self.parts:
            p.close()

    def get_images(self) -> list[Any]:
        return self.parts[0].get_images()

    def _local(self, indices: Any) -> list[tuple[Any, int]]:
        """(part, row within the part) of each requested row, the rows checked and read as
        SB3's VecEnvs read them (``hunting_env.envs.sb3.vec_rows``: negative rows count from the
        end, a row out of range raises ``IndexError``)."""
        out = []
        for row in vec_rows(self, indices):
            j = int(np.searchsorted(self._rows, row, side="right")) - 1
            out.append((self.parts[j], row - int(self._rows[j])))
        return out

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [p.get_attr(attr_name, [r])[0] for p, r in self._local(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        if set(self._get_indices(indices)) != set(range(self.num_envs)):
            raise ValueError("set_attr applies to all rows at once (indices=None)")
        for p in self.parts:
            p.set_attr(attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list[Any]:
        local = self._local(indices)
        results = {id(p): p.env_method(method_name, *method_args, **method_kwargs)[0]
                   for p in {id(p): p for p, _ in local}.values()}  # only the parts asked
        return [results[id(p)] for p, _ in local]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [p.env_is_wrapped(wrapper_class, [r])[0] for p, r in self._local(indices)]


def make_env(args: PredatorArgs, seed: int, prey_policy: Any) -> Any:
    """The training VecEnv: one ``PredatorsSB3VecEnv`` of ``--num-envs`` worlds against the
    prey, or with ``--mix-prey`` a :class:`MixedPreyVecEnv` splitting them between the prey
    (``prey_policy``, when given, is ``--prey``'s)."""
    from hunting_env.envs.sb3 import PredatorsSB3VecEnv

    cfg = args.hunting_config()
    if not args.mix_prey:
        prey = cfg.prey if prey_policy is None else prey_policy
        return PredatorsSB3VecEnv(config=cfg, num_envs=args.num_envs, seed=seed, prey=prey)
    worlds = [len(w) for w in np.array_split(np.arange(args.num_envs), len(args.all_prey()))]
    parts, first = [], seed
    for j, (name, n) in enumerate(zip(args.all_prey(), worlds, strict=True)):
        prey = prey_policy if j == 0 and prey_policy is not None else name
        parts.append(PredatorsSB3VecEnv(config=cfg, num_envs=n, seed=first, prey=prey))
        first += n
    return MixedPreyVecEnv(parts)


def evaluate_all_prey(args: PredatorArgs, cfg: HuntingConfig, model: Any,
                      prey_policy: Any) -> dict[str, float]:
    """The periodic evaluation: ``evaluate_matchup`` against --prey (``prey_policy`` when it is
    a learned one) and, with --mix-prey, each of those too — then every metric is the mean over
    the prey (the pooled rate for the rates, equal episodes each), with each prey's own as
    ``<prey>_<metric>``, and ``episodes`` the total."""
    first = evaluate_matchup(cfg, args.eval_episodes, args.eval_seed, robot_policy=model,
                             prey_policy=prey_policy)
    if not args.mix_prey:
        return first
    each = {args.prey if prey_policy is None else "prey_policy": first}
    for name in args.mix_prey:
        each[name] = evaluate_matchup(cfg.replace(prey=name), args.eval_episodes, args.eval_seed,
                                      robot_policy=model)
    out = {key: float(np.mean([m[key] for m in each.values()])) for key in first}
    out["episodes"] = sum(m["episodes"] for m in each.values())
    out.update({f"{name}_{key}": v for name, m in each.items() for key, v in m.items()
                if key != "episodes"})
    return out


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
        return evaluate_all_prey(args, cfg, model, prey)

    return {"mode": "predators",
            **fit(args, env, run_dir, evaluate, predators_score, "predators")}


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_train_args(PredatorArgs, argv, "hunting-env train predators")
    out = train(args, {"command": ["hunting-env", "train", "predators", *(argv or [])]})
    from .report import print_run

    print_run(out, "predators")
    return 130 if out["timing"]["interrupted"] else 0
