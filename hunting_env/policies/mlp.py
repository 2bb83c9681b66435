"""``MLPPolicy``: a trained policy exported as plain NumPy weights (``.npz``), with ``predict()``.

The portable form of a policy trained by any library: ``hunting-env evaluate --predators
runs/x/best_robot.npz`` runs it like any predictor, with nothing but NumPy (no torch, no Ray).
``train.rllib`` writes these files from its RLlib modules.

File format (version 1): a NumPy ``.npz`` archive holding only numeric and string arrays (it
loads with ``allow_pickle=False``):

- ``meta``: a 0-d string array, JSON with ``format`` = ``"hunting_env.mlp_policy"``,
  ``version`` = 1, ``side`` (``"robot"`` or ``"prey"``: whose observations it reads),
  ``obs_dim``, ``act_dim`` (2), ``activations`` (one name per layer: ``tanh``, ``relu``,
  ``elu``, ``silu``, ``sigmoid`` or ``linear``), ``output`` (``"mean"`` or ``"mean_log_std"``)
  and ``source`` (free-form: the trainer, run, step count).
- ``W0, b0, W1, b1, …``: float32 layer weights ``(in, out)`` and biases ``(out,)``; layer ``i``
  computes ``h = activation_i(h @ W_i + b_i)``, starting from the observation.

The last layer's output holds ``act_dim`` action means, followed, when ``output`` is
``"mean_log_std"``, by ``act_dim`` log standard deviations of a diagonal Gaussian. A
deterministic action is the mean; a stochastic one a Gaussian sample. Either is clipped to the
action box [−1, 1] (what RLlib's default ``clip``/``unsquash`` of Box actions does before the env
sees it), so the env receives the action the trainer's own rollouts would send it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.spaces import Box

from .. import outfiles

FORMAT = "hunting_env.mlp_policy"
VERSION = 1
SIDES = ("robot", "prey")
OUTPUTS = ("mean", "mean_log_std")
LOG_STD_BOUNDS = (-20.0, 20.0)
"""Clip of the log standard deviation (RLlib's default ``log_std_clip_param``)."""

ACTIVATIONS = {
    "linear": lambda x: x,
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0.0))),
    "silu": lambda x: x / (1.0 + np.exp(-x)),
    "sigmoid": lambda x: 1.0 / (1.0 + np.exp(-x)),
}


def real_array(value: Any, name: str, exact: str | None = None) -> np.ndarray:
    """``value`` as an array of real numbers, refusing what a cast would silently change or
    cannot read: complex numbers (the imaginary part would be dropped), strings, objects,
    booleans; ``exact`` (a dtype name, e.g. ``"float32"``): only that dtype, so that weights
    load bit for bit. ``ValueError`` naming ``name`` otherwise. The one dtype check of both
    ``.npz`` policy formats (this module's and ``hunting_env.policies.sb3_npz``)."""
    arr = np.asarray(value)
    if arr.dtype.kind not in "fiu" or (exact is not None and arr.dtype != np.dtype(exact)):
        kind = _KINDS.get(arr.dtype.kind, "not real numbers")
        allowed = f"{exact} numbers" if exact else "an array of real numbers (float32)"
        raise ValueError(f"{name} has dtype {arr.dtype} ({kind}): allowed {allowed}")
    return arr


def _real(value: Any, name: str) -> np.ndarray:
    """``value`` as float32 (:func:`real_array`'s checks first)."""
    return real_array(value, name).astype(np.float32)


_KINDS = {"c": "complex: the imaginary part would be dropped", "U": "strings", "S": "bytes",
          "O": "Python objects", "b": "booleans", "V": "raw records", "M": "dates",
          "m": "time spans", "f": "floating point of another precision", "i": "integers",
          "u": "unsigned integers"}


