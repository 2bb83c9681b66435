"""Policy specs: what a predator or prey given by name, file or object resolves to.

A *spec* is what a caller writes: a registered controller's name (``deviated``, or a user's:
``hunting_env.registry.controllers``), a scripted prey model, ``random``, a shipped policy by
name (``residual``, ``ppo``), the path of an SB3 ``.zip`` or of an ``.npz`` (an SB3 model in the
code-free format, or a NumPy export), or an object
with ``predict()``, each optionally ``LABEL=SPEC``. This module turns each into a :class:`Side`
— loading files safely (``.zip`` without unpickling unless trusted; ``.npz`` holds numbers
only) and checking their spaces — and gives each a label, all before any episode runs.
"""

from __future__ import annotations

import os
import stat
import sys
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hunting_env import policies as shipped
from hunting_env import registry
from hunting_env.core.config import PREY_MODELS, ROBOT_ACTIONS, GuidanceParams, HuntingConfig
from hunting_env.core.observe import obs_size, prey_obs_layout, robot_layout
from hunting_env.envs.predictors import is_predictor, open_plane_size
from hunting_env.extras import MissingExtraError, require
from hunting_env.policies import sb3_npz
from hunting_env.policies.sb3_npz import is_sb3_npz

from ..controllers import RandomPolicy, preset_params

__all__ = ["PREDATORS", "PREY", "SB3_ALGORITHMS", "SHIPPED_PREDATORS", "SHIPPED_PREY", "Side",
           "default_labels", "load_exported", "load_sb3", "resolve_predator", "resolve_prey",
           "split_label"]


class _Descriptions(Mapping[str, str]):
    """A live name → description view of a registry: names registered later appear too."""

    def __init__(self, table: registry.Registry) -> None:
        self._table = table

    def __getitem__(self, name: str) -> str:
        if name not in self._table:
            raise KeyError(name)
        return self._table.entry(name).description

    def __iter__(self) -> Iterator[str]:
        return iter(self._table)

    def __len__(self) -> int:
        return len(self._table)

    def __repr__(self) -> str:
        return repr(dict(self))


PREDATORS: Mapping[str, str] = _Descriptions(registry.controllers)
"""Predator policies by name → description: the registered controllers
(``hunting_env.registry.controllers``, the built-ins first; a live view), plus SB3 ``.zip``
paths, exported ``.npz`` paths and shipped policies."""
PREY: dict[str, str] = {**{m: f"scripted prey model '{m}'" for m in PREY_MODELS},
                        "random": "uniformly random actions"}
"""Prey policies by name (plus ``.zip`` / ``.npz`` paths)."""
SHIPPED_PREDATORS = [shipped.SHIPPED[n]["short"] for n in shipped.list("robot")]
"""Short names of the shipped predator policies (``hunting_env.policies``; their full names
work too)."""
SHIPPED_PREY = [shipped.SHIPPED[n]["short"] for n in shipped.list("prey")]
"""Short names of the shipped prey policies (``hunting_env.policies``)."""


@dataclass
class Side:
    """A resolved predator or prey: the built-in controller / scripted model, or a predictor."""

    label: str
    controller: GuidanceParams | None = None
    """Predators run by the core's built-in controller with these parameters."""
    prey_model: str | None = None
    """Prey run by the core's built-in scripted model."""
    make_policy: Callable[[int], Any] | None = None
    """seed → a fresh predictor (policies driven through ``PolicyRunner``)."""
    make_controller: Callable[[HuntingConfig, int], Any] | None = None
    """(the combination's config, seed) → a fresh predictor: a registered controller's
    factory, or a policy for any N rebuilt for the config's N (:func:`_any_n_side`) — built per
    config, so it fits every scenario — driven through ``PolicyRunner``."""
    robot_action: str = "direct"
    """``HuntingConfig.robot_action`` the predictor's actions mean (a policy trained with
    residual actions says so in its ``robot_action`` attribute, saved with the model)."""
    deterministic: bool = True
    """Same observations ⇒ same actions (a deterministic scenario then needs one episode)."""


