"""The package's layout rules, read from the sources (no import runs): imports point one way, the
compiled kernels import only kernels, and no file of the core does several jobs' worth of lines;
and the import paths of the modules that moved (2.0) are those modules (this one imports).

The import graph is built from every ``import`` statement of every module under ``hunting_env/``,
``baselines/`` and ``train/`` (installed as ``hunting_env.baselines`` / ``hunting_env.train``) —
at the top of a module, inside functions (a deferred import still closes a circle, it only
hides it until the call) and under ``if TYPE_CHECKING:`` — with relative imports resolved. An
edge goes to the module named (``from .a import b``: to ``a.b`` when ``b`` is a module, else to
``a``); a package's ``__init__`` is not counted as imported by its submodules' imports (Python
runs it first, but it is the package's front door, not a dependency of the module).
"""

from __future__ import annotations

import ast
import importlib.util
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

from hunting_env._aliases import MOVED

PACKAGE = Path(__file__).resolve().parent.parent / "hunting_env"
CORE = "hunting_env.core"
KERNELS = "hunting_env.core.kernels"

MAX_LINES = 500
"""A source file longer than this does several jobs: split it by job."""
ROOT = PACKAGE.parent
SOURCE_FOLDERS = ("hunting_env", "baselines", "train")
"""What the length rule covers (the installed code: ``baselines`` and ``train`` install as
``hunting_env.baselines`` / ``hunting_env.train``)."""
LONG_FILES_ALLOWED = {
    # The PettingZoo env's docstring is its user reference in Gymnasium's section order
    # (spaces, rewards, episode end, infos, arguments: ~230 lines of tables); the code is ~280.
    "hunting_env/envs/pettingzoo.py": "the env's reference docstring",
    # One class, HuntingBatchEnv, whose reset/step/autoreset contract is one piece (the
    # views and the SB3 VecEnvs build on it); its docstring states the autoreset modes.
    "hunting_env/envs/batch.py": "one class: the batch env's step/reset/autoreset contract",
    # The robots' controllers as predict() policies (428 lines) plus their registration with
    # hunting_env.registry beside the classes it registers.
    "baselines/controllers.py": "the controllers and their registration",
    # RLlib's vector env over HuntingBatchEnv and the EnvRunner that steps it: one contract
    # with RLlib's EnvRunner (episode pieces, spaces, the batched fast path and its fallback).
    "train/rllib_vector.py": "the batched EnvRunner and its vector env, one RLlib contract",
    # HuntingConfig: one frozen dataclass whose every field is documented where it is declared
    # (the docstrings are the reference the docs and error messages point to), then the table
    # of its rules beside it; v2's switches took it past the limit.
    "hunting_env/core/config/fields.py": "HuntingConfig's documented fields and their rules",
}
"""Source files (paths from the project root) allowed above MAX_LINES, each with why."""

KNOWN_CYCLES: list[list[str]] = []
"""Import circles still allowed, each with who removes it (sorted module names)."""

KERNEL_EXTERNAL = {"numba", "numpy", "math"}
"""Third-party (and not-stdlib-listed) top-level packages a kernel module may import."""


INSTALLED_AS = {"hunting_env": "hunting_env", "baselines": "hunting_env.baselines",
                "train": "hunting_env.train"}
"""Each source folder → the dotted package it installs as (pyproject.toml's package-dir)."""


@cache
def _modules() -> dict[str, Path]:
    """Dotted module name (as installed) → its file, for every module under SOURCE_FOLDERS."""
    found = {}
    for folder, package in INSTALLED_AS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = [package, *path.relative_to(ROOT / folder).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


def _resolve(module: str, path: Path, level: int, name: str | None) -> str:
    """The absolute dotted name of ``from <level dots><name> import …`` in ``module``."""
    if level == 0:
        return name or ""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for _ in range(level - 1):
        package = package.rpartition(".")[0]
    return f"{package}.{name}" if name else package


@cache
def _imports(module: str) -> frozenset[str]:
    """Every module ``module`` imports (absolute dotted names, ours and others')."""
    path = _modules()[module]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, path, node.level, node.module)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                out.add(sub if sub in _modules() or sub in MOVED else base)
    return frozenset(out)


