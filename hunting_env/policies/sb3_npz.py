"""Stable-Baselines3 models in a file that cannot carry code: ``hunting_env.sb3_policy`` ``.npz``.

An SB3 ``.zip`` holds pickles (``policy_class``, the spaces, the schedules), and a pickle can run
any code; :mod:`hunting_env.policies.safe_load` reads such files without unpickling, but the
format itself can still carry code. This format cannot: it is a NumPy ``.npz`` archive of
numeric arrays and one JSON string, which ``np.load(allow_pickle=False)`` reads, and every class
it names is looked up in an allow-list of this installation — never imported from the file.

File format (version 1):

- ``meta``: a 0-d string array holding a JSON object with

  - ``format`` = ``"hunting_env.sb3_policy"``, ``version`` = 1;
  - ``algorithm``: ``"PPO"`` or ``"SAC"``;
  - ``policy_class``: ``"module:qualname"`` of :data:`POLICY_CLASSES` (SB3's
    ``ActorCriticPolicy`` for PPO, ``SACPolicy`` for SAC);
  - ``policy_kwargs``: the policy's constructor arguments as JSON (``net_arch``,
    ``log_std_init``, ``ortho_init``, ``optimizer_kwargs``, ``features_extractor_kwargs``, …);
    the classes among them by name: ``activation_fn`` one of :data:`ACTIVATIONS` (``"Tanh"``),
    ``optimizer_class`` one of :data:`OPTIMIZERS` (``"Adam"``), ``features_extractor_class``
    a ``"module:qualname"`` of :data:`FEATURES_EXTRACTORS` (``hunting_env.policies.allowlist``);
  - ``observation_space``, ``action_space``: ``{"type": "Box", "shape", "dtype", "low",
    "high"}`` (bounds as flat lists; ``"inf"`` / ``"-inf"`` for unbounded entries);
  - ``hyperparameters``: the algorithm's training settings (:data:`HYPERPARAMETERS`: PPO's
    ``learning_rate``, ``n_steps``, ``batch_size``, ``gamma``, ``clip_range``, …; a schedule
    as a number or ``{"schedule": "constant", "value"}`` / ``{"schedule": "linear", "start",
    "end", "end_fraction"}``), so a loaded model learns on with the settings it was trained with;
  - ``num_timesteps``: the steps it was trained for; ``side``: ``"robot"`` or ``"prey"``
    (whose observations it reads); ``robot_action``: what a robot policy's actions mean
    (``HuntingConfig.robot_action``; ``"direct"`` for a prey); ``source``: free-form provenance
    (the file or run it came from).

- ``param/<key>``: each tensor of the policy's ``state_dict()`` (``param/action_net.weight``,
  …) as a float32 array, bit for bit.

:func:`load` rebuilds the model as SB3's own ``load()`` does (the algorithm without setting it
up, the spaces and settings put in place, ``_setup_model()``), then loads the tensors with
``load_state_dict(strict=True)``: a model loaded from here acts bit for bit like the same model
loaded from its ``.zip``. Anything that is not what this docstring says — a class off the
allow-lists, an entry other than ``meta`` and the policy's ``param/`` tensors, a tensor of
another shape or dtype, an object array (a pickle), JSON that does not parse — is refused with
:class:`~hunting_env.policies.safe_load.UnsafeModelError` (a ``ValueError``) naming the file and
the entry.

What it does not hold: the optimizer's state (Adam's moments) and SAC's entropy coefficient.
A run started from one (``train --init FILE.npz``) starts from its weights with a fresh
optimizer; ``--resume`` needs a run folder's ``last.zip``. Write one with :func:`export_sb3`
(a model) or ``hunting_env.policies.convert`` (a ``.zip``: ``python -m
hunting_env.policies.convert IN.zip OUT.npz --side robot``); trainers write one with
``--export PATH.npz``. The allow-lists live in ``hunting_env.policies.allowlist``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import outfiles
from .allowlist import (
    DROPPED_KWARGS,
    POLICY_CLASSES,
    UnsafeModelError,
    class_name_of,
    import_name,
    kwarg_class_json,
    kwargs_from_json,
    refuse,
)
from .mlp import npz_entry, npz_meta, real_array

FORMAT = "hunting_env.sb3_policy"
VERSION = 1
SIDES = ("robot", "prey")
PARAM = "param/"
"""Prefix of the tensor entries: ``param/<state_dict key>``."""

HYPERPARAMETERS: dict[str, tuple[str, ...]] = {
    "PPO": ("learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda",
            "clip_range", "clip_range_vf", "normalize_advantage", "ent_coef", "vf_coef",
            "max_grad_norm", "use_sde", "sde_sample_freq", "target_kl"),
    "SAC": ("learning_rate", "buffer_size", "learning_starts", "batch_size", "tau", "gamma",
            "train_freq", "gradient_steps", "ent_coef", "target_update_interval",
            "target_entropy", "use_sde", "sde_sample_freq", "use_sde_at_warmup"),
}
"""The training settings a file holds per algorithm (SB3's attribute names), all of them."""
SCHEDULES = ("learning_rate", "clip_range", "clip_range_vf")
"""Settings that may be an SB3 schedule (a number, or a constant / linear schedule)."""

META_KEYS = ("format", "version", "algorithm", "policy_class", "policy_kwargs",
             "observation_space", "action_space", "hyperparameters", "num_timesteps", "side",
             "robot_action", "source")
"""The keys of ``meta``, all required (``source`` may be an empty object)."""



# -- JSON encodings ------------------------------------------------------------------------
def _plain(value: Any, name: str) -> Any:
    """``value`` when it is plain JSON data (finite numbers, strings, booleans, None, lists,
    string-keyed objects); ``ValueError`` naming ``name`` otherwise."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value):
            raise ValueError(f"{name}={value!r} is not finite: allowed a finite number")
        return float(value)
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{name}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
        return {k: _plain(v, f"{name}.{k}") for k, v in value.items()}
    raise ValueError(f"{name}={value!r} is not plain data: allowed numbers, strings, lists "
                     "and objects")


def _bounds(values: np.ndarray) -> list[float | str]:
    return [float(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
            for v in np.asarray(values, dtype=np.float64).ravel()]


def space_json(space: Any, name: str) -> dict[str, Any]:
    """A ``gymnasium.spaces.Box`` as JSON (its bounds exact: a float32 prints and reads back
    as itself); ``ValueError`` for another space."""
    from gymnasium.spaces import Box

    if not isinstance(space, Box):
        raise ValueError(f"{name} is {space!r}: allowed a gymnasium Box")
    return {"type": "Box", "shape": [int(n) for n in space.shape], "dtype": str(space.dtype),
            "low": _bounds(space.low), "high": _bounds(space.high)}


def _space(item: Any, where: str, entry: str) -> Any:
    """The Box ``item`` describes (:func:`space_json`), or a refusal naming the entry."""
    from gymnasium.spaces import Box

    if not isinstance(item, dict) or item.get("type") != "Box" or set(item) != {
            "type", "shape", "dtype", "low", "high"}:
        raise refuse(where, entry, "is not a Box space: allowed {type: 'Box', shape, dtype, "
                      "low, high}")
    shape = item["shape"]
    if not (isinstance(shape, list) and all(isinstance(n, int) and n >= 1 for n in shape)):
        raise refuse(where, entry, f"has shape {shape!r}: allowed a list of sizes >= 1")
    if item["dtype"] not in ("float32", "float64"):
        raise refuse(where, entry, f"has dtype {item['dtype']!r}: allowed float32 or float64")
    size = math.prod(shape)
    bounds = []
    for key in ("low", "high"):
        raw = item[key]
        if not (isinstance(raw, list) and len(raw) == size and all(
                (isinstance(v, (int, float)) and not isinstance(v, bool))
                or v in ("inf", "-inf") for v in raw)):
            raise refuse(where, entry, f"has {key}={raw!r}: allowed {size} numbers "
                          "('inf' / '-inf' where unbounded)")
        bounds.append(np.array([float(v) for v in raw], dtype=item["dtype"]).reshape(shape))
    return Box(bounds[0], bounds[1], tuple(shape), dtype=item["dtype"])


def schedule_json(value: Any, name: str) -> Any:
    """An SB3 learning-rate / clip-range setting as JSON: a number, or SB3's
    ``ConstantSchedule`` / ``LinearSchedule`` (inside a ``FloatSchedule``) by its parameters;
    ``ValueError`` naming ``name`` for anything else (a lambda: code)."""
    from stable_baselines3.common import utils

    if value is None or (isinstance(value, (int, float)) and not isinstance(value, bool)):
        return _plain(value, name)
    if isinstance(value, getattr(utils, "FloatSchedule", ())):
        return schedule_json(value.value_schedule, name)
    if isinstance(value, getattr(utils, "ConstantSchedule", ())):
        return {"schedule": "constant", "value": _plain(value.val, name)}
    if isinstance(value, getattr(utils, "LinearSchedule", ())):
        return {"schedule": "linear", "start": _plain(value.start, name),
                "end": _plain(value.end, name), "end_fraction": _plain(value.end_fraction, name)}
    raise ValueError(f"{name}={value!r} cannot be written without code: allowed a number or "
                     "SB3's ConstantSchedule / LinearSchedule")


def _schedule(item: Any, where: str, entry: str) -> Any:
    from stable_baselines3.common import utils

    if item is None or (isinstance(item, (int, float)) and not isinstance(item, bool)):
        return item
    if isinstance(item, dict):
        keys = {"constant": {"schedule", "value"},
                "linear": {"schedule", "start", "end", "end_fraction"}}.get(item.get("schedule"))
        if keys == set(item) and all(isinstance(item[k], (int, float)) for k in keys - {
                "schedule"}):
            if item["schedule"] == "constant":
                return utils.ConstantSchedule(float(item["value"]))
            return utils.LinearSchedule(float(item["start"]), float(item["end"]),
                                        float(item["end_fraction"]))
    raise refuse(where, entry, f"is {item!r}: allowed a number, {{schedule: 'constant', "
                  "value}} or {schedule: 'linear', start, end, end_fraction}")


# -- writing -------------------------------------------------------------------------------
def model_meta(model: Any, side: str, source: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``meta`` of ``model`` (module docstring); ``ValueError`` naming what cannot be
    written without code (another algorithm or policy class, a lambda schedule, a class off
    the allow-lists)."""
    from ..core.config import ROBOT_ACTIONS

    algo = type(model).__name__
    if algo not in HYPERPARAMETERS:
        raise ValueError(f"model {algo} is invalid: allowed a {' or '.join(HYPERPARAMETERS)} "
                         "model")
    policy_name = class_name_of(type(model.policy))
    if POLICY_CLASSES.get(policy_name) != algo:
        raise ValueError(f"the {algo} model's policy {policy_name} is invalid: allowed "
                         f"{[k for k, v in POLICY_CLASSES.items() if v == algo]}")
    if side not in SIDES:
        raise ValueError(f"side={side!r} is invalid: allowed one of {SIDES}")
    robot_action = str(getattr(model, "robot_action", "direct"))
    if robot_action not in ROBOT_ACTIONS:
        raise ValueError(f"the model's robot_action={robot_action!r} is invalid: allowed one of "
                         f"{ROBOT_ACTIONS}")
    kwargs: dict[str, Any] = {}
    for key, value in model.policy._get_constructor_parameters().items():
        if key in DROPPED_KWARGS or value is None or (key == "use_sde" and algo == "PPO"):
            continue  # PPO passes use_sde itself; None is the constructor's default
        named = kwarg_class_json(key, value)
        kwargs[key] = named if named is not None else _plain(value, f"policy_kwargs.{key}")
    hyper: dict[str, Any] = {}
    for key in HYPERPARAMETERS[algo]:
        value = getattr(model, key)
        if key in SCHEDULES:
            hyper[key] = schedule_json(value, key)
        elif key == "train_freq":
            hyper[key] = [int(value.frequency), str(value.unit.value)]
        else:
            hyper[key] = _plain(value, key)
    return {"format": FORMAT, "version": VERSION, "algorithm": algo, "policy_class": policy_name,
            "policy_kwargs": kwargs,
            "observation_space": space_json(model.observation_space, "observation_space"),
            "action_space": space_json(model.action_space, "action_space"),
            "hyperparameters": hyper, "num_timesteps": int(model.num_timesteps), "side": side,
            "robot_action": robot_action if side == "robot" else "direct",
            "source": _plain(dict(source or {}), "source")}


def export_sb3(model: Any, path: str | Path, side: str,
               source: Mapping[str, Any] | None = None) -> Path:
    """Write ``model`` (SB3 PPO or SAC) to ``path`` (``.npz``) in this module's format; ``side``:
    whose observations it reads (``robot`` / ``prey``); ``source``: provenance (JSON).
    Atomic: a reader never sees half a file, a symlink at ``path`` is replaced. Returns
    ``path``."""
    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"path {str(path)!r} is invalid: allowed a file name ending in .npz")
    meta = model_meta(model, side, source)
    arrays: dict[str, np.ndarray] = {"meta": np.array(json.dumps(meta, allow_nan=False))}
    for key, tensor in model.policy.state_dict().items():
        arr = tensor.detach().cpu().numpy()
        real_array(arr, f"the policy tensor {key!r}", exact="float32")
        arrays[PARAM + key] = arr
    path.parent.mkdir(parents=True, exist_ok=True)
    with outfiles.replacing(path) as tmp:
        np.savez(tmp, **arrays)
    return path


