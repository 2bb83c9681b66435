"""``hunting-env sweep --grid``: the cells of a grid, what each row reports, and the options.

The smoke grid (2 small cells here, 1 episode each) runs end to end; the guard test and the
cell configuration are checked on constructed inputs.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hunting_env.analysis import sweep
from hunting_env.core.config import PREY_MODELS
from hunting_env.core.geometry import unit


def test_the_v2_grid_covers_the_issue_s_cells():
    """Every cell the acceptance sweep asks for: N 3–16, l0 1.5–5 m, 0–8 obstacles, vp/vi
    0.5–0.95, every scripted prey, with and without an arena."""
    g = sweep.GRIDS["v2"]
    assert g["robots"] == tuple(range(3, 17))
    assert min(g["l0"]) == 1.5 and max(g["l0"]) == 5.0
    assert min(g["obstacles"]) == 0 and max(g["obstacles"]) == 8
    assert min(g["ratio"]) == 0.5 and max(g["ratio"]) == 0.95
    assert set(g["prey"]) == set(PREY_MODELS) and set(g["arena"]) == {False, True}
    assert len(sweep.grid_cells(g)) == 14 * 4 * 3 * 4 * 8 * 2


def test_cell_config_sets_the_cell_and_a_long_enough_episode():
    cfg = sweep.cell_config(9, 1.5, 8, 0.95, "breakout", True)
    assert (cfg.n_robots, cfg.formation_radius, cfg.n_random_obstacles) == (9, 1.5, 8)
    assert cfg.prey_speed == pytest.approx(0.95 * cfg.robot_speed) and cfg.prey == "breakout"
    h = sweep.ARENA_HALF
    assert cfg.arena == (-h, -h, h, h)
    # a tail chase from 18 m at vi − vp = 0.15 m/s fits twice: 240 s = 2400 steps
    assert cfg.max_cycles == 2400
    assert sweep.cell_config(9, 1.5, 0, 0.5, "straight", False).max_cycles == 600
    # 'min': the smallest l0 the config accepts, rounded up to the cm
    m = sweep.cell_config(16, "min", 0, 0.5, "straight", False)
    assert m.formation_radius == 2.06
    with pytest.raises(ValueError, match="formation_radius"):
        sweep.cell_config(16, 2.05, 0, 0.5, "straight", False)


def test_guards_enclose_needs_three_guards_around_the_prey():
    ring = 2.0 * unit(np.radians([0, 120, 240]))[None]
    half = 2.0 * unit(np.radians([0, 60, 170]))[None]
    grazing = 2.0 * unit(np.radians([0, 90, 180]))[None]  # a gap of exactly π: on the edge
    rel = np.concatenate((ring, half, grazing, ring))
    guard = np.ones((4, 3), bool)
    guard[3, 2] = False  # two guards only
    np.testing.assert_array_equal(sweep.guards_enclose(rel, guard), [True, False, False, False])
    four = 2.0 * unit(np.radians([10, 100, 190, 280]))[None]
    np.testing.assert_array_equal(sweep.guards_enclose(four, np.ones((1, 4), bool)), [True])
    np.testing.assert_array_equal(
        sweep.guards_enclose(four, np.array([[True, True, True, False]])), [False])


def test_the_smoke_grid_runs_and_reports_every_cell(tmp_path, capsys):
    """Two cells (N = 3 and 9 at l0 = 1.5 m, 2 obstacles, straight prey, no arena) and a cell
    the config refuses (16 robots on a 1.5 m ring): the table's structure and the values it
    can check — rates in [0, 1], contact counts of every kind, guards ≤ N, the refusal's
    reason; space-separated lists, and the comma form still accepted with a note."""
    code = sweep.main(["--grid", "smoke", "--episodes", "1", "--robots", "3", "9", "16",
                       "--obstacles", "2", "--prey", "straight", "--arena", "off",
                       "--out", str(tmp_path)])
    assert code == 0
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert data["grid"] == "smoke" and data["episodes"] == 1
    rows = data["rows"]
    assert [(r["n_robots"], r["n_obstacles"], r["prey"], r["arena"]) for r in rows] == [
        (3, 2, "straight", False), (9, 2, "straight", False), (16, 2, "straight", False)]
    refused = rows[2]
    assert "formation_radius=1.5 is invalid" in refused["refused"]
    assert "2.051 m" in refused["refused"]
    for r in rows[:2]:
        assert "refused" not in r and r["episodes"] == 1
        assert 0 <= r["enclosure_rate"] <= 1
        assert {"robot_collisions", "obstacle_collisions", "wall_collisions",
                "prey_touches"} <= set(r["contacts"])
        assert set(r["contacts_in_hold"]) == set(r["contacts"])
        assert r["contacts_total"] == sum(r["contacts"].values()) + sum(
            r["contacts_in_hold"].values())
        assert 0 <= r["guards_at_end_min"] <= r["guards_at_end_mean"] <= r["n_robots"]
        assert r["hold_time"] == pytest.approx(max(1.0, 2 * 1.5 * 1.5 / (0.5 * 3.0)), abs=1e-5)
        assert r["steps"] <= r["max_cycles"]
        # enclosed under the v2 rule means at least 3 guards (robots within the band) at its end
        if r["enclosure_rate"] == 1:
            assert r["guards_at_end_min"] >= 3
            assert 0 <= r["stay_in_band_rate"] <= 1 and 0 <= r["guards_hold_rate"] <= 1
        else:
            assert math.isnan(r["stay_in_band_rate"])
    md = (tmp_path / "sweep.md").read_text()
    assert "2 cells run, 1 refused by the config." in md
    assert "### The 2 worst cells" in md and "### Refused cells" in md
    assert md.count("| straight | off | robust |") == 4  # worst cells + every cell
    assert md.count(" rw 0 ") == 8  # robot–wall contacts (none without an arena), both columns
    assert "rw = robot–wall" in md
    assert data["worst"][0].startswith("N=")
    out = capsys.readouterr()
    assert "deprecated" not in out.err
    sweep.main(["--grid", "smoke", "--episodes", "1", "--robots", "3", "--obstacles", "0",
                "--prey", "straight,breakout", "--arena", "off", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert "comma-separated --prey is deprecated" in err and "--prey straight breakout" in err
    rows = json.loads((tmp_path / "sweep.json").read_text())["rows"]
    assert [r["prey"] for r in rows] == ["straight", "breakout"]


def test_breakout_ring_does_not_sag_after_enclosure():
    """vp/vi = 0.9 against the breakout prey (N = 4, l0 = 2 m): after the enclosure every
    robot stays within the band for the whole hold window (main: a robot drifted past it in
    32 of 40 episodes), without a contact."""
    cfg = sweep.cell_config(4, 2.0, 0, 0.9, "breakout", False)
    row = sweep.run_cell(cfg, 8, seed=0)
    assert row["enclosure_rate"] == 1
    assert row["stay_in_band_rate"] == 1 and row["guards_hold_rate"] == 1
    assert row["contacts_total"] == 0


@pytest.mark.parametrize("argv", [["--grid", "v9"], ["--grid", "smoke", "--l0", "0"],
                                  ["--grid", "smoke", "--ratio", "x"], ["--robots", "3"],
                                  ["--grid", "smoke", "--arena", "maybe"]])
def test_bad_grid_arguments_are_rejected(argv):
    with pytest.raises(SystemExit):
        sweep.main(argv)


def test_check_grid_flags_contacts_and_low_enclosure():
    ok = {"n_robots": 9, "l0": 1.5, "n_obstacles": 0, "ratio": 0.5, "prey": "gap",
          "arena": False, "rule": "robust", "enclosure_rate": 1.0, "contacts_total": 0,
          "stay_in_band_rate": 1.0}
    assert sweep.check_grid([ok, {**ok, "refused": "no"}]) == []
    assert len(sweep.check_grid([{**ok, "enclosure_rate": 0.9}, {**ok, "contacts_total": 1}])) == 2
    worst = sweep.worst_cells([ok, {**ok, "contacts_total": 3}, {**ok, "enclosure_rate": 0.5}],
                              k=2)
    assert [w["enclosure_rate"] for w in worst] == [0.5, 1.0] and worst[1]["contacts_total"] == 3
