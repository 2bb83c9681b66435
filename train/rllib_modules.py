"""An RLlib run's modules on disk: the algorithm checkpoint (written atomically), one module's
weights loaded from an earlier run, which modules learn, and the export of a PPO module's actor
to a NumPy ``MLPPolicy`` (``hunting_env.mlp_policy``) checked against RLlib's own forward pass.
"""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hunting_env.policies.mlp import MLPPolicy

from .rllib_args import CHECKPOINT, RLlibArgs, module_checkpoint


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
    obs = np.random.default_rng(0).standard_normal((check_batch, policy.obs_dim))
    with torch.no_grad():
        ref = module.forward_inference({"obs": torch.as_tensor(obs, dtype=torch.float32)})
    ref_out = ref["action_dist_inputs"].cpu().numpy()
    got = policy.forward(obs.astype(np.float32))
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
