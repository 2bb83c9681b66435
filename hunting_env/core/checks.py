"""Argument checks of the simulator's public entry points (seeds, action arrays).

Each raises a clear ``TypeError``/``ValueError`` naming the argument before anything changes.
Moved out of ``sim`` so that what runs a policy (``predictors.PolicyRunner``) and the simulator
share them without importing each other; ``hunting_env.core.sim`` re-exports them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


def check_seed(seed: Any, name: str = "seed", offset: int = 0) -> int | None:
    """A seed: None (fresh entropy) or an integer (int or NumPy integer) with
    seed + ``offset`` >= 0 (world b of a batch draws from seed + b) → int or None.

    A bool, a float (even 1.0: it would be silently truncated elsewhere) or any other type
    raises ``TypeError``; a negative seed ``ValueError`` — both naming ``name``.
    """
    allowed = f"None or an integer >= {-offset}"
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{name}={seed!r} is invalid: allowed {allowed} "
                        f"(got {type(seed).__name__})")
    if int(seed) + offset < 0:
        raise ValueError(f"{name}={seed!r} is invalid: allowed {allowed}")
    return int(seed)


def check_seeds(seed: Any, count: int, per: str = "world") -> int | list[int | None] | None:
    """A seed for ``count`` worlds: None, an integer >= 0 (``check_seed``) or a sequence of
    ``count`` seeds, each None (continue that world's generator) or an integer >= 0 — every
    entry checked before any is used (what ``HuntingSim._reset`` takes; ``per``: what each
    one is for, in messages)."""
    if isinstance(seed, (str, bytes)) or not isinstance(seed, (Sequence, np.ndarray)) \
            or (isinstance(seed, np.ndarray) and seed.ndim == 0):
        return check_seed(seed)  # None, an int, or refused with its message
    seeds = [check_seed(x, f"seed[{j}]") for j, x in enumerate(seed)]
    if len(seeds) != count:
        raise ValueError(f"seed has {len(seeds)} entries; expected one per {per} ({count}) "
                         "or a single int")
    return seeds


def _plain_actions(actions: Any, who: str) -> Any:
    """``actions`` with what NumPy would silently misread made plain: a masked array with masked
    entries is refused (``np.asarray`` reads the data under the mask), one with none becomes its
    data; a torch tensor (``requires_grad``, on any device, bfloat16 included) becomes a NumPy
    copy of its values (the simulator is NumPy: no gradient can flow through a step, so the
    graph is dropped, as ``.detach().cpu().numpy()`` would); lists and tuples holding them
    (a PettingZoo dict's agents stacked) are walked. Anything else is returned as it is."""
    if isinstance(actions, np.ma.MaskedArray):
        mask = np.ma.getmaskarray(actions)
        if mask.any():
            at = [i[0] if len(i) == 1 else tuple(i) for i in np.argwhere(mask).tolist()]
            where = (f"index {at[:8]}" + (" …" if len(at) > 8 else "")) if mask.ndim \
                else "the value"
            raise ValueError(f"{who}: actions are a masked array with {int(mask.sum())} masked "
                             f"entr{'y' if mask.sum() == 1 else 'ies'} (at {where}); the mask "
                             "would be ignored: pass a plain array (e.g. a.filled(0.0))")
        return np.ma.getdata(actions)
    if isinstance(actions, np.ndarray):
        return actions
    if isinstance(actions, (list, tuple)):  # rebuilt only if an entry changes
        plain = actions
        for j, x in enumerate(actions):
            t = type(x)
            if t is np.ndarray or t is float or t is int:  # plain: no call (the common case)
                continue
            if t is list and len(x) == 2 and type(x[0]) is float and type(x[1]) is float:
                continue  # one (x, y) action of a nested list
            y = _plain_actions(x, who)
            if y is not x:
                if plain is actions:
                    plain = list(actions)
                plain[j] = y
        return plain
    import sys  # torch only if the caller has imported it (the simulator never does)

    torch = sys.modules.get("torch")
    if torch is not None and isinstance(actions, torch.Tensor):
        if actions.dtype == torch.bfloat16:  # NumPy has no bfloat16
            actions = actions.float()
        return actions.numpy(force=True)  # detached, on the CPU: a copy of the values
    return actions


def check_action_array(actions: Any, shape: tuple[int, ...], who: str) -> np.ndarray:
    """Validate an action array: numeric, the right shape, finite. Returns a float64 copy.

    Anything else raises ``ValueError`` starting with ``who`` (ragged nesting and non-numeric
    entries included), so no conversion error from NumPy reaches the caller. A masked array
    with masked entries is refused (its mask would be ignored); a torch tensor is read by
    value, also one with ``requires_grad`` or on a GPU (:func:`_plain_actions`).
    """
    if type(actions) is not np.ndarray:  # lists, masked arrays, tensors
        actions = _plain_actions(actions, who)
    try:
        a = np.asarray(actions)
    except (ValueError, TypeError) as exc:  # ragged nesting, objects NumPy cannot stack
        raise ValueError(f"{who}: actions must be a numeric array of shape {shape}; got a "
                         f"ragged or non-numeric value ({exc})") from None
    if a.shape != shape:
        raise ValueError(f"{who}: action shape {a.shape} is wrong; expected {shape}")
    if a.dtype.kind not in "biuf":
        raise ValueError(f"{who}: actions must be numeric, got dtype {a.dtype}")
    a = a.astype(np.float64)
    if np.count_nonzero(np.isfinite(a)) != a.size:  # all finite (without a ufunc reduction)
        raise ValueError(f"{who}: actions contain NaN or inf; finite values in [-1, 1] expected")
    return a
