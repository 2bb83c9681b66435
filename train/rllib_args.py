"""The arguments of ``hunting-env train rllib`` (``RLlibArgs``) and the names a run uses:
module ids, the checkpoint folder, the env name registered with Ray.

Imports no Ray (``train.rllib`` re-exports every name here), so ``--help`` works
without the ``[rllib]`` extra.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import ClassVar

from hunting_env.core.config import PREY_MODELS, SCENARIOS, HuntingConfig, make_config

from .args import RESUME_MAY_CHANGE
from .common import (
    _check,
    parse_overrides,
)

ENV_NAME = "hunting_env/hunting_v2"
"""The name the env creator is registered under with Ray (``ray.tune.register_env``)."""
ROBOT, PREY = "robot", "prey"
"""Module ids: every robot agent maps to ``robot``, the prey agent to ``prey``."""
CHECKPOINT = "checkpoint"
"""The algorithm checkpoint's folder inside a run folder."""
ACTIVATIONS = ("tanh", "relu", "elu", "silu")
VECTOR_ENVS = ("batched", "pettingzoo")
"""How an EnvRunner steps its worlds (``--vector-env``)."""
CRITICS = ("local", "central")
"""What the robots' value function reads (``--critic``): ``local``, each robot's own
observation (independent PPO with parameter sharing); ``central``, the robot's own observation
followed by the world's global state (MAPPO-style CTDE, ``train.rllib_modules``)."""


def _require_ray() -> None:
    try:
        import ray  # noqa: F401
        import ray.rllib  # noqa: F401
    except ImportError:
        raise ImportError("hunting-env train rllib needs Ray RLlib: pip install "
                          "'hunting-env[rllib]' (in a venv of its own: Ray pins gymnasium)"
                          ) from None


