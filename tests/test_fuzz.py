"""Property-based fuzzing of the configuration and of whole episodes (hypothesis, bounded).

- Every field of ``HuntingConfig`` and ``GuidanceParams`` (read from ``dataclasses.fields``, so
  a new field is covered without editing this file) refuses values outside its rule with a
  ``ValueError`` (bad value) or ``TypeError`` (wrong type) that names the field and says what
  is allowed — at construction.
- Random valid configurations (drawn from the same rules, over their whole ranges) × random
  actions (extreme finite ones included: 1e300, whose norm overflows) run whole episodes
  through the PettingZoo, Gymnasium and Gymnasium-vector views: observations, rewards and infos
  stay finite, every observation lies in its declared space (dtype and shape included), and
  every episode ends by max_cycles; after reset and every step no robot is inside another
  robot, an obstacle or a wall and the prey inside no obstacle or wall (1e-9 m).

Bounded: ``max_examples`` per test and short episodes, so the file runs in well under a minute
on 2 cores; ``HUNTING_FUZZ_SCALE=20`` multiplies the examples for a deeper local run. Where a
generated configuration is refused later by a placement check (a clean ``ValueError`` naming
fields), the example is rejected, not failed.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import fields
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, example, given, reject, settings
from hypothesis import strategies as st

from hunting_env import hunting_v2
from hunting_env.core.config import (
    CONFIG_RULES,
    GUIDANCE_RULES,
    Choice,
    Flag,
    GuidanceParams,
    HuntingConfig,
    Instance,
    Integer,
    NoneOr,
    Params,
    Real,
    Record,
    Rule,
    SequenceOf,
    make_config,
)
from hunting_env.envs.gym import PreyEscapeEnv
from hunting_env.envs.gym_vector import PredatorsVectorEnv

CLASSES = {HuntingConfig: CONFIG_RULES, GuidanceParams: GUIDANCE_RULES}
FIELDS = [(cls, f.name) for cls in CLASSES for f in fields(cls)]
SCALE = int(os.environ.get("HUNTING_FUZZ_SCALE", "1"))


def _budget(examples: int, **kw: Any) -> settings:
    return settings(max_examples=examples * SCALE, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow], **kw)


MAX_STEPS = 25  # steps per fuzzed episode (max_cycles is drawn in [1, MAX_STEPS])
MIN_SCRIPTED_ROBOTS = 1
"""The paper's controller runs with any number of robots, one included (issue 8's N = 1 fixes,
compiled under issue 11)."""
NOT_HAPPENED = {"time_to_enclose", "time_to_contact", "time_to_l0", "min_separation",
                "min_obstacle_clearance"}
"""Info keys where the core still reports NaN ("did not happen") or inf ("no pair") — the views
are to make every info finite (issue 9); then this set should be emptied."""


# -- invalid values of every field ------------------------------------------------------------
_WRONG_TYPES = st.sampled_from([None, True, False, np.bool_(True), "1", b"1", 1j, object(),
                                {"a": 1}, {1.0}])


def _invalid(rule: Rule) -> st.SearchStrategy[tuple[Any, type]]:
    """(value, expected exception type) pairs that ``rule`` must refuse."""
    wrong = _WRONG_TYPES.map(lambda v: (v, TypeError))
    if isinstance(rule, Real):
        lo, hi = rule.lo, rule.hi
        bad = [st.just(math.nan), st.just(-math.inf),
               st.floats(max_value=lo, exclude_max=not rule.lo_open, allow_nan=False),
               st.floats(min_value=hi, exclude_min=not rule.hi_open, allow_nan=False)
               .filter(lambda x: not (rule.inf and x == math.inf))]
        if not rule.inf:
            bad.append(st.just(math.inf))
        out = st.one_of(*bad).map(lambda v: (v, ValueError))
        return st.one_of(out, out.map(lambda p: (np.float64(p[0]), ValueError)), wrong)
    if isinstance(rule, Integer):
        out = st.one_of(st.integers(max_value=rule.lo - 1), st.integers(min_value=rule.hi + 1))
        return st.one_of(out.map(lambda v: (v, ValueError)),
                         out.map(lambda v: (np.int64(max(min(v, 2**62), -2**62)), ValueError)),
                         st.floats(rule.lo, rule.hi).map(lambda v: (v, TypeError)), wrong)
    if isinstance(rule, Choice):
        return st.one_of(st.text(max_size=12).filter(lambda s: s not in rule.options)
                         .map(lambda v: (v, ValueError)),
                         st.integers().map(lambda v: (v, TypeError)),
                         wrong.filter(lambda p: not isinstance(p[0], str)))
    if isinstance(rule, Flag):  # a bool is the one right type
        return st.one_of(wrong.filter(lambda p: not isinstance(p[0], (bool, np.bool_))),
                         st.sampled_from([0, 1, 1.0, np.int64(1)]).map(lambda v: (v, TypeError)))
    if isinstance(rule, Instance):
        return st.one_of(wrong, st.just(("robust", TypeError)))
    if isinstance(rule, NoneOr):
        return _invalid(rule.rule).filter(lambda p: p[0] is not None)
    if isinstance(rule, Record):
        n = len(rule.items)

        @st.composite
        def one_bad_entry(draw: Any) -> tuple[Any, type]:
            i = draw(st.integers(0, n - 1))
            value, exc = draw(_invalid(rule.items[i]))
            entries = [draw(_valid(r)) for r in rule.items]
            entries[i] = value
            return tuple(entries), exc

        lengths = st.integers(0, n + 2).filter(lambda k: k != n)
        return st.one_of(one_bad_entry(), lengths.map(lambda k: ((0.0,) * k, ValueError)),
                         st.sampled_from(["x", 1.0, 3]).map(lambda v: (v, TypeError)))
    if isinstance(rule, SequenceOf):
        @st.composite
        def one_bad_item(draw: Any) -> tuple[Any, type]:
            value, exc = draw(_invalid(rule.item))
            k = draw(st.integers(max(rule.min_len, 1), min(rule.max_len, 4)))
            items = [draw(_valid(rule.item)) for _ in range(k - 1)]
            return tuple(items) + (value,), exc

        too_long = _valid(rule.item).map(lambda v: ((v,) * (rule.max_len + 1), ValueError))
        cases = [one_bad_item(), too_long,
                 st.sampled_from(["abc", 1.0, 7]).map(lambda v: (v, TypeError))]
        if rule.min_len > 0:
            cases.append(st.just(((), ValueError)))
        return st.one_of(*cases)
    if isinstance(rule, Params):  # not a mapping, a name not a string, an undeclared name
        return st.sampled_from([("abc", TypeError), (1.0, TypeError), ({1: 2.0}, TypeError),
                                ({"undeclared": 1.0}, ValueError)])
    raise AssertionError(f"no invalid-value strategy for {type(rule).__name__}")


def test_every_field_has_a_rule() -> None:
    """A field without a rule would be neither normalised nor fuzzed: add it to the rules."""
    for cls, rules in CLASSES.items():
        missing = sorted({f.name for f in fields(cls)} - set(rules))
        assert not missing, f"{cls.__name__} fields without a rule in the rules table: {missing}"
        assert not set(rules) - {f.name for f in fields(cls)}, "rules for fields that don't exist"


@pytest.mark.parametrize(("cls", "name"), FIELDS, ids=[f"{c.__name__}.{n}" for c, n in FIELDS])
@_budget(12)
@given(data=st.data())
def test_invalid_value_of_every_field_is_refused_at_construction(cls: type, name: str,
                                                                 data: Any) -> None:
    rule = CLASSES[cls].get(name)
    if rule is None:
        pytest.skip(f"{cls.__name__}.{name} has no rule (test_every_field_has_a_rule fails)")
    value, exc = data.draw(_invalid(rule), label="value, expected")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        with pytest.raises(exc) as info:
            cls(**{name: value})
    text = str(info.value)
    assert re.match(rf"{name}(\[\d+\])*=", text), text
    assert "allowed" in text, text


# -- valid configurations × actions, whole episodes -------------------------------------------
def _valid(rule: Rule) -> st.SearchStrategy[Any]:
    """Values ``rule`` accepts, over its whole range (edges included)."""
    if isinstance(rule, Real):
        inner = st.floats(rule.lo, rule.hi, exclude_min=rule.lo_open, exclude_max=rule.hi_open)
        return st.one_of(inner, st.just(math.inf)) if rule.inf else inner
    if isinstance(rule, Integer):
        return st.integers(rule.lo, rule.hi)
    if isinstance(rule, Choice):
        return st.sampled_from(rule.options)
    if isinstance(rule, Flag):
        return st.sampled_from([True, False, np.bool_(True), np.bool_(False)])
    if isinstance(rule, NoneOr):
        return st.one_of(st.none(), _valid(rule.rule))
    if isinstance(rule, Record):
        return st.tuples(*(_valid(r) for r in rule.items))
    if isinstance(rule, SequenceOf):
        return st.lists(_valid(rule.item), min_size=rule.min_len,
                        max_size=min(rule.max_len, 4)).map(tuple)
    if isinstance(rule, Instance) and rule.cls is GuidanceParams:
        return st.fixed_dictionaries({k: _valid(r) for k, r in GUIDANCE_RULES.items()}
                                     ).map(lambda kw: GuidanceParams(**kw))
    if isinstance(rule, Params):  # the built-in scenarios and prey declare no parameters
        return st.just(())
    raise AssertionError(f"no valid-value strategy for {type(rule).__name__}")


# Fields whose whole range would make an example slow, or whose useful values are a small part
# of the range (the rules' edges are still drawn: hypothesis favours bounds).
# Radii: placement refuses the starts of bodies metres wide (a clean ValueError when the config
# is built, tested in test_core_scenarios.py), so radii stay below 1.5 m here.
_LOG_RADIUS = st.one_of(st.floats(1e-3, 1.0), st.sampled_from([1e-3, 1.5]))
_OVERRIDES: dict[str, st.SearchStrategy[Any]] = {
    "max_cycles": st.integers(1, MAX_STEPS),
    "substeps": st.sampled_from([1, 2, 3, 1000]),
    "robot_radius": _LOG_RADIUS,
    "prey_radius": st.one_of(st.just(0.0), _LOG_RADIUS),
    # Fixed obstacles 40–60 m from the origin: clear of every scenario's start (within ≈ 35 m).
    "obstacles": st.lists(st.tuples(st.floats(40, 60), st.floats(-math.pi, math.pi),
                                    st.floats(0.05, 3.0)), max_size=3)
    .map(lambda obs: tuple((r * math.cos(a), r * math.sin(a), rad) for r, a, rad in obs)),
    "arena": st.one_of(st.none(), st.floats(0.0, 300.0)),  # half-side beyond the minimum, m
}


@st.composite
def valid_configs(draw: Any) -> HuntingConfig:
    kw = {name: draw(_OVERRIDES.get(name, _valid(rule))) for name, rule in CONFIG_RULES.items()}
    # Repair the relations between fields instead of filtering (keeps examples valid).
    # Settings a scenario ignores stay at their defaults (a scenario may refuse them).
    if kw["scenario"] == "paper":
        kw["n_robots"], kw["n_obstacles"] = 4, 0
    else:
        kw["prey_heading"] = None
    d, rp, l0, n = kw["robot_radius"], kw["prey_radius"], kw["formation_radius"], kw["n_robots"]
    need = max(d + rp, d / math.sin(math.pi / n) if n >= 3 else 0.0)
    if n < 3 or l0 <= need or kw["enclose_radius_tol"] >= l0:
        kw["capture"] = "contact"  # the enclosure geometry relations apply to enclosure only
    if kw["arena"] is not None:
        centre = 12.0 if kw["scenario"] == "paper" else 0.0  # contain the start
        half = max(2 * l0 + 1.0, 90.0 + 2 * d + 2 * rp) + kw["arena"]  # fixed obstacles too
        kw["arena"] = (centre - half, centre - half, centre + half, centre + half)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # vp ≥ vi and long holds are allowed
        try:
            return make_config(**kw)
        except ValueError as exc:  # a placement check the repairs above don't know of
            assert re.match(r"\w+(\[\d+\])*=", str(exc)), exc  # a clean refusal, naming fields
            reject()


actions = st.one_of(st.sampled_from([0.0, 1e-300, 1.0, 3.0, 1e300, 1.7e308]),
                    st.floats(0.0, 1e3))


def _reset(env: Any, seed: int) -> Any:
    try:
        return env.reset(seed=seed)
    except ValueError as exc:  # a placement that cannot be satisfied: a clean refusal
        assert re.match(r"\w+(\[\d+\])*=", str(exc)), exc
        reject()


def _finite_leaves(tree: Any, path: str = "") -> None:
    """Every number in a (nested) info is finite, except the NOT_HAPPENED markers."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            _finite_leaves(v, f"{path}.{k}")
        return
    if isinstance(tree, str) or tree is None:
        return
    arr = np.asarray(tree)
    if arr.dtype.kind in "biuf" and path.rsplit(".", 1)[-1] not in NOT_HAPPENED:
        assert np.isfinite(arr).all(), f"info{path} = {tree!r}"


