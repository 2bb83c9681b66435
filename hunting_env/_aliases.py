"""The import paths of modules that moved (2.0) into subpackages, kept without shim files.

A module moved by job (``hunting_env.batch`` → ``hunting_env.envs.batch``) still imports under
its old dotted name, and the old name gives THE SAME module object as the new one, not a copy
that re-exports names: ``import hunting_env.batch``, ``from hunting_env.batch import X``,
``importlib.import_module("hunting_env.env")``, the attribute ``hunting_env.batch`` and
unpickling an object saved under the old path all end at ``sys.modules["hunting_env.envs.batch"]``,
so monkeypatching either name patches both and ``isinstance`` never sees two classes.

How: a finder on ``sys.meta_path`` (installed by ``hunting_env/__init__.py``) answers only the
names in :data:`MOVED`; its loader imports the new module and hands that object back as the
module of the old name (Python then stores it in ``sys.modules`` under the old name too and sets
it as the parent package's attribute). A shim file (``from .envs.batch import *``) would make a
second module with copies of the names: patching one would miss the other, and each move would
leave a file behind. ``python -m <old name>`` runs the new module as ``__main__``.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from types import CodeType, ModuleType

MOVED: dict[str, str] = {
    # the views a user imports and their support → hunting_env.envs
    "hunting_env.env": "hunting_env.envs.pettingzoo",
    "hunting_env.batch": "hunting_env.envs.batch",
    "hunting_env.views": "hunting_env.envs.views",
    "hunting_env.gym_envs": "hunting_env.envs.gym",
    "hunting_env.gym_vector": "hunting_env.envs.gym_vector",
    "hunting_env.sb3": "hunting_env.envs.sb3",
    "hunting_env.infos": "hunting_env.envs.infos",
    "hunting_env.bounds": "hunting_env.envs.bounds",
    "hunting_env.checks": "hunting_env.envs.checks",
    "hunting_env.predictors": "hunting_env.envs.predictors",
    "hunting_env.vector": "hunting_env.envs.vector",
    # the policy formats → hunting_env.policies
    "hunting_env.mlp_policy": "hunting_env.policies.mlp",
    "hunting_env.safe_load": "hunting_env.policies.safe_load",
    # rendering and the analysis tools (their shim files are gone)
    "hunting_env.trails": "hunting_env.render.trails",
    "hunting_env.figures": "hunting_env.analysis.figures",
    "hunting_env.plots": "hunting_env.analysis.plots",
    "hunting_env.sweep": "hunting_env.analysis.sweep",
}
"""Old dotted name → the module it now is (one module object under both names)."""


class _AliasLoader(importlib.abc.Loader):
    """Loads an old name as the module of its new name (imported, not copied)."""

    def __init__(self, new: str) -> None:
        self.new = new

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        module = importlib.import_module(self.new)
        self._spec = module.__spec__  # Python sets __spec__ to the alias's: restored below
        return module

    def exec_module(self, module: ModuleType) -> None:
        module.__spec__ = self._spec  # already run under its new name: nothing to execute

    def get_code(self, fullname: str) -> CodeType:
        """For ``python -m <old name>`` (runpy asks the loader for code): run the new module as
        ``__main__``, with its own package, so its relative imports resolve."""
        return compile(f"import runpy\nrunpy.run_module({self.new!r}, run_name='__main__', "
                       "alter_sys=True)\n", f"<{fullname}: moved to {self.new}>", "exec")


class AliasFinder(importlib.abc.MetaPathFinder):
    """Finds only the old names of :data:`MOVED`; every other import passes it by."""

    def find_spec(self, fullname: str, path: object = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        new = MOVED.get(fullname)
        if new is None:
            return None
        return importlib.util.spec_from_loader(fullname, _AliasLoader(new))


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once, however often the package imports)."""
    if not any(isinstance(f, AliasFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, AliasFinder())
