"""Load Stable-Baselines3 ``.zip`` models without running code from the file.

An SB3 ``.zip`` is a zip of a JSON ``data`` entry and torch tensors (``*.pth``). SB3's own
``load()`` unpickles (``cloudpickle.loads``) every entry of ``data`` marked ``:serialized:`` —
``policy_class``, ``observation_space``, ``lr_schedule``, … — and a pickle can run any code:
a crafted ``.zip`` given to ``PPO.load`` runs its payload before anything is checked.

This module never unpickles. It reads ``data`` as plain JSON and replaces every serialized entry
by an object rebuilt here from the entry's readable fields (SB3 writes them beside the pickle):

- ``policy_class``, ``rollout_buffer_class``, ``replay_buffer_class``: only the classes of
  :data:`KNOWN_CLASSES` (SB3's ``ActorCriticPolicy`` = PPO/A2C ``MlpPolicy``, ``SACPolicy``,
  ``TD3Policy`` and their buffers), named by the entry's ``__module__`` and the qualified name
  in its ``__init__``; the class is imported from this installation, never from the file.
- ``observation_space``, ``action_space``: a ``gymnasium.spaces.Box`` from its shape, dtype and
  printed bounds (with ``env``: the env's own spaces, when they agree).
- ``learning_rate``, ``lr_schedule``, ``clip_range``, ``clip_range_vf``: SB3's
  ``ConstantSchedule`` / ``LinearSchedule`` / ``FloatSchedule`` from their printed parameters
  (a model loaded only to act: a constant 0 where they do not rebuild, as SB3 < 2.6's
  closures; only the optimizer reads them).
- ``train_freq``: SB3's ``TrainFreq`` (given by the caller, else one step).
- ``_last_obs``, ``_last_episode_starts``, ``_last_original_obs``, ``ep_info_buffer``,
  ``ep_success_buffer`` (rollout state and logging buffers): dropped (``None``; SB3 resets the
  env and recreates the buffers on the next ``learn``).

- any other entry (``policy_kwargs`` holding an activation or optimizer class, as A2C's
  does): decoded only when its pickle is plain data — its opcodes build numbers, strings,
  lists, tuples, dicts and sets and name globals, none calls anything (:data:`DATA_OPCODES`: no
  ``REDUCE``, ``BUILD``, ``NEWOBJ``, ``INST``, ``OBJ``), and every global it names is one of
  :data:`DATA_GLOBALS` (torch optimizers and activation functions, SB3's flat and this
  package's set features extractor), imported from this installation.

Anything else (a custom policy class, a lambda schedule, a pickle that calls or names anything
else, a space other than a Box) is refused with :class:`UnsafeModelError` naming the file and
the entry, before anything of it is decoded. The tensors are loaded by SB3 with
``torch.load(weights_only=True)``, which runs no code, into the rebuilt policy (exact key and
shape match). ``trust=True`` loads the file the SB3 way (pickles and all) for a file you made
or trust.
"""

from __future__ import annotations

import base64
import binascii
import importlib
import io
import json
import pickle
import pickletools
import re
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .allowlist import FEATURES_EXTRACTORS, UnsafeModelError, import_name

TRUST_HINT = ("only if you trust the file, load it with trust=True (--trust-pickle on the "
              "command line): its pickles can run any code")

KNOWN_CLASSES: dict[tuple[str, str], str] = {
    ("stable_baselines3.common.policies", "ActorCriticPolicy"): "PPO",
    ("stable_baselines3.sac.policies", "SACPolicy"): "SAC",
    ("stable_baselines3.td3.policies", "TD3Policy"): "TD3",
    ("stable_baselines3.common.buffers", "RolloutBuffer"): "",
    ("stable_baselines3.common.buffers", "ReplayBuffer"): "",
}
"""(module, class name) of the classes a safe load rebuilds → the SB3 algorithm that loads a
model with that policy class ('' for a buffer). A policy of A2C loads as PPO (the same
``ActorCriticPolicy``), one of DDPG as TD3."""