SB3_ALGORITHMS = ("PPO", "A2C", "SAC", "TD3", "DDPG")
"""Algorithms whose ``.zip`` loads here (continuous ``Box(-1, 1, (2,))`` actions; an ``.npz`` of
the code-free format holds PPO or SAC)."""


def _policy_file(path: str | Path) -> Path:
    """``path`` as a Path if it is a file; else ValueError saying what it is instead."""
    path = Path(path)
    if path.exists() and not path.is_dir() and not path.is_file():
        raise ValueError(f"{str(path)!r} is {_special_kind(path)}, not a file: allowed the path "
                         "of an SB3 .zip or an exported .npz")
    if path.is_dir():
        raise ValueError(f"{str(path)!r} is a folder: allowed the path of an SB3 .zip or an "
                         "exported .npz (a run folder holds best.zip and last.zip)")
    if not path.is_file():
        raise ValueError(f"{str(path)!r}: no such file; allowed a policy name or the path of "
                         "an SB3 .zip or an exported .npz")
    return path


def _special_kind(path: Path) -> str:
    """What a path that exists but is neither a file nor a folder is, in words."""
    mode = path.stat().st_mode
    for test, kind in ((stat.S_ISFIFO, "a named pipe (FIFO)"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device")):
        if test(mode):
            return kind
    return "a special file"


def load_exported(path: str | Path) -> Any:
    """An exported NumPy policy (``hunting_env.policies.mlp.MLPPolicy``); a missing, damaged or
    foreign ``.npz`` raises ``ValueError`` naming the file."""
    from hunting_env.policies.mlp import MLPPolicy

    path = _policy_file(path)
    try:
        return MLPPolicy.load(path)
    except ValueError:
        raise
    except Exception as exc:  # a damaged archive fails anywhere in zipfile, NumPy or json
        raise ValueError(f"{str(path)!r} is not a readable exported policy (truncated, or not "
                         f"written by MLPPolicy.save()): {type(exc).__name__}: {exc}") from None


def load_sb3(path: str | Path, trust: bool = False) -> Any:
    """Load a Stable-Baselines3 model from a ``.zip`` without running code from it
    (``hunting_env.policies.safe_load``: the JSON read as JSON, SB3's own policy classes, Box
    spaces and schedules rebuilt, the tensors loaded with ``weights_only``), choosing the
    algorithm by its policy class (:data:`SB3_ALGORITHMS`), or from an ``.npz`` of the code-free
    format (``hunting_env.policies.sb3_npz``: nothing in it can run). ``trust=True`` loads a
    ``.zip`` the SB3 way (its pickles run).
    A missing file, a file that is not an SB3 model (truncated, another zip), a model of another
    algorithm (DQN, ...) or one that needs a pickle raises ``ValueError`` naming the file;
    without stable-baselines3, a ``MissingExtraError`` naming the install command."""
    from hunting_env.policies import safe_load

    path = _policy_file(path)
    require("stable_baselines3", f"loading the policy {str(path)!r}")
    return safe_load.load_sb3(path, device="cpu", trust=trust)


def _check_spaces(model: Any, size: int | Sequence[int], who: str, label: str) -> None:
    """The policy's actions must be a (2,) Box and its observations of ``size`` (or one of the
    sizes: the evaluation's scenarios; the cells of another size are skipped, see
    :func:`plan_cells`)."""
    sizes = sorted({size} if isinstance(size, int) else set(size))
    obs_space, act_space = getattr(model, "observation_space", None), getattr(model,
                                                                            "action_space", None)
    if obs_space is not None and tuple(obs_space.shape or ()) not in [(s,) for s in sizes]:
        shapes = " or ".join(f"({s},)" for s in sizes)
        raise ValueError(f"{who} policy {label!r} takes observations of shape {obs_space.shape}; "
                         f"this configuration's {who} observations have shape {shapes}")
    if act_space is not None and (type(act_space).__name__ != "Box"
                                  or tuple(act_space.shape) != (2,)):
        raise ValueError(f"{who} policy {label!r} has actions {act_space}: allowed Box(-1, 1, "
                         "(2,)), a velocity command")


def _is_policy_file(spec: Any) -> bool:
    """A policy file by its suffix: an SB3 ``.zip`` or an exported ``.npz``."""
    return isinstance(spec, (str, Path)) and str(spec).endswith((".zip", ".npz"))


def _looks_like_path(spec: Any) -> bool:
    return isinstance(spec, Path) or (isinstance(spec, str) and (
        "/" in spec or os.sep in spec or Path(spec).exists()))


def _resolve_policy(spec: Any, label: str | None, obs_dim: int | Sequence[int], who: str,
                    trust: bool = False) -> Side | None:
    """The kinds of side a predator and a prey share: ``random``, an SB3 ``.zip`` (loaded
    safely unless ``trust``: :func:`load_sb3`), an ``.npz`` — an SB3 model in the code-free
    format (``hunting_env.policies.sb3_npz``, the shipped policies') or a NumPy export
    (``hunting_env.policies.mlp``), told apart by its ``meta`` ``format``; its side and
    observation size checked against ``who`` and ``obs_dim`` — or a predictor object; None
    otherwise."""
    if spec == "random":
        return Side(label or spec, make_policy=RandomPolicy, deterministic=False)
    if isinstance(spec, str) and not _looks_like_path(spec) and shipped.name(spec, who):
        label, spec = label or spec, shipped.path(spec, who)  # a shipped policy by name
    if isinstance(spec, (str, Path)) and str(spec).endswith(".npz") and is_sb3_npz(spec):
        model = load_sb3(spec)  # an SB3 model in the code-free format: it says its side
        side = sb3_npz.read_meta(spec)["side"]
        if side != who:
            raise ValueError(f"{who} policy {str(spec)!r} was exported for the {side} side")
        return _model_side(model, label or Path(spec).stem, who, str(spec), obs_dim)
    if isinstance(spec, (str, Path)) and str(spec).endswith(".npz"):
        mlp = load_exported(spec)
        if mlp.side != who:
            raise ValueError(f"{who} policy {str(spec)!r} was exported for the {mlp.side} side")
        return _model_side(mlp, label or Path(spec).stem, who, str(spec), obs_dim)
    if _is_policy_file(spec) or _looks_like_path(spec):
        model = load_sb3(spec, trust=trust)
        return _model_side(model, label or Path(spec).stem, who, str(spec), obs_dim)
    if not isinstance(spec, (str, Path)) and is_predictor(spec):
        name = type(spec).__name__
        return _model_side(spec, label or name, who, name, None)
    return None


def _model_side(model: Any, label: str, who: str, name: str,
                obs_dim: int | Sequence[int] | None) -> Side:
    """The side of a loaded model or predictor: a policy for any N (:func:`_any_n_side`), else
    the model as it is, its spaces checked against ``obs_dim`` (None: a predictor object,
    which need not declare spaces)."""
    any_n = _any_n_side(model, label, who, name)
    if any_n is not None:
        return any_n
    if obs_dim is not None:
        _check_spaces(model, obs_dim, who, name)
    return Side(label, make_policy=lambda _seed: model,
                robot_action=_robot_action(model, who, name))


def _any_n_side(model: Any, label: str, who: str, name: str) -> Side | None:
    """The side of a robot policy for any N (an SB3 model whose features extractor is
    ``hunting_env.policies.features.RobotSetFeatures``, ``train predators --features set``):
    its weights rebuilt for each combination's config (``features.for_n_robots``, once per N and
    obstacle slots), so it runs every cell instead of the cells of its training N only; None
    for any other side (then sized by :func:`_check_spaces`)."""
    # such a model exists only once SB3 is imported: no torch import for any other predictor
    if who != "robot" or "stable_baselines3" not in sys.modules:
        return None
    from hunting_env.policies.features import for_n_robots, is_any_n

    if not is_any_n(model):
        return None
    _check_spaces(model, model.observation_space.shape[0], who, name)  # its actions
    built: dict[tuple[int, int], Any] = {}

    def make(cfg: HuntingConfig, _seed: int) -> Any:
        key = (cfg.n_robots, cfg.obs_obstacles)
        if key not in built:
            built[key] = for_n_robots(model, cfg)
        return built[key]

    return Side(label, make_controller=make, robot_action=_robot_action(model, who, name))


def _robot_action(policy: Any, who: str, label: str) -> str:
    """What a robot policy's actions mean (its ``robot_action`` attribute, or key of a
    registered controller's meta; 'direct' if none);
    a value the env does not know (a damaged or foreign file) is refused now, not mid-run."""
    if who != "robot":
        return "direct"
    mode = (policy.get("robot_action", "direct") if isinstance(policy, Mapping)
            else getattr(policy, "robot_action", "direct"))
    if mode not in ROBOT_ACTIONS:
        raise ValueError(f"robot policy {label!r} has robot_action={mode!r}: "
                         f"allowed one of {ROBOT_ACTIONS}")
    return str(mode)


def _sizes_of(who: str, cfg: HuntingConfig) -> list[int]:
    """The observation sizes a ``who`` policy may take on ``cfg``: its layout's, and for a
    robot policy where the observations carry the walls (``observe_walls``) the size without
    them too (such a policy is fed the prefix: ``envs.predictors.fit_robot_policy``)."""
    if who != "robot":
        return [obs_size(prey_obs_layout(cfg.n_robots, cfg.obs_obstacles))]
    prefix = open_plane_size(cfg)
    return [obs_size(robot_layout(cfg))] + ([] if prefix is None else [prefix])


def _obs_sizes(who: str, configs: Sequence[HuntingConfig]) -> list[int]:
    return sorted({size for c in configs for size in _sizes_of(who, c)})


def _registered_side(name: str, label: str | None, cfg: HuntingConfig) -> Side:
    """The side of a registered controller: a preset (meta names ``tracking``) on the compiled
    controller, else its factory run through ``PolicyRunner`` (``baselines.controllers``),
    built once on ``cfg`` now so that a factory that fails, or returns no predictor, is
    refused before any episode."""
    entry = registry.controllers.entry(name)
    meta = entry.meta
    if "tracking" in meta:
        return Side(label or name, controller=preset_params(**meta))
    target = entry.target
    try:
        factory = entry.load()
    except MissingExtraError:
        raise
    except ImportError as exc:  # a lazy "module:attr" whose module is missing or broken
        raise ValueError(f"controller {name!r} is registered as {target!r}, which cannot be "
                         f"imported: {type(exc).__name__}: {exc}") from None
    if not callable(factory):
        raise TypeError(f"controller {name!r} is registered as {factory!r}: allowed a factory "
                        "cfg -> an object with predict()")
    seeded = bool(meta.get("seeded", False))

    def make(cfg: HuntingConfig, seed: int) -> Any:
        policy = factory(cfg, seed) if seeded else factory(cfg)
        if not is_predictor(policy):
            raise TypeError(f"controller {name!r}: its factory returned {type(policy).__name__}, "
                            "not an object with predict()")
        return policy

    side = Side(label or name, make_controller=make,
                robot_action=_robot_action(meta, "robot", name),
                deterministic=bool(meta.get("deterministic", True)))
    make(cfg.replace(robot_action=side.robot_action), 0)
    return side


def resolve_predator(spec: Any, cfg: HuntingConfig, label: str | None = None,
                     trust: bool = False, configs: Sequence[HuntingConfig] | None = None
                     ) -> Side:
    """A predator by registered name, ``.zip`` / ``.npz`` path, shipped policy or predictor
    object (clear error otherwise: the registry's, listing every registered name); ``trust``:
    load a ``.zip`` with its pickles (:func:`load_sb3`); ``configs``: a policy's observations
    may fit any of these (default: ``cfg``)."""
    if isinstance(spec, str) and spec in registry.controllers:
        return _registered_side(spec, label, cfg)
    side = _resolve_policy(spec, label, _obs_sizes("robot", configs or [cfg]), "robot", trust)
    if side is None:
        raise ValueError(f"predator: {_refusal(registry.controllers, spec)} (the registered "
                         f"controllers); or a shipped policy {SHIPPED_PREDATORS}, the path of "
                         "an SB3 .zip or an exported .npz (optionally LABEL=PATH), or an object "
                         "with predict()")
    return side


def _refusal(table: registry.Registry, name: Any) -> str:
    """The registry's refusal of an unknown ``name``: it lists every registered name."""
    try:
        table.entry(name)
    except ValueError as exc:
        return str(exc)
    return f"{table.kind}={name!r} is invalid"


def resolve_prey(spec: Any, cfg: HuntingConfig, label: str | None = None,
                 trust: bool = False, configs: Sequence[HuntingConfig] | None = None) -> Side:
    """A prey by name (a built-in model or one registered in ``hunting_env.registry.prey``),
    ``.zip`` path or predictor object (clear error otherwise);
    ``trust``: load a ``.zip`` with its pickles (:func:`load_sb3`); ``configs``: a policy's
    observations may fit any of these (default: ``cfg``)."""
    if isinstance(spec, str) and spec in registry.prey:  # built-in or registered by name
        return Side(label or spec, prey_model=spec)
    side = _resolve_policy(spec, label, _obs_sizes("prey", configs or [cfg]), "prey", trust)
    if side is None:
        names = sorted(set(PREY) | set(registry.prey))
        raise ValueError(f"prey {spec!r} is invalid: allowed one of {names}, a shipped "
                         f"policy {SHIPPED_PREY}, the path of an SB3 .zip or an exported .npz "
                         "(optionally LABEL=PATH), or an object with predict()")
    return side


def split_label(spec: Any) -> tuple[str | None, Any]:
    """``"LABEL=SPEC"`` → ``(LABEL, SPEC)``; anything else → ``(None, spec)``.

    The part before the first ``=`` is a label only if it is not empty and holds no path
    separator, and the whole string is not itself an existing file (so a path with ``=`` in a
    folder name still works).
    """
    if not isinstance(spec, str) or "=" not in spec or Path(spec).is_file():
        return None, spec
    label, _, rest = spec.partition("=")
    if not label or "/" in label or os.sep in label:
        return None, spec
    if not rest:
        raise ValueError(f"{spec!r} is invalid: allowed LABEL=NAME or LABEL=PATH.zip (nothing "
                         "after '=')")
    return label, rest


def _labelled(specs: Any) -> list[tuple[str | None, Any]]:
    if isinstance(specs, (str, Path)) or is_predictor(specs):
        specs = [specs]
    if isinstance(specs, Mapping):
        return [(str(k), v) for k, v in specs.items()]
    return [split_label(s) for s in specs]


def default_labels(items: Sequence[tuple[str | None, Any]]) -> list[str]:
    """A label per ``(label, spec)``: the explicit label; a name as itself; a predictor by its
    class name; a ``.zip`` by its file name without the suffix, lengthened by its folders
    (``a/best``, ``run1/a/best``) while another label is the same — so ``runs/a/best.zip`` and
    ``runs/b/best.zip`` come out as ``a/best`` and ``b/best``."""
    labels: list[str] = []
    parts: dict[int, tuple[str, ...]] = {}
    for k, (label, spec) in enumerate(items):
        if label is not None:
            labels.append(label)
        elif _is_policy_file(spec):
            parts[k] = Path(os.path.abspath(spec)).with_suffix("").parts[1:]  # no root
            labels.append(parts[k][-1])
        elif isinstance(spec, (str, Path)):
            labels.append(str(spec))
        else:
            labels.append(type(spec).__name__)
    depth = dict.fromkeys(parts, 1)
    while True:
        count = Counter(labels)
        grow = [k for k in parts if count[labels[k]] > 1 and depth[k] < len(parts[k])]
        if not grow:
            return labels
        for k in grow:
            depth[k] += 1
            labels[k] = "/".join(parts[k][-depth[k]:])


def _obs_shape(side: Side) -> tuple[int, ...] | None:
    """The observation shape a policy side takes (None: a built-in side, or no space)."""
    if side.make_policy is None:
        return None
    space = getattr(side.make_policy(0), "observation_space", None)
    return None if space is None else tuple(space.shape or ())


def _fits(side: Side, cfg: HuntingConfig, who: str) -> bool:
    """Whether ``side`` takes the observations of ``cfg`` (a built-in controller, a scripted
    prey or a policy for any N always does; a policy with an observation space only of that
    size): a default cell that changes N is skipped for a policy trained on another N."""
    if side.make_policy is None:
        return True
    space = getattr(side.make_policy(0), "observation_space", None)
    if space is None:
        return True
    return tuple(space.shape or ()) in [(size,) for size in _sizes_of(who, cfg)]
