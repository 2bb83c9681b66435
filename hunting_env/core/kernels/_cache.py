"""numba's on-disk cache of the kernels, invalidated when any source a kernel compiles in changes.

numba (``cache=True``) keys a cached function on its own file's modification time and size
only. A kernel that calls a function of another file (``kernels/guidance.py`` inlines
``kernels/util._wrap``; ``kernels/parallel.py`` compiles every serial kernel into its chunk
drivers) keeps the old
machine code when only that other file changes — e.g. after a ``git pull`` into an editable
install (the README's ``pip install -e``), which rewrites only the files that changed. Its
results would then silently differ from the sources' (numba 0.68 still does not track such
dependencies; numba/numba#8396 and #9563 tried; ``tests/test_kernel_cache.py`` shows it).

So each kernel file (``kernels/*.py``, and ``_start_kernels.py`` beside this folder) gets,
instead of numba's stamp, the SHA-256 of its own content and of every kernel file it compiles
in (``DEPENDS``, checked against the imports by a test): changing one of them recompiles
exactly the kernels that include it. The locator numba would pick
(in-tree ``__pycache__``, ``NUMBA_CACHE_DIR``, the user-wide cache…) still decides where the
cache lives; only the stamp differs. ``NUMBA_CACHE_LOCATOR_CLASSES``, if set, replaces the
locators, this one included (numba's own rule).

Each kernel module imports this one before its first ``@njit(cache=True)``: numba picks a
function's locator when it is decorated.

It also keeps the time this process spent compiling (``compile_seconds``; numba compiles only
what it finds no cached machine code for) and can announce the first compilation
(``on_next_compile``): with an empty cache — the first run after an install or an update —
the kernels take about a minute to compile on 2 cores (README, Performance), which the
commands say rather than seem to hang.
"""

from __future__ import annotations

import hashlib
import logging
import os
import time
import warnings
from collections.abc import Callable
from functools import cache

from numba.core import caching, event

_HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(_HERE)
"""``hunting_env/core``: the folder the names of ``DEPENDS`` are relative to."""

_K = "kernels/"
DEPENDS: dict[str, tuple[str, ...]] = {
    "_start_kernels.py": (),
    _K + "util.py": (),
    _K + "sweep.py": (_K + "util.py",),
    _K + "contacts.py": (_K + "sweep.py", _K + "util.py"),
    _K + "physics.py": (_K + "contacts.py", _K + "sweep.py", _K + "util.py"),
    _K + "ring.py": (_K + "util.py",),
    _K + "trap.py": (_K + "ring.py", _K + "util.py"),
    _K + "events.py": (_K + "ring.py", _K + "trap.py", _K + "util.py"),
    _K + "observe.py": (_K + "ring.py", _K + "util.py"),
    _K + "guidance_params.py": (),
    _K + "guidance_avoid.py": (_K + "guidance_params.py", _K + "util.py"),
    _K + "guidance.py": (_K + "guidance_avoid.py", _K + "guidance_params.py", _K + "util.py"),
    _K + "guidance_rows.py": (_K + "guidance.py", _K + "guidance_avoid.py",
                              _K + "guidance_params.py", _K + "util.py"),
    _K + "prey.py": (_K + "guidance_avoid.py", _K + "guidance_params.py", _K + "observe.py",
                     _K + "ring.py", _K + "util.py"),
    _K + "parallel.py": tuple(_K + name for name in (
        "contacts.py", "events.py", "guidance.py", "guidance_avoid.py", "guidance_params.py",
        "guidance_rows.py", "observe.py", "physics.py", "prey.py", "ring.py", "sweep.py",
        "trap.py", "util.py")),
}
"""Kernel source (a path relative to ``ROOT``: every module of ``kernels/`` but this one, and
``_start_kernels.py``) → the other kernel sources whose numba functions or module constants it
compiles in (directly or through them; numba freezes a global constant into the machine code
too, so ``guidance_params.py``, with no function of its own, is a source). ``tests/
test_kernel_cache.py`` checks it against the imports."""


@cache
def sources_stamp(paths: tuple[str, ...]) -> tuple[str, str]:
    """A picklable stamp of the files ``paths``: their SHA-256, in the given order."""
    digest = hashlib.sha256()
    for path in paths:
        with open(path, "rb") as f:
            data = f.read()
        digest.update(f"{os.path.basename(path)}\0{len(data)}\0".encode())
        digest.update(data)
    return ("hunting_env kernel sources, sha256", digest.hexdigest())


