"""Batching and seeding of the core simulator: a batch of B steps exactly (bitwise) as B
single worlds seeded s + b; the same seed gives the same rollout; a partial reset touches only
its rows."""

from __future__ import annotations

import numpy as np
import pytest

from hunting_env.core.config import make_config
from hunting_env.core.sim import HuntingSim


def snapshot_rows(sim: HuntingSim, rows) -> dict[str, np.ndarray]:
    """Everything that evolves, for ``rows``: state, controller memory, metrics, observations."""
    out = {}
    for group in ("state", "memory", "metrics"):
        obj = getattr(sim, group)
        for name in obj.__dataclass_fields__:
            out[f"{group}.{name}"] = np.array(getattr(obj, name)[rows])
    out["robot_obs"] = sim.robot_obs[rows].copy()
    out["prey_obs"] = sim.prey_obs[rows].copy()
    return out


def assert_same(a: dict, b: dict, where: str) -> None:
    assert a.keys() == b.keys()
    for k in a:
        # Bitwise: equal_nan for the not-yet-happened event times.
        assert np.array_equal(a[k], b[k], equal_nan=True), f"{where}: {k} differs"


@pytest.mark.parametrize(("prey", "rule"), [("straight", "robust"), ("apollonius", "robust"),
                                            ("gap", "paper"), ("sinusoid", "none")])
def test_batch_of_8_equals_8_single_worlds(prey, rule):
    cfg = make_config(scenario="random", n_obstacles=2, prey=prey, avoidance=rule)
    seed, b = 40, 8
    batch = HuntingSim(cfg, b)
    batch.reset(seed=seed)
    singles = [HuntingSim(cfg, 1) for _ in range(b)]
    for i, s in enumerate(singles):
        s.reset(seed=seed + i)
    modes = set()
    for step in range(160):
        batch.step()
        for s in singles:
            s.step()
        for i, s in enumerate(singles):
            assert_same(snapshot_rows(batch, [i]), snapshot_rows(s, [0]), f"step {step} env {i}")
        modes.update(np.unique(batch.memory.mode).tolist())
    # The comparison covered the controller's branches, not only straight tracking.
    assert {0, 3} <= modes and len(modes) >= 3


def test_same_seed_same_rollout_and_other_seed_differs():
    cfg = make_config(scenario="random", n_obstacles=2, prey="repulsive")
    a, b, c = HuntingSim(cfg, 4), HuntingSim(cfg, 4), HuntingSim(cfg, 4)
    a.reset(seed=7)
    b.reset(seed=7)
    c.reset(seed=8)
    assert not np.array_equal(a.state.robot_pos, c.state.robot_pos)
    for step in range(120):
        a.step()
        b.step()
        c.step()
        assert_same(snapshot_rows(a, slice(None)), snapshot_rows(b, slice(None)), f"step {step}")
    # Seed 8 is seed 7 shifted by one env: env b of c is env b + 1 of a.
    assert_same(snapshot_rows(c, [0, 1, 2]), snapshot_rows(a, [1, 2, 3]), "shifted seeds")


def test_partial_reset_leaves_other_rows_untouched():
    cfg = make_config(scenario="random", n_obstacles=2, prey="turn")
    a, b = HuntingSim(cfg, 6), HuntingSim(cfg, 6)
    a.reset(seed=3)
    b.reset(seed=3)
    for _ in range(30):
        a.step()
        b.step()
    rows, kept = [2, 5], [0, 1, 3, 4]
    before = snapshot_rows(b, rows)
    b.reset(seed=123, index=np.array(rows))
    assert not np.array_equal(before["state.robot_pos"], b.state.robot_pos[rows])
    assert (b.state.time[rows] == 0).all() and (b.state.time[kept] > 0).all()
    assert not b.done[rows].any()
    fresh = [HuntingSim(cfg, 1) for _ in rows]
    for r, f in zip(rows, fresh, strict=True):
        f.reset(seed=123 + r)  # env r re-seeded with seed 123 draws from default_rng(123 + r)
        assert_same(snapshot_rows(b, [r]), snapshot_rows(f, [0]), f"reset row {r}")
    for step in range(60):
        a.step()
        b.step()
        for f in fresh:
            f.step()
        assert_same(snapshot_rows(a, kept), snapshot_rows(b, kept), f"step {step} kept rows")
        for r, f in zip(rows, fresh, strict=True):
            assert_same(snapshot_rows(b, [r]), snapshot_rows(f, [0]), f"step {step} row {r}")
