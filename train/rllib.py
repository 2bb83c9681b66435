"""Multi-agent PPO on RLlib (Ray): robots share one module, a learned prey has its own; the
sampling scales out over a Ray cluster. Needs the ``[rllib]`` extra (in a venv of its own:
Ray pins gymnasium exactly).

::

    hunting-env train rllib                                    # robots vs the scripted prey
    hunting-env train rllib --prey agent                       # robots and prey both learn
    hunting-env train rllib --critic central                   # MAPPO-style centralised critic
    hunting-env train rllib --prey agent --train prey --init-robot runs/rllib_seed0
    hunting-env train rllib --resume runs/rllib_seed0 --total-timesteps 200000
    hunting-env train rllib --address auto --num-env-runners 32    # on a Ray cluster
    hunting-env train rllib --benchmark-steps 4000 --num-env-runners 2   # sampling env steps/s
    hunting-env train rllib --address HEAD:6379 --num-env-runners 8 --runner-resources node2=1

RLlib's current API stack: PPO with one ``RLModule`` per module id in a ``MultiRLModule``,
trained by a ``Learner`` (in this process, or ``--num-learners`` remote ones), fed by
``EnvRunner`` actors (``--num-env-runners``; 0 = sample in this process) that each step
``--num-envs-per-env-runner`` worlds: ``--vector-env batched`` (default) as one
``HuntingBatchEnv`` sampled by ``train.rllib_vector.HuntingBatchedEnvRunner`` (one module call
and one compiled env call per step for all worlds, no per-agent Python), ``--vector-env
pettingzoo`` as RLlib's stock vector env over one PettingZoo env
(``hunting_env.hunting_v2.parallel_env``) per world through ``ParallelPettingZooEnv``; both
give the learner the same observations, rewards and episodes (tests/test_rllib.py replays
the batched runner's episodes on the PettingZoo env). Every robot maps to the module
``robot`` (parameter sharing: one network learns from every robot's experience and acts on
each robot's own view, like the paper's decentralized controller); with ``--prey agent`` the
prey maps to the module ``prey``. ``--train`` chooses which modules learn (the others stay
frozen: at their initial weights, or those of ``--init-robot`` / ``--init-prey RUN_DIR``, an
earlier run's checkpoint). Rewards are the env's (``hunting_env.core.rewards``), unshaped.

``--critic central`` gives the robots a centralised critic (MAPPO-style, centralised training
with decentralized execution): RLlib's observation of each robot is then its own observation
followed by the world's global state (``HuntingEnv.state()``), the actor reads only the own
part and exports as with the default ``--critic local``, the value function reads it all
(``train.rllib_modules.CentralCriticPPOTorchRLModule``; the prey's module is unchanged).

Steps: ``--total-timesteps`` and every ``*_freq`` count env steps (one world step, which gives
one sample per agent: N robots, and the prey when it is an agent). One PPO iteration samples
``--train-batch-size`` env steps, then updates.

A run lives in ``runs/<name>/``: ``args.json`` (arguments, config, versions, command line),
``tb/`` (TensorBoard: RLlib's results flattened, ``eval/*``), ``checkpoint/`` (the whole
algorithm: what ``--resume RUN_DIR`` restores; the resumed segment takes every argument from
``args.json`` and may change only how, where and how long it samples and what it logs
(``RLlibArgs.resume_may_change``), and ``args.json`` keeps each earlier segment's record under
``previous_segments``), ``last_robot.npz`` / ``last_prey.npz`` (the
final modules exported to NumPy, ``hunting_env.policies.mlp``), ``best_robot.npz`` /
``best_prey.npz`` (at the best periodic evaluation), ``evaluations.json`` and ``timing.json``.
``hunting-env evaluate --predators runs/<name>/best_robot.npz`` evaluates an export like any
policy.

The periodic evaluation runs the exported modules through the evaluation harness
(``train.common.evaluate_matchup``): the robot module against the training prey (the scripted
model, or the prey module), and a prey module also against the paper's controller
(``prey_vs_controller_*`` keys). ``best_*`` follows the robots' score (more enclosures, then
faster) when the robots learn, else the prey's (longer survival); a resumed segment that
changes ``--train`` to the other side starts its own best.

On a cluster, ``--runner-resources key=amount`` places the env runners on the nodes that
declare that custom resource, and ``timing.json`` records the learner's and every runner's
node. When every runner is lost (their node died) and none comes back within
``--runner-timeout-s``, the run saves its checkpoint and stops with exit status 3
(``timing.json``: ``stopped``); ``--resume`` continues it (e.g. where runners can run).

Sampling speed: ``--benchmark-steps`` measures one configuration, ``benchmarks/bench_rllib.py``
compares the batched and the PettingZoo runner; the README's RLlib section has the figures and the
cluster recipe (``ray start``, KubeRay).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hunting_env.core.config import HuntingConfig
from hunting_env.policies.mlp import MLPPolicy

from .args import check_resume, parse_train_args, recorded_args
from .common import (
    evaluate_matchup,
    predators_score,
    prepare_run_dir,
    prey_score,
    write_json,
)
from .rllib_algo import (  # noqa: F401  (re-exported)
    _node_id,
    build_config,
    env_steps,
    init_ray,
    make_env,
    model_config,
    module_for,
    module_spec,
    placement,
)
from .rllib_args import (  # noqa: F401  (re-exported: train.rllib is their public home too)
    ACTIVATIONS,
    CHECKPOINT,
    CRITICS,
    ENV_NAME,
    PREY,
    ROBOT,
    VECTOR_ENVS,
    RLlibArgs,
    _require_ray,
    module_checkpoint,
)
from .rllib_modules import (  # noqa: F401
    LOCAL_OBS_DIM,
    CentralCriticPPOTorchRLModule,
    central_observations,
    export_modules,
    load_module,
    module_policy,
    robot_observation_space,
    save_checkpoint,
    set_trained,
)


# -- evaluation ------------------------------------------------------------------------------
def evaluate_policies(args: RLlibArgs, cfg: HuntingConfig, policies: dict[str, MLPPolicy]
                      ) -> dict[str, float]:
    """The evaluation harness on the exported modules: robots against the training prey, and
    a learned prey also against the paper's controller (``prey_vs_controller_*``)."""
    prey = policies.get(PREY)
    out = evaluate_matchup(cfg, args.eval_episodes, args.eval_seed, robot_policy=policies[ROBOT],
                           prey_policy=prey)
    if prey is not None:
        ref = evaluate_matchup(cfg, args.eval_episodes, args.eval_seed, prey_policy=prey)
        out.update({f"prey_vs_controller_{k}": v for k, v in ref.items() if k != "episodes"})
    return out


