"""Configuration validation, and the core's import isolation (NumPy and numba, no RL/GUI stack)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from hunting_env.core.config import GuidanceParams, HuntingConfig, make_config

NAN, INF = math.nan, math.inf

# Values of the right type outside the allowed range: ValueError.
INVALID = [
    ("n_robots", 0), ("n_robots", 17),
    ("robot_speed", 0.0), ("robot_speed", -3.0), ("robot_speed", NAN), ("robot_speed", INF),
    ("robot_speed", 10**400), ("n_robots", 10**400),
    ("prey_speed", 0.0), ("prey_speed", NAN),
    ("robot_radius", 0.0), ("robot_radius", -0.3),
    ("prey_radius", -0.1), ("prey_radius", NAN),
    ("formation_radius", 0.0), ("formation_radius", INF),
    ("formation_exit_factor", 1.0), ("formation_exit_factor", 100.0),
    ("dt", 0.0), ("dt", -0.1), ("dt", INF), ("dt", 1e300), ("dt", 1e-6),
    ("substeps", 0), ("substeps", 1001),
    ("speed_gain", 0.0), ("speed_gain", -1.0), ("speed_gain", NAN), ("speed_gain", -INF),
    ("heading_gain", 0.0), ("heading_gain", NAN),
    ("prey", "cat"), ("prey", "agent_x"),
    ("prey_heading", NAN), ("prey_heading", INF), ("prey_heading", 1e4),
    ("prey_turn_rate", 0.0), ("sinusoid_amplitude", -0.1), ("sinusoid_frequency", 0.0),
    ("turn_rate", NAN), ("apollonius_headings", 3), ("apollonius_headings", 721),
    ("scenario", "maze"), ("n_obstacles", -1), ("n_obstacles", 17),
    ("obstacles", ((0.0, 0.0, -1.0),)), ("obstacles", ((0.0, 0.0),)),
    ("obstacles", ((NAN, 0.0, 1.0),)), ("obstacles", ((1e7, 0.0, 1.0),)),
    ("obstacles", ((0.0, 0.0, 1.0),) * 65),
    ("arena", (0.0, 0.0, 1.0, 1.0)), ("arena", (0.0, 0.0, 10.0)), ("arena", (0, 0, INF, 20)),
    ("capture", "touch"), ("enclose_radius_tol", 0.0), ("enclose_gap_tol", 0.0),
    ("enclose_hold_time", -1.0), ("enclose_escape_headings", 7),
    ("enclose_escape_headings", 721), ("enclose_hold_time", 1e18), ("max_cycles", 0),
    ("max_cycles", 10**12), ("obs_obstacles", -1), ("obs_obstacles", 17),
    ("obs_length_scale", 0.0), ("obs_length_scale", 1e-40),
    ("reward_progress", -1.0), ("reward_formation", -1.0), ("reward_enclose", -1.0),
    ("reward_capture", -1.0), ("reward_collision", -1.0), ("reward_obstacle", -1.0),
    ("reward_time", NAN), ("reward_time", 1e300),
    # Controller fields, accepted at top level by make_config.
    ("tracking", "greedy"), ("alphas", ()), ("alphas", (math.pi / 2,)), ("alphas", (NAN,)),
    ("alphas", (0.1,) * 17),
    ("avoidance", "magic"), ("margin", -0.1), ("obstacle_range", 0.0), ("avoid_range", 0.0),
    ("velocity_range", -1.0), ("formation_gain_radial", 0.0),
    ("formation_gain_angular", -1.0), ("robust_step", 0.0), ("robust_step", 1.0),
    ("robust_step", 1e-7),
]

# Values of a wrong type: TypeError (a bool is not a number, a float not an integer).
WRONG_TYPE = [
    ("n_robots", 2.5), ("n_robots", "4"), ("n_robots", True), ("n_robots", 4.0),
    ("max_cycles", True), ("max_cycles", 1.5), ("substeps", np.float64(2.0)),
    ("robot_speed", True), ("robot_speed", "3"), ("robot_speed", None), ("dt", 1j),
    ("prey", 3), ("scenario", None), ("capture", b"contact"), ("tracking", 1),
    ("obstacles", "rock"), ("obstacles", [("a", 0.0, 1.0)]), ("obstacles", [(0.0, 0.0, None)]),
    ("obstacles", {(0.0, 0.0, 1.0)}), ("obstacles", ((0.0, 0.0, True),)),
    ("arena", "box"), ("arena", (0.0, 0.0, "20", 20.0)),
    ("alphas", 0.1), ("alphas", "paper"), ("alphas", [None]), ("alphas", np.float64(0.1)),
    ("controller", "robust"), ("reward_time", np.bool_(True)), ("margin", [0.2]),
    ("prey_avoid_surfaces", 1), ("prey_avoid_surfaces", "yes"), ("prey_avoid_surfaces", None),
    ("observe_walls", 1), ("observe_walls", "True"),
]


def _base(field):
    # n_robots ≠ 4 is only rejected by the paper scenario; test the range check on 'random'.
    return make_config(scenario="random") if field == "n_robots" else None


@pytest.mark.parametrize(("field", "value"), INVALID, ids=[f"{f}={v!r}"[:60] for f, v in INVALID])
def test_invalid_value_raises_value_error_naming_the_field(field, value):
    with pytest.raises(ValueError, match=rf"^{field}(\[\d+\])*=") as info:
        make_config(_base(field), **{field: value})
    assert "allowed" in str(info.value)


@pytest.mark.parametrize(("field", "value"), WRONG_TYPE,
                         ids=[f"{f}={v!r}"[:60] for f, v in WRONG_TYPE])
def test_wrong_type_raises_type_error_naming_the_field(field, value):
    with pytest.raises(TypeError, match=rf"^{field}(\[\d+\])*=.*allowed .*\(got \w+\)$"):
        make_config(_base(field), **{field: value})


def test_numpy_scalars_lists_and_arrays_are_stored_as_python_values():
    cfg = make_config(n_robots=np.int64(5), scenario=np.str_("random"), dt=np.float32(0.05),
                      max_cycles=np.uint16(300), robot_speed=np.array(3.5),
                      obstacles=np.array([[1, 2, 0.5], [5, 5, 1]]), arena=[-30, -30, 30, 30],
                      alphas=np.array([0.1, -0.2]))
    assert (cfg.n_robots, type(cfg.n_robots)) == (5, int)
    assert type(cfg.scenario) is str and type(cfg.max_cycles) is int
    assert type(cfg.dt) is float and cfg.dt == float(np.float32(0.05))
    assert type(cfg.robot_speed) is float
    assert cfg.obstacles == ((1.0, 2.0, 0.5), (5.0, 5.0, 1.0))
    assert all(type(x) is float for o in cfg.obstacles for x in o)
    assert cfg.arena == (-30.0, -30.0, 30.0, 30.0) and cfg.controller.alphas == (0.1, -0.2)
    hash(cfg)  # tuples, not lists or arrays: a config stays hashable
    # The same on the dataclasses themselves, not only through make_config.
    assert HuntingConfig(max_cycles=np.int32(70)).max_cycles == 70
    assert GuidanceParams(alphas=[0.1]).alphas == (0.1,)


def test_refused_numpy_scalar_message_shows_the_value():
    with pytest.raises(ValueError, match=r"^n_robots=np\.int64\(17\) is invalid: allowed an "
                                         r"integer in \[1, 16\]$"):
        make_config(scenario="random", n_robots=np.int64(17))


@pytest.mark.parametrize(("overrides", "field", "text"), [
    (dict(formation_radius=0.5), "formation_radius", r"robot_radius \+ prey_radius = 0.6"),
    (dict(scenario="random", n_robots=16, robot_radius=0.5), "formation_radius",
     "n_robots=16"),
    (dict(enclose_radius_tol=2.0), "enclose_radius_tol", "formation_radius = 2"),
    (dict(scenario="random", arena=(-4.0, -20.0, 4.0, 20.0)), "arena", "4·l0 = 8"),
    (dict(scenario="paper", n_robots=3), "n_robots", "scenario='paper'"),
    # v2: no ring of fewer than 3 robots can enclose; the message names the fix
    (dict(scenario="random", n_robots=2), "n_robots", "≥ 3 with capture='enclosure'.*contact"),
    (dict(scenario="random", n_robots=1), "n_robots", "≥ 3 with capture='enclosure'"),
])
def test_relations_between_fields_are_checked(overrides, field, text):
    with pytest.raises(ValueError, match=rf"^{field}=.*allowed.*{text}"):
        make_config(**overrides)


def test_ranges_that_are_accepted_run():
    """The edges of the ranges the relations leave open are accepted (and tests/test_fuzz.py
    runs whole episodes on random valid configs)."""
    # v2: the hold is H = max(enclose_hold_time, 2 R_b / vp) = max(1, 2·3/2) = 3 s (+ 1 µs)
    cfg = make_config(dt=0.001, max_cycles=3000)  # the 3 s hold is exactly 3000 steps
    assert cfg.hold_time_required == pytest.approx(3.0 + 1e-6, abs=1e-12)
    assert cfg.hold_steps == cfg.max_cycles
    assert make_config(enclose_hold_time=5.0).hold_time_required == 5.0
    assert make_config(enclose_hold_time=0.0, prey_speed=999.0, robot_speed=1000.0,
                       dt=0.01).hold_steps == 1  # 2·3/999 s = 0.6 step
    assert make_config(scenario="random", n_robots=2, capture="contact").n_robots == 2
    assert make_config(scenario="random", n_robots=3).n_robots == 3
    assert make_config(enclose_escape_headings=8).enclose_escape_headings == 8
    make_config(speed_gain=INF, heading_gain=1e6, robust_step=math.pi / 180)


@pytest.mark.parametrize(("overrides", "text", "fine"), [
    # vp ≥ vi: allowed (propositions 1–3 are tested on it), but nothing can be forced.
    (dict(prey_speed=3.0), "prey_speed=3 >= robot_speed=3", dict(prey_speed=2.9)),
    # A hold longer than the episode (dt too small for max_cycles): never ends by enclosure.
    # v2: the hold is 3 s (2 R_b / vp with the defaults)
    (dict(dt=0.001), r"hold_time_required=3 s .* = 3000 steps of dt=0.001 s, more than "
                     "max_cycles=600",
     dict(dt=0.001, max_cycles=3000)),
    (dict(max_cycles=5), "30 steps .* max_cycles=5", dict(max_cycles=5, capture="contact")),
])
def test_settings_that_cannot_be_won_warn(overrides, text, fine):
    with pytest.warns(UserWarning, match=text):
        make_config(**overrides)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_config(**fine)  # just inside: no warning


def test_paper_scenario_needs_four_robots():
    with pytest.raises(ValueError, match="^n_robots=3 .*scenario='paper'"):
        make_config(n_robots=3, scenario="paper")
    assert make_config(n_robots=3, scenario="random").n_robots == 3


def test_controller_overrides_need_a_guidance_params_controller():
    with pytest.raises(TypeError, match="^controller='x' is invalid: allowed a GuidanceParams"):
        make_config(controller="x", margin=0.3)
    assert make_config(controller=GuidanceParams(margin=0.1), avoidance="paper"
                       ).controller == GuidanceParams(margin=0.1, avoidance="paper")


@pytest.mark.parametrize("key", ["n_robot", "speed", "Avoidance", "render_mode"])
def test_unknown_keys_raise_type_error(key):
    with pytest.raises(TypeError, match=key):
        make_config(**{key: 1})
    with pytest.raises(TypeError):
        HuntingConfig().replace(**{key: 1})


def test_valid_overrides_and_derived_values():
    cfg = make_config(n_robots=6, scenario="random", formation_radius=3.0, avoidance="paper")
    assert cfg.controller.avoidance == "paper"
    assert cfg.formation_spacing == pytest.approx(2 * 3.0 * math.sin(math.pi / 6))
    assert len(cfg.alphas) == 6
    with pytest.raises(AttributeError):
        cfg.n_robots = 3  # frozen


# -- import isolation -------------------------------------------------------------------------

FORBIDDEN = ("gymnasium", "pettingzoo", "matplotlib", "pygame", "torch", "stable_baselines3",
             "supersuit", "imageio")

_PROBE = r"""
import importlib, json, pkgutil, sys, types
pkg_dir, full = sys.argv[1], sys.argv[2] == "full"
before = {m.split(".")[0] for m in sys.modules}
if full:
    import hunting_env  # control: the real package __init__ (it registers Gymnasium ids)
