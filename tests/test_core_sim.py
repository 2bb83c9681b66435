"""HuntingSim refuses bad calls before it changes anything: a refused step or reset leaves the
worlds, the controller memory, the metrics and the generators exactly as they were, so catching
the error and going on equals a clean run. Seeds and actions are checked with clear messages;
finite actions of any size move the robot at full speed in their direction."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from hunting_env.core import sim as sim_module
from hunting_env.core.config import make_config
from hunting_env.core.sim import HuntingSim, check_seed, clip_unit_disc

B, N = 3, 4
CFG = make_config(scenario="random", n_robots=N, n_obstacles=2, prey="apollonius")


def _fingerprint(sim: HuntingSim) -> dict:
    """Everything a step or reset may change, as plain copies."""
    out = {"robot_obs": sim.robot_obs.copy(), "prey_obs": sim.prey_obs.copy(),
           "done": sim.done.copy(), "range": sim._range.copy(),
           "rngs": [g.bit_generator.state for g in sim.rngs]}
    for name in ("state", "memory", "metrics"):
        part = getattr(sim, name)
        out.update({f"{name}.{f.name}": getattr(part, f.name).copy() for f in fields(part)})
    return out


def _assert_same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        if k == "rngs":
            assert a[k] == b[k]
        else:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def _actions(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    return rng.uniform(-1.5, 1.5, (B, N, 2)), rng.uniform(-1, 1, (B, 2))


BAD_STEPS = {
    "robot NaN": lambda r, p: (np.where(np.arange(2) == 0, np.nan, r), p),
    "robot inf": lambda r, p: (r * np.inf, p),
    "robot shape": lambda r, p: (r[:, :-1], p),
    "robot strings": lambda r, p: (r.astype(str), p),
    "robot complex": lambda r, p: (r + 1j, p),
    "robot ragged": lambda r, p: ([[[0.0, 0.0]] * N, [[0.0]] * N, [[0.0, 0.0]] * N], p),
    "prey NaN, robots scripted": lambda r, p: (None, p * np.nan),
    "prey shape, robots scripted": lambda r, p: (None, p[:, :1]),
    "prey NaN, robots given": lambda r, p: (r, p * np.nan),
    "prey object": lambda r, p: (r, np.array([object()] * (2 * B)).reshape(B, 2)),
}


@pytest.mark.parametrize("scripted", [False, True], ids=["given", "scripted"])
@pytest.mark.parametrize("bad", list(BAD_STEPS), ids=list(BAD_STEPS))
def test_refused_step_then_the_clean_step_equals_a_clean_run(bad: str, scripted: bool) -> None:
    clean, tried = HuntingSim(CFG, B), HuntingSim(CFG, B)
    clean.reset(seed=7)
    tried.reset(seed=7)
    rng_a, rng_b = np.random.default_rng(1), np.random.default_rng(1)
    for t in range(12):
        ra, pa = _actions(rng_a)
        rb, pb = _actions(rng_b)
        if scripted:
            ra = rb = None
        if t in (0, 5):  # the first step (memory still fresh) and one mid-episode
            before = _fingerprint(tried)
            bad_r, bad_p = BAD_STEPS[bad](np.full((B, N, 2), 0.5) if rb is None else rb, pb)
            with pytest.raises(ValueError, match="actions"):
                tried.step(bad_r, bad_p)
            _assert_same(before, _fingerprint(tried))
        clean.step(ra, pa)
        tried.step(rb, pb)
        _assert_same(_fingerprint(clean), _fingerprint(tried))


BAD_SEEDS = [(1.5, TypeError), (1.0, TypeError), (True, TypeError), (np.float64(2), TypeError),
             ("3", TypeError), ([1], TypeError), (-1, ValueError), (np.int64(-5), ValueError)]


@pytest.mark.parametrize(("seed", "error"), BAD_SEEDS, ids=[repr(s) for s, _ in BAD_SEEDS])
def test_refused_seed_names_the_seed_and_changes_nothing(seed, error) -> None:
    sim = HuntingSim(CFG, B)
    sim.reset(seed=3)
    sim.step()
    before = _fingerprint(sim)
    with pytest.raises(error, match=r"^seed=.* is invalid: allowed None or an integer >= 0"):
        sim.reset(seed=seed)
    with pytest.raises(error, match=r"^seed="):
        sim.seed(seed)
    _assert_same(before, _fingerprint(sim))


@pytest.mark.parametrize("seed", [np.int64(11), np.uint32(11), np.int8(11)])
def test_numpy_integer_seeds_are_their_python_values(seed) -> None:
    a, b = HuntingSim(CFG, B), HuntingSim(CFG, B)
    a.reset(seed=11)
    b.reset(seed=seed)
    _assert_same(_fingerprint(a), _fingerprint(b))
    assert check_seed(seed) == 11 and type(check_seed(seed)) is int


BAD_INDEX = [(np.array([True, False, True]), TypeError), ([0.0, 1.0], TypeError),
             ([[0, 1]], TypeError), ([3], ValueError), ([-1], ValueError),
             ([1, 1], ValueError)]


@pytest.mark.parametrize(("index", "error"), BAD_INDEX, ids=[repr(i) for i, _ in BAD_INDEX])
def test_refused_partial_reset_changes_nothing(index, error) -> None:
    sim = HuntingSim(CFG, B)
    sim.reset(seed=3)
    sim.step()
    before = _fingerprint(sim)
    with pytest.raises(error, match="^index="):
        sim.reset(index=index)
    _assert_same(before, _fingerprint(sim))


def test_a_reset_that_fails_inside_leaves_the_generators_unchanged(monkeypatch) -> None:
    """If building the start fails (e.g. a placement that cannot be satisfied), the draws it
    made are undone: a retry draws the same numbers."""
    sim, ref = HuntingSim(CFG, B), HuntingSim(CFG, B)
    for s in (sim, ref):
        s.reset(seed=5)
        s.step()

    def boom(cfg, u):
        raise ValueError("placement failed")

    before = _fingerprint(sim)
    with monkeypatch.context() as m:
        m.setattr(sim_module, "initial_state", boom)
        with pytest.raises(ValueError, match="placement failed"):
            sim.reset(index=np.array([0, 2]))
        with pytest.raises(ValueError, match="placement failed"):
            sim.reset(seed=9)
    _assert_same(before, _fingerprint(sim))
    sim.reset(index=np.array([0, 2]))
    ref.reset(index=np.array([0, 2]))
    _assert_same(_fingerprint(ref), _fingerprint(sim))


def test_constructor_arguments_are_checked() -> None:
    with pytest.raises(TypeError, match="^batch_size=True is invalid"):
        HuntingSim(CFG, True)
    with pytest.raises(TypeError, match="^batch_size=2.0 is invalid"):
        HuntingSim(CFG, 2.0)
    with pytest.raises(ValueError, match="^batch_size=0 is invalid"):
        HuntingSim(CFG, 0)
    with pytest.raises(TypeError, match="cfg must be a HuntingConfig"):
        HuntingSim({"n_robots": 4}, 1)
    assert HuntingSim(CFG, np.int64(2)).batch_size == 2


@pytest.mark.parametrize("action", [(1e300, 1e300), (-1e308, 1e308), (1.7e308, -1e-300),
                                    (3e200, 4e200), (1e300, 0.0)])
def test_a_finite_action_of_any_size_moves_at_full_speed_in_its_direction(action) -> None:
    a = np.array(action)
    direction = a / np.abs(a).max()
    direction /= np.linalg.norm(direction)
    np.testing.assert_allclose(clip_unit_disc(a[None])[0], direction, rtol=0, atol=1e-15)
    cfg = make_config(scenario="random", n_robots=3, n_obstacles=0, prey="straight")
    huge, unit = HuntingSim(cfg, 1), HuntingSim(cfg, 1)
    for s in (huge, unit):
        s.reset(seed=0)
    start = huge.state.robot_pos.copy()
    huge.step(np.broadcast_to(a, (1, 3, 2)), np.broadcast_to(a, (1, 2)))
    unit.step(np.broadcast_to(direction, (1, 3, 2)), np.broadcast_to(direction, (1, 2)))
    np.testing.assert_allclose(huge.state.robot_pos, unit.state.robot_pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(huge.state.prey_pos, unit.state.prey_pos, rtol=0, atol=1e-12)
    moved = np.linalg.norm(huge.state.robot_pos - start, axis=-1)
    np.testing.assert_allclose(moved, cfg.robot_speed * cfg.dt, rtol=1e-9)  # full speed


def test_short_actions_are_unchanged_by_clipping() -> None:
    a = np.array([[0.3, -0.4], [0.0, 0.0], [1e-300, 0.0], [0.6, 0.8]])
    np.testing.assert_array_equal(clip_unit_disc(a), a)


def test_the_learned_preys_command_is_the_numpy_formula_bit_for_bit() -> None:
    """``sim.prey_command`` (two compiled passes around NumPy's arctan2) gives the bits of the
    NumPy formula it replaced: the action scaled onto the unit disc, heading + its direction
    (kept for a ~zero action), speed = prey_speed × its length."""
    from hunting_env.core.geometry import angle_of, norm
    from hunting_env.core.sim import prey_command

    rng = np.random.default_rng(7)
    b = 4096
    actions = rng.uniform(-1.5, 1.5, (b, 2)) * 10.0 ** rng.integers(-12, 3, (b, 1))
    actions[:8] = [[0.0, 0.0], [-0.0, 0.0], [1e-10, 0.0], [0.0, -1e-10], [1e300, -1e300],
                   [1.0, 0.0], [0.6, 0.8], [-1.0, -0.0]]
    heading = rng.uniform(-np.pi, np.pi, b)
    unit = clip_unit_disc(actions)
    length = norm(unit)
    want_heading = np.where(length > 1e-9, heading + angle_of(unit), heading)
    want_speed = 0.8 * length
    got_heading, got_speed = prey_command(actions, heading, 0.8)
    np.testing.assert_array_equal(got_heading.view(np.uint64), want_heading.view(np.uint64))
    np.testing.assert_array_equal(got_speed.view(np.uint64), want_speed.view(np.uint64))
    assert (got_heading == heading)[:4].all() and not (got_heading == heading)[4:8].all()