class MLPPolicy:
    """A multilayer perceptron policy with SB3's ``predict()`` (see the module docstring).

    ``weights`` / ``biases``: per layer, ``(in, out)`` and ``(out,)`` arrays; ``activations``:
    one name per layer (the last usually ``linear``); ``side``: whose observations it reads.
    """

    def __init__(self, weights: Sequence[np.ndarray], biases: Sequence[np.ndarray],
                 activations: Sequence[str], side: str, act_dim: int = 2,
                 output: str = "mean_log_std", source: dict[str, Any] | None = None,
                 seed: int | None = None) -> None:
        ws = [_real(w, f"W{i}") for i, w in enumerate(weights)]
        bs = [_real(b, f"b{i}") for i, b in enumerate(biases)]
        acts = list(activations)
        if side not in SIDES:
            raise ValueError(f"side={side!r} is invalid: allowed one of {SIDES}")
        if output not in OUTPUTS:
            raise ValueError(f"output={output!r} is invalid: allowed one of {OUTPUTS}")
        if not ws or len(ws) != len(bs) or len(ws) != len(acts):
            raise ValueError(f"weights, biases and activations must have one entry per layer "
                             f"(at least one): got {len(ws)}, {len(bs)}, {len(acts)}")
        for i, (w, b, a) in enumerate(zip(ws, bs, acts, strict=True)):
            if w.ndim != 2 or b.shape != (w.shape[1],):
                raise ValueError(f"layer {i}: W{i} must be (in, out) and b{i} (out,); got "
                                 f"{w.shape} and {b.shape}")
            if i and w.shape[0] != ws[i - 1].shape[1]:
                raise ValueError(f"layer {i}: W{i} takes {w.shape[0]} inputs but layer {i - 1} "
                                 f"gives {ws[i - 1].shape[1]}")
            if a not in ACTIVATIONS:
                raise ValueError(f"layer {i}: activation {a!r} is invalid: allowed one of "
                                 f"{sorted(ACTIVATIONS)}")
            if not (np.isfinite(w).all() and np.isfinite(b).all()):
                raise ValueError(f"layer {i}: W{i} / b{i} hold NaN or inf")
        out_dim = act_dim * (2 if output == "mean_log_std" else 1)
        if ws[-1].shape[1] != out_dim:
            raise ValueError(f"the last layer gives {ws[-1].shape[1]} outputs; output={output!r} "
                             f"with act_dim={act_dim} needs {out_dim}")
        self.weights, self.biases, self.activations = ws, bs, acts
        self.side, self.act_dim, self.output = side, int(act_dim), output
        self.source = dict(source or {})
        self.obs_dim = int(ws[0].shape[0])
        # the spaces the evaluation harness checks against the configuration's observations
        self.observation_space = Box(-np.inf, np.inf, (self.obs_dim,), dtype=np.float32)
        self.action_space = Box(-1.0, 1.0, (self.act_dim,), dtype=np.float32)
        self.rng = np.random.default_rng(seed)

    # -- inference -------------------------------------------------------------------------
    def forward(self, obs: np.ndarray) -> np.ndarray:
        """The raw network output (B, out_dim) for observations (B, obs_dim), float32."""
        h = np.asarray(obs, dtype=np.float32)
        for w, b, a in zip(self.weights, self.biases, self.activations, strict=True):
            h = ACTIVATIONS[a](h @ w + b).astype(np.float32)
        return h

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, None]:
        """SB3's ``predict()``: actions (B, act_dim) for observations (B, obs_dim), or (act_dim,)
        for one observation (obs_dim,); the mean (deterministic) or a Gaussian sample, clipped
        to [−1, 1]. Stateless: ``state`` and ``episode_start`` are ignored."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        if obs.ndim not in (1, 2) or obs.shape[-1] != self.obs_dim:
            raise ValueError(f"observation of shape {obs.shape} is invalid: this {self.side} "
                             f"policy takes ({self.obs_dim},) or (batch, {self.obs_dim})")
        out = self.forward(obs[None] if single else obs)
        action = out[:, :self.act_dim]
        if not deterministic and self.output == "mean_log_std":
            log_std = np.clip(out[:, self.act_dim:], *LOG_STD_BOUNDS)
            action = action + np.exp(log_std) * self.rng.standard_normal(action.shape)
        action = np.clip(action, -1.0, 1.0).astype(np.float32)
        return (action[0] if single else action), None

    # -- files -----------------------------------------------------------------------------
    def meta(self) -> dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, "side": self.side, "obs_dim": self.obs_dim,
                "act_dim": self.act_dim, "activations": self.activations,
                "output": self.output, "source": self.source}

    def save(self, path: str | Path) -> Path:
        """Write the ``.npz`` file (format in the module docstring); returns its path."""
        path = Path(path)
        if path.suffix != ".npz":
            raise ValueError(f"path {str(path)!r} is invalid: allowed a file name ending in .npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, np.ndarray] = {"meta": np.array(json.dumps(self.meta()))}
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            arrays[f"W{i}"], arrays[f"b{i}"] = w, b
        # readers (a running evaluation) never see half a file, and a symlink planted at path
        # is replaced, never written through (hunting_env.outfiles)
        with outfiles.replacing(path) as tmp:
            np.savez(tmp, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path, seed: int | None = None) -> MLPPolicy:
        """Read a file written by :meth:`save`; a file of another format or version, or an
        entry that is not what the format says (non-JSON meta, complex, string or object
        weights), raises ``ValueError`` naming the file and the entry."""
        path = Path(path)
        where = repr(str(path))
        if not path.is_file():
            raise ValueError(f"{where} is not a file: allowed an exported policy .npz")
        with np.load(path, allow_pickle=False) as data:
            if "meta" not in data:
                raise ValueError(f"{where} is not an exported policy: no 'meta' entry "
                                 f"(format {FORMAT!r})")
            meta = npz_meta(npz_entry(data, "meta", where), where)
            if meta.get("format") != FORMAT or meta.get("version") != VERSION:
                raise ValueError(f"{where} has format {meta.get('format')!r} version "
                                 f"{meta.get('version')!r}: allowed {FORMAT!r} version {VERSION}")
            missing_keys = [k for k in META_KEYS if k not in meta]
            if missing_keys:
                raise ValueError(f"{where}: its 'meta' entry lacks {missing_keys}")
            if not isinstance(meta["activations"], list):
                raise ValueError(f"{where}: 'meta' activations={meta['activations']!r} is "
                                 "invalid: allowed a list of names, one per layer")
            n = len(meta["activations"])
            missing = [k for i in range(n) for k in (f"W{i}", f"b{i}") if k not in data]
            if missing:
                raise ValueError(f"{where} lacks the arrays {missing}")
            ws = [npz_entry(data, f"W{i}", where) for i in range(n)]
            bs = [npz_entry(data, f"b{i}", where) for i in range(n)]
        try:
            policy = cls(ws, bs, meta["activations"], meta["side"], meta["act_dim"],
                         meta["output"], meta.get("source"), seed)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{where}: {exc}") from None
        if policy.obs_dim != meta["obs_dim"]:
            raise ValueError(f"{where}: meta says obs_dim={meta['obs_dim']} but W0 takes "
                             f"{policy.obs_dim} inputs")
        return policy


META_KEYS = ("side", "obs_dim", "act_dim", "activations", "output")
"""The keys of ``meta`` besides ``format`` and ``version`` (``source`` is optional)."""


def npz_entry(data: Any, key: str, where: str) -> np.ndarray:
    """Entry ``key`` of an open ``.npz``; an object array (pickled Python objects, which
    ``allow_pickle=False`` will not load) raises ``ValueError`` naming the file and the entry."""
    try:
        return data[key]
    except ValueError:
        raise ValueError(f"{where}: entry {key!r} is an object array (pickled Python objects, "
                         "never loaded): allowed numeric arrays and a string 'meta'") from None


def npz_meta(raw: np.ndarray, where: str) -> dict[str, Any]:
    """The JSON object in the 0-d string array ``meta``; ``ValueError`` naming the file else."""
    if raw.dtype.kind != "U" or raw.ndim != 0:
        raise ValueError(f"{where}: entry 'meta' has dtype {raw.dtype} and shape {raw.shape}: "
                         "allowed a 0-d string array holding JSON")
    try:
        meta = json.loads(str(raw))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{where}: entry 'meta' is not JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{where}: entry 'meta' holds a JSON {type(meta).__name__}: allowed "
                         "a JSON object")
    return meta