else:
    # Stand-in parent package: importing hunting_env.core must not run hunting_env/__init__.py
    # (which imports gymnasium), so the parent is an empty namespace over the same folder.
    stub = types.ModuleType("hunting_env")
    stub.__path__ = [pkg_dir]
    sys.modules["hunting_env"] = stub
import hunting_env.core as core
for info in pkgutil.iter_modules(core.__path__):  # every core module, lazily imported or not
    importlib.import_module("hunting_env.core." + info.name)
after = {m.split(".")[0] for m in sys.modules}
print(json.dumps({"before": sorted(before), "new": sorted(after - before),
                  "core_file": core.__file__}))
"""


def _probe(full: bool) -> dict:
    pkg_dir = Path(__file__).resolve().parents[1] / "hunting_env"
    res = subprocess.run([sys.executable, "-c", _PROBE, str(pkg_dir), "full" if full else "core"],
                         capture_output=True, text=True, timeout=120, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_core_imports_nothing_from_the_rl_or_gui_stack():
    """In a fresh interpreter, import hunting_env.core (and every module in it) under an empty
    stand-in for the parent package, then look for forbidden top-level modules.

    Why a stand-in: ``import hunting_env.core`` always runs ``hunting_env/__init__.py`` first,
    and that imports gymnasium on purpose (registration), so a plain import would measure the
    parent, not the core. The stand-in has the real package folder as its ``__path__``, so the
    very same core files load, and nothing but their own imports runs.
    """
    res = _probe(full=False)
    assert not set(FORBIDDEN) & set(res["before"]), "interpreter start-up preloaded them"
    assert res["core_file"].endswith("hunting_env/core/__init__.py")
    assert "numpy" in res["new"]  # the probe did import the core
    bad = sorted(set(FORBIDDEN) & set(res["new"]))
    assert not bad, f"hunting_env.core pulls in {bad}"


def test_import_probe_detects_a_forbidden_import():
    """Control: the same probe on the real package sees gymnasium, so it can fail."""
    assert "gymnasium" in _probe(full=True)["new"]


def _imports(path: Path) -> set[str]:
    """The modules ``path`` imports (absolute names; relative ones resolved inside the
    package), read from its syntax tree."""
    import ast

    parts = path.relative_to(Path(__file__).resolve().parents[1]).with_suffix("").parts
    package = parts[:-1]  # a module's package, or the package of an __init__
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = list(package[:len(package) - node.level + 1]) if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            out |= {mod} | {f"{mod}.{a.name}" for a in node.names}
    return out


def test_configuration_and_scenarios_import_one_way():
    """config → registry (a leaf); scenarios → config; never config → scenarios (the scenario
    a config names is found through the registry at run time)."""
    root = Path(__file__).resolve().parents[1] / "hunting_env"
    for path in sorted((root / "core" / "config").glob("*.py")):
        bad = sorted(m for m in _imports(path) if "scenarios" in m)
        assert not bad, f"{path.name} imports {bad}"
    stdlib = {"__future__", "importlib", "re", "collections.abc", "dataclasses", "typing"}
    assert {m.split(".")[0] for m in _imports(root / "registry.py")} <= \
        {m.split(".")[0] for m in stdlib}, "hunting_env.registry must stay a leaf"
    assert any("config" in m for m in _imports(root / "core" / "scenarios" / "base.py"))
