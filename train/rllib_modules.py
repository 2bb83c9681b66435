"""An RLlib run's modules: the robots' centralised critic (``--critic central``), the algorithm
checkpoint (written atomically), one module's weights loaded from an earlier run, which modules
learn, and the export of a PPO module's actor to a NumPy ``MLPPolicy``
(``hunting_env.policies.mlp``) checked against RLlib's own forward pass.

**The centralised critic** (CTDE, MAPPO-style: Yu et al. 2022, "agent-specific global state").
With ``--critic central`` RLlib sees each robot's observation as one flat vector of
``(N + 1)·D + Dp`` features (D: a robot's observation, Dp: the prey's, N robots):

    [ the robot's own observation (D) | HuntingEnv.state(): robot_0 … robot_{N-1} (N·D), prey (Dp) ]

(:func:`central_observations`, :func:`robot_observation_space`; the PettingZoo path appends
``state()`` itself, the batched runner builds the same rows from its arrays: a lockstep test).
:class:`CentralCriticPPOTorchRLModule` is RLlib's default PPO torch module whose actor encoder
reads only the first D features (the robot's own observation: decentralized execution, the
NumPy export is the same network as with a local critic) and whose critic encoder reads all of
them: the global state says where every robot and the prey are, the leading own observation
which robot's return it predicts (each robot has its own reward). Everything else is RLlib's
PPO: the value function goes through ``ValueFunctionAPI.compute_values`` in GAE and in the
loss, so the bootstrap value at a cut episode reads the global state as well. The flat layout
(rather than a Dict space or infos) keeps both runners, RLlib's episodes, its learner
connectors and the checkpoint unchanged: the central part is an ordinary observation column.
"""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.spaces import Box

from hunting_env.core.config import HuntingConfig
from hunting_env.envs.bounds import ObservationBounds
from hunting_env.policies.mlp import MLPPolicy

from .rllib_args import CHECKPOINT, CRITICS, RLlibArgs, module_checkpoint

try:  # importable without Ray (the module class needs Ray's bases: only built with it)
    from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import (
        DefaultPPOTorchRLModule,
    )
    from torch import nn
except ImportError:  # pragma: no cover - the [rllib] venv has Ray and torch
    DefaultPPOTorchRLModule = object  # type: ignore[misc,assignment]
    nn = None  # type: ignore[assignment]

LOCAL_OBS_DIM = "local_obs_dim"
"""The model-config key of :class:`CentralCriticPPOTorchRLModule`: D, the leading features of
its input that the actor reads."""


# -- the centralised critic ------------------------------------------------------------------
def central_observations(robot: np.ndarray, prey: np.ndarray) -> np.ndarray:
    """What RLlib sees of each robot with ``--critic central``: every robot's own observation
    followed by its world's global state (``HuntingEnv.state()``: the robots' observations in
    index order, then the prey's).

    Args:
        robot: (..., N, D) the robots' observations (clipped into their bounds, float32).
        prey: (..., Dp) the prey's observation of the same worlds.

    Returns:
        (..., N, (N + 1)·D + Dp) float32, a new array.
    """
    lead, (n, d) = robot.shape[:-2], robot.shape[-2:]
    state = np.concatenate([robot.reshape(*lead, n * d), prey], axis=-1)
    wide = np.broadcast_to(state[..., None, :], (*lead, n, state.shape[-1]))
    return np.concatenate([robot, wide], axis=-1, dtype=np.float32)


def robot_observation_space(config: HuntingConfig, critic: str) -> Box:
    """A robot's observation space as RLlib sees it: the env's (``critic='local'``), or the
    bounds of :func:`central_observations`'s rows (``'central'``: the own observation's, then
    ``HuntingEnv.state_space``'s)."""
    if critic not in CRITICS:
        raise ValueError(f"critic={critic!r} is invalid: allowed one of {CRITICS}")
    bounds = ObservationBounds(config)
    own = bounds.robot.box()
    if critic == "local":
        return own
    prey, n = bounds.prey.box(), config.n_robots
    return Box(np.concatenate([own.low, np.tile(own.low, n), prey.low]),
               np.concatenate([own.high, np.tile(own.high, n), prey.high]), dtype=np.float32)


class OwnObservation(nn.Module if nn is not None else object):  # type: ignore[misc]
    """An encoder fed only the first ``dim`` features of the observation column (the robot's
    own observation): the central module's actor encoder."""

    def __init__(self, encoder: Any, dim: int) -> None:
        super().__init__()
        self.encoder, self.dim = encoder, int(dim)

    def forward(self, inputs: dict[str, Any], **kwargs: Any) -> Any:
        from ray.rllib.core.columns import Columns

        return self.encoder({**inputs, Columns.OBS: inputs[Columns.OBS][..., :self.dim]},
                            **kwargs)


class CentralCriticPPOTorchRLModule(DefaultPPOTorchRLModule):  # type: ignore[misc,valid-type]
    """RLlib's default PPO torch module (separate actor and critic MLPs, a Gaussian head) whose
    actor reads only the robot's own observation (the first ``model_config["local_obs_dim"]``
    features of its input) and whose critic reads the whole input, the own observation and the
    global state (see the module docstring). Forward passes, ``compute_values`` and the
    inference-only copy on the env runners (actor only) are RLlib's own."""

    def setup(self) -> None:
        from ray.rllib.algorithms.ppo.ppo_catalog import PPOCatalog

        super().setup()  # on the whole input: the critic encoder, pi and vf heads
        dim = int(self.model_config[LOCAL_OBS_DIM])
        space = self.observation_space
        if not isinstance(space, Box) or len(space.shape) != 1 or not 0 < dim < space.shape[0]:
            raise ValueError(f"{LOCAL_OBS_DIM}={dim} is invalid for the observation space "
                             f"{space}: allowed a flat Box longer than the actor's part")
        own = Box(space.low[:dim], space.high[:dim], dtype=space.dtype)
        catalog = PPOCatalog(own, self.action_space, self.model_config)
        # the actor's encoder (the same MLP as a local module's), on the own observation only
        self.encoder.actor_encoder = OwnObservation(
            catalog._encoder_config.build(framework="torch"), dim)


