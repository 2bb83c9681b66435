"""The figures, plots and sweep built on the core: ``hunting-env figures`` / ``sweep`` write what
they promise, and the plotting helpers compute what the figures show."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from hunting_env.analysis import figures, plots, sweep
from hunting_env.core.config import make_config
from hunting_env.core.rollout import run_scripted

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _is_png(path) -> bool:
    with open(path, "rb") as f:
        return f.read(8) == PNG_MAGIC and path.stat().st_size > 10_000


def test_unwrap_degrees_is_continuous_and_placed_near_the_reference():
    t = np.linspace(0, 1, 50)
    heading = np.angle(np.exp(1j * (3.0 + 1.5 * t)))  # crosses +π → −π once
    out = plots.unwrap_degrees(heading[:, None], reference=0.0)
    assert np.abs(np.diff(out[:, 0])).max() < 5.0  # no 360° jump
    assert abs(out[-1, 0]) <= 180.0
    np.testing.assert_allclose(np.diff(out[:, 0]), np.degrees(np.diff(3.0 + 1.5 * t)))
    start = plots.unwrap_degrees(heading[:, None])
    assert -180 < start[0, 0] <= 180


def test_mode_switches_report_when_the_new_mode_started():
    traj = run_scripted(make_config(scenario="paper"), seed=0)
    sw = plots.mode_switches(traj)
    assert len(sw) == 4
    ended_in_formation = 0
    for i, rows in enumerate(sw):
        # Every robot ends on the ring: in formation mode, or joining it (within reach of the
        # ring, running the formation law; the capture can end the episode before the last
        # robot has crossed l0).
        assert rows and rows[-1][2] in ("formation", "joining")
        if rows[-1][2] == "joining":
            assert math.isnan(traj.metrics["time_to_l0"][i])  # not at l0 yet
            continue
        ended_in_formation += 1
        assert rows[-2][2] == "joining"  # robots reach the ring through the joining mode
        t_form = rows[-1][0]
        # Formation mode starts with the step after the one in which the robot reached l0
        # (time_to_l0 is exact, within that step).
        dt = traj.cfg.dt
        assert t_form - dt - 1e-9 < traj.metrics["time_to_l0"][i] <= t_form + 1e-9
        times = [r[0] for r in rows]
        assert times == sorted(times)
    assert ended_in_formation >= 3


def test_figures_command_writes_the_paper_figures_and_events(tmp_path, capsys):
    assert figures.main(["--out", str(tmp_path)]) == 0
    for name in ("fig5_paths.png", "fig6_headings.png", "fig5_rules.png"):
        assert _is_png(tmp_path / name), name
    text = (tmp_path / "events.md").read_text()
    printed = capsys.readouterr().out
    for rule in ("robust", "paper"):
        assert f"{rule} avoidance rule" in text
    for i in range(1, 5):
        assert f"| R{i} |" in text
    assert "trapped from 15.00 s, held 3 s" in text and "→ formation" in text  # v1: 14.97 s, 1 s
    assert "1.5·l0" in text and "180° − 10°" in text  # the capture rule, printed
    assert "time_to_formation 17.10 s" in text  # the paper's criterion beside it (v1: 18.15 s)
    assert text.split("### ")[1] in printed  # the same table on stdout


def test_paper_trajectory_reads_like_fig5_and_fig6():
    """What the figures must show: the prey runs +x and ends enclosed (inside the robots'
    ring); continued past the capture, the robots converge to the paper's goal, the l0 circle
    with uniform spacing, and their headings to the prey's (Fig. 6: small deviations)."""
    traj = figures.paper_trajectory("robust")
    cfg = traj.cfg
    assert np.isfinite(traj.metrics["time_to_enclose"]) and traj.metrics["contained"]
    # The figures run on past the termination until the formation has held (Fig. 5: the ring).
    assert traj.metrics["time_to_formation"] > traj.metrics["time_to_enclose"]
    assert traj.time[-1] == pytest.approx(traj.metrics["time_to_formation"]
                                          + cfg.enclose_hold_time, abs=cfg.dt)
    assert traj.prey_pos[-1, 0] > traj.prey_pos[0, 0] + 20 and np.ptp(traj.prey_pos[:, 1]) == 0
    rel = traj.robot_pos[-1] - traj.prey_pos[-1]
    assert (np.linalg.norm(rel, axis=1) <= cfg.enclose_band * cfg.formation_radius).all()
    bearings = np.sort(np.degrees(np.arctan2(rel[:, 1], rel[:, 0])))
    assert np.diff(np.r_[bearings, bearings[0] + 360]).max() < 180 - np.degrees(
        cfg.enclose_gap_margin)
    later = run_scripted(cfg, seed=0, steps=int(round(25.0 / cfg.dt)), stop_on_end=False)
    assert later.metrics["time_to_formation"] > traj.metrics["time_to_enclose"]
    rel = later.robot_pos[-1] - later.prey_pos[-1]
    np.testing.assert_allclose(np.linalg.norm(rel, axis=1), cfg.formation_radius, atol=0.1)
    bearings = np.sort(np.degrees(np.arctan2(rel[:, 1], rel[:, 0])))
    np.testing.assert_allclose(np.diff(np.r_[bearings, bearings[0] + 360]), 90, atol=5)
    final = plots.unwrap_degrees(later.robot_heading,
                                 reference=float(later.prey_heading[-1]))[-1]
    assert np.abs(final - math.degrees(later.prey_heading[-1])).max() < 15