DATA_OPCODES = frozenset({
    "PROTO", "FRAME", "STOP", "MARK", "POP", "POP_MARK", "DUP", "MEMOIZE", "PUT", "BINPUT",
    "LONG_BINPUT", "GET", "BINGET", "LONG_BINGET", "NONE", "NEWTRUE", "NEWFALSE", "INT",
    "BININT", "BININT1", "BININT2", "LONG", "LONG1", "LONG4", "FLOAT", "BINFLOAT", "STRING",
    "BINSTRING", "SHORT_BINSTRING", "UNICODE", "SHORT_BINUNICODE", "BINUNICODE", "BINUNICODE8",
    "BINBYTES", "SHORT_BINBYTES", "BINBYTES8", "EMPTY_DICT", "DICT", "SETITEM", "SETITEMS",
    "EMPTY_LIST", "LIST", "APPEND", "APPENDS", "EMPTY_TUPLE", "TUPLE", "TUPLE1", "TUPLE2",
    "TUPLE3", "EMPTY_SET", "ADDITEMS", "FROZENSET", "GLOBAL", "STACK_GLOBAL"})
"""Pickle opcodes that build plain data (numbers, strings, lists, tuples, dicts, sets) or name a
global: none calls anything (no REDUCE, BUILD, NEWOBJ, INST, OBJ), so a pickle made of these
alone runs no code when loaded — and the globals it names are checked against
:data:`DATA_GLOBALS` as it loads."""

DATA_GLOBALS: frozenset[tuple[str, str]] = frozenset(
    [("torch.optim." + m, c) for m, c in (("adam", "Adam"), ("adamw", "AdamW"),
                                          ("rmsprop", "RMSprop"), ("sgd", "SGD"))]
    + [("torch.nn.modules.activation", c) for c in ("Tanh", "ReLU", "ELU", "LeakyReLU", "SiLU",
                                                     "GELU", "Sigmoid", "Softplus", "Mish")])
"""Classes a plain-data pickle may name (by reference, imported from this installation):
the optimizers and activation functions an SB3 ``policy_kwargs`` holds (A2C saves
``optimizer_class=RMSprop``, a custom ``activation_fn`` pickles ``policy_kwargs``), and the
features extractors of :data:`FEATURES_EXTRACTORS`."""

SCHEDULE_KEYS = ("learning_rate", "lr_schedule", "clip_range", "clip_range_vf")
DROPPED_KEYS = ("_last_obs", "_last_episode_starts", "_last_original_obs", "ep_info_buffer",
                "ep_success_buffer")
CLASS_KEYS = ("policy_class", "rollout_buffer_class", "replay_buffer_class")
SPACE_KEYS = ("observation_space", "action_space")


def _refuse(path: Path, key: str, what: str) -> UnsafeModelError:
    return UnsafeModelError(f"{str(path)!r}: its entry {key!r} is {what}; a safe load rebuilds "
                            "only SB3's own policy classes, Box spaces and schedules, and runs "
                            f"no pickle: {TRUST_HINT}")


def read_data(path: str | Path) -> dict[str, Any]:
    """The JSON ``data`` entry of an SB3 ``.zip`` as a plain dict (nothing unpickled);
    ``ValueError`` naming the file when it is not a zip or has no JSON object there."""
    path = Path(path)
    what = (f"{str(path)!r} is not a readable Stable-Baselines3 model (truncated, or not "
            "written by model.save())")
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{what}: it is not a zip archive")
    try:
        with zipfile.ZipFile(path) as zf:
            data = json.loads(zf.read("data"))
    except KeyError:
        raise ValueError(f"{what}: it has no 'data' entry") from None
    except (OSError, ValueError, zipfile.BadZipFile, UnicodeDecodeError) as exc:
        raise ValueError(f"{what}: {type(exc).__name__}: {exc}") from None
    if not isinstance(data, dict) or "policy_class" not in data:
        raise ValueError(f"{what}: its 'data' entry names no policy class")
    return data


def _is_serialized(item: Any) -> bool:
    return isinstance(item, dict) and ":serialized:" in item


