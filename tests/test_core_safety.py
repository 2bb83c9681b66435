"""Safety and success of the paper's controller: obstacle clearance, robot separation (robust
rule vs the paper's rule as written) and enclosure reached and held (spec §3–§5, §7)."""

from __future__ import annotations

import numpy as np
import pytest

from hunting_env.core.config import PREY_MODELS, make_config
from hunting_env.core.events import enclosure_condition
from hunting_env.core.sim import HuntingSim


def run_batch(cfg, batch: int, seed: int) -> HuntingSim:
    """Step a batch with the paper's controller until every episode ended (or max_cycles)."""
    sim = HuntingSim(cfg, batch)
    sim.reset(seed=seed)
    for _ in range(cfg.max_cycles):
        sim.step()
        if sim.done.all():
            break
    return sim


@pytest.mark.parametrize("prey", ["straight", "turn", "apollonius"])
def test_robust_default_never_touches_an_obstacle(prey):
    """Seeded random scenarios with obstacles placed between the robots and the prey: no robot
    centre ever comes within d of an obstacle surface (clearance ≥ d: no contact)."""
    cfg = make_config(scenario="random", n_obstacles=3, prey=prey)
    assert cfg.controller.avoidance == "robust"
    sim = run_batch(cfg, 64, seed=1000)
    m = sim.metrics
    assert np.isfinite(m.min_obstacle_clearance).all()  # obstacles were there and measured
    assert (m.min_obstacle_clearance >= cfg.robot_radius).all(), (
        f"seeds {1000 + np.flatnonzero(m.min_obstacle_clearance < cfg.robot_radius)}")
    assert (m.obstacle_collisions == 0).all()
    # Obstacles mattered: some robot came closer than the detection range to one.
    assert (m.min_obstacle_clearance < cfg.robot_radius + cfg.controller.obstacle_range).any()


@pytest.mark.parametrize(("prey", "n_obstacles"), [("straight", 2), ("sinusoid", 0),
                                                   ("repulsive", 2), ("gap", 0)])
def test_robust_default_keeps_robots_apart_in_random_scenarios(prey, n_obstacles):
    cfg = make_config(scenario="random", n_obstacles=n_obstacles, prey=prey)
    sim = run_batch(cfg, 64, seed=2000)
    m = sim.metrics
    assert (m.min_separation >= 2 * cfg.robot_radius).all(), (
        f"seeds {2000 + np.flatnonzero(m.min_separation < 2 * cfg.robot_radius)}")
    assert (m.robot_collisions == 0).all()


def test_rules_in_the_paper_scenario():
    """Table 1: the robust rule keeps every pair ≥ 2d apart against every prey model; the
    paper's rule as written lets robots touch (the documented weakness, spec §4/§7)."""
    d = make_config().robot_radius
    for prey in PREY_MODELS:
        robust = run_batch(make_config(scenario="paper", prey=prey), 1, seed=0).metrics
        assert robust.min_separation[0] >= 2 * d, prey
        assert robust.robot_collisions[0] == 0, prey
    paper = run_batch(make_config(scenario="paper", avoidance="paper"), 1, seed=0).metrics
    assert paper.min_separation[0] < 2 * d
    assert paper.robot_collisions[0] > 0
    none = run_batch(make_config(scenario="paper", avoidance="none"), 1, seed=0).metrics
    assert none.robot_collisions[0] > 0  # without avoidance the robots collide (spec §7)


@pytest.mark.parametrize("prey", PREY_MODELS)
def test_enclosure_is_reached_and_held_in_the_paper_scenario(prey):
    """Every prey model: the enclosure (spec §5) is reached, and the condition then holds at
    every step of the next 20 s (the core keeps stepping after the terminal step)."""
    cfg = make_config(scenario="paper", prey=prey)
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    first = None
    for k in range(cfg.max_cycles):
        out = sim.step()
        if out.terminated[0]:
            first = k
            break
    assert first is not None, f"{prey}: not enclosed within {cfg.max_cycles} steps"
    assert np.isfinite(sim.metrics.time_to_enclose[0])
    held = []
    for _ in range(int(round(20.0 / cfg.dt))):
        sim.step()
        held.append(bool(enclosure_condition(sim.state, cfg)[0]))
    assert all(held), f"{prey}: enclosure lost at step {held.index(False)} after enclosing"
    # Enclosed means surrounded: every robot at l0 from the prey, gaps all 2π/N.
    rho = np.linalg.norm(sim.state.robot_pos[0] - sim.state.prey_pos[0], axis=1)
    np.testing.assert_allclose(rho, cfg.formation_radius, atol=cfg.enclose_radius_tol)
