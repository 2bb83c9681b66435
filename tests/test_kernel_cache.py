"""The kernels' disk cache is renewed when any source they compile in changes
(``hunting_env.core.kernels._cache``), not only when their own file does (numba's rule)."""

from __future__ import annotations

import ast
import importlib
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from numba import njit
from numba.core.registry import CPUDispatcher

from hunting_env.core.kernels import _cache as _kernel_cache

CORE = Path(_kernel_cache.ROOT)
MODULES = tuple(importlib.import_module("hunting_env.core." + name.removesuffix(".py")
                                        .replace("/", ".")) for name in _kernel_cache.DEPENDS)


def _fresh_python(code: str, cache: Path) -> str:
    """The stdout of ``code`` run in a fresh interpreter whose numba cache is ``cache``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    env.pop("NUMBA_CACHE_LOCATOR_CLASSES", None)
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=120, check=True).stdout


def _kernel_imports(name: str) -> set[str]:
    """The kernel files (``DEPENDS`` names: paths relative to ``hunting_env/core``) whose names
    ``name`` imports (``from .x import f``: what its compiled functions can call and the
    constants they freeze)."""
    path = CORE / name
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level >= 1 and node.module:
            folder = path.parent
            for _ in range(node.level - 1):
                folder = folder.parent
            file = (folder / (node.module.replace(".", "/") + ".py")).relative_to(CORE)
            if file.as_posix() in _kernel_cache.DEPENDS:
                found.add(file.as_posix())
    return found


def _cached_njit(path: Path) -> bool:
    return re.search(r"^@njit\(.*cache=True", path.read_text(), re.MULTILINE) is not None


def test_depends_lists_every_kernel_file_a_kernel_file_compiles_in() -> None:
    """DEPENDS is each kernel file's imports of other kernel files, closed transitively, and
    every file of this folder that defines a cached numba function is a kernel file."""
    for name, deps in _kernel_cache.DEPENDS.items():
        closure, todo = set(), list(_kernel_imports(name))
        while todo:
            dep = todo.pop()
            if dep not in closure:
                closure.add(dep)
                todo.extend(_kernel_imports(dep))
        closure.discard(name)
        assert set(deps) == closure, f"DEPENDS[{name!r}] = {deps}, its imports need {closure}"
    # The kernel sources: every file of the core that defines a cached numba function, and
    # every module of kernels/ (its constants are compiled in too) but the cache's own.
    cached = {p.relative_to(CORE).as_posix() for p in CORE.rglob("*.py") if _cached_njit(p)}
    kernels = {p.relative_to(CORE).as_posix() for p in (CORE / "kernels").glob("*.py")
               if p.name not in ("__init__.py", "_cache.py")}
    assert "kernels/physics.py" in cached and "kernels/guidance_params.py" not in cached
    assert set(_kernel_cache.DEPENDS) == cached | kernels
    # Elsewhere in the package a cached kernel must stand alone (numba's own stamp suffices).
    for path in CORE.parent.rglob("*.py"):
        text = path.read_text()
        if not path.is_relative_to(CORE) and _cached_njit(path):
            assert not re.search(r"^from \S*\b(kernels|_start_kernels)\b", text, re.MULTILINE), path


def test_every_cached_kernel_is_stamped_with_its_sources() -> None:
    """Every cached dispatcher of the kernel modules uses the kernels' locator, stamped with its
    own file and its DEPENDS, and caches where numba's own locator would."""
    seen = 0
    for module in MODULES:
        name = Path(module.__file__).relative_to(CORE).as_posix()
        for obj in vars(module).values():
            if not (isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == module.__name__
                    and obj._cache.__class__.__name__ == "FunctionCache"):
                continue
            locator = obj._cache._impl.locator
            assert isinstance(locator, _kernel_cache.KernelSourcesLocator), obj
            expected = (str(CORE / name), *(str(CORE / d) for d in _kernel_cache.DEPENDS[name]))
            assert locator.get_source_stamp() == _kernel_cache.sources_stamp(expected)
            inner = locator._inner
            assert type(inner) in _kernel_cache.KernelSourcesLocator._standard
            assert locator.get_cache_path() == inner.get_cache_path()
            seen += 1
    assert seen > 50  # the kernels themselves, not only a few helpers


def test_the_stamp_changes_with_any_of_its_files(tmp_path: Path) -> None:
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    stamp = _kernel_cache.sources_stamp.__wrapped__
    before = stamp((str(b), str(a)))
    a.write_text("x = 3\n")  # same size, same second
    assert stamp((str(b), str(a))) != before
    assert stamp((str(b),)) == stamp((str(b),))


@pytest.mark.parametrize("renew", [True, False])
def test_a_cached_caller_picks_up_its_callees_change(tmp_path: Path, renew: bool) -> None:
    """End to end, in fresh interpreters: ``b.f`` (cached) inlines ``a.g`` from another file;
    after ``a.py`` changes, ``f`` returns the new value with the kernels' locator installed for
    the folder. Without it (``renew=False``) numba serves the old machine code — the stale
    result the locator exists for (checked here so that this test would notice if the setup
    stopped showing it)."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "b.py").write_text(textwrap.dedent("""
        from numba import njit
        from .a import g

        @njit(cache=True)
        def f():
            return g()
    """))
    run = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        if {renew!r}:
            from hunting_env.core.kernels import _cache as kc
            kc.install(kc.SourcesLocator.for_folder({str(pkg)!r},
                                                     {{"a.py": (), "b.py": ("a.py",)}}))
        from pkg.b import f
        print(f())
    """)
    results = []
    for value in (1, 2):
        (pkg / "a.py").write_text(textwrap.dedent(f"""
            from numba import njit

            @njit(cache=True, inline="always")
            def g():
                return {value}
        """))
        results.append(_fresh_python(run, tmp_path / "cache").strip())
    assert results == (["1", "2"] if renew else ["1", "1"])