def class_name(item: Any) -> tuple[str, str] | None:
    """(module, name) of a serialized class entry from its readable fields (``__module__`` and
    the qualified name in the repr of its ``__init__``), or None when they do not say."""
    if not isinstance(item, dict):
        return None
    module, init = item.get("__module__"), item.get("__init__")
    match = re.fullmatch(r"<function (\w+)\.__init__ at 0x[0-9a-fA-F]+>", str(init))
    if not isinstance(module, str) or match is None:
        return None
    return module, match.group(1)


def algorithm_name(data: Mapping[str, Any], path: str | Path) -> str:
    """The SB3 algorithm (``PPO``, ``SAC``, ``TD3``) whose ``load`` fits the model's policy class
    (read from the JSON: nothing unpickled); ``ValueError`` naming the file otherwise."""
    name = class_name(data.get("policy_class"))
    algo = KNOWN_CLASSES.get(name) if name else None
    if not algo:
        shown = ".".join(name) if name else "an unnamed class"
        parts = name[0].split(".") if name else []
        kind = (f"a {parts[1].upper()} model" if len(parts) > 2 and parts[0] == "stable_baselines3"
                else "a model of another kind")
        raise ValueError(f"{str(path)!r} is {kind} (policy {shown}): allowed a PPO/A2C, SAC or "
                         "TD3/DDPG model with continuous actions")
    return algo


class _DataUnpickler(pickle.Unpickler):
    """Loads only globals of :data:`DATA_GLOBALS` (the opcodes were checked beforehand)."""

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) not in DATA_GLOBALS and f"{module}:{name}" not in FEATURES_EXTRACTORS:
            raise pickle.UnpicklingError(f"it names {module}.{name}")
        return _import(module, name)


def plain_data(item: Any) -> tuple[bool, Any]:
    """(True, value) when a serialized entry is a pickle of plain data only (opcodes of
    :data:`DATA_OPCODES`, globals of :data:`DATA_GLOBALS`): decoded without calling anything;
    else (False, why)."""
    try:
        raw = base64.b64decode(str(item[":serialized:"]).encode(), validate=True)
        ops = {op.name for op, _, _ in pickletools.genops(raw)}
    except (binascii.Error, ValueError) as exc:
        return False, f"not a readable pickle ({exc})"
    calls = sorted(ops - DATA_OPCODES)
    if calls:
        return False, f"a pickle that calls code (opcodes {', '.join(calls)})"
    try:
        return True, _DataUnpickler(io.BytesIO(raw)).load()
    except (pickle.UnpicklingError, ImportError, AttributeError, EOFError) as exc:
        return False, f"a pickle that {exc}"


def _import(module: str, name: str) -> Any:
    return getattr(importlib.import_module(module), name)


def _float(text: Any) -> float:
    value = float(str(text))
    return value


def _schedule(item: Any) -> Any:
    """An SB3 schedule rebuilt from its readable fields, or None when they do not say."""
    from stable_baselines3.common import utils

    typ = str(item.get(":type:", ""))
    try:
        if typ.endswith(".LinearSchedule'>"):
            return utils.LinearSchedule(_float(item["start"]), _float(item["end"]),
                                        _float(item["end_fraction"]))
        if typ.endswith(".ConstantSchedule'>"):
            return utils.ConstantSchedule(_float(item["val"]))
        if typ.endswith(".FloatSchedule'>"):
            text = str(item.get("value_schedule", ""))
            num = r"([-+0-9.eE]+|inf|-inf|nan)"
            m = re.fullmatch(rf"ConstantSchedule\(val={num}\)", text)
            if m:
                return utils.FloatSchedule(utils.ConstantSchedule(_float(m.group(1))))
            m = re.fullmatch(rf"LinearSchedule\(start={num}, end={num}, end_fraction={num}\)",
                             text)
            if m:
                return utils.FloatSchedule(utils.LinearSchedule(*map(_float, m.groups())))
    except (KeyError, ValueError, TypeError):
        return None
    return None