def score_side(args: RLlibArgs) -> str:
    """Whose score picks ``best_*``: the robots' when they learn, else the prey's."""
    return ROBOT if ROBOT in args.trained() else PREY


def score(args: RLlibArgs, metrics: dict[str, float]) -> tuple[float, ...]:
    """The score of ``score_side(args)`` (higher is better)."""
    return predators_score(metrics) if score_side(args) == ROBOT else prey_score(metrics)


class Evaluations:
    """``evaluations.json`` and the best score so far, kept across resumed segments; a
    segment that scores another side (``--train`` changed on resume) starts its own best."""

    def __init__(self, run_dir: Path, side: str) -> None:
        self.path, self.side = run_dir / "evaluations.json", side
        self.history: list[dict[str, Any]] = (json.loads(self.path.read_text())
                                              if self.path.exists() else [])
        scores = [tuple(h["score"]) for h in self.history if h.get("score_side") == side]
        self.best: tuple[float, ...] | None = max(scores) if scores else None

    def add(self, timesteps: int, metrics: dict[str, float], value: tuple[float, ...]) -> bool:
        improved = self.best is None or value > self.best
        if improved:
            self.best = value
        self.history.append({"timesteps": int(timesteps), **metrics, "score": list(value),
                             "score_side": self.side, "best": improved})
        write_json(self.path, self.history)
        return improved


# -- training --------------------------------------------------------------------------------
def _scalars(result: dict[str, Any]) -> dict[str, float]:
    """RLlib's result dict flattened to the finite scalars worth a TensorBoard curve."""
    from ray.tune.utils import flatten_dict

    keep = {k: result[k] for k in ("env_runners", "learners", "timers") if k in result}
    out = {}
    for key, value in flatten_dict(keep, delimiter="/").items():
        if isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
            v = float(value)
            if math.isfinite(v):
                out[key] = v
    return out


def _check_resume(args: RLlibArgs) -> None:
    """A resumed run keeps its run: ``args`` may differ from the arguments its ``args.json``
    recorded only in :attr:`RLlibArgs.resume_may_change` (``ValueError`` naming the first
    option that differs otherwise). The command line gets there by taking the record as its
    defaults (:func:`parse_resumed`); code passes the recorded arguments itself."""
    check_resume(recorded_args(RLlibArgs, args.run_dir(), args.resume), args)  # type: ignore[arg-type]


def parse_resumed(argv: Sequence[str] | None) -> RLlibArgs:
    """``RLlibArgs`` from the command line; with ``--resume RUN_DIR`` every option not given
    comes from ``RUN_DIR/args.json`` (:func:`train.args.parse_train_args`)."""
    return parse_train_args(RLlibArgs, argv, "hunting-env train rllib")  # type: ignore[type-var]