# -- reading -------------------------------------------------------------------------------
def is_sb3_npz(path: str | Path) -> bool:
    """Whether ``path`` is an ``.npz`` whose ``meta`` names this format (False for a missing
    file, another ``.npz`` — an ``MLPPolicy`` export — or anything unreadable)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = npz_meta(npz_entry(data, "meta", repr(str(path))), repr(str(path)))
    except Exception:  # noqa: BLE001 - a damaged archive fails anywhere in zipfile or NumPy
        return False
    return meta.get("format") == FORMAT


def read(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(meta, {state_dict key: float32 array}) of a file of this format, checked as the module
    docstring says (nothing of torch or SB3 imported); ``ValueError`` naming the file and the
    entry otherwise."""
    path = Path(path)
    where = repr(str(path))
    if not path.is_file():
        raise ValueError(f"{where} is not a file: allowed a {FORMAT} .npz")
    try:
        with np.load(path, allow_pickle=False) as data:
            if "meta" not in data:
                raise ValueError(f"{where} is not a {FORMAT} file: no 'meta' entry")
            meta = npz_meta(npz_entry(data, "meta", where), where)
            _check_meta(meta, where)
            params: dict[str, np.ndarray] = {}
            for key in data.files:
                if key == "meta":
                    continue
                if not key.startswith(PARAM) or len(key) == len(PARAM):
                    raise refuse(where, key, f"is not part of the format: allowed 'meta' and "
                                  f"'{PARAM}<tensor name>' entries")
                arr = npz_entry(data, key, where)
                try:
                    params[key[len(PARAM):]] = real_array(arr, f"entry {key!r}",
                                                          exact="float32")
                except ValueError as exc:
                    raise UnsafeModelError(f"{where}: {exc}") from None
    except ValueError:
        raise
    except Exception as exc:  # a damaged archive fails anywhere in zipfile or NumPy
        raise ValueError(f"{where} is not a readable {FORMAT} file (truncated, or not written "
                         f"by export_sb3): {type(exc).__name__}: {exc}") from None
    return meta, params


