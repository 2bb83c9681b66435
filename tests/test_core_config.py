"""Configuration validation, and the core's import isolation (NumPy only, no RL/GUI stack)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from hunting_env.core.config import GuidanceParams, HuntingConfig, make_config

NAN, INF = math.nan, math.inf

INVALID = [
    ("n_robots", 0), ("n_robots", 17), ("n_robots", 2.5), ("n_robots", "4"),
    ("robot_speed", 0.0), ("robot_speed", -3.0), ("robot_speed", NAN), ("robot_speed", INF),
    ("prey_speed", 0.0), ("prey_speed", NAN),
    ("robot_radius", 0.0), ("robot_radius", -0.3),
    ("prey_radius", -0.1), ("prey_radius", NAN),
    ("formation_radius", 0.0), ("formation_radius", INF),
    ("formation_exit_factor", 1.0), ("formation_exit_factor", 100.0),
    ("dt", 0.0), ("dt", -0.1), ("dt", INF),
    ("substeps", 0), ("substeps", 1001), ("substeps", 2.0),
    ("speed_gain", 0.0), ("speed_gain", -1.0), ("speed_gain", NAN),
    ("heading_gain", 0.0), ("heading_gain", NAN),
    ("prey", "cat"), ("prey", "agent_x"),
    ("prey_heading", NAN), ("prey_heading", INF),
    ("prey_turn_rate", 0.0), ("sinusoid_amplitude", -0.1), ("sinusoid_frequency", 0.0),
    ("turn_rate", NAN), ("apollonius_headings", 3), ("apollonius_headings", 721),
    ("scenario", "maze"), ("n_obstacles", -1), ("n_obstacles", 17),
    ("obstacles", ((0.0, 0.0, -1.0),)), ("obstacles", ((0.0, 0.0),)), ("obstacles", "rock"),
    ("arena", (0.0, 0.0, 1.0, 1.0)), ("arena", (0.0, 0.0, 10.0)),
    ("capture", "touch"), ("enclose_radius_tol", 0.0), ("enclose_gap_tol", 0.0),
    ("enclose_hold_time", -1.0), ("max_cycles", 0), ("max_cycles", 1.5),
    ("obs_obstacles", -1), ("obs_obstacles", 17), ("obs_length_scale", 0.0),
    ("controller", "robust"),
    ("reward_progress", -1.0), ("reward_formation", -1.0), ("reward_enclose", -1.0),
    ("reward_capture", -1.0), ("reward_collision", -1.0), ("reward_obstacle", -1.0),
    ("reward_time", NAN),
    # Controller fields, accepted at top level by make_config.
    ("tracking", "greedy"), ("alphas", ()), ("alphas", (math.pi / 2,)), ("alphas", (NAN,)),
    ("avoidance", "magic"), ("margin", -0.1), ("obstacle_range", 0.0), ("avoid_range", 0.0),
    ("velocity_range", -1.0), ("formation_gain_radial", 0.0),
    ("formation_gain_angular", -1.0), ("robust_step", 0.0), ("robust_step", 1.0),
]


@pytest.mark.parametrize(("field", "value"), INVALID, ids=[f"{f}={v!r}" for f, v in INVALID])
def test_invalid_value_raises_value_error_naming_the_field(field, value):
    # n_robots ≠ 4 is only rejected by the paper scenario; test the range check on 'random'.
    base = make_config(scenario="random") if field == "n_robots" else None
    with pytest.raises(ValueError, match=rf"^{field}=") as info:
        make_config(base, **{field: value})
    assert "allowed" in str(info.value)


def test_paper_scenario_needs_four_robots():
    with pytest.raises(ValueError, match="^n_robots=3 .*scenario='paper'"):
        make_config(n_robots=3, scenario="paper")
    assert make_config(n_robots=3, scenario="random").n_robots == 3


def test_guidance_params_validate_on_their_own():
    with pytest.raises(ValueError, match="^alphas="):
        GuidanceParams(alphas=[0.1])  # a list is not a tuple (make_config converts lists)
    assert make_config(alphas=[0.1, -0.1]).controller.alphas == (0.1, -0.1)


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
