"""The allow-lists of the policy loaders: which classes a policy file may name, and the error a
file that names another one raises.

A policy file never says *how* to build an object, only *which* one, by name; a loader looks the
name up here and imports the class from this installation. Two loaders share these lists:
``hunting_env.policies.safe_load`` (SB3 ``.zip`` files, without unpickling) and
``hunting_env.policies.sb3_npz`` (the code-free ``.npz`` format). A module of this package that
defines an SB3 features extractor registers its class in :data:`FEATURES_EXTRACTORS`.
Nothing here imports torch or SB3 at import time.
"""

from __future__ import annotations

import importlib
import inspect
from typing import Any


class UnsafeModelError(ValueError):
    """A model file that a safe load refuses: loading it needs a pickle (code from the file), or
    it names a class off these allow-lists, or (an ``.npz``) it strays from its format."""


FEATURES_EXTRACTORS: dict[str, str] = {
    "stable_baselines3.common.torch_layers:FlattenExtractor": "SB3's default: the observation "
                                                              "as it is",
    "hunting_env.policies.features:RobotSetFeatures": "the permutation-invariant any-N "
                                                      "extractor of robot observations",
}
"""``module:qualname`` of the SB3 features-extractor classes a policy may use → a line about
each: the allow-list of both a ``.zip``'s plain-data ``policy_kwargs`` pickle and an
``.npz``'s ``features_extractor_class`` (``hunting_env.policies.sb3_npz``). The class is
imported from this installation by that name, never from the file; a module of this package
that defines an extractor adds its class here (an entry is a promise that importing the module
and building the class from JSON arguments runs no code of the file's choosing). The same dict
is ``hunting_env.policies.safe_load.FEATURES_EXTRACTORS``."""

POLICY_CLASSES: dict[str, str] = {
    "stable_baselines3.common.policies:ActorCriticPolicy": "PPO",
    "stable_baselines3.sac.policies:SACPolicy": "SAC",
}
"""``module:qualname`` of the policy classes a file may name → the algorithm that runs it
(PPO's ``MlpPolicy`` is ``ActorCriticPolicy``, SAC's is ``SACPolicy``)."""

ACTIVATIONS = ("Tanh", "ReLU", "ELU", "LeakyReLU", "SiLU", "GELU", "Sigmoid", "Softplus",
               "Mish")
"""``torch.nn`` activation classes ``policy_kwargs.activation_fn`` may name."""
OPTIMIZERS = ("Adam", "AdamW", "RMSprop", "SGD")
"""``torch.optim`` classes ``policy_kwargs.optimizer_class`` may name."""


DROPPED_KWARGS = {"observation_space", "action_space", "lr_schedule"}
"""Constructor parameters of a policy that the algorithm passes itself (never in a file)."""


def import_name(name: str) -> Any:
    """The object ``"module:qualname"`` names, imported from this installation (the callers
    check ``name`` against an allow-list first)."""
    module, _, qualname = name.partition(":")
    obj: Any = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def refuse(where: str, entry: str, what: str) -> ValueError:
    return UnsafeModelError(f"{where}: entry {entry!r} {what}")


def class_name_of(cls: Any) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def kwarg_class_json(key: str, value: Any) -> str | None:
    """The name a class-valued policy argument is written as, or None for another key."""
    if key in ("activation_fn", "optimizer_class"):
        import torch

        where, allowed, what = ((torch.nn, ACTIVATIONS, "torch.nn activations")
                                if key == "activation_fn"
                                else (torch.optim, OPTIMIZERS, "torch.optim classes"))
        if getattr(where, getattr(value, "__name__", ""), None) is not value or (
                value.__name__ not in allowed):
            raise ValueError(f"policy_kwargs.{key}={value!r}: allowed one of the {what} "
                             f"{list(allowed)}")
        return value.__name__
    if key == "features_extractor_class":
        name = class_name_of(value) if isinstance(value, type) else repr(value)
        if name not in FEATURES_EXTRACTORS:
            raise ValueError(f"policy_kwargs.features_extractor_class={name!r}: allowed one of "
                             f"{sorted(FEATURES_EXTRACTORS)} (safe_load.FEATURES_EXTRACTORS)")
        return name
    return None


def kwargs_from_json(kwargs: Any, policy_cls: type, where: str) -> dict[str, Any]:
    """The policy's constructor arguments from ``meta.policy_kwargs``: every key a parameter of
    ``policy_cls``, the classes looked up by name in the allow-lists."""
    import torch

    if not isinstance(kwargs, dict):
        raise refuse(where, "meta", f"has policy_kwargs={kwargs!r}: allowed a JSON object")
    params = set(inspect.signature(policy_cls.__init__).parameters) - {"self"} - DROPPED_KWARGS
    out: dict[str, Any] = {}
    for key, value in kwargs.items():
        entry = f"meta.policy_kwargs.{key}"
        if key not in params:
            raise refuse(where, entry, f"is not an argument of {policy_cls.__name__}: allowed "
                          f"{sorted(params)}")
        if key == "activation_fn":
            if value not in ACTIVATIONS:
                raise refuse(where, entry, f"is {value!r}: allowed one of {list(ACTIVATIONS)}")
            value = getattr(torch.nn, value)
        elif key == "optimizer_class":
            if value not in OPTIMIZERS:
                raise refuse(where, entry, f"is {value!r}: allowed one of {list(OPTIMIZERS)}")
            value = getattr(torch.optim, value)
        elif key == "features_extractor_class":
            if value not in FEATURES_EXTRACTORS:
                raise refuse(where, entry, f"is {value!r}: allowed one of "
                              f"{sorted(FEATURES_EXTRACTORS)}")
            value = import_name(value)
        out[key] = value
    return out


__all__ = ["ACTIVATIONS", "DROPPED_KWARGS", "FEATURES_EXTRACTORS", "OPTIMIZERS", "POLICY_CLASSES",
           "UnsafeModelError", "class_name_of", "import_name", "kwarg_class_json",
           "kwargs_from_json", "refuse"]