def read_meta(path: str | Path) -> dict[str, Any]:
    """The checked ``meta`` of a file of this format (:func:`read`)."""
    return read(path)[0]


def _check_meta(meta: dict[str, Any], where: str) -> None:
    """The keys and plain fields of ``meta`` (the classes, spaces and settings are checked as
    they are rebuilt, :func:`load`)."""
    from ..core.config import ROBOT_ACTIONS

    if meta.get("format") != FORMAT or meta.get("version") != VERSION:
        from .mlp import FORMAT as MLP_FORMAT

        hint = (" (this is a NumPy MLPPolicy export, an actor only: load it with "
                "hunting_env.policies.mlp.MLPPolicy.load)" if meta.get("format") == MLP_FORMAT
                else "")
        raise ValueError(f"{where} has format {meta.get('format')!r} version "
                         f"{meta.get('version')!r}: allowed {FORMAT!r} version {VERSION}{hint}")
    missing = [k for k in META_KEYS if k not in meta]
    extra = sorted(set(meta) - set(META_KEYS))
    if missing or extra:
        raise refuse(where, "meta", f"has the keys {sorted(meta)}: allowed exactly "
                      f"{list(META_KEYS)}" + (f" (missing {missing})" if missing else "")
                      + (f" (unknown {extra})" if extra else ""))
    algo, policy = meta["algorithm"], meta["policy_class"]
    if algo not in HYPERPARAMETERS:
        raise refuse(where, "meta.algorithm", f"is {algo!r}: allowed one of "
                      f"{list(HYPERPARAMETERS)}")
    if POLICY_CLASSES.get(policy) != algo:
        raise refuse(where, "meta.policy_class", f"is {policy!r}: allowed "
                      f"{[k for k, v in POLICY_CLASSES.items() if v == algo]} for {algo}")
    if meta["side"] not in SIDES:
        raise refuse(where, "meta.side", f"is {meta['side']!r}: allowed one of {SIDES}")
    if meta["robot_action"] not in ROBOT_ACTIONS:
        raise refuse(where, "meta.robot_action", f"is {meta['robot_action']!r}: allowed one "
                      f"of {ROBOT_ACTIONS}")
    if not isinstance(meta["num_timesteps"], int) or meta["num_timesteps"] < 0:
        raise refuse(where, "meta.num_timesteps", f"is {meta['num_timesteps']!r}: allowed an "
                      "integer >= 0")
    hyper = meta["hyperparameters"]
    if not isinstance(hyper, dict) or set(hyper) != set(HYPERPARAMETERS[algo]):
        got = sorted(hyper) if isinstance(hyper, dict) else hyper
        raise refuse(where, "meta.hyperparameters", f"is {got!r}: allowed exactly "
                      f"{list(HYPERPARAMETERS[algo])}")
    for key, value in hyper.items():
        if key not in SCHEDULES and key != "train_freq" and not (
                value is None or isinstance(value, (bool, int, float, str))):
            raise refuse(where, f"meta.hyperparameters.{key}", f"is {value!r}: allowed a "
                          "number, a string, a boolean or null")
    if not isinstance(meta["source"], dict):
        raise refuse(where, "meta.source", f"is {meta['source']!r}: allowed a JSON object")


