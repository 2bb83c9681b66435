"""``controller.obstacle_arcs``: the formation law keeps the arc of the ring an obstacle cuts
off empty (``kernels.guidance._obstacle_gaps``), so a slow prey parked beside an obstacle is
held (issue 22's cells below 95 %)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hunting_env.analysis.sweep_run import cell_config, run_cell
from hunting_env.core.config import make_config
from hunting_env.core.kernels import guidance_params
from hunting_env.core.kernels.guidance import _obstacle_gaps

DEG = math.pi / 180


def _prm(**kw) -> np.ndarray:
    return guidance_params.guidance_params(make_config(n_robots=5, formation_radius=2.0,
                                                       **kw))[0]


def _gaps(own: float, centre: tuple[float, float], radius: float, g_plus: float,
          g_minus: float, prm: np.ndarray, ring: float = 2.0,
          prey_vel: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float]:
    """_obstacle_gaps for a robot on the ``ring`` m circle at bearing ``own`` rad from the prey,
    one obstacle at ``centre`` (relative to the prey, m) of ``radius`` m, the prey moving at
    ``prey_vel`` m/s."""
    prx, pry = -ring * math.cos(own), -ring * math.sin(own)  # the prey relative to the robot
    orel = np.array([[centre[0] + prx, centre[1] + pry]])
    return _obstacle_gaps(g_plus, g_minus, prx, pry, prey_vel[0], prey_vel[1], orel,
                          np.array([radius]), ring, prm)


# The obstacle of seed 9 of the cell (5, 2 m, 4 obstacles, vp/vi 0.5, repulsive, arena): R = 1.3
# m at 1.8 m from the prey; with d + δ = 0.5 m it cuts the l0 = 2 m ring at ±acos(5/9).
HALF = math.acos((4 + 1.8**2 - 1.8**2) / (2 * 2 * 1.8))


def test_a_wide_arc_stops_the_robot_beside_it_at_its_edge():
    prm = _prm()
    own = -90 * DEG  # the arc spans ±56.3° about bearing 0: 33.7° ccw of this robot
    to_edge = -HALF - own
    # its neighbour across the arc 150° ccw, the other 70° cw: the paper's law would turn it
    # ccw at (k_φ/2)·80°, into the arc; it turns at most (k_φ/2)·(its angle to the edge).
    gp, gm = _gaps(own, (1.8, 0.0), 1.3, 150 * DEG, 70 * DEG, prm)
    assert gp == pytest.approx(70 * DEG + to_edge, abs=1e-12)
    assert gm == 70 * DEG
    # at the edge it stops: g⁺ = g⁻
    gp, gm = _gaps(-HALF - 1e-9, (1.8, 0.0), 1.3, 150 * DEG, 70 * DEG, prm)
    assert gp - gm == pytest.approx(0.0, abs=1e-8)
    # mirrored: the arc on the robot's cw side
    gp, gm = _gaps(90 * DEG, (1.8, 0.0), 1.3, 70 * DEG, 150 * DEG, prm)
    assert (gp, gm) == (70 * DEG, pytest.approx(70 * DEG + (90 * DEG - HALF), abs=1e-12))


def test_an_arc_turning_about_the_prey_moves_its_edge_robot_with_it():
    """A prey running at 1.5 m/s past the obstacle (bearing 0, 1.8 m: the arc turns at
    −1.5/1.8 rad/s, cw toward a robot on its cw side): the robot 10° from the edge must turn
    away (cw) already — the cap on g⁺ − g⁻ is its angle to the edge plus (2/k_φ)·φ̇ < 0."""
    prm = _prm()
    turn = -1.5 / 1.8  # rad/s: (c − p) × (−v_p) / D² with c − p = (1.8, 0), v_p = (0, 1.5)
    own = -HALF - 10 * DEG
    gp, gm = _gaps(own, (1.8, 0.0), 1.3, 72 * DEG, 72 * DEG, prm, prey_vel=(0.0, 1.5))
    assert gp - gm == pytest.approx(10 * DEG + 2.0 * turn, abs=1e-12)
    assert gp - gm < 0
    # the prey running the other way turns the arc away: the paper's law again
    assert _gaps(own, (1.8, 0.0), 1.3, 72 * DEG, 72 * DEG, prm,
                 prey_vel=(0.0, -1.5)) == (72 * DEG, 72 * DEG)


def test_an_arc_that_fits_in_a_gap_leaves_the_paper_law():
    prm = _prm()
    # uniform 72° gaps; the edge 33.7° away: turning away from it or not at all is unchanged
    assert _gaps(-90 * DEG, (1.8, 0.0), 1.3, 72 * DEG, 72 * DEG, prm) == (72 * DEG, 72 * DEG)
    assert _gaps(-90 * DEG, (1.8, 0.0), 1.3, 60 * DEG, 84 * DEG, prm) == (60 * DEG, 84 * DEG)
    # an obstacle clear of the ring circle (inside it, outside it) changes nothing
    assert _gaps(0.0, (0.9, 0.0), 0.2, 150 * DEG, 70 * DEG, prm) == (150 * DEG, 70 * DEG)
    assert _gaps(0.0, (4.0, 0.0), 1.0, 150 * DEG, 70 * DEG, prm) == (150 * DEG, 70 * DEG)


def test_a_robot_inside_an_arc_leaves_by_its_nearer_edge():
    prm = _prm()
    assert _gaps(20 * DEG, (1.8, 0.0), 1.3, 50 * DEG, 90 * DEG, prm) == (50 * DEG, 0.0)  # ccw
    assert _gaps(-20 * DEG, (1.8, 0.0), 1.3, 90 * DEG, 50 * DEG, prm) == (0.0, 50 * DEG)  # cw


def test_off_and_small_rings_keep_v1s_law():
    for prm in (_prm(obstacle_arcs=False),
                guidance_params.guidance_params(make_config(n_robots=4))[0]):
        assert _gaps(-90 * DEG, (1.8, 0.0), 1.3, 150 * DEG, 70 * DEG, prm) == (150 * DEG,
                                                                                70 * DEG)
        assert _gaps(20 * DEG, (1.8, 0.0), 1.3, 50 * DEG, 90 * DEG, prm) == (50 * DEG,
                                                                              90 * DEG)


def test_a_slow_prey_beside_an_obstacle_is_held():
    """Issue 22's cell (5 robots, l0 = 2 m, 4 obstacles, vp/vi = 0.5, repulsive prey, arena):
    under v1's law three of its 20 seeds circle an obstacle trapped for most of the 60 s and
    are never held for the 4 s (a robot pushed round the obstacle leaves the band and the hold
    starts over); with the arcs every seed is enclosed, without a contact."""
    cfg = cell_config(5, 2.0, 4, 0.5, "repulsive", True)
    on = run_cell(cfg, 20)
    off = run_cell(cfg.replace(obstacle_arcs=False), 20)
    assert on["enclosure_rate"] == 1.0 and on["contacts_total"] == 0
    assert off["enclosure_rate"] < 0.95