def _in_space(obs: np.ndarray, space: Any, who: str) -> None:
    assert obs.dtype == space.dtype and obs.shape == space.shape, (who, obs.dtype, obs.shape)
    assert np.isfinite(obs).all(), (who, obs)
    assert space.contains(obs), (who, obs, space)


@_budget(100)
@given(cfg=valid_configs(), prey_agent=st.booleans(), seed=st.integers(0, 2**32),
       action_seed=st.integers(0, 2**32), scale=actions)
def test_pettingzoo_episodes_on_random_valid_configs(cfg: HuntingConfig, prey_agent: bool,
                                                     seed: int, action_seed: int,
                                                     scale: float) -> None:
    env = hunting_v2.parallel_env(cfg, prey="agent" if prey_agent else None)
    obs, infos = _reset(env, seed)
    rng = np.random.default_rng(action_seed)
    steps = 0
    while env.agents:
        for a, o in obs.items():
            _in_space(o, env.observation_space(a), a)
        _finite_leaves(infos)
        acts = {a: scale * rng.uniform(-1, 1, 2) for a in env.agents}
        obs, rewards, term, trunc, infos = env.step(acts)
        steps += 1
        assert all(math.isfinite(r) for r in rewards.values()), rewards
        assert steps <= cfg.max_cycles
    assert any(term.values()) or (all(trunc.values()) and steps == cfg.max_cycles)
    for a, o in obs.items():
        _in_space(o, env.observation_space(a), a)
    _finite_leaves(infos)


