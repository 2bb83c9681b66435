"""A permutation-invariant, any-N view of a robot observation: one predators policy for every N.

SB3's ``MlpPolicy`` reads a robot observation as one flat vector whose size grows with the team
(``hunting_env.core.observe.robot_obs_layout``: 6 features per other robot, N − 1 of them, in
ascending index order), so a policy trained at N = 4 cannot run at N = 6, and it learns each
other robot by its slot. :class:`RobotSetFeatures` (an SB3 features extractor,
``policy_kwargs={"features_extractor_class": RobotSetFeatures, ...}``; ``hunting-env train
predators --features set``) splits the observation by that layout instead:

- the robot's own and the prey's part (``self_*``, ``prey_*``, ``formation_gaps``) as it is;
- each other robot, as a set: its 6 features plus its range and bearing (cos, sin) from the
  robot and, around the prey, its range from the prey and the angle (cos, sin) from this robot
  to it — all computed from the observation — through one shared small MLP φ, then pooled by
  the mean and the max over the others (Deep Sets, Zaheer et al. 2017; de Souza et al. 2021 sort
  the neighbours by bearing instead, which is not smooth where two bearings cross);
- each obstacle slot likewise (its x, y, radius, range, clearance = range − radius and bearing
  through a shared ψ), its ``present`` flag as the mask of a masked mean and max, plus one
  feature saying whether any obstacle is seen (the pooled part is 0 when none is).

Why mean and max (not attention): both are exactly symmetric in their inputs, so the features
do not depend on the order of the others (nor of the obstacle slots) by construction, and both
are defined for any count; the mean keeps the team's average picture without growing with N (a
sum would), the max keeps the extreme (the nearest robot, the one closest to the prey), which
collision avoidance and formation need. φ and ψ end in a ReLU (outputs ≥ 0), so the masked max
over obstacle slots is exact with the absent slots zeroed (and ReLU costs less than tanh on
the CPU). Attention would add a pairwise, slower block to a policy trained at ≈ 5,000 robot
rows per second on two CPU cores (the flat MLP: ≈ 10,000), for N ≤ 8 where pooling already
sees every neighbour.

No parameter's shape depends on N (nor on the number of obstacle slots K), so the same
``state_dict`` loads strictly into the policy built for another observation space:
:func:`for_n_robots` does that, giving a predictor (SB3's ``predict()``) for an env of another N.
N is read from the observation space (``n_obstacle_slots`` K is a constructor argument: the
size 9 + 4K + 6(N − 1) alone does not tell N and K apart). The constructor's arguments are plain
JSON (ints, lists of ints), so a code-free model format can rebuild the extractor from its
dotted name ``hunting_env.policies.features:RobotSetFeatures``.

torch is imported here only: ``import hunting_env.policies`` does not need it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from ..core.config import HuntingConfig
from ..core.observe import OBSTACLE_FEATURES, OTHER_FEATURES, obs_size, robot_obs_layout

SET_SLICES = ("obstacles", "others")
"""The layout's set-valued slices; every other slice is the ego/prey part."""
OTHER_INPUTS = OTHER_FEATURES + 6
"""φ's inputs per other robot: its 6 observed features, range, cos and sin of its bearing, its
range from the prey, cos and sin of the angle around the prey from this robot to it."""
OBSTACLE_INPUTS = 7
"""ψ's inputs per obstacle: x, y, radius, range, clearance, cos and sin of its bearing."""
_EPS = 1e-9  # a range below this has no bearing: (cos, sin) = (0, 0) there


def n_robots_from_obs(obs_dim: int, n_obstacle_slots: int) -> int:
    """N of a robot observation of ``obs_dim`` features with ``n_obstacle_slots`` obstacle slots
    (the inverse of ``robot_obs_layout``); ``ValueError`` when no N ≥ 2 fits."""
    base = obs_size(robot_obs_layout(1, n_obstacle_slots))  # no other robot
    extra = obs_dim - base
    if extra < OTHER_FEATURES or extra % OTHER_FEATURES:
        raise ValueError(f"observation size {obs_dim} is invalid for a robot observation with "
                         f"n_obstacle_slots={n_obstacle_slots}: allowed {base} + "
                         f"{OTHER_FEATURES}·(N − 1) for N ≥ 2 (hunting_env.core.observe."
                         "robot_obs_layout)")
    return extra // OTHER_FEATURES + 1