# -- arguments -------------------------------------------------------------------------------
@dataclasses.dataclass
class RLlibArgs:
    """Multi-agent PPO on RLlib: parameter-shared robots against a scripted or learned prey.

    ``--resume RUN_DIR`` takes every argument from ``RUN_DIR/args.json`` (the SB3 trainers'
    mechanism, :func:`train.args.parse_train_args`); the options given with it may change only
    :attr:`resume_may_change` (how and where it samples, how long, what it logs and which
    modules learn), every other one must match the run.
    """

    resume_may_change: ClassVar[frozenset[str]] = RESUME_MAY_CHANGE | {
        "name", "runs_dir", "overwrite",  # a resumed run is where --resume points
        "num_env_runners", "num_envs_per_env_runner", "vector_env", "address",  # how it samples
        "num_cpus", "runner_resources", "runner_timeout_s",
        "eval_freq", "checkpoint_freq", "benchmark_steps",  # when it evaluates and saves
        "train",  # which modules learn (a segment scoring the other side starts its own best)
        "init_robot", "init_prey",  # read only by a new run: the checkpoint holds the modules
    }
    """Arguments a ``--resume`` may change; every other one must match the resumed run (the
    modules, their optimisers and the world come from it: a new learning rate, batch size or
    ``--config`` would silently be a different run)."""

    name: str = ""
    """Run name: the run folder is runs_dir/name (default rllib_<prey>_seed<seed>)."""
    runs_dir: str = "runs"
    """Folder holding the run folders."""
    seed: int = 0
    """Seed of RLlib (env runners' envs, torch) and of nothing else; see eval_seed."""
    total_timesteps: int = 1_000_000
    """Env steps to sample in this segment (each gives one sample per agent; ≈ 25 min on 2
    cores); a resumed run samples this many more (default: as many as its last segment)."""
    prey: str = "apollonius"
    """The prey: a scripted model (straight, sinusoid, turn, apollonius, repulsive, gap) or
    'agent' (a module of its own, trained or frozen)."""
    train: tuple[str, ...] = ()
    """Modules that learn: robot, prey (default: every module); the others stay frozen."""
    init_robot: str = ""
    """Start the robot module from this earlier rllib run folder's checkpoint (empty: fresh)."""
    init_prey: str = ""
    """Start the prey module from this earlier rllib run folder's checkpoint (empty: fresh)."""
    scenario: str = "random"
    """Training scenario: 'random' (seeded placements, 2 obstacles) or 'paper' (Table 1)."""
    num_env_runners: int = 0
    """EnvRunner actors sampling in parallel (0 = sample in this process)."""
    num_envs_per_env_runner: int = 64
    """Worlds each EnvRunner steps as one vector env: one module call per step for all of
    them (the batched runner's per-step overhead is per call, not per world: 64–256 worlds
    amortise it; benchmarks/bench_rllib.py)."""
    vector_env: str = "batched"
    """How each EnvRunner steps its worlds: 'batched' (one HuntingBatchEnv of them all, one
    compiled call per step: train.rllib_vector) or 'pettingzoo' (RLlib's make_vec over one
    ParallelPettingZooEnv per world); the same observations, rewards and episodes."""
    runner_resources: tuple[str, ...] = ()
    """Custom Ray resources each remote EnvRunner asks for, as key=amount, e.g.
    --runner-resources node2=1: the runners go only to nodes that declare them
    (ray start --resources '{"node2": 2}')."""
    num_learners: int = 0
    """Remote Learner actors (0 = learn in this process)."""
    address: str = ""
    """Ray cluster to join ('auto', HOST:PORT or ray://HOST:10001); empty = start a local Ray."""
    num_cpus: int = 0
    """CPUs of the local Ray (0 = this machine's, at least num_env_runners); not with
    --address."""
    train_batch_size: int = 4000
    """Env steps sampled per PPO iteration (per learner)."""
    minibatch_size: int = 1024
    """Agent samples per SGD minibatch (per module; at most train_batch_size)."""
    num_epochs: int = 5
    """PPO epochs over each iteration's batch."""
    learning_rate: float = 3e-4
    """Adam learning rate."""
    gamma: float = 0.99
    """Discount factor per env step (dt = 0.1 s)."""
    gae_lambda: float = 0.95
    """PPO's GAE λ."""
    clip_param: float = 0.2
    """PPO clipping range."""
    entropy_coeff: float = 0.0
    """Entropy bonus coefficient."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer sizes of each module's policy and value networks (separate)."""
    activation: str = "tanh"
    """Hidden-layer activation: tanh, relu, elu or silu."""
    critic: str = "local"
    """The robots' value function (training only; the actor always acts on the robot's own
    observation and exports as before): 'local' reads the robot's own observation; 'central'
    (MAPPO-style) reads it followed by the world's global state, HuntingEnv.state() (every
    robot's observation in index order, then the prey's): (N+1)·D + Dp inputs."""
    eval_freq: int = 100_000
    """Evaluate every this many env steps (0 = only at the end)."""
    eval_episodes: int = 32
    """Episodes per periodic evaluation (run as one batch)."""
    eval_seed: int = 10_000
    """Seed of the evaluation episodes (kept apart from the training seed)."""
    checkpoint_freq: int = 100_000
    """Save checkpoint/ every this many env steps (0 = only at the end)."""
    resume: str = ""
    """Continue this run folder from its checkpoint/ (the step count continues)."""
    overwrite: bool = False
    """Allow writing into an existing run folder that was not resumed."""
    progress_bar: bool = True
    """Show a tqdm progress bar."""
    tensorboard: bool = True
    """Write TensorBoard logs into the run folder's tb/."""
    torch_threads: int = 1
    """torch.set_num_threads in this process (the learner's; 0 = torch's default)."""
    export: str = ""
    """Also copy the chosen export (best_robot.npz if evaluated, else last_robot.npz; the
    prey's when only the prey learns) to this path."""
    runner_timeout_s: float = 120.0
    """Stop (checkpoint saved, the run resumable) when no env runner has sampled for this
    many seconds: their node died and RLlib cannot restart them anywhere; the run's
    timing.json then says so under 'stopped'."""
    benchmark_steps: int = 0
    """Instead of training: sample this many env steps with the fresh policy, print the
    sampling throughput as JSON and exit (writes nothing)."""
    config: tuple[str, ...] = ()
    """HuntingConfig overrides as key=value, e.g. --config n_robots=3 max_cycles=300."""

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise ``ValueError`` naming the argument and what is allowed."""
        _check(self.scenario in SCENARIOS, "scenario", f"one of {SCENARIOS}", self.scenario)
        _check(self.prey in (*PREY_MODELS, "agent"), "prey",
               f"one of {(*PREY_MODELS, 'agent')}", self.prey)
        for name in ("seed", "num_env_runners", "num_learners", "num_cpus", "eval_freq",
                     "checkpoint_freq", "torch_threads", "benchmark_steps", "eval_seed"):
            v = getattr(self, name)
            _check(isinstance(v, int) and v >= 0, name, "an integer >= 0", v)
        for name in ("total_timesteps", "num_envs_per_env_runner", "train_batch_size",
                     "minibatch_size", "num_epochs", "eval_episodes"):
            v = getattr(self, name)
            _check(isinstance(v, int) and v >= 1, name, "an integer >= 1", v)
        for name in ("learning_rate", "clip_param", "runner_timeout_s"):
            v = getattr(self, name)
            _check(isinstance(v, (int, float)) and math.isfinite(v) and v > 0, name,
                   "a finite number > 0", v)
        for name in ("gamma", "gae_lambda"):
            v = getattr(self, name)
            _check(isinstance(v, (int, float)) and 0 < v <= 1, name, "a number in (0, 1]", v)
        _check(isinstance(self.entropy_coeff, (int, float)) and math.isfinite(self.entropy_coeff)
               and self.entropy_coeff >= 0, "entropy_coeff", "a finite number >= 0",
               self.entropy_coeff)
        self.net_arch = tuple(self.net_arch)
        _check(len(self.net_arch) >= 1 and all(isinstance(h, int) and h >= 1
                                                for h in self.net_arch),
               "net_arch", "one or more layer sizes >= 1, e.g. --net-arch 64 64", self.net_arch)
        _check(self.activation in ACTIVATIONS, "activation", f"one of {ACTIVATIONS}",
               self.activation)
        _check(self.vector_env in VECTOR_ENVS, "vector_env", f"one of {VECTOR_ENVS}",
               self.vector_env)
        _check(self.critic in CRITICS, "critic", f"one of {CRITICS}", self.critic)
        self.runner_resources = tuple(self.runner_resources)
        self.custom_resources()  # a bad item fails now, naming the option
        self.train = tuple(self.train)
        _check(len(set(self.train)) == len(self.train)
               and set(self.train) <= set(self.modules()), "train",
               f"distinct module ids among {self.modules()} (prey only with --prey agent)",
               self.train)
        _check(not self.name or ("/" not in self.name and self.name not in (".", "..")), "name",
               "a plain folder name without '/'", self.name)
        _check(not (self.address and self.num_cpus), "num_cpus",
               "0 with --address (the cluster's nodes declare their CPUs)", self.num_cpus)
        self.config = tuple(self.config)
        _check("prey" not in parse_overrides(self.config), "config",
               "no prey=... override (choose the prey with --prey)", list(self.config))
        self.hunting_config()  # a bad override fails now, naming the key
        for name, module in (("init_robot", ROBOT), ("init_prey", PREY)):
            path = getattr(self, name)
            if path and not self.resume:  # a resumed run's modules come from its checkpoint
                _check(module in self.modules(), name, f"empty: this run has no '{module}' "
                       "module (it needs --prey agent)", path)
                _check(module_checkpoint(path, module).is_dir()
                       and (Path(path) / "args.json").is_file(), name,
                       f"an rllib run folder whose checkpoint has a '{module}' module", path)
                self._check_same_modules(name, path)
        if self.resume:
            self.resumed_run(self.resume)

    @classmethod
    def resumed_run(cls, spec: str) -> Path:
        """The run folder ``--resume spec`` continues (``ValueError`` if it is none)."""
        path = Path(spec)
        _check((path / CHECKPOINT).is_dir() and (path / "args.json").is_file(), "resume",
               f"an rllib run folder holding {CHECKPOINT}/ and args.json", spec)
        return path

    def custom_resources(self) -> dict[str, float]:
        """``--runner-resources`` as {resource: amount}."""
        out: dict[str, float] = {}
        for item in self.runner_resources:
            key, sep, raw = item.partition("=")
            try:
                amount = float(raw)
            except ValueError:
                amount = -1.0
            _check(bool(sep and key.strip()) and math.isfinite(amount) and amount > 0
                   and key.strip() not in out and key.strip() not in ("CPU", "GPU"),
                   "runner_resources", "distinct custom resources as key=amount > 0, e.g. "
                   "node2=1 (CPU and GPU are Ray's own)", list(self.runner_resources))
            out[key.strip()] = amount
        return out

    def _check_same_modules(self, name: str, path: str) -> None:
        """A module loaded from another run must have the same network and observation size
        (and, for the robots, the same critic: a central one has more inputs)."""
        record = json.loads((Path(path) / "args.json").read_text())
        cfg, other_cfg = self.hunting_config(), record.get("config", {})
        other_args = record.get("args", {})
        wanted = {"n_robots": (cfg.n_robots, other_cfg.get("n_robots")),
                  "obs_obstacles": (cfg.obs_obstacles, other_cfg.get("obs_obstacles")),
                  "net_arch": (list(self.net_arch), other_args.get("net_arch")),
                  "activation": (self.activation, other_args.get("activation"))}
        if name == "init_robot":  # runs recorded before --critic had the local one
            wanted["critic"] = (self.critic, other_args.get("critic", "local"))
        for key, (mine, theirs) in wanted.items():
            _check(mine == theirs, name, f"a run with {key}={mine} like this one (it has "
                   f"{theirs})", path)

    def modules(self) -> tuple[str, ...]:
        """The module ids of this run: ``robot``, plus ``prey`` with ``--prey agent``."""
        return (ROBOT, PREY) if self.prey == "agent" else (ROBOT,)

    def trained(self) -> tuple[str, ...]:
        """The module ids that learn (``--train``, default every module)."""
        return self.train or self.modules()

    def base_config(self) -> HuntingConfig:
        """The world before --config overrides (a learned prey keeps a placeholder model)."""
        scripted = self.prey if self.prey in PREY_MODELS else "straight"
        return HuntingConfig(scenario=self.scenario, n_robots=4, prey=scripted)

    def hunting_config(self) -> HuntingConfig:
        """The world this run trains in: base_config() with the --config overrides."""
        try:
            return make_config(self.base_config(), **parse_overrides(self.config))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"--config {list(self.config)} is invalid: {exc}") from exc

    def default_name(self) -> str:
        return f"rllib_{self.prey}_seed{self.seed}"

    def run_dir(self) -> Path:
        """The resumed run's folder, else runs_dir/name."""
        if self.resume:
            return Path(self.resume)
        return Path(self.runs_dir) / (self.name or self.default_name())


def module_checkpoint(run_dir: str | Path, module: str) -> Path:
    """Where a run folder's checkpoint keeps the weights of ``module``."""
    return Path(run_dir) / CHECKPOINT / "learner_group" / "learner" / "rl_module" / module