@_budget(80)
@given(cfg=valid_configs().filter(lambda c: c.n_robots >= MIN_SCRIPTED_ROBOTS),
       seed=st.integers(0, 2**32), action_seed=st.integers(0, 2**32), scale=actions)
def test_scripted_robots_on_random_valid_configs(cfg: HuntingConfig, seed: int,
                                                 action_seed: int, scale: float) -> None:
    """The paper's controller (PreyEscape: the learner is the prey) on every valid config."""
    env = PreyEscapeEnv(cfg)
    obs, info = _reset(env, seed)
    rng = np.random.default_rng(action_seed)
    for _ in range(cfg.max_cycles):
        _in_space(obs, env.observation_space, "prey")
        obs, reward, terminated, truncated, info = env.step(scale * rng.uniform(-1, 1, 2))
        assert math.isfinite(reward)
        _finite_leaves(info)
        if terminated or truncated:
            break
    assert terminated or truncated, f"not ended after max_cycles={cfg.max_cycles} steps"
    _in_space(obs, env.observation_space, "prey")


@_budget(30)
@given(cfg=valid_configs(), seed=st.integers(0, 2**32), action_seed=st.integers(0, 2**32),
       scale=actions)
def test_vector_env_with_autoreset_on_random_valid_configs(cfg: HuntingConfig, seed: int,
                                                           action_seed: int,
                                                           scale: float) -> None:
    """Predators-v2's vector entry point, 3 worlds, through autoresets: every world's episode
    ends within max_cycles steps, observations stay in the batched space."""
    envs = PredatorsVectorEnv(3, cfg, prey=cfg.prey)
    obs, _ = _reset(envs, seed)
    rng = np.random.default_rng(action_seed)
    ends = np.zeros(3, dtype=int)
    for _ in range(2 * cfg.max_cycles + 1):
        _in_space(obs, envs.observation_space, "vector")
        act = scale * rng.uniform(-1, 1, envs.action_space.shape)
        obs, reward, terminated, truncated, infos = envs.step(act)
        assert np.isfinite(reward).all(), reward
        _finite_leaves({k: v for k, v in infos.items() if k != "final_obs"})
        ends += terminated | truncated
    assert (ends >= 1).all(), ends
    _in_space(obs, envs.observation_space, "vector")