def _sizes(name: str, value: Any) -> list[int]:
    """``value`` as a list of layer sizes ≥ 1 (TypeError/ValueError naming ``name``)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise TypeError(f"{name}={value!r} is invalid: allowed a list of layer sizes, e.g. "
                        "[32, 32]")
    sizes = list(value)
    if not sizes or not all(isinstance(h, int) and not isinstance(h, bool) and h >= 1
                            for h in sizes):
        raise ValueError(f"{name}={value!r} is invalid: allowed one or more integer layer "
                         "sizes >= 1, e.g. [32, 32]")
    return sizes


def _mlp(n_in: int, sizes: list[int]) -> nn.Sequential:
    """Linear + ReLU layers: outputs ≥ 0, which the masked max relies on."""
    layers: list[nn.Module] = []
    for h in sizes:
        layers += [nn.Linear(n_in, h), nn.ReLU()]
        n_in = h
    return nn.Sequential(*layers)


def _polar(xy: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(range (..., 1), unit vector = (cos, sin) of the bearing (..., 2)) of vectors (..., 2);
    the unit vector is (0, 0) at the origin (x = y = 0 there, divided by a positive floor)."""
    r = torch.linalg.vector_norm(xy, dim=-1, keepdim=True)
    return r, xy / r.clamp(min=_EPS)


def _ego_slices(layout: dict[str, slice]) -> list[slice]:
    """The layout's ego/prey slices (every slice but :data:`SET_SLICES`), adjacent ones merged
    (one slice today: fewer ops per forward pass, the same values)."""
    out: list[slice] = []
    for name, sl in layout.items():
        if name in SET_SLICES or sl.stop == sl.start:
            continue
        if out and out[-1].stop == sl.start:
            out[-1] = slice(out[-1].start, sl.stop)
        else:
            out.append(sl)
    return out


