"""Explicit, batch-first state: dataclasses of NumPy arrays, shapes (B, N, ...).

B environments × N robots; M obstacles (the same count in every environment of a batch).
Axis order is always (batch, robot, xy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .geometry import unit

MODE_TRACKING = 0
MODE_OBSTACLE = 1
MODE_AVOIDANCE = 2
MODE_FORMATION = 3
MODE_JOINING = 4
MODE_NAMES = ("tracking", "obstacle", "avoidance", "formation", "joining")
"""Controller modes by code: the paper's four navigation modes (sec 4), and 'joining' — a
robot within reach of the ring (``kernels.guidance_params.join_reach``) that is not yet in formation
mode, running the formation law on its way in."""
MODE_EXTERNAL = -1
"""Mode code of a robot driven by external actions (a learned or user policy)."""
MODE_LABELS: dict[int, str] = {MODE_EXTERNAL: "external", **dict(enumerate(MODE_NAMES))}
"""Label by mode code (legends, infos' ``MODE_CODES``): the one table of mode codes."""


def rows_index(idx: np.ndarray) -> np.ndarray | int:
    """Distinct world indices ``idx`` as the cheapest index of the same rows: a Python int for
    one world (NumPy's basic indexing costs a half to a third of a fancy index per array
    written; ``_Arrays.put`` then takes a one-entry sub-batch), else ``idx`` itself."""
    return int(idx[0]) if idx.size == 1 else idx


class _Arrays:
    """Shared helpers for dataclasses whose fields are arrays with a leading batch axis."""

    def copy(self):
        return type(self)(**{f.name: getattr(self, f.name).copy() for f in fields(self)})

    def take(self, index: np.ndarray | slice | int):
        """The sub-batch ``index`` (a copy for fancy indices)."""
        if isinstance(index, int):
            index = slice(index, index + 1)
        return type(self)(**{f.name: getattr(self, f.name)[index] for f in fields(self)})

    def put(self, index: np.ndarray | slice | int, other) -> None:
        """Write ``other`` (a sub-batch; of one entry for an int ``index``) into rows
        ``index``."""
        one = isinstance(index, int)
        for f in fields(self):
            value = getattr(other, f.name)
            getattr(self, f.name)[index] = value[0] if one else value

    FRESH: dict[str, tuple[object, type]] = {}
    """{field: (value, dtype)} of a fresh entry (subclasses that have one)."""

    def clear(self, index: np.ndarray | slice | int) -> None:
        """Make rows ``index`` fresh (each field's ``FRESH`` value) in place."""
        for name, (value, _) in self.FRESH.items():
            getattr(self, name)[index] = value

    @classmethod
    def _fresh_fields(cls, shapes: dict[str, tuple[int, ...]]) -> dict[str, np.ndarray]:
        return {name: np.full(shapes[name], value, dtype=dtype)
                for name, (value, dtype) in cls.FRESH.items()}


@dataclass
class WorldState(_Arrays):
    """Physical state of B worlds."""

    robot_pos: np.ndarray
    """(B, N, 2) m."""
    robot_heading: np.ndarray
    """(B, N) rad, wrapped."""
    robot_speed: np.ndarray
    """(B, N) m/s."""
    prey_pos: np.ndarray
    """(B, 2) m."""
    prey_heading: np.ndarray
    """(B,) rad, wrapped."""
    prey_speed: np.ndarray
    """(B,) m/s."""
    prey_heading0: np.ndarray
    """(B,) rad: the prey's initial heading (the sinusoid and turn prey are defined from it)."""
    obstacle_pos: np.ndarray
    """(B, M, 2) m: centres of the static circular obstacles."""
    obstacle_radius: np.ndarray
    """(B, M) m."""
    in_formation: np.ndarray
    """(B, N) bool: robot i is in circle-formation mode (r ≤ l0, latched with hysteresis)."""
    time: np.ndarray
    """(B,) s since reset."""
    steps: np.ndarray
    """(B,) int: env steps since reset."""

    @property
    def batch_size(self) -> int:
        return self.robot_pos.shape[0]

    @property
    def n_robots(self) -> int:
        return self.robot_pos.shape[1]

    @property
    def robot_vel(self) -> np.ndarray:
        """(B, N, 2) m/s."""
        return self.robot_speed[..., None] * unit(self.robot_heading)

    @property
    def prey_vel(self) -> np.ndarray:
        """(B, 2) m/s."""
        return self.prey_speed[..., None] * unit(self.prey_heading)


@dataclass
class GuidanceMemory(_Arrays):
    """The paper controller's small per-robot memory (each robot keeps its own entry).

    Leading axes match the views it goes with: (B, N) in the simulator, rows in a policy. It
    holds only what the robot itself saw or chose: the controller stays decentralized.
    """

    mode: np.ndarray
    """int8 MODE_* code of the last step."""
    obstacle_side: np.ndarray
    """int8 +1 / −1 side chosen around the current obstacle, 0 = none."""
    avoid_side: np.ndarray
    """int8 +1 / −1 side of the robot–robot avoidance manoeuvre, 0 = none."""
    avoid_partner: np.ndarray
    """int8 index (in the robot's list of others) of the paper rule's partner, −1 = none."""
    prey_aspect: np.ndarray
    """float64 rad: the prey's aspect angle ψ = angle(prey_vel) − angle(prey_rel) in the last
    view (frame-invariant; the next view's turn-rate estimate starts from it)."""
    prey_turn_rate: np.ndarray
    """float64 rad/s: the prey's turn rate over the last step, estimated from the last two
    views (0 until two views were seen)."""
    prey_seen: np.ndarray
    """int8 1 once ``prey_aspect`` holds a view of a moving prey, 0 = none (fresh memory)."""

    FRESH = {"mode": (0, np.int8), "obstacle_side": (0, np.int8), "avoid_side": (0, np.int8),
             "avoid_partner": (-1, np.int8), "prey_aspect": (0.0, np.float64),
             "prey_turn_rate": (0.0, np.float64), "prey_seen": (0, np.int8)}

    @classmethod
    def zeros(cls, shape: tuple[int, ...]) -> GuidanceMemory:
        """Fresh memory (nothing seen or chosen yet) of leading shape ``shape``."""
        return cls(**cls._fresh_fields(dict.fromkeys(cls.FRESH, shape)))


@dataclass
class Metrics(_Arrays):
    """Running episode metrics and event times of B worlds (NaN = not happened yet).

    Every time is exact within its step (s since reset), found on the swept paths
    (``events.update_metrics``), not rounded to the step's end.

    The capture test (v2, ``events`` module docstring) is *trapped and held*: the guards (robots
    within ``enclose_band`` × l0) and the barriers (walls, obstacles) close every angular gap
    around the prey (< π − ``enclose_gap_margin``) and intercept every escape heading before the
    prey leaves the ring (dominance test, vi / vp); the hold's founders stay in the band and the
    prey stays trapped for ``HuntingConfig.hold_time_required`` = enclosed. The ``contained_*``
    fields keep their v1 names and mean "held". The paper's
    geometric goal (uniform spacing on the l0 circle) is measured separately: the formation
    test (every |ρ_i − l0| ≤ ε_r, every gap within ε_g of 2π/N) and the formation errors.
    """

    min_separation: np.ndarray
    """(B,) m: smallest centre distance between two robots on their paths (contact below 2d)."""
    min_obstacle_clearance: np.ndarray
    """(B,) m: smallest centre distance of a robot to an obstacle minus its radius, on the
    paths (contact below d)."""
    robot_collisions: np.ndarray
    """(B,) int: robot–robot contact onsets (pairs), passes touched and left in a step
    included."""
    obstacle_collisions: np.ndarray
    """(B,) int: robot–obstacle contact onsets."""
    path_length: np.ndarray
    """(B, N) m travelled by each robot."""
    prey_path_length: np.ndarray
    """(B,) m."""
    time_to_l0: np.ndarray
    """(B, N) s: first time r_i ≤ l0."""
    contained_now: np.ndarray
    """(B,) bool: a hold is on at the end of the last step (the prey trapped, every founder in
    the band)."""
    contained_since: np.ndarray
    """(B,) s: start of the current hold (NaN when none)."""
    longest_contained: np.ndarray
    """(B,) s: the longest hold without a break so far (the current one included)."""
    time_to_enclose: np.ndarray
    """(B,) s: start of the first hold that lasted hold_time_required (enclosed at
    time_to_enclose + hold_time_required)."""
    hold_founders: np.ndarray
    """(B,) int: bitmask of the current hold's founders (robot i = bit i; 0 when none): the
    guards when the hold began, each of which must stay in the band."""
    formed_now: np.ndarray
    """(B,) bool: the formation test holds at the end of the last step."""
    formed_since: np.ndarray
    """(B,) s: start of the current run of the formation test (NaN when it fails)."""
    time_to_formation: np.ndarray
    """(B,) s: start of the first run of the formation test that held for enclose_hold_time
    (what v0 called the time to enclose; the paper's geometric goal reached)."""
    formation_radius_error: np.ndarray
    """(B,) m: max_i |ρ_i − l0| (every robot) at the end of the latest step that ended with a
    hold on — the ring's shape while it holds the prey (at an enclosure's termination: at
    the capture). NaN until the prey has been contained."""
    formation_gap_error: np.ndarray
    """(B,) rad: max |gap − 2π/N| over the angular gaps between consecutive robots, at the same
    instant. NaN until the prey has been contained."""
    time_to_contact: np.ndarray
    """(B,) s: first robot–prey contact (centres ≤ d + prey_radius apart)."""
    time_to_robot_collision: np.ndarray
    """(B,) s: first robot–robot contact onset."""
    time_to_obstacle_collision: np.ndarray
    """(B,) s: first robot–obstacle contact onset."""
    robot_contact: np.ndarray
    """(B, N, N) bool: pairs in contact at the end of the last step (for onsets)."""
    obstacle_contact: np.ndarray
    """(B, N, M) bool."""
    wall_collisions: np.ndarray
    """(B,) int: robot–wall contact onsets, each robot × each of the four arena walls on its
    own (a robot that touches a wall it was not resting on at the end of the last step: one
    onset; resting on it or sliding along it afterwards is none; two walls at a corner: two),
    from the sweep's exact contact log (``kernels.contacts.robot_wall_contacts``). Not part of
    ``obstacle_collisions``; always 0 without an arena."""
    time_to_wall_collision: np.ndarray
    """(B,) s: first robot–wall contact onset (exact, from the swept motion)."""
    wall_contact: np.ndarray
    """(B, N, 4) bool: robot i touches wall w (x_min, x_max, y_min, y_max) at the end of the
    last step (for onsets)."""
    prey_obstacle_collisions: np.ndarray
    """(B,) int: prey–obstacle contact onsets (the prey stops at an obstacle it runs into and
    slides along it; a touch while resting on it is not a new onset)."""
    time_to_prey_obstacle_collision: np.ndarray
    """(B,) s: first prey–obstacle contact onset (exact, from the swept motion)."""
    prey_wall_collisions: np.ndarray
    """(B,) int: prey–wall contact onsets (each of the four walls on its own)."""
    time_to_prey_wall_collision: np.ndarray
    """(B,) s: first prey–wall contact onset."""
    prey_surface_contact: np.ndarray
    """(B, M+4) bool: the prey touches obstacle q / wall M + w (x_min, x_max, y_min, y_max) at
    the end of the last step (for onsets)."""

    FRESH = {
        "min_separation": (np.inf, np.float64),
        "min_obstacle_clearance": (np.inf, np.float64),
        "robot_collisions": (0, np.int64),
        "obstacle_collisions": (0, np.int64),
        "path_length": (0.0, np.float64),
        "prey_path_length": (0.0, np.float64),
        "time_to_l0": (np.nan, np.float64),
        "contained_now": (False, np.bool_),
        "contained_since": (np.nan, np.float64),
        "longest_contained": (0.0, np.float64),
        "time_to_enclose": (np.nan, np.float64),
        "hold_founders": (0, np.int64),
        "formed_now": (False, np.bool_),
        "formed_since": (np.nan, np.float64),
        "time_to_formation": (np.nan, np.float64),
        "formation_radius_error": (np.nan, np.float64),
        "formation_gap_error": (np.nan, np.float64),
        "time_to_contact": (np.nan, np.float64),
        "time_to_robot_collision": (np.nan, np.float64),
        "time_to_obstacle_collision": (np.nan, np.float64),
        "robot_contact": (False, np.bool_),
        "obstacle_contact": (False, np.bool_),
        "wall_collisions": (0, np.int64),
        "time_to_wall_collision": (np.nan, np.float64),
        "wall_contact": (False, np.bool_),
        "prey_obstacle_collisions": (0, np.int64),
        "time_to_prey_obstacle_collision": (np.nan, np.float64),
        "prey_wall_collisions": (0, np.int64),
        "time_to_prey_wall_collision": (np.nan, np.float64),
        "prey_surface_contact": (False, np.bool_),
    }

    @classmethod
    def fresh(cls, batch: int, n: int, m: int) -> Metrics:
        """Metrics of B = ``batch`` episodes that have just begun (N robots, M obstacles)."""
        shapes = dict.fromkeys(cls.FRESH, (batch,))
        shapes.update(path_length=(batch, n), time_to_l0=(batch, n),
                      robot_contact=(batch, n, n), obstacle_contact=(batch, n, m),
                      wall_contact=(batch, n, 4),
                      prey_surface_contact=(batch, m + 4))
        return cls(**cls._fresh_fields(shapes))

    def summary(self, b: int = 0) -> dict[str, float]:
        """Plain-Python episode metrics of world ``b`` (for infos and reports).

        ``enclosed`` / ``time_to_enclose``: the capture by containment held (its start, s);
        ``contained`` (at the end) and ``longest_contained`` (s); ``captured`` /
        ``time_to_contact``: first robot–prey contact; ``time_to_formation`` (s) and
        ``formation_radius_error`` (m) / ``formation_gap_error`` (rad) of the ring the last
        time it held the prey: the paper's geometric goal; separation, clearance, collision
        counts and the first collisions' times (robot–robot, robot–obstacle, robot–wall,
        prey–obstacle, prey–wall); path lengths; ``time_to_l0``."""
        time_to_enclose, time_to_contact = float(self.time_to_enclose[b]), \
            float(self.time_to_contact[b])
        return {
            "enclosed": math.isfinite(time_to_enclose),
            "time_to_enclose": time_to_enclose,
            "contained": bool(self.contained_now[b]),
            "longest_contained": float(self.longest_contained[b]),
            "captured": math.isfinite(time_to_contact),
            "time_to_contact": time_to_contact,
            "time_to_formation": float(self.time_to_formation[b]),
            "formation_radius_error": float(self.formation_radius_error[b]),
            "formation_gap_error": float(self.formation_gap_error[b]),
            "min_separation": float(self.min_separation[b]),
            "min_obstacle_clearance": float(self.min_obstacle_clearance[b]),
            "robot_collisions": int(self.robot_collisions[b]),
            "obstacle_collisions": int(self.obstacle_collisions[b]),
            "time_to_robot_collision": float(self.time_to_robot_collision[b]),
            "time_to_obstacle_collision": float(self.time_to_obstacle_collision[b]),
            "wall_collisions": int(self.wall_collisions[b]),
            "time_to_wall_collision": float(self.time_to_wall_collision[b]),
            "prey_obstacle_collisions": int(self.prey_obstacle_collisions[b]),
            "time_to_prey_obstacle_collision": float(self.time_to_prey_obstacle_collision[b]),
            "prey_wall_collisions": int(self.prey_wall_collisions[b]),
            "time_to_prey_wall_collision": float(self.time_to_prey_wall_collision[b]),
            # ndarray.mean's own arithmetic (the sum, then / N), without its Python layer
            "path_length": float(self.path_length[b].sum()) / self.path_length.shape[1],
            "prey_path_length": float(self.prey_path_length[b]),
            "time_to_l0": self.time_to_l0[b].tolist(),  # Python floats
        }