@pytest.mark.parametrize("avoidance", ["robust", "paper", "none"])
def test_one_scripted_robot_runs(avoidance: str) -> None:
    env = PreyEscapeEnv(scenario="random", n_robots=1, n_obstacles=3, avoidance=avoidance,
                        max_cycles=60, capture="contact")
    env.reset(seed=0)
    for _ in range(60):
        *_, terminated, truncated, _ = env.step(np.array([1.0, 0.3]))
        if terminated or truncated:
            break
    assert truncated or terminated


# A jam that the separation rounds alone left 0.1 mm deep (this test found it with
# HUNTING_FUZZ_SCALE=8 before the jam fallback): the paper's controller, without avoidance, at
# 406 m/s and 8.4 s steps presses the robots against the arena's walls.
_JAM = {"robot_speed": 406.3436522674416, "formation_radius": 532.073901724058,
        "formation_exit_factor": 66.6664579937379, "dt": 8.42913894103877,
        "arena": (-1085.477602871136,) * 2 + (1085.477602871136,) * 2, "capture": "contact",
        "robot_action": "residual",
        "controller": GuidanceParams(alphas=(2.225073858507e-311, 1.1219835639977174),
                                     avoidance="none", obstacle_range=974.8428066494761,
                                     avoid_range=734.1090834929843,
                                     velocity_range=2.7168441802721753e-42,
                                     formation_gain_radial=0.99999,
                                     formation_gain_angular=47.71530829357241)}


