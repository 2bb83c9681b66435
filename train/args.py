"""Training arguments: documented dataclasses that ``tyro`` turns into the command line.

Each field has a one-line docstring (CleanRL style) that ``tyro`` shows in ``--help`` with its
type and default; ``Literal`` fields list their choices. ``--config key=value ...`` sets
``HuntingConfig`` fields (values are Python literals where they parse as one), and may be
repeated: ``--config a=1 --config b=2`` is ``--config a=1 b=2``.

The arguments are validated in ``__post_init__``, whether they come from the command line or
from code, and a bad one raises ``ValueError`` naming the option and what is allowed. A
``--config`` key that the trainer would ignore (``prey=`` for the prey trainer, whose prey is the
policy being trained) or that another option owns (``scenario=``: ``--scenario``) is an error
too: :meth:`TrainArgs.ignored_config` lists them.

``--resume RUN`` takes every argument from ``RUN/args.json``; options given with it override the
recorded ones only where a resumed run can honour them (:data:`RESUME_MAY_CHANGE`).

Nothing here imports Stable-Baselines3 (``train.rllib`` shares it in a venv without SB3).
"""

from __future__ import annotations

import ast
import dataclasses
import difflib
import math
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar, Literal, TypeVar

from hunting_env.core.config import PREY_MODELS, GuidanceParams, HuntingConfig, make_config

Device = Literal["cpu", "cuda", "auto"]
LrSchedule = Literal["constant", "linear"]
DEVICES: tuple[str, ...] = typing.get_args(Device)
LR_SCHEDULES: tuple[str, ...] = typing.get_args(LrSchedule)
ALGOS = ("ppo", "sac")

RESUME_MAY_CHANGE = frozenset({"resume", "total_timesteps", "progress_bar", "tensorboard",
                               "torch_threads", "device", "verbose", "export", "trust_pickle"})
"""Arguments a ``--resume`` may change; every other one must match the resumed run (the model
and its optimiser come from the checkpoint, so a new learning rate, say, would be ignored)."""

PREY_MODEL_FIELDS: dict[str, tuple[str, ...]] = {
    "sinusoid": ("sinusoid_amplitude", "sinusoid_frequency"),
    "turn": ("turn_rate",),
    "apollonius": ("apollonius_headings",),
}
"""The ``HuntingConfig`` fields only one scripted prey model reads."""

CONTROLLER_ONLY_FIELDS = tuple(f.name for f in dataclasses.fields(GuidanceParams)
                               if f.name != "obstacle_range")
"""Controller fields only the paper's robots read (the scripted prey reads obstacle_range)."""

CONFIG_KEYS = frozenset(f.name for cls in (HuntingConfig, GuidanceParams)
                        for f in dataclasses.fields(cls)) - {"controller"}
"""The keys --config takes: the fields of HuntingConfig and (at top level) GuidanceParams."""

ROBOT_REWARD_FIELDS = ("reward_progress", "reward_formation", "reward_collision",
                       "reward_obstacle")
"""Reward weights of robot terms only (the prey's reward uses reward_time, _enclose, _capture)."""


def check(cond: bool, name: str, allowed: str, value: Any) -> None:
    """Raise ``ValueError`` ``--NAME=VALUE is invalid: allowed ALLOWED`` unless ``cond``."""
    if not cond:
        raise ValueError(f"--{name.replace('_', '-')}={value!r} is invalid: allowed {allowed}")


_check = check  # the name train.rllib imports


def shipped(spec: str, side: str) -> str:
    """``spec`` as a file path: the shipped policy it names (``residual``, ``prey_ppo``, …:
    ``hunting_env.policies``) for ``side`` ('robot' or 'prey'), else ``spec`` unchanged."""
    from hunting_env import policies

    if not spec or Path(spec).exists():
        return spec
    full = policies.name(spec, side)
    return str(policies.path(full)) if full else spec


POLICY_SUFFIXES = (".zip", ".npz")
"""Suffixes of the SB3 model files the trainers take: a ``.zip`` (loaded without unpickling
unless ``--trust-pickle``) or an ``.npz`` of the code-free format
(``hunting_env.policies.sb3_npz``, the shipped policies')."""


def is_policy_file(spec: str) -> bool:
    """Whether ``spec`` is an existing SB3 model file (:data:`POLICY_SUFFIXES`)."""
    return spec.endswith(POLICY_SUFFIXES) and Path(spec).is_file()


