"""The RLlib side of a run: the env creator every EnvRunner calls, the policy mapping, the
``PPOConfig`` (modules, runners, learners), starting or joining Ray, and where the processes
ran. ``train.rllib`` (the training loop and the CLI) re-exports every name.
"""

from __future__ import annotations

import logging
import os
from typing import Any

from hunting_env.envs.pettingzoo import PREY_AGENT

from .rllib_args import (
    CRITICS,
    ENV_NAME,
    PREY,
    ROBOT,
    RLlibArgs,
)
from .rllib_modules import (
    LOCAL_OBS_DIM,
    CentralCriticPPOTorchRLModule,
    robot_observation_space,
)


def make_env(env_config: dict[str, Any]) -> Any:
    """The env creator every EnvRunner calls: the PettingZoo parallel env (``config``: a
    ``HuntingConfig``; ``prey``: None for the config's scripted model, or ``"agent"``) behind
    RLlib's ``ParallelPettingZooEnv``; with ``critic`` ``"central"`` the robots' observations
    are followed by the env's ``state()`` (``train.rllib_vector.CentralStatePettingZooEnv``)."""
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    from hunting_env import hunting_v2

    env = hunting_v2.parallel_env(env_config["config"], prey=env_config.get("prey"))
    critic = env_config.get("critic", "local")
    if critic == "central":
        from .rllib_vector import CentralStatePettingZooEnv

        return CentralStatePettingZooEnv(env)
    if critic != "local":
        raise ValueError(f"env_config critic={critic!r} is invalid: allowed one of {CRITICS}")
    return ParallelPettingZooEnv(env)


def module_for(agent_id: str, episode: Any = None, **kwargs: Any) -> str:
    """RLlib's policy mapping: the prey agent → ``prey``, every robot → ``robot``."""
    return PREY if agent_id == PREY_AGENT else ROBOT


def model_config(args: RLlibArgs) -> dict[str, Any]:
    """Every module's ``model_config``: ``--net-arch`` and ``--activation`` for the actor's
    and the critic's MLPs, which share no layers."""
    return {"fcnet_hiddens": list(args.net_arch), "fcnet_activation": args.activation,
            "vf_share_layers": False}


def module_spec(args: RLlibArgs, module: str) -> Any:
    """The ``RLModuleSpec`` of ``module``: RLlib's default PPO module, or for the robots with
    ``--critic central`` :class:`~train.rllib_modules.CentralCriticPPOTorchRLModule` (its
    actor reads the first D features: a robot's own observation). The network's sizes come
    from the config's :func:`model_config`, merged in by RLlib."""
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    if module != ROBOT or args.critic == "local":
        return RLModuleSpec()
    own = robot_observation_space(args.hunting_config(), "local").shape[0]
    return RLModuleSpec(module_class=CentralCriticPPOTorchRLModule,
                        model_config={LOCAL_OBS_DIM: own})


def build_config(args: RLlibArgs) -> Any:
    """The ``PPOConfig`` of a run (current API stack: RLModule, Learner, EnvRunner)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.tune.registry import register_env

    register_env(ENV_NAME, make_env)
    modules = args.modules()
    env_config = {"config": args.hunting_config(), "prey": "agent" if PREY in modules else None,
                  "critic": args.critic}
    runner: dict[str, Any] = {}
    if args.vector_env == "batched":
        from .rllib_vector import HuntingBatchedEnvRunner

        runner["env_runner_cls"] = HuntingBatchedEnvRunner
    return (
        PPOConfig()
        .environment(ENV_NAME, env_config=env_config)
        .env_runners(num_env_runners=args.num_env_runners,
                     num_envs_per_env_runner=args.num_envs_per_env_runner,
                     custom_resources_per_env_runner=args.custom_resources(), **runner)
        .learners(num_learners=args.num_learners)
        .multi_agent(policies=set(modules), policy_mapping_fn=module_for,
                     policies_to_train=list(args.trained()))
        .rl_module(rl_module_spec=MultiRLModuleSpec(
                       rl_module_specs={m: module_spec(args, m) for m in modules}),
                   model_config=model_config(args))
        # RLlib refuses a minibatch larger than the batch: clamp, so small runs stay valid
        .training(train_batch_size_per_learner=args.train_batch_size,
                  minibatch_size=min(args.minibatch_size, args.train_batch_size),
                  num_epochs=args.num_epochs,
                  lr=args.learning_rate, gamma=args.gamma, lambda_=args.gae_lambda,
                  clip_param=args.clip_param, entropy_coeff=args.entropy_coeff)
        .debugging(seed=args.seed, log_level="ERROR")
    )


def init_ray(args: RLlibArgs) -> bool:
    """Set this process's torch threads, then start a local Ray or join ``--address``; False
    when Ray was already initialized (then the caller must not shut it down)."""
    import ray

    if args.torch_threads > 0:  # this process's learner (and local sampling) uses torch
        import torch

        torch.set_num_threads(args.torch_threads)
    if ray.is_initialized():
        return False
    common: dict[str, Any] = {"logging_level": logging.ERROR, "log_to_driver": True}
    if args.address:
        ray.init(address=args.address, **common)
        cpus = ray.cluster_resources().get("CPU", 0)
        if cpus < args.num_env_runners:  # an autoscaler may still add nodes: warn, don't fail
            print(f"warning: the cluster has {cpus:g} CPUs for {args.num_env_runners} env "
                  "runners (1 CPU each): they wait until enough CPUs join (ray start "
                  "--address=... on more nodes, or an autoscaler); or lower --num-env-runners")
    else:
        # A local Ray with fewer CPUs than env runners would wait for them forever: declare
        # at least one CPU per runner (the OS then shares the cores).
        cpus = args.num_cpus or max(os.cpu_count() or 1, args.num_env_runners)
        ray.init(num_cpus=cpus, include_dashboard=False, **common)
    return True


def _node_id(_runner: Any = None) -> str:
    """The Ray node the caller runs on (run inside each EnvRunner by :func:`placement`)."""
    import ray

    return ray.get_runtime_context().get_node_id()


def placement(algo: Any) -> dict[str, Any]:
    """Where the run's processes are: ``learner_node`` (this process's node, {node id,
    resources}) and ``env_runner_nodes`` (one such entry per remote env runner): what
    timing.json records, so a cluster run says which nodes did the sampling."""
    import ray

    nodes = {n["NodeID"]: n for n in ray.nodes() if n.get("Alive")}

    def entry(node: str) -> dict[str, Any]:
        resources = nodes.get(node, {}).get("Resources", {})
        return {"node_id": node, "resources": {k: v for k, v in resources.items()
                                               if not k.startswith("node:")
                                               and "memory" not in k}}

    runners = algo.env_runner_group.foreach_env_runner(_node_id, local_env_runner=False)
    return {"learner_node": entry(_node_id()), "env_runner_nodes": [entry(n) for n in runners]}


def env_steps(algo: Any) -> int:
    """Env steps sampled over the algorithm's lifetime (restored checkpoints included)."""
    from ray.rllib.utils.metrics import ENV_RUNNER_RESULTS, NUM_ENV_STEPS_SAMPLED_LIFETIME

    return int(algo.metrics.peek((ENV_RUNNER_RESULTS, NUM_ENV_STEPS_SAMPLED_LIFETIME),
                                 default=0))