class RobotSetFeatures(BaseFeaturesExtractor):
    """SB3 features extractor of a robot observation: ego/prey part, pooled other robots,
    pooled obstacles (the module docstring says what and why).

    Output (features_dim): the ego/prey part (9 values), the mean and the max of φ over the
    other robots (2·other_hidden[-1]), the masked mean and max of ψ over the present obstacles
    (2·obstacle_hidden[-1], 0 when none) and whether any obstacle is present (1). The order of
    the other robots and of the obstacle slots does not change it (up to float rounding of the
    means' sums), and no parameter's shape depends on N or K.

    Args:
        observation_space: a robot observation Box (D,) (``robot_obs_layout(N, K)``); N is
            read from its size.
        n_obstacle_slots: K, the observed obstacle slots (``HuntingConfig.obs_obstacles``).
        other_hidden: φ's layer sizes (ReLU), shared by every other robot.
        obstacle_hidden: ψ's layer sizes (ReLU), shared by every obstacle slot.
    """

    def __init__(self, observation_space: spaces.Box, n_obstacle_slots: int = 2,
                 other_hidden: Sequence[int] = (32, 32),
                 obstacle_hidden: Sequence[int] = (16, 16)) -> None:
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise TypeError(f"observation_space={observation_space!r} is invalid: allowed a "
                            "flat Box (D,) of robot observations")
        if (isinstance(n_obstacle_slots, bool) or not isinstance(n_obstacle_slots, int)
                or n_obstacle_slots < 0):
            raise ValueError(f"n_obstacle_slots={n_obstacle_slots!r} is invalid: allowed an "
                             "integer >= 0 (HuntingConfig.obs_obstacles)")
        other_sizes = _sizes("other_hidden", other_hidden)
        obstacle_sizes = _sizes("obstacle_hidden", obstacle_hidden)
        n = n_robots_from_obs(int(observation_space.shape[0]), n_obstacle_slots)
        layout = robot_obs_layout(n, n_obstacle_slots)
        ego = _ego_slices(layout)
        ego_dim = sum(sl.stop - sl.start for sl in ego)
        super().__init__(observation_space,
                         ego_dim + 2 * other_sizes[-1] + 2 * obstacle_sizes[-1] + 1)
        self.n_robots, self.n_obstacle_slots = n, n_obstacle_slots
        self._layout, self._ego = layout, ego
        self._prey = layout["prey_pos"]
        self.other_net = _mlp(OTHER_INPUTS, other_sizes)
        self.obstacle_net = _mlp(OBSTACLE_INPUTS, obstacle_sizes)
        self._obstacle_out = obstacle_sizes[-1]

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        obs = observations.float()
        b = obs.shape[0]
        ego = obs[:, self._ego[0]] if len(self._ego) == 1 else torch.cat(
            [obs[:, sl] for sl in self._ego], dim=1)
        return torch.cat([ego, self._others(obs, b), *self._obstacles(obs, b)], dim=1)

    def _others(self, obs: torch.Tensor, b: int) -> torch.Tensor:
        """Mean and max of φ over the other robots (B, 2·h)."""
        o = obs[:, self._layout["others"]].reshape(b, self.n_robots - 1, OTHER_FEATURES)
        xy = o[..., 0:2]
        r, bearing = _polar(xy)
        # around the prey: the other as seen from the prey (rel), in the frame whose x axis
        # points from the prey to this robot (a = −prey / |prey|): the angle from this robot
        # to the other there, as (cos, sin)
        prey = obs[:, self._prey]
        _, a = _polar(-prey)
        rel = xy - prey.unsqueeze(1)
        frame = torch.stack([a, torch.stack([-a[:, 1], a[:, 0]], dim=1)], dim=2)  # (B, 2, 2)
        rp = torch.linalg.vector_norm(rel, dim=-1, keepdim=True)
        _, angle = _polar(torch.bmm(rel, frame))
        h = self.other_net(torch.cat([o, r, bearing, rp, angle], dim=-1))
        return torch.cat([h.mean(dim=1), h.amax(dim=1)], dim=1)

    def _obstacles(self, obs: torch.Tensor, b: int) -> list[torch.Tensor]:
        """Masked mean and max of ψ over the present obstacles (B, 2·h) (0 where none), and
        whether any is present (B, 1)."""
        k = self.n_obstacle_slots
        if k == 0:
            return [obs.new_zeros(b, 2 * self._obstacle_out), obs.new_zeros(b, 1)]
        ob = obs[:, self._layout["obstacles"]].reshape(b, k, OBSTACLE_FEATURES)
        xy, radius = ob[..., 0:2], ob[..., 2:3]
        mask = (ob[..., 3:4] > 0.5).float()  # (B, K, 1)
        r, bearing = _polar(xy)
        h = self.obstacle_net(torch.cat([xy, radius, r, r - radius, bearing], dim=-1))
        count = mask.sum(dim=1)  # (B, 1)
        kept = h * mask  # an absent slot's row is 0
        # ψ ends in a ReLU (values ≥ 0): the 0 rows of absent slots change no max of present
        # ones, and the max is 0 when none is present — exactly, without a fill value
        mean = kept.sum(dim=1) / count.clamp(min=1.0)
        return [torch.cat([mean, kept.amax(dim=1)], dim=1), (count > 0).float()]


def is_any_n(model_or_policy: Any) -> bool:
    """Whether an SB3 model's (or policy's) features extractor is :class:`RobotSetFeatures`,
    so :func:`for_n_robots` can run it at another N."""
    policy = getattr(model_or_policy, "policy", model_or_policy)
    return isinstance(getattr(policy, "features_extractor", None), RobotSetFeatures)