class SourcesLocator:
    """The locator numba would use for a file of ``folder`` listed in ``depends`` (``inner``),
    with ``sources_stamp`` of the file and of its dependencies as the source stamp. Subclass it
    with those two set (``for_folder``); files elsewhere are left to numba's other locators."""

    folder: str = ""
    depends: dict[str, tuple[str, ...]] = {}
    _standard: tuple[type, ...] = ()  # numba's locators, in numba's order (set by ``install``)

    def __init__(self, inner, paths: tuple[str, ...]) -> None:
        self._inner, self._paths = inner, paths

    def __getattr__(self, name: str):  # everything but the stamp: numba's own locator
        return getattr(self._inner, name)

    def get_source_stamp(self):
        try:
            return sources_stamp(self._paths)
        except OSError:  # sources not readable as files (a zip, a frozen app): numba's stamp
            return self._inner.get_source_stamp()

    @classmethod
    def from_function(cls, py_func, py_file: str):
        path = os.path.abspath(py_file)
        if not path.startswith(cls.folder + os.sep):
            return None  # not under the folder: numba's next locator decides
        name = os.path.relpath(path, cls.folder).replace(os.sep, "/")
        if name not in cls.depends:
            return None  # not one of these files: numba's next locator decides
        for standard in cls._standard:
            inner = standard.from_function(py_func, py_file)
            if inner is not None:
                paths = (path, *(os.path.join(cls.folder, *dep.split("/"))
                                 for dep in cls.depends[name]))
                return cls(inner, paths)
        return None

    @classmethod
    def for_folder(cls, folder: str, depends: dict[str, tuple[str, ...]]) -> type:
        """A locator class for the files ``depends`` (path relative to ``folder``, ``/``
        separated → the paths of the files under ``folder`` it compiles in) of ``folder``."""
        return type(cls.__name__, (cls,), {"folder": os.path.abspath(folder),
                                           "depends": dict(depends)})


def install(locator: type) -> None:
    """Put ``locator`` (a ``SourcesLocator`` class) first in numba's cache locators (once).
    numba keeps them on ``CacheImpl`` (``_CacheImpl`` in older releases); a numba with neither
    gets a warning and its own stamps."""
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    if not isinstance(classes, list):
        warnings.warn("this numba version keeps its cache locators elsewhere: a kernel's disk "
                      "cache is renewed only when its own file changes (after editing a kernel "
                      "file, delete hunting_env/core/kernels/__pycache__/*.nbi)", RuntimeWarning,
                      stacklevel=2)
        return
    if locator not in classes:
        locator._standard = tuple(c for c in classes if not issubclass(c, SourcesLocator))
        classes.insert(0, locator)


KernelSourcesLocator = SourcesLocator.for_folder(ROOT, DEPENDS)
"""The locator of the kernel files (``DEPENDS``)."""
install(KernelSourcesLocator)


LOGGER = logging.getLogger("hunting_env")
COMPILE_NOTICE = ("hunting_env: compiling the numba kernels: the first use after an install or "
                  "an update, about a minute on 2 cores; they are cached on disk for the next "
                  "runs ('hunting-env warm' compiles them ahead)")
"""Said once per process, as a warning of the ``hunting_env`` logger (so on stderr unless
logging is configured otherwise), when one of this package's kernels starts compiling: a cache
miss, never a kernel loaded from the disk cache. Silence it with
``logging.getLogger("hunting_env").setLevel(logging.ERROR)``."""


def _ours(ev) -> bool:
    """Whether a compile event is for a function of this package (not a user's own njit)."""
    data = getattr(ev, "data", None) or {}
    func = getattr(data.get("dispatcher"), "py_func", None)
    return getattr(func, "__module__", "").startswith("hunting_env.")


class _CompileClock(event.Listener):
    """numba's compile events (``numba:compile``: sent only for a real compilation, not for a
    function loaded from the cache): the wall seconds of the outermost ones, the callbacks
    waiting for the next one to start, and the one notice of this package's first compilation
    (``COMPILE_NOTICE``)."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.waiting: list[Callable[[], object]] = []
        self.announced = False
        self._depth, self._t0 = 0, 0.0

    def on_start(self, ev) -> None:
        if self._depth == 0:
            self._t0 = time.perf_counter()
            waiting, self.waiting = self.waiting, []
            for callback in waiting:
                callback()
        if not self.announced and _ours(ev):
            self.announced = True
            LOGGER.warning(COMPILE_NOTICE)
        self._depth += 1

    def on_end(self, ev) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.perf_counter() - self._t0


_CLOCK = _CompileClock()
event.register("numba:compile", _CLOCK)


def compile_seconds() -> float:
    """Wall seconds this process has spent compiling numba functions (0 while everything came
    from the disk cache; nested compilations counted once)."""
    return _CLOCK.seconds


def on_next_compile(callback: Callable[[], object]) -> None:
    """Call ``callback()`` once, when this process next starts compiling a numba function (a
    cache miss), before the compilation runs (asking again before then changes nothing)."""
    if callback not in _CLOCK.waiting:
        _CLOCK.waiting.append(callback)
