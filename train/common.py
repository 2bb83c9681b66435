"""What every training script shares: arguments, run folders, evaluation callback, PPO/SAC setup.

- Arguments are dataclasses (CleanRL style): each field has a one-line docstring, and
  :func:`parse_args` turns the fields into an ``argparse`` parser (``--total-timesteps 1000``,
  ``--no-progress-bar``, ``--config scenario=random prey_speed=2.5``), so ``--help`` is the
  documentation and nothing beyond the standard library is needed.
- A run lives in ``runs/<name>/``: ``args.json`` (the arguments, the ``HuntingConfig`` as
  ``dataclasses.asdict``, library versions, the command line), TensorBoard logs under ``tb/``,
  ``last.zip`` (the final model), ``best.zip`` (the best model by the periodic evaluation) and
  ``evaluations.json`` (every periodic evaluation).
- :class:`HuntingEvalCallback` evaluates the model every ``eval_freq`` steps with the evaluation
  harness, logs enclosure rate and time to enclose, and keeps ``best.zip``.

Multi-core: the scripts train on the batched vector env (``hunting_env.vector``), which steps all
``num_envs`` worlds in one NumPy call in one process; on 2 cores that beats any process-parallel
scheme. With more cores, SB3's ``SubprocVecEnv`` runs several single Gymnasium envs in
subprocesses, e.g. for the prey::

    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv
    # "module:id" makes each subprocess import hunting_env (which registers the id) first
    venv = make_vec_env("hunting_env:hunting_env/PreyEscape-v1", n_envs=16, seed=0,
                        vec_env_cls=SubprocVecEnv)
    PPO("MlpPolicy", venv).learn(1_000_000)

(guard it with ``if __name__ == "__main__":`` in a script: the subprocesses re-import it).
Each subprocess then pays Python overhead per world, and the predators' Gymnasium env is a
joint-action team env, not the shared-parameter rows of ``PredatorsSB3VecEnv``; the batched env
stays the faster layout until the network, not the env, is the bottleneck (``timing.json`` in
each run folder gives the env's share of the wall time).
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import json
import math
import platform
import shutil
import textwrap
import time
import typing
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

try:
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnvWrapper
except ImportError:  # the [rllib] venv (train.rllib) has no SB3: the arguments, run folders and
    # evaluation below still import; only the SB3 callbacks and wrappers need it
    BaseCallback = VecEnvWrapper = object  # type: ignore[assignment,misc]

from hunting_env.core.config import HuntingConfig, make_config

ALGOS = ("ppo", "sac")
DEVICES = ("cpu", "cuda", "auto")
LR_SCHEDULES = ("constant", "linear")


# -- arguments -------------------------------------------------------------------------------
def field_docs(cls: type) -> dict[str, str]:
    """The one-line docstring under each dataclass field (the string literal after it), for
    ``cls`` and its dataclass bases."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        except (OSError, TypeError):  # no source (e.g. built in a REPL): no help text
            continue
        body = tree.body[0].body  # type: ignore[attr-defined]
        for node, nxt in zip(body, body[1:], strict=False):
            if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                    and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                    and isinstance(nxt.value.value, str)):
                docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _check(cond: bool, name: str, allowed: str, value: Any) -> None:
    if not cond:
        raise ValueError(f"--{name.replace('_', '-')}={value!r} is invalid: allowed {allowed}")


