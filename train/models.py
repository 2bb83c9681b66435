"""Model set-up and the training loop shared by the trainers: a fresh, initialised or resumed
PPO/SAC model, ``learn`` up to the run's target total with Ctrl-C handling, and saved models
loaded as predictors."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hunting_env import outfiles

from .args import TrainArgs
from .callbacks import HuntingEvalCallback, Interrupt, RichProgress, TimedVecEnv
from .runs import BEST, LAST, TIMING, resolve_resume, save_model, write_json


def set_torch_threads(n: int) -> None:
    import torch

    if n > 0:
        torch.set_num_threads(n)


def load_policy(path: str, device: str = "cpu", trust: bool = False) -> Any:
    """A saved SB3 model (the algorithm chosen by its policy class) as a predictor, loaded
    without running code from the file (``hunting_env.policies.safe_load``) unless ``trust``;
    a ``.npz`` of the code-free format (``hunting_env.policies.sb3_npz``) holds none."""
    from hunting_env.policies import safe_load

    return safe_load.load_sb3(path, device=device, trust=trust)


def make_model(args: TrainArgs, env: Any, run_dir: Path) -> Any:
    """The model a run trains: the ``--resume`` checkpoint loaded onto ``env`` (its
    hyper-parameters kept, its step count continued), or a fresh PPO/SAC model from ``args``
    (its features extractor from ``args.features_kwargs()``: SB3's flat one by default), with
    the ``--init`` model's weights when given."""
    from stable_baselines3 import PPO, SAC

    set_torch_threads(args.torch_threads)
    tb = str(run_dir / "tb") if args.tensorboard else None
    cls = {"ppo": PPO, "sac": SAC}[args.algo]
    if args.resume:
        _, checkpoint = resolve_resume(args.resume)
        from hunting_env.policies import safe_load

        # without unpickling (unless --trust-pickle): the rollout state (last observations,
        # episode buffers) is not restored, so the resumed segment starts from env.reset()
        model = safe_load.load_sb3(checkpoint, env=env, device=args.device,
                                   trust=args.trust_pickle, algorithm=cls.__name__,
                                   training=True, tensorboard_log=tb)
        model.set_random_seed(args.seed + model.num_timesteps)
        return model
    policy_kwargs: dict[str, Any] = {"net_arch": list(args.net_arch), **args.features_kwargs()}
    lr: Any = args.learning_rate
    if args.lr_schedule == "linear":
        from stable_baselines3.common.utils import LinearSchedule

        # SB3 calls it with progress_remaining: 1 at the start of learn(), 0 at the end
        lr = LinearSchedule(args.learning_rate, 0.0, 1.0)
    if args.algo == "ppo":
        policy_kwargs["log_std_init"] = args.log_std_init
        # n_steps × rows per update must split into minibatches: clamp batch_size so tiny
        # smoke runs (few rows, few steps) stay valid.
        rollout = args.n_steps * env.num_envs
        model = PPO("MlpPolicy", env, n_steps=args.n_steps,
                    batch_size=min(args.batch_size, rollout), n_epochs=args.n_epochs,
                    learning_rate=lr, gamma=args.gamma, gae_lambda=args.gae_lambda,
                    ent_coef=args.ent_coef, clip_range=args.clip_range,
                    policy_kwargs=policy_kwargs, tensorboard_log=tb, seed=args.seed,
                    device=args.device, verbose=args.verbose)
    else:
        model = SAC("MlpPolicy", env, batch_size=args.batch_size, learning_rate=lr,
                    gamma=args.gamma, policy_kwargs=policy_kwargs, tensorboard_log=tb,
                    seed=args.seed, device=args.device, verbose=args.verbose,
                    learning_starts=min(1000, args.total_timesteps // 2), train_freq=1,
                    gradient_steps=1)
    for key, value in args.model_attributes().items():
        setattr(model, key, value)
    if args.init:
        try:
            if args.init.endswith(".npz"):  # the weights only: the optimizer starts fresh
                from hunting_env.policies import sb3_npz

                sb3_npz.load_weights(model, args.init)
            else:
                model.set_parameters(args.init, exact_match=True, device=args.device)
        except (RuntimeError, KeyError, ValueError) as exc:
            features = getattr(args, "features", None)
            same = f"--features {features}, " if features else ""
            raise ValueError(f"--init={args.init!r} is invalid: its weights do not fit this "
                             f"{args.algo} model (--net-arch {' '.join(map(str, args.net_arch))}"
                             f", {same}the same observations and actions): {exc}") from None
    return model


def export(run_dir: Path, path: str, side: str, device: str = "cpu") -> Path:
    """Write the run's chosen model (``best.zip`` when it was evaluated, else ``last.zip``) to
    ``path``: an ``.npz`` in the code-free format (``hunting_env.policies.sb3_npz``: weights,
    spaces and settings, no optimizer state, no pickle), a ``.zip`` as a copy."""
    chosen = run_dir / (BEST if (run_dir / BEST).exists() else LAST)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    if not path.endswith(".npz"):
        return outfiles.copy_file(chosen, path)
    from hunting_env.policies import safe_load, sb3_npz

    model = safe_load.load_sb3(chosen, device=device)  # the file this run just wrote
    return sb3_npz.export_sb3(model, path, side or "robot",
                              {"run": run_dir.name, "checkpoint": chosen.name})


def planned_end(model: Any, target: int) -> int:
    """The step count ``model.learn`` will reach when told to go on to ``target``: PPO collects
    whole rollouts (n_steps × rows), SAC one step of every row at a time."""
    start = model.num_timesteps
    if hasattr(model, "n_steps"):
        per = model.n_steps * model.n_envs
    else:
        freq = model.train_freq
        per = freq.frequency * model.n_envs if freq.unit.value == "step" else 1
    return start + math.ceil(max(target - start, 0) / per) * per


def learn(model: Any, args: TrainArgs, run_dir: Path, callbacks: list[Any], tb_name: str,
          interrupt: Interrupt) -> dict[str, Any]:
    """Train ``model`` until its step count reaches ``args.total_timesteps`` (or Ctrl-C), save
    ``last.zip`` (and the ``--export``, if the run finished: :func:`export`) and
    ``timing.json``; returns the timing figures (steps/s, the env's share of the wall time,
    ``interrupted``)."""
    start = model.num_timesteps
    end = planned_end(model, args.total_timesteps)
    callbacks = [*callbacks, interrupt]
    if args.progress_bar:
        callbacks.append(RichProgress(end, tb_name))
    env = model.get_env()
    env_before = env.seconds if isinstance(env, TimedVecEnv) else None
    with interrupt.installed():
        t0 = time.perf_counter()
        model.learn(total_timesteps=args.total_timesteps - start, callback=callbacks,
                    progress_bar=False, tb_log_name=tb_name, reset_num_timesteps=start == 0)
        wall = time.perf_counter() - t0
        if interrupt.requested:  # the rollout cut short was never learned from: not counted
            model.num_timesteps = interrupt.learned_timesteps
        save_model(model, run_dir / LAST)
        steps = model.num_timesteps - start
        timing = {"timesteps": int(model.num_timesteps), "target_timesteps": args.total_timesteps,
                  "planned_timesteps": end, "segment_timesteps": int(steps),
                  "interrupted": interrupt.requested, "wall_seconds": wall,
                  "steps_per_second": steps / max(wall, 1e-9),
                  "eval_seconds": sum(getattr(c, "eval_seconds", 0.0) for c in callbacks)}
        if env_before is not None:
            timing["env_step_seconds"] = env.seconds - env_before
            timing["env_share"] = timing["env_step_seconds"] / max(wall, 1e-9)
        if args.export and not interrupt.requested:
            export(run_dir, args.export, type(args).learner_side, args.device)
        write_json(run_dir / TIMING, timing)
    return timing


def fit(args: TrainArgs, env: Any, run_dir: Path, evaluate: Callable[[Any], dict[str, float]],
        score: Callable[[dict[str, float]], tuple[float, ...]], tb_name: str) -> dict[str, Any]:
    """The whole training of one run on ``env`` (wrapped in :class:`TimedVecEnv` here): the
    model, the periodic evaluation ``evaluate``/``score`` and :func:`learn`. Returns the run
    folder, the timing, the last evaluation and the best one."""
    model = make_model(args, TimedVecEnv(env), run_dir)
    interrupt = Interrupt()
    evals = HuntingEvalCallback(evaluate, score, args.eval_freq, run_dir, interrupt,
                                args.verbose)
    timing = learn(model, args, run_dir, [evals], tb_name, interrupt)
    best = [h for h in evals.history if h["best"]]
    return {"run_dir": str(run_dir), "timing": timing,
            "evaluation": evals.history[-1] if evals.history else None,
            "best": best[-1] if best else None}


__all__ = ["export", "fit", "learn", "load_policy", "make_model", "planned_end",
           "set_torch_threads"]