def _bounds(text: Any, shape: tuple[int, ...], dtype: np.dtype) -> np.ndarray | None:
    """A Box bound from its printed form (``str(array)``), or None if it does not parse to the
    shape (a print elided with '...', say)."""
    if not isinstance(text, str) or "..." in text:
        return None
    try:
        values = np.array(text.replace("[", " ").replace("]", " ").split(), dtype=dtype)
    except ValueError:
        return None
    n = int(np.prod(shape))
    return values.reshape(shape) if values.size == n else None


def _space(item: Any, env_space: Any) -> Any:
    """A Box rebuilt from its readable fields (the env's own Box when it is the same), or None
    when the entry is not a Box or its fields do not say."""
    from gymnasium.spaces import Box

    if str(item.get(":type:")) != "<class 'gymnasium.spaces.box.Box'>":
        return None
    try:
        shape = tuple(int(s) for s in item["_shape"])
        dtype = np.dtype(str(item["dtype"]))
    except (KeyError, TypeError, ValueError):
        return None
    if dtype.kind != "f" or not shape:
        return None
    low, high = _bounds(item.get("low"), shape, dtype), _bounds(item.get("high"), shape, dtype)
    if low is None or high is None:
        return None
    space = Box(low, high, shape, dtype)
    if env_space is not None and env_space == space:
        return env_space
    return space


def safe_objects(path: str | Path, data: Mapping[str, Any], env: Any = None,
                 train_freq: Any = None, training: bool = False) -> dict[str, Any]:
    """SB3's ``custom_objects`` that replace every serialized entry of ``data`` by an object
    rebuilt here (the module docstring says which); :class:`UnsafeModelError` naming the file
    and the entry for any other. Not ``training`` (a model loaded to act), a schedule that does
    not rebuild (SB3 < 2.6 saved them as closures) becomes a constant 0: only the optimizer
    reads it, never ``predict``."""
    path = Path(path)
    out: dict[str, Any] = {}
    for key, item in data.items():
        if not _is_serialized(item):
            continue
        typ = str(item.get(":type:", "?"))
        if key in DROPPED_KEYS:
            out[key] = None
        elif key in CLASS_KEYS:
            name = class_name(item)
            if name not in KNOWN_CLASSES:
                shown = ".".join(name) if name else f"a class of {typ}"
                raise _refuse(path, key, f"the class {shown}")
            out[key] = _import(*name)
        elif key in SPACE_KEYS:
            space = _space(item, getattr(env, key, None))
            if space is None:
                raise _refuse(path, key, f"a space of {typ} whose fields do not rebuild a Box")
            out[key] = space
        elif key in SCHEDULE_KEYS:
            schedule = _schedule(item)
            if schedule is None and not training:
                from stable_baselines3.common import utils

                schedule = utils.FloatSchedule(utils.ConstantSchedule(0.0))
            if schedule is None:
                raise _refuse(path, key, f"a schedule of {typ} (not SB3's constant or linear one)")
            out[key] = schedule
        elif key == "train_freq":
            from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit

            out[key] = train_freq if train_freq is not None else TrainFreq(
                1, TrainFrequencyUnit.STEP)
        else:
            ok, value = plain_data(item)
            if not ok:
                raise _refuse(path, key, f"{value} (a pickled {typ})")
            out[key] = value
    return out


def check_robot_action(model: Any, env_robot_action: str, label: str) -> None:
    """``ValueError`` naming both when a robot policy's saved ``robot_action`` (what its actions
    mean: 'direct' commands, 'residual' corrections of the paper's controller or 'shielded'
    commands through its safety filter) is not the env's — such a policy runs without an
    error but drives the robots wrong (a shielded policy on a direct env: unfiltered)."""
    mode = str(getattr(model, "robot_action", "direct"))
    if mode != env_robot_action:
        raise ValueError(f"robot policy {label!r} was trained with robot_action={mode!r} but the "
                         f"env has robot_action={env_robot_action!r}: its actions would mean "
                         f"something else; make the env with robot_action={mode!r}")


