"""Optional extras: which ``pip`` extra provides a module, and the one-line hint that says so.

The core (``pip install hunting-env``: numpy, numba, gymnasium, pettingzoo) runs the envs and
the renderer; everything else comes with an extra (``pyproject.toml``). A feature that needs
one calls :func:`require` (import, or a :class:`MissingExtraError` naming the install command)
or :func:`check_installed` (the same test without importing, to refuse before any work); the
``hunting-env`` command turns any such error, or a plain ``ModuleNotFoundError`` for a module
listed here, into one line (:func:`hint`).
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Iterable
from types import ModuleType

EXTRAS: dict[str, tuple[str, str]] = {
    # import name: (distribution on PyPI, extra that installs it)
    "stable_baselines3": ("stable-baselines3", "train"),
    "torch": ("torch", "train"),
    "tensorboard": ("tensorboard", "train"),
    "tqdm": ("tqdm", "train"),
    "rich": ("rich", "train"),
    "matplotlib": ("matplotlib", "render"),
    "imageio": ("imageio", "render"),
    "PIL": ("pillow", "render"),
    "pygame": ("pygame-ce", "render"),
    "moviepy": ("moviepy", "render"),
    "supersuit": ("supersuit", "interop"),
    "torchrl": ("torchrl", "interop"),
    "pytest": ("pytest", "dev"),
    "hypothesis": ("hypothesis", "dev"),
    "mpe2": ("mpe2", "bench"),
    "vmas": ("vmas", "bench"),
}
"""Top-level import name → (distribution, extra)."""

CPU_TORCH = "pip install torch --index-url https://download.pytorch.org/whl/cpu"
"""PyTorch's CPU-only build (PyPI's default torch on Linux is the multi-GB CUDA build)."""


def install_command(extra: str) -> str:
    """The command that installs ``extra``, e.g. ``pip install "hunting-env[train]"`` (from a
    clone, ``pip install -e ".[train]"`` does the same)."""
    return f'pip install "hunting-env[{extra}]"'


class MissingExtraError(ImportError):
    """An optional dependency is not installed; the message names the command that installs
    it."""


def missing_extra(module: str, what: str) -> MissingExtraError:
    """The error for ``what`` (e.g. "loading a .zip policy") lacking the top-level ``module``."""
    root = module.split(".")[0]
    dist, extra = EXTRAS.get(root, (root, ""))
    if not extra:
        return MissingExtraError(f"{what} needs {dist}: pip install {dist}", name=root)
    msg = f"{what} needs {dist} (the [{extra}] extra): {install_command(extra)}"
    if extra == "train":
        msg += f" (for the CPU-only torch, first: {CPU_TORCH})"
    return MissingExtraError(msg, name=root)


def require(module: str, what: str) -> ModuleType:
    """Import ``module``, or raise :class:`MissingExtraError` if it (or its top-level package)
    is not installed. An ImportError from inside an installed package is not hidden."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is not None and module.split(".")[0] == exc.name.split(".")[0]:
            raise missing_extra(module, what) from None
        raise


def check_installed(modules: Iterable[str], what: str) -> None:
    """Raise :class:`MissingExtraError` for the first of ``modules`` that is not installed,
    without importing any of them (so a command can refuse before doing any work)."""
    for module in modules:
        if importlib.util.find_spec(module.split(".")[0]) is None:
            raise missing_extra(module, what)


def hint(exc: BaseException, what: str = "this command") -> str | None:
    """One line for an ImportError caused by a missing optional module (``what`` names the
    feature when the error does not already); None for any other error (which should then
    surface as it is)."""
    if isinstance(exc, MissingExtraError):
        return str(exc)
    if isinstance(exc, ModuleNotFoundError) and exc.name:
        root = exc.name.split(".")[0]
        if root in EXTRAS:
            return str(missing_extra(root, what))
    return None


__all__ = ["EXTRAS", "MissingExtraError", "check_installed", "hint", "install_command",
           "missing_extra", "require"]