def _graph() -> dict[str, set[str]]:
    """Our modules → the modules of ours they import (self-imports dropped; an old import path
    counted as the module it is)."""
    ours = _modules()
    return {m: {d for d in (MOVED.get(i, i) for i in _imports(m)) if d in ours and d != m}
            for m in ours}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (each a circle of imports),
    sorted (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def test_the_graph_sees_relative_and_deferred_imports() -> None:
    """The reader resolves ``from . import x``, ``from .a import f`` and imports inside
    functions (the kinds that made the kernels' old circle), so an empty answer means none."""
    assert f"{CORE}.threads" in _imports(f"{CORE}.world")  # from . import threads
    assert f"{KERNELS}.physics" in _imports(f"{CORE}.threads")  # from .kernels.physics import …
    assert f"{CORE}.guidance" in _imports(f"{CORE}.worker")  # inside a function
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_package_imports_in_no_circle() -> None:
    """No circle of imports among the modules of ``hunting_env``, ``hunting_env.baselines`` and
    ``hunting_env.train`` (the core included: Python modules → ``threads``, the dispatcher →
    ``kernels``), but the KNOWN_CYCLES, each still there (an entry that is gone must go too)."""
    assert "hunting_env.baselines.evaluate.run" in _modules()  # baselines/ and train/ are read
    assert "hunting_env.train.predators" in _modules()
    cycles = _cycles(_graph())
    for c in cycles:
        print("import circle:", " ↔ ".join(c))
    new = [c for c in cycles if c not in KNOWN_CYCLES]
    assert new == [], f"import circles: {new}"
    gone = [c for c in KNOWN_CYCLES if c not in cycles]
    assert gone == [], f"no longer circles, remove from KNOWN_CYCLES: {gone}"


def test_the_kernels_dispatcher_and_python_side_import_one_way() -> None:
    """The kernels' old circle stays broken: ``threads`` imports kernels and no Python-side
    module of the core; no kernel imports ``threads``, ``guidance``, ``prey`` or ``observe``."""
    graph = _graph()
    assert {d for d in graph[f"{CORE}.threads"] if d.startswith(CORE + ".")} <= {
        m for m in _modules() if m.startswith(KERNELS + ".")}
    python_side = {f"{CORE}.{name}" for name in ("threads", "guidance", "prey", "observe",
                                                 "events", "world", "sim", "state")}
    for module, deps in graph.items():
        if module.startswith(KERNELS + "."):
            assert not deps & python_side, (module, deps & python_side)


def test_kernels_import_only_kernels_numba_numpy_and_the_standard_library() -> None:
    """A kernel module (``hunting_env/core/kernels/``, pure ``@njit`` code) never imports the
    dispatcher that runs it (``threads``) nor any Python-side module: only other kernels,
    numba, numpy, math and the standard library."""
    kernel_modules = [m for m in _modules() if m.startswith(KERNELS + ".")]
    assert len(kernel_modules) >= 10
    for module in kernel_modules:
        for dep in _imports(module):
            top = dep.partition(".")[0]
            if top == "hunting_env":
                assert dep == KERNELS or dep.startswith(KERNELS + "."), f"{module} imports {dep}"
            else:
                allowed = top in KERNEL_EXTERNAL or top in sys.stdlib_module_names
                assert allowed or top == "__future__", f"{module} imports {dep}"


def test_no_source_file_is_longer_than_the_limit_but_the_listed_ones() -> None:
    """Every file of the installed code (SOURCE_FOLDERS) has at most MAX_LINES lines, except
    those listed in LONG_FILES_ALLOWED (each entry says why); an entry whose file is short
    again goes."""
    lengths = {p.relative_to(ROOT).as_posix(): len(p.read_text(encoding="utf-8").splitlines())
               for folder in SOURCE_FOLDERS for p in (ROOT / folder).rglob("*.py")}
    too_long = {name: n for name, n in lengths.items()
                if n > MAX_LINES and name not in LONG_FILES_ALLOWED}
    assert too_long == {}, f"split these by job (limit {MAX_LINES} lines): {too_long}"
    stale = {name for name in LONG_FILES_ALLOWED if lengths.get(name, 0) <= MAX_LINES}
    assert stale == set(), f"no longer long, remove from LONG_FILES_ALLOWED: {stale}"


def test_every_subpackage_is_in_the_wheel() -> None:
    """Every folder of ``hunting_env/`` with an ``__init__.py`` is listed in pyproject.toml's
    ``packages`` (setuptools installs only those: an unlisted subpackage works in the checkout
    and is missing from the wheel)."""
    import tomllib

    listed = set(tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())
                 ["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(PACKAGE.parent).parts)
             for p in PACKAGE.rglob("__init__.py")}
    assert found - listed == set(), f"add to pyproject.toml packages: {sorted(found - listed)}"


# -- the modules that moved (2.0) and their old import paths ---------------------------------------
def test_our_code_imports_no_old_path() -> None:
    """The installed code (hunting_env/, baselines/, train/) imports every moved module by its
    new path (the old ones are for users' code and saved files); no shim file is left behind."""
    old = {m: sorted(_imports(m) & MOVED.keys()) for m in _modules()}
    assert {m: o for m, o in old.items() if o} == {}
    for name in MOVED:
        stem = name.removeprefix("hunting_env.").replace(".", "/")
        assert not (PACKAGE / f"{stem}.py").exists(), f"a shim file of {name} is back"
        assert MOVED[name] in _modules(), f"{name} → {MOVED[name]}: no such module"


def test_old_import_paths_are_the_new_modules() -> None:
    """In a fresh process, each old path (``hunting_env.batch``, ``hunting_env.env``, …) gives THE
    SAME module object as its new path, however it is reached: ``import``, ``from … import``,
    ``importlib.import_module``, the package's attribute before any import, and unpickling a
    reference saved under the old path; the module keeps its own name and spec, and patching an
    attribute through one name patches it for both."""
    if importlib.util.find_spec("stable_baselines3") is None:  # hunting_env.sb3 imports it
        pytest.skip("needs the [train] extra")
    code = f"""
import importlib, pickle, sys
import hunting_env
moved = {MOVED!r}
for i, (old, new) in enumerate(moved.items()):
    short = old.rpartition(".")[2]
    assert old not in sys.modules, old
    if i % 2:  # half reached first by the package attribute, half by an import statement
        module = getattr(hunting_env, short)
    else:
        module = importlib.import_module(old)
    assert module is importlib.import_module(new) is sys.modules[old] is sys.modules[new], old
    assert getattr(hunting_env, short) is module, old
    assert module.__name__ == new and module.__spec__.name == new, (old, module.__spec__)
    exec(f"import {{old}} as by_import; from {{old}} import __name__ as by_from")
    assert by_import is module and by_from == new, old
from hunting_env.batch import HuntingBatchEnv
from hunting_env.envs.batch import HuntingBatchEnv as new_class
assert HuntingBatchEnv is new_class
assert pickle.loads(b"chunting_env.batch\\nHuntingBatchEnv\\n.") is new_class
assert pickle.loads(b"chunting_env.env\\nHuntingEnv\\n.") is hunting_env.envs.pettingzoo.HuntingEnv
assert b"hunting_env.envs.batch" in pickle.dumps(new_class)  # saved from now on: the new path
import hunting_env.sb3
hunting_env.sb3.vec_rows = "patched"
assert hunting_env.envs.sb3.vec_rows == "patched"
print("ok", len(moved))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0 and out.stdout.split() == ["ok", str(len(MOVED))], out.stderr


def test_python_dash_m_runs_a_moved_tool_by_its_old_path() -> None:
    """``python -m hunting_env.sweep --help`` (as before the move) runs
    ``hunting_env.analysis.sweep`` as ``__main__``: its own usage, exit status 0."""
    old = subprocess.run([sys.executable, "-m", "hunting_env.sweep", "--help"],
                         capture_output=True, text=True, timeout=120)
    new = subprocess.run([sys.executable, "-m", "hunting_env.analysis.sweep", "--help"],
                         capture_output=True, text=True, timeout=120)
    assert old.returncode == 0 and "usage:" in old.stdout, old.stderr
    assert old.stdout == new.stdout