@dataclasses.dataclass
class TrainArgs:
    """Arguments every training script takes."""

    name: str = ""
    """Run name: the run folder is runs_dir/name (default: the script's default name)."""
    runs_dir: str = "runs"
    """Folder holding the run folders."""
    seed: int = 0
    """Seed of the envs, the evaluation episodes and torch (the whole run is reproducible)."""
    total_timesteps: int = 200_000
    """Training samples to collect (SB3 timesteps; one per env row per step)."""
    algo: str = "ppo"
    """Algorithm: 'ppo' (or 'sac' where the script allows it)."""
    num_envs: int = 16
    """Parallel worlds in the batched vector env (one process)."""
    n_steps: int = 256
    """PPO rollout length per env row (samples per update = n_steps × rows)."""
    batch_size: int = 512
    """Minibatch size (PPO and SAC)."""
    n_epochs: int = 5
    """PPO epochs per rollout."""
    learning_rate: float = 3e-4
    """Adam learning rate (at the start, see lr_schedule)."""
    lr_schedule: str = "constant"
    """'constant', or 'linear': decays to 0 at the end of total_timesteps (steadier final
    policy)."""
    gamma: float = 0.99
    """Discount factor per env step (dt = 0.1 s)."""
    gae_lambda: float = 0.95
    """PPO's GAE λ."""
    ent_coef: float = 0.0
    """PPO entropy bonus coefficient."""
    clip_range: float = 0.2
    """PPO clipping range."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer sizes of the policy and value networks."""
    eval_freq: int = 20_000
    """Evaluate every this many timesteps (0 = never; best.zip then is last.zip)."""
    eval_episodes: int = 32
    """Episodes per periodic evaluation (run as one batch)."""
    eval_seed: int = 10_000
    """Seed of the evaluation episodes (kept apart from the training seed)."""
    resume: str = ""
    """Continue from this checkpoint (.zip); the step count continues."""
    overwrite: bool = False
    """Allow writing into an existing run folder that was not resumed."""
    progress_bar: bool = True
    """Show a progress bar (SB3's rich bar if rich is installed, else a tqdm bar)."""
    tensorboard: bool = True
    """Write TensorBoard logs into runs_dir/name/tb."""
    torch_threads: int = 1
    """torch.set_num_threads (0 = leave torch's default)."""
    device: str = "cpu"
    """Torch device: 'cpu', 'cuda' or 'auto'."""
    verbose: int = 0
    """SB3 verbosity (0, 1 or 2)."""
    export: str = ""
    """Also copy the chosen model (best.zip if evaluated, else last.zip) to this path."""
    config: tuple[str, ...] = ()
    """HuntingConfig overrides as key=value, e.g. --config scenario=random prey_speed=2.5."""

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise ``ValueError`` naming the argument and what is allowed."""
        _check(isinstance(self.seed, int) and self.seed >= 0, "seed", "an integer >= 0",
               self.seed)
        for name in ("total_timesteps", "num_envs", "n_steps", "batch_size", "n_epochs",
                     "eval_episodes"):
            v = getattr(self, name)
            _check(isinstance(v, int) and v >= 1, name, "an integer >= 1", v)
        _check(isinstance(self.eval_freq, int) and self.eval_freq >= 0, "eval_freq",
               "an integer >= 0 (0 = no periodic evaluation)", self.eval_freq)
        _check(self.algo in self.allowed_algos(), "algo", f"one of {self.allowed_algos()}",
               self.algo)
        _check(self.device in DEVICES, "device", f"one of {DEVICES}", self.device)
        _check(self.lr_schedule in LR_SCHEDULES, "lr_schedule", f"one of {LR_SCHEDULES}",
               self.lr_schedule)
        _check(self.verbose in (0, 1, 2), "verbose", "0, 1 or 2", self.verbose)
        for name in ("learning_rate", "clip_range"):
            v = getattr(self, name)
            _check(isinstance(v, (int, float)) and math.isfinite(v) and v > 0, name,
                   "a finite number > 0", v)
        for name in ("gamma", "gae_lambda"):
            v = getattr(self, name)
            _check(isinstance(v, (int, float)) and 0 < v <= 1, name, "a number in (0, 1]", v)
        _check(isinstance(self.ent_coef, (int, float)) and self.ent_coef >= 0, "ent_coef",
               "a number >= 0", self.ent_coef)
        self.net_arch = tuple(self.net_arch)
        _check(len(self.net_arch) >= 1 and all(isinstance(h, int) and h >= 1
                                                for h in self.net_arch),
               "net_arch", "one or more layer sizes >= 1, e.g. --net-arch 64 64", self.net_arch)
        _check(isinstance(self.torch_threads, int) and self.torch_threads >= 0, "torch_threads",
               "an integer >= 0", self.torch_threads)
        if self.resume:
            _check(self.resume.endswith(".zip") and Path(self.resume).is_file(), "resume",
                   "an existing SB3 checkpoint .zip file", self.resume)
        _check(not self.name or ("/" not in self.name and self.name not in (".", "..")), "name",
               "a plain folder name without '/'", self.name)
        self.config = tuple(self.config)
        self.hunting_config()  # a bad override fails now, naming the key

    @classmethod
    def allowed_algos(cls) -> tuple[str, ...]:
        return ("ppo",)

    def default_name(self) -> str:
        return f"{self.algo}_seed{self.seed}"

    def base_config(self) -> HuntingConfig:
        """The script's default world before --config overrides."""
        return HuntingConfig()

    def hunting_config(self) -> HuntingConfig:
        """The world this run trains in: base_config() with the --config overrides."""
        overrides = parse_overrides(self.config)
        try:
            return make_config(self.base_config(), **overrides)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"--config {list(self.config)} is invalid: {exc}") from exc

    def run_dir(self) -> Path:
        return Path(self.runs_dir) / (self.name or self.default_name())


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """``["scenario=random", "prey_speed=2.5"]`` → ``{"scenario": "random", "prey_speed": 2.5}``
    (values are Python literals where they parse as one, strings otherwise)."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--config item {item!r} is invalid: allowed key=value, e.g. "
                             "scenario=random")
        key, raw = item.split("=", 1)
        try:
            value = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            value = raw
        out[key.strip()] = value
    return out


def build_parser(cls: type, prog: str, description: str) -> argparse.ArgumentParser:
    """An ``argparse`` parser with one option per field of dataclass ``cls`` (help = the
    field's docstring, default shown)."""
    parser = argparse.ArgumentParser(prog=prog, description=description,
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    docs = field_docs(cls)
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        flag = "--" + f.name.replace("_", "-")
        kw: dict[str, Any] = {"dest": f.name, "default": default, "help": docs.get(f.name, "")}
        if hint is bool:
            kw["action"] = argparse.BooleanOptionalAction
        elif typing.get_origin(hint) is tuple:
            (inner, *_rest) = typing.get_args(hint)
            kw.update(nargs="*", type=inner)
        else:
            kw["type"] = hint
        parser.add_argument(flag, **kw)
    return parser


def parse_args(cls: type, argv: Sequence[str] | None, prog: str, description: str) -> Any:
    """Instance of dataclass ``cls`` from command-line ``argv`` (validated)."""
    ns = build_parser(cls, prog, description).parse_args(list(argv or []))
    values = {k: (tuple(v) if isinstance(v, list) else v) for k, v in vars(ns).items()}
    return cls(**values)


# -- run folder ------------------------------------------------------------------------------
def versions() -> dict[str, str]:
    """Versions of the libraries a run depends on (those installed: SB3 runs have no Ray,
    RLlib runs no SB3)."""
    from contextlib import suppress
    from importlib import metadata

    import hunting_env

    out = {"python": platform.python_version(), "numpy": np.__version__}
    for key, dist in (("torch", "torch"), ("stable_baselines3", "stable-baselines3"),
                      ("ray", "ray"), ("gymnasium", "gymnasium"), ("pettingzoo", "pettingzoo")):
        with suppress(metadata.PackageNotFoundError):
            out[key] = metadata.version(dist)
    out["hunting_env"] = hunting_env.__version__
    return out


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)  # JSON has no inf / nan
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    return obj


def write_json(path: Path, data: Any) -> None:
    path.write_text(json.dumps(_jsonable(data), indent=2) + "\n")


def prepare_run_dir(args: TrainArgs, script: str, extra: dict[str, Any] | None = None) -> Path:
    """Create ``runs_dir/name`` and write ``args.json`` into it.

    An existing run folder is refused unless the run resumes or ``--overwrite`` is given, so a
    second run never silently mixes its logs and checkpoints with the first's.
    """
    run_dir = args.run_dir()
    if (run_dir / "args.json").exists() and not (args.resume or args.overwrite):
        raise FileExistsError(
            f"run folder {run_dir} already holds a run: pass --name NEW_NAME, --overwrite, or "
            f"--resume {run_dir / 'last.zip'}")
    run_dir.mkdir(parents=True, exist_ok=True)
    record = {
        "script": script,
        "args": dataclasses.asdict(args),
        "config": dataclasses.asdict(args.hunting_config()),
        "versions": versions(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    if extra:
        record.update(extra)
    if args.resume and (run_dir / "args.json").exists():
        # keep the first segment's record; append this one
        previous = json.loads((run_dir / "args.json").read_text())
        record["previous_segments"] = [*previous.pop("previous_segments", []), previous]
    write_json(run_dir / "args.json", record)
    return run_dir


def set_torch_threads(n: int) -> None:
    import torch

    if n > 0:
        torch.set_num_threads(n)


# -- evaluation ------------------------------------------------------------------------------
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
    (any robot–prey contact), ``collisions`` (robot–robot contact onsets per episode) and
    ``episodes``.
    """
    from baselines.evaluate import run_episodes, summarize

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
    """Higher is better for the robots: more enclosures, then a shorter (censored) time, then
    fewer robot–robot collisions (the tie-break while nothing is enclosed yet)."""
    return (metrics["enclosure_rate"], -metrics["censored_time_to_enclose"],
            -metrics["collisions"])


class HuntingEvalCallback(BaseCallback):
    """Every ``eval_freq`` timesteps: evaluate the model with ``evaluate(model) -> metrics``,
    log ``eval/<metric>`` to TensorBoard, append to ``evaluations.json`` and save ``best.zip``
    whenever ``score(metrics)`` beats the best so far. Also evaluates once at the end of
    training, so the final model always competes for best.zip."""

    def __init__(self, evaluate: Callable[[Any], dict[str, float]],
                 score: Callable[[dict[str, float]], tuple[float, ...]], eval_freq: int,
                 run_dir: Path, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.evaluate_fn, self.score_fn = evaluate, score
        self.eval_freq, self.run_dir = eval_freq, Path(run_dir)
        self.eval_seconds = 0.0
        self.history: list[dict[str, Any]] = []
        self.best: tuple[float, ...] | None = None
        self._last_eval = 0
        path = self.run_dir / "evaluations.json"
        if path.exists():  # resuming: the best so far stays the one to beat
            self.history = json.loads(path.read_text())
            scores = [tuple(h["score"]) for h in self.history]
            self.best = max(scores) if scores else None

    def _on_training_start(self) -> None:
        self._last_eval = self.num_timesteps

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.num_timesteps - self._last_eval >= self.eval_freq:
            self._last_eval = self.num_timesteps
            self.run_evaluation()
        return True

    def _on_training_end(self) -> None:
        if not self.history or self.history[-1]["timesteps"] != self.num_timesteps:
            self.run_evaluation()

    def run_evaluation(self) -> dict[str, float]:
        t0 = time.perf_counter()
        metrics = self.evaluate_fn(self.model)
        score = tuple(float(s) for s in self.score_fn(metrics))
        for key, value in metrics.items():
            self.logger.record(f"eval/{key}", value)
        seconds = time.perf_counter() - t0
        self.eval_seconds += seconds
        self.logger.record("eval/seconds", seconds)
        improved = self.best is None or score > self.best
        if improved:
            self.best = score
            self.model.save(self.run_dir / "best.zip")
        self.history.append({"timesteps": int(self.num_timesteps), **metrics,
                             "score": list(score), "best": improved})
        write_json(self.run_dir / "evaluations.json", self.history)
        if self.verbose:
            print(f"[eval] t={self.num_timesteps} {metrics} {'(best)' if improved else ''}")
        return metrics


class TqdmProgress(BaseCallback):
    """A plain tqdm progress bar (SB3's own bar needs rich, an optional extra)."""

    def __init__(self, total: int) -> None:
        super().__init__()
        self.total = total

    def _on_training_start(self) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=self.total, unit="step", dynamic_ncols=True)
        self.bar.update(0)

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


class TimedVecEnv(VecEnvWrapper):
    """Pass-through VecEnv wrapper that adds up the wall time spent in the env's
    ``step_wait`` (s), to tell env time from network time."""

    def __init__(self, venv: Any) -> None:
        super().__init__(venv)
        self.seconds = 0.0

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> Any:
        t0 = time.perf_counter()
        out = self.venv.step_wait()
        self.seconds += time.perf_counter() - t0
        return out


def has_rich() -> bool:
    try:
        import rich  # noqa: F401
        import tqdm.rich  # noqa: F401
    except ImportError:
        return False
    return True


# -- models ----------------------------------------------------------------------------------
def make_model(args: TrainArgs, env: Any, run_dir: Path) -> Any:
    """A fresh PPO/SAC model for ``env`` from ``args``, or the ``--resume`` checkpoint loaded
    onto ``env`` (its hyper-parameters kept, its step count continued)."""
    from stable_baselines3 import PPO, SAC

    set_torch_threads(args.torch_threads)
    tb = str(run_dir / "tb") if args.tensorboard else None
    cls = {"ppo": PPO, "sac": SAC}[args.algo]
    if args.resume:
        model = cls.load(args.resume, env=env, device=args.device, tensorboard_log=tb)
        model.set_random_seed(args.seed)
        return model
    policy_kwargs = {"net_arch": list(args.net_arch)}
    lr: Any = args.learning_rate
    if args.lr_schedule == "linear":
        from stable_baselines3.common.utils import LinearSchedule

        # SB3 calls it with progress_remaining: 1 at the start of learn(), 0 at the end
        lr = LinearSchedule(args.learning_rate, 0.0, 1.0)
    if args.algo == "ppo":
        # n_steps × rows per update must split into minibatches: clamp batch_size so tiny
        # smoke runs (few rows, few steps) stay valid.
        rollout = args.n_steps * env.num_envs
        return PPO("MlpPolicy", env, n_steps=args.n_steps,
                   batch_size=min(args.batch_size, rollout), n_epochs=args.n_epochs,
                   learning_rate=lr, gamma=args.gamma,
                   gae_lambda=args.gae_lambda, ent_coef=args.ent_coef,
                   clip_range=args.clip_range, policy_kwargs=policy_kwargs,
                   tensorboard_log=tb, seed=args.seed, device=args.device,
                   verbose=args.verbose)
    return SAC("MlpPolicy", env, batch_size=args.batch_size, learning_rate=lr,
               gamma=args.gamma, policy_kwargs=policy_kwargs, tensorboard_log=tb,
               seed=args.seed, device=args.device, verbose=args.verbose,
               learning_starts=min(1000, args.total_timesteps // 2), train_freq=1,
               gradient_steps=1)


def learn(model: Any, args: TrainArgs, run_dir: Path, callbacks: list[Any],
          tb_name: str) -> dict[str, Any]:
    """Train ``model`` for ``args.total_timesteps`` more steps, save ``last.zip`` (and the
    export), and return timing figures (steps/s, env share)."""
    progress = False
    if args.progress_bar:
        if has_rich():
            progress = True
        else:
            callbacks = [*callbacks, TqdmProgress(args.total_timesteps)]
    start_steps = model.num_timesteps
    env = model.get_env()
    env_before = env.seconds if isinstance(env, TimedVecEnv) else None
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.total_timesteps, callback=callbacks,
                progress_bar=progress, tb_log_name=tb_name,
                reset_num_timesteps=not args.resume)
    wall = time.perf_counter() - t0
    model.save(run_dir / "last.zip")
    eval_seconds = sum(getattr(c, "eval_seconds", 0.0) for c in callbacks)
    steps = model.num_timesteps - start_steps
    timing = {"timesteps": int(model.num_timesteps), "segment_timesteps": int(steps),
              "wall_seconds": wall, "steps_per_second": steps / max(wall, 1e-9),
              "eval_seconds": eval_seconds}
    if env_before is not None:
        timing["env_step_seconds"] = env.seconds - env_before
        timing["env_share"] = timing["env_step_seconds"] / max(wall, 1e-9)
    chosen = run_dir / ("best.zip" if (run_dir / "best.zip").exists() else "last.zip")
    if args.export:
        Path(args.export).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(chosen, args.export)
    write_json(run_dir / "timing.json", timing)
    return timing
