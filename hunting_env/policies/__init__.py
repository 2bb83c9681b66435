"""The trained policies shipped with the package, by name — found after ``pip install`` too.

::

    from hunting_env import policies
    policies.list()           # ['predators_residual', 'predators_shielded', 'prey_ppo']
    policies.path("residual", "robot")  # …/hunting_env/baselines/policies/predators_residual.npz
    model = policies.load("prey_ppo")  # an SB3 PPO model; the file holds no code

and on the command line, wherever a policy file goes: ``hunting-env evaluate --predators
residual --prey ppo``, ``hunting-env train prey --predators residual``.

Each policy has its full name (the file's stem) and a short name for its side: ``residual``
and ``shielded`` as predators, ``ppo`` as prey. The files are Stable-Baselines3 PPO models in
the code-free
``.npz`` format of :mod:`hunting_env.policies.sb3_npz` (numeric arrays and one JSON string,
read with ``np.load(allow_pickle=False)``; package data of ``hunting_env.baselines``): loading
one cannot run code, whoever made the file.

The from-scratch PPO predators (``predators_ppo``) are no longer shipped: they touch an
obstacle in 73–82 % of episodes (``docs/training.md``). ``predators_residual`` corrects the
paper's controller under its safety filter; ``predators_shielded`` is trained from scratch
(``--robot-action shielded --features set``): each robot's own command through the same
safety filter, one set of weights for any N (``hunting_env.policies.features.for_n_robots``).
"""

from __future__ import annotations

import builtins
from importlib import resources
from pathlib import Path
from typing import Any

SHIPPED: dict[str, dict[str, str]] = {
    "predators_residual": {"side": "robot", "short": "residual", "robot_action": "residual",
                           "about": "PPO predators whose actions correct the paper's "
                                    "controller (robot_action='residual')"},
    "predators_shielded": {"side": "robot", "short": "shielded", "robot_action": "shielded",
                           "about": "PPO predators from scratch, any N (set features), direct "
                                    "commands through the safety filter "
                                    "(robot_action='shielded')"},
    "prey_ppo": {"side": "prey", "short": "ppo", "robot_action": "direct",
                 "about": "PPO prey trained against the paper's controller"},
}
"""Full name → its side (``robot`` / ``prey``), short name, ``robot_action`` and a line."""

SIDES = ("robot", "prey")


def _folder() -> Path:
    return Path(str(resources.files("hunting_env.baselines").joinpath("policies")))


def list(side: str | None = None) -> builtins.list[str]:  # noqa: A001 - the documented name
    """The full names of the shipped policies (of one ``side``: ``robot`` or ``prey``)."""
    if side is not None and side not in SIDES:
        raise ValueError(f"side={side!r} is invalid: allowed one of {SIDES} or None")
    return [n for n, info in SHIPPED.items() if side is None or info["side"] == side]


def name(spec: str, side: str | None = None) -> str | None:
    """The full name ``spec`` stands for (a full name, or a short one of ``side``), or None."""
    if spec in SHIPPED and (side is None or SHIPPED[spec]["side"] == side):
        return spec
    if side is not None:
        for full, info in SHIPPED.items():
            if info["side"] == side and info["short"] == spec:
                return full
    return None


def path(spec: str, side: str | None = None) -> Path:
    """The file of a shipped policy by full name (or short name with ``side``); ``ValueError``
    listing the names otherwise."""
    full = name(spec, side)
    if full is None:
        shorts = sorted({i["short"] for i in SHIPPED.values() if side in (None, i["side"])})
        which = f" {side}" if side else ""
        raise ValueError(f"shipped{which} policy {spec!r} is invalid: allowed one of "
                         f"{list(side)}" + (f" or {shorts}" if side else ""))
    file = _folder() / f"{full}.npz"
    if not file.is_file():
        raise FileNotFoundError(f"the shipped policy {full!r} is missing from this installation "
                                f"({file}): reinstall hunting-env")
    return file


def load(spec: str, side: str | None = None, device: str = "cpu") -> Any:
    """A shipped policy as an SB3 model (``hunting_env.policies.sb3_npz``: no code in the
    file; needs the ``[train]`` extra)."""
    from . import safe_load

    return safe_load.load_sb3(path(spec, side), device=device)


__all__ = ["SHIPPED", "list", "load", "name", "path"]