@_budget(50, phases=[Phase.explicit, Phase.generate])
@example(cfg=make_config(**_JAM), seed=730, action_seed=272, scale=5.960464477539063e-08)
@given(cfg=valid_configs(), seed=st.integers(0, 2**32), action_seed=st.integers(0, 2**32),
       scale=actions)
def test_no_body_ends_a_step_inside_another(cfg: HuntingConfig, seed: int, action_seed: int,
                                            scale: float) -> None:
    """After reset and after every step, beyond rounding (1e-9 m): no robot inside another, no
    robot or prey inside an obstacle or beyond a wall. Robots are not kept out of the prey:
    touching it is the capture event (``_kernels._resolve_world``), so a robot that ends a step
    inside the prey's disc must have touched it — the episode's contact is recorded."""
    env = hunting_v2.parallel_env(cfg, prey="agent")
    _reset(env, seed)
    rng = np.random.default_rng(action_seed)
    tol, d, rp = 1e-9, cfg.robot_radius, cfg.prey_radius
    while True:
        s, m = env.sim.state, env.sim.metrics
        pair = np.linalg.norm(s.robot_pos[0, :, None] - s.robot_pos[0, None], axis=-1)
        pair[np.diag_indices(cfg.n_robots)] = np.inf
        assert pair.min() >= 2 * d - tol, f"robots {2 * d - pair.min():.3g} m inside each other"
        gap = np.linalg.norm(s.robot_pos[0, :, None] - s.obstacle_pos[0, None], axis=-1)
        assert (gap - s.obstacle_radius[0] - d >= -tol).all(), "a robot inside an obstacle"
        pgap = np.linalg.norm(s.prey_pos[0, None] - s.obstacle_pos[0], axis=-1)
        assert (pgap - s.obstacle_radius[0] - rp >= -tol).all(), "the prey inside an obstacle"
        if cfg.arena is not None:
            lo, hi = np.array(cfg.arena[:2]), np.array(cfg.arena[2:])
            assert ((s.robot_pos[0] >= lo + d - tol) & (s.robot_pos[0] <= hi - d + tol)).all(), (
                "a robot beyond a wall")
            assert ((s.prey_pos[0] >= lo + rp - tol) & (s.prey_pos[0] <= hi - rp + tol)).all(), (
                "the prey beyond a wall")
        inside = np.linalg.norm(s.robot_pos[0] - s.prey_pos[0], axis=-1) < d + rp - tol
        if inside.any():
            assert m.time_to_contact[0] <= s.time[0], "a robot inside the prey, no contact"
        if not env.agents:
            break
        env.step({a: scale * rng.uniform(-1, 1, 2) for a in env.agents})