def _hyperparameters(meta: dict[str, Any], where: str) -> dict[str, Any]:
    """The algorithm's settings as SB3 attributes (schedules and ``train_freq`` rebuilt)."""
    out: dict[str, Any] = {}
    for key, value in meta["hyperparameters"].items():
        entry = f"meta.hyperparameters.{key}"
        if key in SCHEDULES:
            value = _schedule(value, where, entry)
        elif key == "train_freq":
            if not (isinstance(value, list) and len(value) == 2 and isinstance(value[0], int)
                    and value[0] >= 1 and value[1] in ("step", "episode")):
                raise refuse(where, entry, f"is {value!r}: allowed [frequency >= 1, 'step' or "
                              "'episode']")
            value = (value[0], value[1])
        out[key] = value
    return out


def load(path: str | Path, env: Any = None, device: str = "cpu", **kwargs: Any) -> Any:
    """The SB3 model of a file of this format (the module docstring), loaded as SB3's own
    ``load()`` would load the same model's ``.zip`` — its predictions are the same bit for bit.
    ``env``: the env it will act or learn in (its spaces must be the file's); ``kwargs`` set
    attributes after loading (``tensorboard_log=…``), as SB3's ``load`` does. ``ValueError``
    (:class:`~hunting_env.policies.safe_load.UnsafeModelError`) naming the file and the entry
    for anything the format does not allow."""
    import stable_baselines3 as sb3
    from stable_baselines3.common.utils import check_for_correct_spaces

    path = Path(path)
    where = repr(str(path))
    meta, params = read(path)
    cls = getattr(sb3, meta["algorithm"])
    policy_cls = import_name(meta["policy_class"])
    policy_kwargs = kwargs_from_json(meta["policy_kwargs"], policy_cls, where)
    obs_space = _space(meta["observation_space"], where, "meta.observation_space")
    act_space = _space(meta["action_space"], where, "meta.action_space")
    hyper = _hyperparameters(meta, where)
    if env is not None:
        env = cls._wrap_env(env, 0)
        try:
            check_for_correct_spaces(env, obs_space, act_space)
        except ValueError as exc:
            raise ValueError(f"{where} does not fit the env: {exc}") from None
    model = cls(policy=policy_cls, env=env, device=device, _init_setup_model=False)
    model.__dict__.update(hyper)
    model.__dict__.update(observation_space=obs_space, action_space=act_space,
                          policy_kwargs=policy_kwargs, num_timesteps=meta["num_timesteps"],
                          n_envs=env.num_envs if env is not None else 1)
    if meta["side"] == "robot":
        model.robot_action = meta["robot_action"]
    model.__dict__.update(kwargs)
    try:
        model._setup_model()
    except Exception as exc:  # JSON arguments SB3 or torch cannot build from, whatever fails
        raise refuse(where, "meta", f"does not build a {cls.__name__} model: "
                      f"{type(exc).__name__}: {exc}") from None
    _load_state(model.policy, params, where)
    return model