def saved_robot_action(path: str) -> str:
    """The ``robot_action`` a robot policy file was trained with (``direct`` when it says
    none), read from its JSON without loading it (``safe_load.saved_attributes``)."""
    from hunting_env.policies.safe_load import saved_attributes

    return str(saved_attributes(path).get("robot_action", "direct"))


def ignored_by_prey_model(prey: str) -> dict[str, str]:
    """{field: why} for the prey-model fields that the scripted prey ``prey`` does not read
    (all of them when ``prey`` is a learned policy)."""
    return {f: f"the {prey!r} prey does not read it" for model, names in PREY_MODEL_FIELDS.items()
            if model != prey for f in names}


@dataclasses.dataclass
class TrainArgs:
    """Arguments every training script takes."""

    resume_may_change: ClassVar[frozenset[str]] = RESUME_MAY_CHANGE
    learner_side: ClassVar[str] = ""
    """'robot' or 'prey': whose shipped policy a name given to --init means."""
    """Arguments a ``--resume`` may change (the others must match the resumed run)."""

    name: str = ""
    """Run name: the run folder is runs_dir/name (default: the script's default name)."""
    runs_dir: str = "runs"
    """Folder holding the run folders."""
    seed: int = 0
    """Seed of the envs and torch (the evaluation episodes use --eval-seed)."""
    total_timesteps: int = 200_000
    """Target total of training samples of the run (--resume trains on up to it)."""
    algo: str = "ppo"
    """Algorithm."""
    num_envs: int = 16
    """Parallel worlds in the batched vector env (one process)."""
    n_steps: int = 256
    """PPO rollout length per env row (samples per update = n_steps × rows)."""
    batch_size: int = 512
    """Minibatch size (PPO and SAC)."""
    n_epochs: int = 5
    """PPO epochs per rollout."""
    learning_rate: float = 3e-4
    """Adam learning rate (at the start, see --lr-schedule)."""
    lr_schedule: LrSchedule = "constant"
    """'linear' decays the learning rate to 0 at --total-timesteps."""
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
    log_std_init: float = 0.0
    """PPO's initial log standard deviation of the Gaussian actions."""
    eval_freq: int = 20_000
    """Evaluate every this many timesteps (0 = only at the end)."""
    eval_episodes: int = 32
    """Episodes per periodic evaluation (run as one batch)."""
    eval_seed: int = 10_000
    """Seed of the evaluation episodes (kept apart from the training seed)."""
    resume: str = ""
    """Continue this run folder (or its last.zip / best.zip) up to --total-timesteps."""
    init: str = ""
    # an .npz is the code-free format (hunting_env.policies.sb3_npz): weights, spaces and
    # settings, no optimizer state (a run started from one starts Adam afresh), no pickle
    """Start a new run from this model's weights (.zip or .npz, same --net-arch); steps from 0."""
    trust_pickle: bool = False
    # default: .zip models (--resume, opponents) load without unpickling anything, and one that
    # needs a pickle is refused (hunting_env.policies.safe_load); an .npz holds no pickle
    """Load .zip models with their pickles, as SB3 does: code in them runs (trusted files only)."""
    overwrite: bool = False
    """Allow writing into an existing run folder that was not resumed."""
    progress_bar: bool = True
    """Show a progress bar (rich), ending at the step count the run will reach."""
    tensorboard: bool = True
    """Write TensorBoard logs into runs_dir/name/tb."""
    torch_threads: int = 1
    """torch.set_num_threads (0 = leave torch's default)."""
    device: Device = "cpu"
    """Torch device."""
    verbose: Literal[0, 1, 2] = 0
    """SB3 verbosity."""
    export: str = ""
    # PATH.npz: the code-free format (hunting_env.policies.sb3_npz, what the shipped policies
    # are); PATH.zip: a copy of SB3's file (with the optimizer state; it holds pickles)
    """Also write the chosen model (best.zip if evaluated, else last.zip): PATH.npz or PATH.zip."""
    config: tuple[str, ...] = ()
    """HuntingConfig overrides key=value, e.g. --config n_obstacles=3 prey_speed=2.5."""

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise ``ValueError`` naming the argument and what is allowed."""
        check(isinstance(self.seed, int) and self.seed >= 0, "seed", "an integer >= 0",
              self.seed)
        for name in ("total_timesteps", "num_envs", "n_steps", "batch_size", "n_epochs",
                     "eval_episodes"):
            v = getattr(self, name)
            check(isinstance(v, int) and v >= 1, name, "an integer >= 1", v)
        check(isinstance(self.eval_freq, int) and self.eval_freq >= 0, "eval_freq",
              "an integer >= 0 (0 = only at the end)", self.eval_freq)
        check(self.algo in self.allowed_algos(), "algo", f"one of {self.allowed_algos()}",
              self.algo)
        check(self.device in DEVICES, "device", f"one of {DEVICES}", self.device)
        check(self.lr_schedule in LR_SCHEDULES, "lr_schedule", f"one of {LR_SCHEDULES}",
              self.lr_schedule)
        check(self.verbose in (0, 1, 2), "verbose", "0, 1 or 2", self.verbose)
        for name in ("learning_rate", "clip_range"):
            v = getattr(self, name)
            check(isinstance(v, (int, float)) and math.isfinite(v) and v > 0, name,
                  "a finite number > 0", v)
        for name in ("gamma", "gae_lambda"):
            v = getattr(self, name)
            check(isinstance(v, (int, float)) and 0 < v <= 1, name, "a number in (0, 1]", v)
        check(isinstance(self.ent_coef, (int, float)) and math.isfinite(self.ent_coef)
              and self.ent_coef >= 0, "ent_coef", "a finite number >= 0", self.ent_coef)
        check(isinstance(self.log_std_init, (int, float)) and -20 <= self.log_std_init <= 2,
              "log_std_init", "a number in [-20, 2]", self.log_std_init)
        self.net_arch = tuple(self.net_arch)
        check(len(self.net_arch) >= 1 and all(isinstance(h, int) and h >= 1
                                              for h in self.net_arch),
              "net_arch", "one or more layer sizes >= 1, e.g. --net-arch 64 64", self.net_arch)
        check(isinstance(self.torch_threads, int) and self.torch_threads >= 0, "torch_threads",
              "an integer >= 0", self.torch_threads)
        if self.init and not self.resume:  # a resumed run has its model (and keeps its record)
            self.init = shipped(self.init, self.learner_side) if self.learner_side else self.init
            check(is_policy_file(self.init), "init", "an existing SB3 model (.zip, or a "
                  "code-free .npz: hunting_env.policies.sb3_npz)", self.init)
            self._check_init_robot_action()
        check(not self.export or self.export.endswith(POLICY_SUFFIXES), "export",
              "empty, a PATH.npz (the code-free format) or a PATH.zip (SB3's, with the "
              "optimizer state)", self.export)
        if self.resume:
            self.validate_resume()
        check(not self.name or ("/" not in self.name and self.name not in (".", "..")), "name",
              "a plain folder name without '/'", self.name)
        self.config = tuple(self.config)
        self.hunting_config()  # a bad or ignored override fails now, naming the key

    def _check_init_robot_action(self) -> None:
        """The ``--init`` model's saved ``robot_action`` must mean what this run's does: a
        residual policy's weights under direct or shielded actions (or the reverse) start from
        actions that meant something else; direct and shielded ones mean the same command.
        Read from the model's JSON, nothing unpickled; an ``.npz`` says its side and algorithm
        too, which must be this run's."""
        if self.init.endswith(".npz"):
            from hunting_env.policies import sb3_npz

            meta = sb3_npz.read_meta(self.init)
            if self.learner_side:
                check(meta["side"] == self.learner_side, "init", f"a {self.learner_side} "
                      f"policy (that one reads {meta['side']} observations)", self.init)
            check(meta["algorithm"].lower() == self.algo, "init", f"a {self.algo.upper()} "
                  f"model, as --algo (that one is {meta['algorithm']})", self.init)
        want = self.model_attributes().get("robot_action")
        if want is None:
            return
        saved = saved_robot_action(self.init)
        # direct and shielded actions mean the same command (the desired velocity; shielded
        # only filters it), so either starts the other; a residual means a correction
        meaning = {"shielded": "direct"}
        check(meaning.get(saved, saved) == meaning.get(want, want), "init",
              f"a model trained with --robot-action {want}, this run's (that one was trained "
              f"with --robot-action {saved}: pass --robot-action {saved})", self.init)

    @classmethod
    def allowed_algos(cls) -> tuple[str, ...]:
        return ("ppo",)

    def default_name(self) -> str:
        return f"{self.algo}_seed{self.seed}"

    def base_config(self) -> HuntingConfig:
        """The script's default world before --config overrides."""
        return HuntingConfig()

    def ignored_config(self) -> dict[str, str]:
        """{HuntingConfig key: why} for the --config keys this run would ignore or that an
        option of its own sets; giving one is an error."""
        return {"scenario": "set it with --scenario"}

    def hunting_config(self) -> HuntingConfig:
        """The world this run trains in: base_config() with the --config overrides."""
        overrides = parse_overrides(self.config)
        ignored = self.ignored_config()
        for key in overrides:
            if key in ignored:
                raise ValueError(f"--config {key}=... is not allowed here: {ignored[key]}")
            if key not in CONFIG_KEYS:
                close = difflib.get_close_matches(key, sorted(CONFIG_KEYS), n=3)
                hint = f"did you mean {' or '.join(close)}?" if close else (
                    "see the fields of HuntingConfig and GuidanceParams (hunting_env.core.config)")
                raise ValueError(f"--config {key}=... is invalid: no such setting; {hint}")
        try:
            return make_config(self.base_config(), **overrides)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"--config {' '.join(self.config)} is invalid: {exc}") from exc

    @classmethod
    def resumed_run(cls, spec: str) -> Path:
        """The run folder ``--resume spec`` continues (``ValueError`` if it is none)."""
        from .runs import resolve_resume

        return resolve_resume(spec)[0]

    def validate_resume(self) -> None:
        """The resumed checkpoint exists and has not reached --total-timesteps yet."""
        done = self.start_timesteps()
        check(self.total_timesteps > done, "total_timesteps", f"more than the {done} steps the "
              "resumed run has done (it is the run's target total)", self.total_timesteps)

    def model_attributes(self) -> dict[str, Any]:
        """Attributes saved with the model (SB3 keeps them in the .zip), which tell how to run
        it: a predator policy's ``robot_action``."""
        return {}

    def features_kwargs(self) -> dict[str, Any]:
        """SB3 ``policy_kwargs`` entries that choose the policy's features extractor
        (``features_extractor_class`` and its kwargs); empty: SB3's default (flat) one."""
        return {}

    def run_dir(self) -> Path:
        """The resumed run's folder, else runs_dir/name."""
        if self.resume:
            return self.resumed_run(self.resume)
        return Path(self.runs_dir) / (self.name or self.default_name())

    def start_timesteps(self) -> int:
        """The step count training starts from: the resumed checkpoint's, else 0."""
        if not self.resume:
            return 0
        from .runs import checkpoint_timesteps, resolve_resume

        return checkpoint_timesteps(resolve_resume(self.resume)[1])

    def env_seed(self) -> int:
        """Seed of the training envs: --seed plus the steps already done, so that a resumed
        segment does not replay the first segment's episodes."""
        return self.seed + self.start_timesteps()


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """``["scenario=random", "prey_speed=2.5"]`` → ``{"scenario": "random", "prey_speed": 2.5}``
    (values are Python literals where they parse as one, strings otherwise)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--config item {item!r} is invalid: allowed key=value, e.g. "
                             "n_obstacles=3")
        try:
            value = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            value = raw
        if key.strip() in out:
            raise ValueError(f"--config {key.strip()} is given twice")
        out[key.strip()] = value
    return out


def merge_repeated(argv: Sequence[str], flag: str = "--config") -> list[str]:
    """``argv`` with every ``flag`` occurrence's values gathered behind one final ``flag``
    (a list option parsed with ``nargs='*'`` would otherwise keep only the last occurrence)."""
    rest: list[str] = []
    values: list[str] = []
    seen = False
    i = 0
    while i < len(argv):
        token = argv[i]
        if token == flag or token.startswith(flag + "="):
            seen = True
            if token != flag:
                values.append(token.split("=", 1)[1])
            i += 1
            while i < len(argv) and not argv[i].startswith("--"):
                values.append(argv[i])
                i += 1
            continue
        rest.append(token)
        i += 1
    return [*rest, flag, *values] if seen else rest


T = TypeVar("T")


def parse_args(cls: type[T], argv: Sequence[str] | None, prog: str,
               description: str | None = None, default: T | None = None) -> T:
    """Instance of dataclass ``cls`` from command-line ``argv`` (validated), with ``default``'s
    values as the defaults when given. A bad argument prints tyro's message (no traceback)
    and exits with status 2."""
    import tyro

    args = merge_repeated(list(argv or []))
    kwargs: dict[str, Any] = {} if default is None else {"default": default}
    return tyro.cli(cls, args=args, prog=prog, description=description or cls.__doc__,
                    **kwargs)


def help_text(cls: type, prog: str, description: str | None = None) -> str:
    """The ``--help`` text of dataclass ``cls`` (what :func:`parse_args` prints)."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.suppress(SystemExit):
        parse_args(cls, ["--help"], prog, description)
    return buf.getvalue()