def for_n_robots(model_or_policy: Any, target: HuntingConfig | spaces.Box) -> BasePolicy:
    """A predictor (SB3's ``predict()``) of the same weights for robot observations of another
    N: the model's policy rebuilt for ``target``'s observation space with the same constructor
    arguments, and its ``state_dict`` loaded strictly (every name, every shape).

    ``target``: a ``HuntingConfig`` (its robot observation Box without the ``walls`` field,
    ``envs.bounds`` — with ``observe_walls`` run it on the observations' prefix,
    ``envs.predictors.fit_robot_policy`` —, and its ``obs_obstacles`` as the extractor's
    ``n_obstacle_slots`` — the obstacles are pooled too, so K may change with N) or a robot
    observation ``Box`` (K kept). The result carries the
    model's ``robot_action`` (what its actions mean) and acts deterministically like the model
    (``predict(obs, deterministic=True)``); for the training N its actions are the model's own.

    Raises ``TypeError`` for something that is no SB3 model or policy, or a target that is
    neither; ``ValueError`` when the policy's observations are of another size and its features
    extractor is not :class:`RobotSetFeatures` (a flat ``MlpPolicy`` runs only at the N it was
    trained for), or when the weights do not load (naming the mismatch).
    """
    policy = getattr(model_or_policy, "policy", model_or_policy)
    if not isinstance(policy, BasePolicy):
        raise TypeError(f"model_or_policy={type(model_or_policy).__name__} is invalid: allowed "
                        "an SB3 model or policy")
    extractor = getattr(policy, "features_extractor", None)
    if isinstance(target, HuntingConfig):
        from ..envs.bounds import ObservationBounds

        # The set features have no wall input: the space is the layout without the walls
        # field (``observe_walls``), whose observations are its exact prefix — the evaluation
        # feeds the policy that prefix (``envs.predictors.fit_robot_policy``).
        space = ObservationBounds(target.replace(observe_walls=False)).robot.box()
        k = target.obs_obstacles
    elif isinstance(target, spaces.Box):
        space = target
        k = getattr(extractor, "n_obstacle_slots", None)
    else:
        raise TypeError(f"target={type(target).__name__} is invalid: allowed a HuntingConfig or "
                        "a robot observation gymnasium.spaces.Box")
    data = policy._get_constructor_parameters()
    if not isinstance(extractor, RobotSetFeatures):
        if tuple(space.shape) != tuple(policy.observation_space.shape):
            raise ValueError(f"this policy's features extractor is {type(extractor).__name__}: "
                             f"it takes observations of shape {policy.observation_space.shape} "
                             f"only, not {space.shape}; a policy for any N has the features "
                             "extractor RobotSetFeatures (hunting-env train predators "
                             "--features set)")
    else:
        data["features_extractor_kwargs"] = {**(data.get("features_extractor_kwargs") or {}),
                                             "n_obstacle_slots": k}
    data["observation_space"] = space
    if hasattr(policy, "share_features_extractor"):
        data["share_features_extractor"] = policy.share_features_extractor
    rebuilt = type(policy)(**data)
    try:
        rebuilt.load_state_dict(policy.state_dict(), strict=True)
    except RuntimeError as exc:  # torch lists every mismatch, one a line: name the first
        lines = [ln.strip() for ln in str(exc).splitlines()[1:] if ln.strip()] or [str(exc)]
        more = f" (and {len(lines) - 1} more)" if len(lines) > 1 else ""
        raise ValueError(f"the weights do not fit the policy rebuilt for observations of shape "
                         f"{space.shape}: {lines[0]}{more}") from None
    rebuilt.to(policy.device)
    rebuilt.set_training_mode(False)
    rebuilt.robot_action = str(getattr(model_or_policy, "robot_action", "direct"))
    return rebuilt


__all__ = ["OBSTACLE_INPUTS", "OTHER_INPUTS", "RobotSetFeatures", "for_n_robots", "is_any_n",
           "n_robots_from_obs"]