def _load_state(policy: Any, params: Mapping[str, np.ndarray], where: str) -> None:
    """Put ``params`` into ``policy`` (``load_state_dict(strict=True)``), after checking that
    its keys and shapes are the policy's, naming the entry that is not."""
    import torch

    own = policy.state_dict()
    for key, arr in params.items():
        if key not in own:
            raise refuse(where, PARAM + key, f"is not a tensor of this policy: allowed "
                          f"{[PARAM + k for k in own]}")
        if tuple(arr.shape) != tuple(own[key].shape):
            raise refuse(where, PARAM + key, f"has shape {tuple(arr.shape)}: this policy's "
                          f"tensor has shape {tuple(own[key].shape)}")
    missing = [PARAM + k for k in own if k not in params]
    if missing:
        raise refuse(where, missing[0], f"is missing (the policy's tensors {missing} are not "
                      "in the file)")
    policy.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in params.items()},
                           strict=True)


def load_weights(model: Any, path: str | Path) -> dict[str, Any]:
    """Put the weights of the file ``path`` into ``model``'s policy (``train --init``; the
    optimizer stays fresh); returns the file's meta. ``ValueError`` naming the file and the
    entry when they do not fit (another architecture, other spaces)."""
    meta, params = read(path)
    _load_state(model.policy, params, repr(str(path)))
    return meta


__all__ = ["FORMAT", "HYPERPARAMETERS", "POLICY_CLASSES", "VERSION", "export_sb3", "is_sb3_npz",
           "load", "load_weights", "model_meta", "read", "read_meta", "schedule_json",
           "space_json"]
