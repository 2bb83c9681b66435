"""What the Python side asks of the kernels' disk cache: its state, and the compile clock.

``cache_state`` (the pytest header's and ``hunting-env warm``'s line) looks at the cache index
of a kernel, so it lives here, outside ``kernels/``: the cache module itself
(``kernels/_cache.py``) is imported by every kernel and imports none. The rest is re-exported
from there under this module's path (the CLI, the evaluation and the tests' header import it):
that module's own objects (one compile clock, one locator), not copies.
"""

from __future__ import annotations

import os

from .kernels._cache import (
    COMPILE_NOTICE,
    DEPENDS,
    LOGGER,
    ROOT,
    KernelSourcesLocator,
    SourcesLocator,
    compile_seconds,
    install,
    on_next_compile,
    sources_stamp,
)

__all__ = ["COMPILE_NOTICE", "DEPENDS", "LOGGER", "ROOT", "KernelSourcesLocator",
           "SourcesLocator", "cache_state", "compile_seconds", "install", "on_next_compile",
           "sources_stamp"]


def cache_state() -> str:
    """One line on numba's disk cache of the kernels (the pytest header prints it): whether the
    index of the step's physics kernel is there (then a run loads the kernels instead of
    compiling them, unless a kernel source changed since), and where."""
    from .kernels.physics import step_physics  # imports numba and the kernel, compiles nothing

    cache = getattr(step_physics, "_cache", None)
    index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
    if index is None:
        return "numba kernel cache: none (NUMBA_DISABLE_JIT or no disk cache)"
    if os.path.exists(index):
        return f"numba kernel cache: found in {os.path.dirname(index)}"
    return (f"numba kernel cache: empty ({os.path.dirname(index)}): the first tests compile the "
            "kernels, about a minute on 2 cores ('hunting-env warm' compiles them ahead)")
