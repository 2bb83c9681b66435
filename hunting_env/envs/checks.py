"""Input checks shared by the views (PettingZoo, Gymnasium, vector, SB3): each raises a clear
``TypeError``/``ValueError`` naming the argument, before anything is mutated."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import fields
from typing import Any

import numpy as np

from ..core.config import GuidanceParams, HuntingConfig
from ..core.sim import check_action_array
from ..core.sim import check_seed as _core_check_seed

CONFIG_KEYS = tuple(sorted({f.name for f in fields(HuntingConfig)}
                           | {f.name for f in fields(GuidanceParams)}))
"""Every configuration field a view accepts as a keyword (world and controller fields)."""


def check_kwargs(owner: str, overrides: Mapping[str, Any], own: Iterable[str] = ()) -> None:
    """Refuse keywords that are neither configuration fields nor ``owner``'s own arguments,
    worded as Python words it (``owner() got an unexpected keyword argument 'x'``), so that
    clients probing optional keywords (TorchRL's ``GymEnv`` passes ``frameskip``) recognise
    it; the message also lists what is allowed."""
    unknown = [k for k in overrides if k not in CONFIG_KEYS]
    if not unknown:
        return
    more = "".join(f", {k!r}" for k in unknown[1:])
    also = f" (and{more[1:]})" if more else ""
    raise TypeError(f"{owner}() got an unexpected keyword argument {unknown[0]!r}{also}; "
                    f"allowed: {sorted(own)} and the configuration fields {list(CONFIG_KEYS)}")


# The views check seeds and actions with the core's own rules (one implementation):
check_seed = _core_check_seed
check_actions = check_action_array


def check_mask(mask: Any, num_envs: int, name: str = "mask") -> np.ndarray:
    """A (num_envs,) bool array with at least one True (Gymnasium's ``reset_mask`` rules)."""
    m = np.asarray(mask) if isinstance(mask, np.ndarray) else None
    if m is None or m.dtype != np.bool_ or m.shape != (num_envs,) or not m.any():
        raise ValueError(f"{name}={mask!r} is invalid: allowed a NumPy bool array of shape "
                         f"({num_envs},) with at least one True")
    return m
