"""Small compiled helpers every kernel shares: angle wrapping, norms, borrowed arrays, tolerances.

``borrowed`` (a reference-count-free view, an LLVM intrinsic), ``_mod_two_pi`` and ``_wrap``
(``np.mod`` and ``geometry.wrap_angle``, bit for bit), ``_norm`` and ``_clip``, and the
tolerances more than one kernel file reads (``RESOLVE_TOL``, ``TIME_TOL``). The functions are
inlined where they are called (``inline="always"``), so the file they live in changes no
result (seeded rollouts hashed before and after the split of the kernel files: identical).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)

PI = math.pi
TWO_PI = 2.0 * math.pi


# -- borrowed arrays ------------------------------------------------------------------------------
@intrinsic
def borrowed(typingctx, arr):
    """A view of array ``arr`` without its reference count (NULL meminfo): handing it to the
    row functions costs no atomic increment and decrement per argument and row (measured: those
    were ≈ 40 % of the controller's time). Valid only while ``arr`` itself is alive — use it on
    a kernel's own arguments (the caller holds them for the whole call), never return it."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, signature, args):
        src = context.make_array(arr)(context, builder, value=args[0])
        dst = context.make_array(arr)(context, builder)
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        dst.parent = cgutils.get_null_value(dst.parent.type)
        dst.nitems, dst.itemsize, dst.data = src.nitems, src.itemsize, src.data
        dst.shape, dst.strides = src.shape, src.strides
        return dst._getvalue()

    return arr(arr), codegen


if numba.config.DISABLE_JIT:  # NUMBA_DISABLE_JIT=1 (debugging the kernels as Python)
    def borrowed(arr):  # noqa: F811  (no reference counts to skip in Python)
        """``arr`` itself: with the JIT disabled the kernels run as Python."""
        return arr


@njit(cache=True, inline="always")
def _mod_two_pi(x: float) -> float:
    """``np.mod(x, 2π)``, bit for bit, without the C library's ``fmod`` call for x in
    [−2π, 4π) (the common case: a difference of two bearings, as in the formation gaps). There
    the remainder is x + 2π (x < 0) or x − 2π (x ≥ 2π), and the subtraction is exact (Sterbenz:
    2π ≤ x < 4π), as ``fmod`` is; x + 2π is the same rounded sum ``np.mod`` takes (fmod(x, 2π)
    = x, then + 2π; at x = −2π both give +0). ``_wrap`` keeps ``np.mod``: its angles are nearly
    always in range already, and this function inlined at its dozens of sites made the first
    compilation ≈ 6 s longer."""
    if 0.0 <= x < TWO_PI:
        return x + 0.0  # np.mod adds 0.0 too: −0 → +0
    if -TWO_PI <= x < 0.0:
        return x + TWO_PI
    if TWO_PI <= x < 2.0 * TWO_PI:
        return x - TWO_PI
    return np.mod(x, TWO_PI)


@njit(cache=True, inline="always")
def _wrap(a: float) -> float:
    """Wrap to (−π, π] (the same formula as geometry.wrap_angle). An angle already in range
    skips the floating-point modulo (the common case; the modulo would return π − a exactly)."""
    x = PI - a
    if 0.0 <= x < TWO_PI:
        return PI - x
    return PI - np.mod(x, TWO_PI)


RESOLVE_TOL = 1e-9
"""Contact resolution leaves no body deeper than this inside an obstacle or a wall, and no pair
of robots closer than 2d minus this (m; given a step that started so)."""
TIME_TOL = 1e-9
"""A hold that ends within this of a step's end counts as complete at that step (s)."""
INF = math.inf


# -- geometry (the formulas of geometry.py, one pair at a time) -----------------------------------
@njit(cache=True, inline="always")
def _norm(x: float, y: float) -> float:
    return math.sqrt(x * x + y * y)


@njit(cache=True, inline="always")
def _clip(x: float, lo: float, hi: float) -> float:
    """np.clip: min(max(x, lo), hi) (hi wins when lo > hi)."""
    return min(max(x, lo), hi)