def train(args: RLlibArgs, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run one training (or one resumed segment); returns the run folder, the final
    evaluation and timing."""
    _require_ray()
    run_dir = args.run_dir()
    if (run_dir / "args.json").exists() and not (args.resume or args.overwrite):
        raise FileExistsError(f"run folder {run_dir} already holds a run: pass --name NEW_NAME, "
                              f"--overwrite, or --resume {run_dir}")
    if args.resume:
        _check_resume(args)
    run_dir = prepare_run_dir(args, "rllib", extra)  # type: ignore[arg-type]
    cfg = args.hunting_config()
    owns_ray = init_ray(args)
    writer = None
    try:
        t_build = time.perf_counter()
        algo = build_config(args).build_algo()
        if args.resume:
            algo.restore_from_path(str((run_dir / CHECKPOINT).resolve()))
            set_trained(algo, args.trained())
        for module, path in ((ROBOT, args.init_robot), (PREY, args.init_prey)):
            if path and not args.resume:  # a resumed run's checkpoint holds its modules
                load_module(algo, module, path)
        build_seconds = time.perf_counter() - t_build
        nodes = placement(algo)
        if args.tensorboard:
            from tensorboardX import SummaryWriter

            writer = SummaryWriter(str(run_dir / "tb"))
        evals = Evaluations(run_dir, score_side(args))
        out = _loop(algo, args, cfg, run_dir, evals, writer)
        out["timing"].update(build_seconds=build_seconds, **nodes)
        write_json(run_dir / "timing.json", out["timing"])
        algo.stop()
    finally:
        if writer is not None:
            writer.close()
        if owns_ray:
            import ray

            ray.shutdown()
    return {"run_dir": str(run_dir), **out}


def _loop(algo: Any, args: RLlibArgs, cfg: HuntingConfig, run_dir: Path, evals: Evaluations,
          writer: Any) -> dict[str, Any]:
    from tqdm.auto import tqdm

    start = steps = env_steps(algo)
    target = start + args.total_timesteps
    last_eval = last_ckpt = start
    eval_seconds = ckpt_seconds = 0.0
    bar = tqdm(total=args.total_timesteps, unit="step", dynamic_ncols=True,
               disable=not args.progress_bar)
    t0 = time.perf_counter()

    def evaluate(now: int) -> None:
        nonlocal eval_seconds
        t = time.perf_counter()
        policies = export_modules(algo, args, "last", now)
        metrics = evaluate_policies(args, cfg, policies)
        value = score(args, metrics)
        if evals.add(now, metrics, value):
            for module in policies:
                shutil.copyfile(run_dir / f"last_{module}.npz", run_dir / f"best_{module}.npz")
        seconds = time.perf_counter() - t
        eval_seconds += seconds
        if writer is not None:
            for key, v in {**metrics, "seconds": seconds}.items():
                if math.isfinite(v):
                    writer.add_scalar(f"eval/{key}", v, now)

    last_progress = time.monotonic()
    stopped = ""
    while steps < target:
        result = algo.train()
        now = env_steps(algo)
        if now == steps:  # nothing sampled: every env runner is gone (their node died)
            waited = time.monotonic() - last_progress
            if waited < args.runner_timeout_s:
                time.sleep(1.0)  # RLlib restarts lost runners where resources allow
                continue
            stopped = (f"no env runner sampled for {waited:.0f} s (lost with their node?): "
                       f"stopped at step {now}, checkpoint saved; resume with --resume "
                       f"{run_dir} (e.g. with --num-env-runners 0, or where runners can run)")
            break
        last_progress = time.monotonic()
        bar.update(min(now, target) - min(steps, target))
        steps = now
        runners = result.get("env_runners", {})
        ret = runners.get("episode_return_mean")
        if ret is not None and math.isfinite(ret):
            bar.set_postfix(ret=f"{ret:.1f}", refresh=False)
        if writer is not None:
            for key, v in _scalars(result).items():
                writer.add_scalar(key, v, now)
        if args.eval_freq and now - last_eval >= args.eval_freq and now < target:
            last_eval = now
            evaluate(now)
        if args.checkpoint_freq and now - last_ckpt >= args.checkpoint_freq and now < target:
            last_ckpt = now
            t = time.perf_counter()
            save_checkpoint(algo, run_dir)
            ckpt_seconds += time.perf_counter() - t
    bar.close()
    if stopped:
        print(f"warning: {stopped}", flush=True)
    wall = time.perf_counter() - t0
    t = time.perf_counter()
    save_checkpoint(algo, run_dir)
    ckpt_seconds += time.perf_counter() - t
    if not evals.history or evals.history[-1]["timesteps"] != steps:
        evaluate(steps)  # the final modules always compete for best_*
    if args.export:
        side = score_side(args)
        chosen = run_dir / f"best_{side}.npz"
        Path(args.export).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(chosen if chosen.exists() else run_dir / f"last_{side}.npz", args.export)
    seg = steps - start
    timing = {"timesteps": int(steps), "segment_timesteps": int(seg), "wall_seconds": wall,
              "steps_per_second": seg / max(wall, 1e-9), "eval_seconds": eval_seconds,
              "checkpoint_seconds": ckpt_seconds, "num_env_runners": args.num_env_runners,
              "num_envs_per_env_runner": args.num_envs_per_env_runner,
              "vector_env": args.vector_env, "critic": args.critic, "stopped": stopped}
    return {"timing": timing, "evaluation": evals.history[-1] if evals.history else None}


# -- sampling benchmark ----------------------------------------------------------------------
def _process_time(_runner: Any = None) -> float:
    """CPU seconds of the calling process (run inside each EnvRunner by the benchmark)."""
    return time.process_time()


def benchmark(args: RLlibArgs) -> dict[str, Any]:
    """Env steps per second of sampling alone (the fresh exploring policy, no learning):
    ``benchmark_steps`` env steps collected the way PPO collects a batch, after one warm-up
    batch of ``train_batch_size`` (which starts the runners' envs and modules).

    Also the CPU seconds that sampling took in this process and in every EnvRunner, summed:
    ``env_steps_per_cpu_second`` is the cost of a step on one core, which shared or busy cores
    (a low ``env_steps_per_second``) do not change much; and one whole training iteration
    (``iteration_seconds``), split into sampling and the learner's update
    (``iteration_learn_seconds``: the part that more env runners do not shorten).
    """
    _require_ray()
    from ray.rllib.execution.rollout_ops import synchronous_parallel_sample

    owns_ray = init_ray(args)
    try:
        algo = build_config(args).build_algo()
        group = algo.env_runner_group

        def sample(n: int) -> int:
            episodes, _ = synchronous_parallel_sample(
                worker_set=group, max_env_steps=n, _uses_new_env_runners=True,
                _return_metrics=True)
            return int(sum(e.env_steps() for e in episodes))

        def cpu() -> float:  # the driver, plus each remote runner (the local one is the driver)
            remote = group.foreach_env_runner(_process_time, local_env_runner=False)
            return time.process_time() + sum(remote)

        sample(args.train_batch_size)
        cpu0, t = cpu(), time.perf_counter()
        n = sample(args.benchmark_steps)
        seconds, cpu_seconds = time.perf_counter() - t, cpu() - cpu0
        cpu1, t = cpu(), time.perf_counter()
        result = algo.train()  # one whole PPO iteration: sampling a batch, then learning
        iteration, iteration_cpu = time.perf_counter() - t, cpu() - cpu1
        # the algorithm's first iteration: its smoothed timers still hold this one's values
        timers = result.get("timers", {})
        algo.stop()
    finally:
        if owns_ray:
            import ray

            ray.shutdown()
    agents = args.hunting_config().n_robots + (PREY in args.modules())
    return {"num_env_runners": args.num_env_runners,
            "num_envs_per_env_runner": args.num_envs_per_env_runner,
            "vector_env": args.vector_env, "env_steps": n,
            "seconds": seconds, "env_steps_per_second": n / seconds,
            "agent_steps_per_second": n * agents / seconds, "cpu_seconds": cpu_seconds,
            "env_steps_per_cpu_second": n / max(cpu_seconds, 1e-9),
            "train_batch_size": args.train_batch_size, "iteration_seconds": iteration,
            "iteration_cpu_seconds": iteration_cpu,
            "iteration_sample_seconds": timers.get("env_runner_sampling_timer"),
            "iteration_learn_seconds": timers.get("learner_update_timer"),
            "cpus": os.cpu_count(),
            "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()]}


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)  # python -m hunting_env.train.rllib
    args = parse_resumed(argv)
    if args.benchmark_steps:
        print(json.dumps(benchmark(args)))
        return 0
    out = train(args, {"command": ["hunting-env", "train", "rllib", *(argv or [])]})
    print(f"run folder: {out['run_dir']}")
    print(f"timing: {out['timing']}")
    if out["evaluation"]:
        print(f"final evaluation: {out['evaluation']}")
    return 3 if out["timing"]["stopped"] else 0  # 3: stopped early, resumable


if __name__ == "__main__":
    raise SystemExit(main())