def set_trained(algo: Any, modules: Sequence[str]) -> None:
    """Make exactly ``modules`` learn: a restored checkpoint brings its own run's choice back
    (RLlib keeps it in the Learner's state), and a resumed run may choose anew."""
    trained = list(modules)

    def apply(learner: Any) -> None:
        learner.config.multi_agent(policies_to_train=trained)

    algo.learner_group.foreach_learner(apply)


def load_module(algo: Any, module: str, run_dir: str | Path) -> None:
    """Load ``module``'s weights from an earlier run folder's checkpoint (and send them to
    the env runners)."""
    from ray.rllib.core import COMPONENT_LEARNER, COMPONENT_LEARNER_GROUP, COMPONENT_RL_MODULE

    component = f"{COMPONENT_LEARNER_GROUP}/{COMPONENT_LEARNER}/{COMPONENT_RL_MODULE}/{module}"
    algo.restore_from_path(module_checkpoint(run_dir, module), component=component)


def save_checkpoint(algo: Any, run_dir: Path) -> Path:
    """Write ``run_dir/checkpoint`` through a temporary folder, so an interrupted save never
    leaves a half-written checkpoint where ``--resume`` looks."""
    final, tmp = run_dir / CHECKPOINT, run_dir / f"{CHECKPOINT}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    algo.save_to_path(str(tmp.resolve()))
    old = run_dir / f"{CHECKPOINT}.old"
    shutil.rmtree(old, ignore_errors=True)
    if final.exists():
        final.rename(old)
    tmp.rename(final)
    shutil.rmtree(old, ignore_errors=True)
    return final


# -- export ----------------------------------------------------------------------------------
def module_policy(module: Any, side: str, source: dict[str, Any] | None = None,
                  check_batch: int = 64) -> MLPPolicy:
    """An RLlib PPO torch module's actor (encoder + policy head) as an ``MLPPolicy``.

    The layers are read off the module (its ``nn.Linear`` layers and their activations, in
    order); the NumPy network is then checked against the module's own ``forward_inference``
    on random observations, so a module that is not a plain MLP (layer norm, a free log std,
    a recurrent encoder) fails here with ``ValueError`` rather than exporting wrong actions.
    A module whose input is wider than its actor's (:class:`CentralCriticPPOTorchRLModule`)
    gets random inputs of its own width and the NumPy actor their leading part: the check
    also fails if its actions depended on the central part.
    """
    import torch
    from torch import nn

    names = {nn.Tanh: "tanh", nn.ReLU: "relu", nn.ELU: "elu", nn.SiLU: "silu",
             nn.Sigmoid: "sigmoid"}
    encoder = getattr(module.encoder, "actor_encoder", None)
    if encoder is None:  # vf_share_layers=True: one encoder for the actor and the critic
        encoder = module.encoder.encoder
    weights: list[np.ndarray] = []
    biases: list[np.ndarray] = []
    acts: list[str] = []
    for part in (encoder, module.pi):
        for layer in part.modules():
            if isinstance(layer, nn.Linear):
                weights.append(layer.weight.detach().cpu().numpy().T.copy())
                biases.append(layer.bias.detach().cpu().numpy().copy())
                acts.append("linear")
            elif type(layer) in names and acts:
                acts[-1] = names[type(layer)]
            elif type(layer) in names or (not list(layer.children())
                                           and any(True for _ in layer.parameters(False))):
                raise ValueError(f"cannot export the {side} module: layer "
                                 f"{type(layer).__name__} is not part of a plain MLP")
    act_dim = int(np.prod(module.action_space.shape))
    output = "mean_log_std" if weights[-1].shape[1] == 2 * act_dim else "mean"
    policy = MLPPolicy(weights, biases, acts, side, act_dim, output, source)
    width = policy.obs_dim
    if getattr(module, "observation_space", None) is not None:
        width = int(np.prod(module.observation_space.shape))
    obs = np.random.default_rng(0).standard_normal((check_batch, width))
    with torch.no_grad():
        ref = module.forward_inference({"obs": torch.as_tensor(obs, dtype=torch.float32)})
    ref_out = ref["action_dist_inputs"].cpu().numpy()
    got = policy.forward(obs[:, :policy.obs_dim].astype(np.float32))
    if got.shape != ref_out.shape or not np.allclose(got, ref_out, rtol=1e-4, atol=1e-5):
        raise ValueError(f"cannot export the {side} module: its NumPy copy disagrees with "
                         "RLlib's forward pass (not a plain MLP actor)")
    return policy


def export_modules(algo: Any, args: RLlibArgs, prefix: str, timesteps: int
                   ) -> dict[str, MLPPolicy]:
    """Export every module of the run to ``<prefix>_<module>.npz`` in the run folder."""
    import ray

    cfg = args.hunting_config()
    out = {}
    for module in args.modules():
        source = {"trainer": "rllib-ppo", "ray": ray.__version__, "module": module,
                  "run_dir": str(args.run_dir()), "timesteps": int(timesteps),
                  "n_robots": cfg.n_robots, "obs_obstacles": cfg.obs_obstacles}
        policy = module_policy(algo.get_module(module), module, source)
        policy.save(args.run_dir() / f"{prefix}_{module}.npz")
        out[module] = policy
    return out