def test_the_compile_clock_counts_compilations_and_announces_the_next_once() -> None:
    """``compile_seconds`` grows by a compilation's time; an ``on_next_compile`` callback runs
    once, at the start of the next compilation (a second one does not call it again)."""
    kc = _kernel_cache
    calls: list[float] = []
    before = kc.compile_seconds()
    kc.on_next_compile(lambda: calls.append(kc.compile_seconds()))
    f = njit(lambda x: x + 1)  # no cache: compiled here, for each argument type
    assert f(1) == 2
    assert calls == [before]  # called before the compilation was counted
    assert f(2.5) == 3.5
    assert len(calls) == 1
    assert kc.compile_seconds() > before


def test_a_function_loaded_from_the_cache_is_no_compilation(tmp_path: Path) -> None:
    """In fresh interpreters: the first run of a cached function compiles it (the clock counts
    it, the callback runs); the second loads it from the cache (neither)."""
    (tmp_path / "mod.py").write_text(textwrap.dedent("""
        from numba import njit

        @njit(cache=True)
        def f(x):
            return 2 * x
    """))
    run = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        from hunting_env.core.kernels import _cache as kc
        kc.on_next_compile(lambda: print("compiling"))
        from mod import f
        assert f(21) == 42
        print(kc.compile_seconds() > 0)
    """)
    outs = [_fresh_python(run, tmp_path / "cache").split() for _ in range(2)]
    assert outs == [["compiling", "True"], ["False"]]


def test_the_library_says_once_when_it_compiles_its_kernels(tmp_path: Path) -> None:
    """In fresh interpreters with an empty cache: the first compilation of one of this
    package's kernels logs ``COMPILE_NOTICE`` on stderr, once (two kernels compiled, one line);
    a user's own njit function does not; with the kernels cached, nothing is said."""
    run = textwrap.dedent("""
        import numpy as np
        from numba import njit
        from hunting_env.core.kernels.events import sum_rows
        from hunting_env.core.kernels.ring import latch_formation
        njit(lambda x: x + 1)(1)  # not ours: no notice
        import sys; print("user function compiled", file=sys.stderr, flush=True)
        rp, pp = np.zeros((1, 3, 2)), np.ones((1, 2))
        latch_formation(rp, pp, np.zeros((1, 3), bool), 2.0, 2.5, np.empty((1, 3)))
        sum_rows(np.ones((2, 3)), np.empty(2))
    """)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("NUMBA_CACHE_LOCATOR_CLASSES", None)
    errs = [subprocess.run([sys.executable, "-c", run], env=env, capture_output=True, text=True,
                           timeout=120, check=True).stderr for _ in range(2)]
    notice = _kernel_cache.COMPILE_NOTICE
    assert errs[0].count(notice) == 1
    assert errs[0].index("user function compiled") < errs[0].index(notice)
    assert notice not in errs[1]  # loaded from the cache


def test_the_cache_state_names_an_empty_or_a_found_cache(tmp_path: Path) -> None:
    """``cache_state`` (the pytest header's line) says 'empty' while the physics kernel's cache
    index is missing and 'found' once it is there, naming the folder (in a fresh interpreter
    with an empty cache; the index is written here by hand: compiling it takes a minute)."""
    run = textwrap.dedent("""
        import os
        from hunting_env.core._kernel_cache import cache_state
        from hunting_env.core.kernels.physics import step_physics
        print(cache_state())
        index = step_physics._cache._cache_file._index_path
        os.makedirs(os.path.dirname(index), exist_ok=True)
        open(index, "wb").close()
        print(cache_state())
    """)
    lines = _fresh_python(run, tmp_path / "cache").splitlines()
    assert lines[0].startswith("numba kernel cache: empty") and str(tmp_path) in lines[0]
    assert lines[1].startswith("numba kernel cache: found") and str(tmp_path) in lines[1]


def test_warm_compiles_nothing_once_the_kernels_are_cached() -> None:
    """``warm_cache`` steps every kind of step; in this process (the kernels are compiled or
    loaded by now) a second call compiles nothing, and the cache is found."""
    from hunting_env.core.warm import warm_cache

    warm_cache()
    assert warm_cache() == 0.0
    from hunting_env.core._kernel_cache import cache_state

    assert cache_state().startswith("numba kernel cache: found")


def test_the_old_module_path_gives_the_same_cache_functions() -> None:
    """``hunting_env.core._kernel_cache`` (the path the CLI, the evaluation and the tests'
    header import) gives the kernels' cache module's own objects, not copies with a clock of
    their own."""
    from hunting_env.core import _kernel_cache as old

    for name in old.__all__:
        if name == "cache_state":  # its own: it reads a kernel's cache index
            continue
        assert getattr(old, name) is getattr(_kernel_cache, name), name