A = TypeVar("A", bound=TrainArgs)


def parse_train_args(cls: type[A], argv: Sequence[str] | None, prog: str) -> A:
    """:func:`parse_args` for a trainer; with ``--resume RUN`` the defaults are the arguments
    recorded in ``RUN/args.json``, and the options given may change only
    :data:`RESUME_MAY_CHANGE` (a clear ``ValueError`` otherwise)."""
    resume = _option_value(list(argv or []), "--resume")
    if not resume:
        return parse_args(cls, argv, prog)
    run_dir = cls.resumed_run(resume)
    recorded = recorded_args(cls, run_dir, resume)
    final = parse_args(cls, argv, prog, default=recorded)
    check_resume(recorded, final)
    return final


def _option_value(argv: list[str], flag: str) -> str:
    """The value of ``flag`` in ``argv`` (``flag VALUE`` or ``flag=VALUE``; the last one wins,
    as in argparse), or ''."""
    value = ""
    for i, token in enumerate(argv):
        if token == flag and i + 1 < len(argv):
            value = argv[i + 1]
        elif token.startswith(flag + "="):
            value = token.split("=", 1)[1]
    return value


def recorded_args(cls: type[A], run_dir: Path, resume: str) -> A:
    """The arguments the run in ``run_dir`` recorded in its args.json, as ``cls``, resumed by
    ``--resume resume``: the defaults of the resumed command line. They are validated only with
    the command line's changes applied (a finished run's target, say, is no valid target)."""
    from .runs import read_record

    values = read_record(run_dir)["args"]
    hints = typing.get_type_hints(cls)
    fields = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(values) - fields)
    if unknown:
        raise ValueError(f"--resume={resume!r} is invalid: its {run_dir / 'args.json'} has "
                         f"arguments {unknown} that {cls.__name__} does not take (another "
                         "trainer's run?)")
    for key, value in values.items():
        if isinstance(value, list) and typing.get_origin(hints[key]) is tuple:
            values[key] = tuple(value)
    # the run folder is where the run is now (it may have moved since it was recorded)
    values.update(name=run_dir.name, runs_dir=str(run_dir.parent), resume=resume)
    recorded = cls.__new__(cls)
    for name in fields:
        setattr(recorded, name, values.get(name, getattr(cls, name)))
    return recorded


def check_resume(recorded: TrainArgs, args: TrainArgs) -> None:
    """``ValueError`` naming the first argument that differs from the resumed run's although a
    resumed run cannot honour the change."""
    may_change = type(args).resume_may_change
    for f in dataclasses.fields(args):
        if f.name in may_change:
            continue
        was, now = getattr(recorded, f.name), getattr(args, f.name)
        options = ", ".join("--" + k.replace("_", "-") for k in sorted(may_change - {"resume"}))
        check(was == now, f.name, f"{was!r}, as in the resumed run (a resumed run may change "
              f"only {options}; start a new run for other changes)", now)


__all__ = ["ALGOS", "CONTROLLER_ONLY_FIELDS", "DEVICES", "LR_SCHEDULES", "POLICY_SUFFIXES",
           "PREY_MODELS", "PREY_MODEL_FIELDS", "RESUME_MAY_CHANGE", "ROBOT_REWARD_FIELDS",
           "TrainArgs",
           "check", "check_resume", "help_text", "ignored_by_prey_model", "is_policy_file",
           "merge_repeated", "parse_args", "parse_overrides", "parse_train_args",
           "recorded_args", "saved_robot_action"]