def load_sb3(path: str | Path, env: Any = None, device: str = "cpu", trust: bool = False,
             algorithm: str | None = None, train_freq: Any = None, training: bool = False,
             **kwargs: Any) -> Any:
    """An SB3 model from a ``.zip``, loaded without unpickling anything (the module docstring);
    ``trust=True``: SB3's own ``load`` (runs the file's pickles). An ``.npz`` of the code-free
    format (``hunting_env.policies.sb3_npz``) loads through :func:`sb3_npz.load` (``trust``,
    ``train_freq`` and ``training`` do not apply: it holds no pickle, its settings rebuild
    exactly). ``algorithm``: the SB3 class
    name (default: chosen by the policy class, :data:`KNOWN_CLASSES`); ``env``, ``device`` and
    ``kwargs`` go to SB3's ``load``; ``training``: the model will learn on (``--resume``), so
    its schedules must rebuild exactly (:func:`safe_objects`); a ``PredatorsSB3VecEnv``
    ``env`` (or one wrapped) must have the model's saved ``robot_action``
    (:func:`check_robot_action`). Raises
    :class:`UnsafeModelError` (a pickle is needed), ``ValueError`` (not an SB3 model of a
    supported kind, a robot_action mismatch, naming the file)."""
    from ..extras import require

    path = Path(path)
    sb3 = require("stable_baselines3", f"loading the policy {str(path)!r}")
    if path.suffix == ".npz":  # the code-free format: nothing to trust or distrust
        from . import sb3_npz

        meta = sb3_npz.read_meta(path)
        if algorithm is not None and algorithm != meta["algorithm"]:
            raise ValueError(f"{str(path)!r} is a {meta['algorithm']} model: allowed a "
                             f"{algorithm} model here")
        predators_env = _predators_env(env)
        if predators_env is not None:
            check_robot_action(_Saved(meta["robot_action"]), predators_env.cfg.robot_action,
                               str(path))
        return sb3_npz.load(path, env=env, device=device, **kwargs)
    data = read_data(path)
    cls = getattr(sb3, algorithm or algorithm_name(data, path))
    predators_env = _predators_env(env)
    if predators_env is not None:  # checked from the JSON, before anything is loaded
        check_robot_action(_Saved(data.get("robot_action", "direct")),
                           predators_env.cfg.robot_action, str(path))
    custom = None if trust else safe_objects(path, data, env, train_freq, training)
    try:
        return cls.load(path, env=env, device=device, custom_objects=custom, **kwargs)
    except UnsafeModelError:
        raise
    except Exception as exc:  # a damaged file fails anywhere in zipfile, json or torch
        raise ValueError(f"{str(path)!r} could not be loaded as {cls.__name__}: "
                         f"{type(exc).__name__}: {exc}") from None


def saved_attributes(path: str | Path) -> dict[str, Any]:
    """What a policy file says about itself, without loading it: a ``.zip``'s JSON ``data``
    (:func:`read_data`), an ``.npz``'s ``meta`` (``hunting_env.policies.sb3_npz``) — for its
    ``robot_action`` (``direct`` when absent) and step count."""
    if Path(path).suffix == ".npz":
        from . import sb3_npz

        return sb3_npz.read_meta(path)
    return read_data(path)


class _Saved:
    def __init__(self, robot_action: Any) -> None:
        self.robot_action = robot_action


def _predators_env(env: Any) -> Any:
    """The ``PredatorsSB3VecEnv`` under ``env`` (through VecEnv wrappers), or None."""
    from ..envs.sb3 import PredatorsSB3VecEnv

    seen = 0
    while env is not None and seen < 32:
        if isinstance(env, PredatorsSB3VecEnv):
            return env
        env, seen = getattr(env, "venv", None), seen + 1
    return None


__all__ = ["FEATURES_EXTRACTORS", "KNOWN_CLASSES", "TRUST_HINT", "UnsafeModelError",
           "algorithm_name", "check_robot_action", "class_name", "import_name", "load_sb3",
           "read_data", "safe_objects", "saved_attributes"]