def test_sweep_command_small(tmp_path):
    code = sweep.main(["--episodes", "6", "--obstacles", "2", "--prey", "straight", "turn",
                       "--rules", "paper", "robust", "--out", str(tmp_path)])
    assert code == 0
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert len(data["rows"]) == 4
    for row in data["rows"]:
        assert row["episodes"] == 6 and 0 <= row["enclosure_rate"] <= 1
        assert row["steps"] <= make_config().max_cycles
        if row["rule"] == "robust":
            assert row["robot_contacts"] == 0 and row["obstacle_contacts"] == 0
    md = (tmp_path / "sweep.md").read_text()
    assert "| straight | robust |" in md and "| turn | paper |" in md
    assert _is_png(tmp_path / "sweep_obstacles2.png")


def test_sweep_rows_match_single_episode_runs():
    """Episode b of the batched sweep is the single world seeded seed + b."""
    row = sweep.run_batch("turn", "robust", 2, episodes=5, seed=11)
    cfg = make_config(scenario="random", n_obstacles=2, prey="turn")
    tte = [run_scripted(cfg, seed=11 + b).metrics["time_to_enclose"] for b in range(5)]
    assert row["enclosure_rate"] == np.mean(np.isfinite(tte))
    assert row["median_time_to_enclose"] == pytest.approx(np.nanmedian(tte))


def test_check_targets_flags_misses():
    ok = {"rule": "robust", "prey": "straight", "n_obstacles": 2, "robot_contacts": 0,
          "obstacle_contacts": 0, "enclosure_rate": 0.99, "robot_contact_seeds": [],
          "obstacle_contact_seeds": [], "not_enclosed_seeds": [3]}
    assert sweep.check_targets([ok, {**ok, "rule": "paper", "robot_contacts": 9}]) == []
    assert sweep.check_targets([{**ok, "prey": "apollonius", "enclosure_rate": 0.5}]) == []
    assert len(sweep.check_targets([{**ok, "enclosure_rate": 0.9}])) == 1
    assert len(sweep.check_targets([{**ok, "robot_contacts": 1, "obstacle_contacts": 2}])) == 2


def test_bad_sweep_arguments_are_rejected():
    with pytest.raises(SystemExit):
        sweep.main(["--prey", "dragon"])
    with pytest.raises(SystemExit):
        sweep.main(["--episodes", "0"])


def test_plots_without_matplotlib_fail_clearly():
    code = ("import sys; sys.modules['matplotlib'] = None\n"
            "from hunting_env.analysis import plots\n"  # importing the module itself must work
            "from hunting_env.core import make_config\n"
            "from hunting_env.core.rollout import run_scripted\n"
            "try:\n"
            "    plots.paper_figure5(run_scripted(make_config(), steps=2))\n"
            "except ImportError as e:\n"
            "    print('IMPORT-ERROR', e)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True)
    assert "IMPORT-ERROR" in res.stdout and "hunting-env[render]" in res.stdout
