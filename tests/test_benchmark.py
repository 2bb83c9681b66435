"""The tiered benchmark (``hunting-env benchmark``): fixed suites, paired statistics, survival,
user entries, refusals, the files it writes."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from hunting_env.baselines.benchmark import cli, paired, report, suites
from hunting_env.baselines.benchmark.run import run_benchmark, survival_time
from hunting_env.baselines.controllers import CollisionCourse
from hunting_env.baselines.evaluate import bootstrap_mean_interval

from hunting_env.core.config import HuntingConfig

ROOT = Path(__file__).resolve().parents[1]
TINY = {"episodes": 2, "max_cycles": 30}
"""Runs of a few short episodes: the machinery, not the results."""


# -- the suites are fixed ----------------------------------------------------------------------
def test_the_suite_definition_is_fixed() -> None:
    """A change to a cell, a suite, a seed or a default changes this digest: update it, the
    docs' table (next test) and the leaderboard together."""
    assert suites.suite_digest() == "73b174c35be76d41"


def test_tiers_seeds_and_cells_are_the_documented_ones() -> None:
    assert list(suites.TIERS) == ["easy", "medium", "hard", "expert"]
    assert {t.name: t.seed_base for t in suites.TIERS.values()} == {
        "easy": 1000, "medium": 2000, "hard": 3000, "expert": 4000}
    assert {t.name: [c.name for c in t.cells] for t in suites.TIERS.values()} == {
        "easy": ["paper", "random"], "medium": ["chase", "random-fast", "clutter-fast"],
        "hard": ["arena-fast", "n3-arena", "random-faster", "fast-sensing"],
        "expert": ["x-arena", "x-arena-small", "n3-fast"]}
    # every tier's seeds and the held-out seeds are pairwise disjoint
    ranges = [set(suites.seed_range(t, suites.SEED_SPAN)) for t in suites.TIERS.values()]
    ranges.append(set(suites.seed_range(suites.TIERS["easy"], suites.HELD_OUT_EPISODES, True)))
    assert min(ranges[-1]) == 7000 and max(ranges[-1]) == 7299
    assert sum(map(len, ranges)) == len(set().union(*ranges))
    # the hardest tier has a prey faster than the robots and N = 3
    expert = [c.config() for c in suites.TIERS["expert"].cells]
    assert any(c.prey_speed > c.robot_speed and c.arena is not None for c in expert)
    assert any(c.n_robots == 3 for c in expert)
    # every name a suite uses is a registered entry
    for t in suites.TIERS.values():
        for c in t.cells:
            assert not c.missing_fields()
            for q in c.prey:
                suites.entry("prey", q)
            for p in c.predators:
                suites.entry("predator", p)


def test_the_docs_table_is_the_suite() -> None:
    page = (ROOT / "docs" / "benchmark.md").read_text(encoding="utf-8")
    assert suites.tiers_markdown() in page
    assert f"`{suites.suite_digest()}`" in page


def test_seed_ranges_refuse_past_their_end() -> None:
    t = suites.TIERS["hard"]
    assert list(suites.seed_range(t, 3)) == [3000, 3001, 3002]
    assert list(suites.seed_range(t, 2, held_out=True)) == [7000, 7001]
    with pytest.raises(ValueError, match=r"allowed an integer in \[1, 300\] \(held-out seeds "
                                         r"7000-7299\)"):
        suites.seed_range(t, 301, held_out=True)
    with pytest.raises(ValueError, match=r"\[1, 1000\] \(tier 'hard'"):
        suites.seed_range(t, 1001)


# -- paired statistics -------------------------------------------------------------------------
ENTRY = [10.0, 12.0, 8.0, 8.0, 15.0]
REF = [9.0, 12.0, 10.0, 8.0, 11.0]
"""d = entry − ref = [1, 0, −2, 0, 4]: mean 0.6; 2 higher, 2 tied, 1 lower."""


def test_paired_difference_by_hand() -> None:
    hi = paired.paired_difference(ENTRY, REF, "higher")
    assert hi.n == 5 and hi.mean == pytest.approx(0.6)
    assert (hi.won, hi.tied, hi.lost) == (0.4, 0.4, 0.2)
    lo = paired.paired_difference(ENTRY, REF, "lower")
    assert (lo.won, lo.tied, lo.lost) == (0.2, 0.4, 0.4) and lo.mean == hi.mean
    # the interval is the bootstrap of the per-seed differences, fixed RNG: deterministic
    d = np.array(ENTRY) - np.array(REF)
    assert (hi.ci_low, hi.ci_high) == bootstrap_mean_interval(d)
    assert paired.paired_difference(ENTRY, REF) == hi
    assert -2.0 <= hi.ci_low < 0.6 < hi.ci_high <= 4.0
    assert hi.separated == 0  # the interval holds 0


def test_pairing_removes_the_worlds_spread() -> None:
    """Seeds that are hard for both: unpaired intervals overlap, the paired one excludes 0."""
    rng = np.random.default_rng(5)
    ref = rng.uniform(5.0, 60.0, 40)  # worlds of very different difficulty
    entry = ref - 1.0 + rng.normal(0.0, 0.3, 40)  # one second faster on each
    p = paired.paired_difference(entry, ref, "lower")
    lo_e, hi_e = bootstrap_mean_interval(entry)
    lo_r, hi_r = bootstrap_mean_interval(ref)
    assert hi_e > lo_r and hi_r > lo_e  # the per-entry intervals overlap
    assert p.ci_high < 0 and p.separated == -1 and p.won > 0.9
    assert p.ci_low < p.mean < p.ci_high


def test_paired_refusals_and_alignment() -> None:
    with pytest.raises(ValueError, match=r"better='up' is invalid: allowed one of \['higher', "
                                         r"'lower'\]"):
        paired.paired_difference(ENTRY, REF, "up")
    with pytest.raises(ValueError, match="1-D of one non-zero length"):
        paired.paired_difference([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="finite"):
        paired.paired_difference([1.0, np.nan], [1.0, 2.0])
    a, b = paired.align({7: 3.0}, {5: 1.0, 6: 2.0})  # one exact episode stands for every seed
    assert a.tolist() == [3.0, 3.0] and b.tolist() == [1.0, 2.0]
    with pytest.raises(ValueError, match="different seeds"):
        paired.align({1: 1.0, 2: 1.0}, {1: 1.0, 3: 1.0})


# -- survival ----------------------------------------------------------------------------------
def test_survival_counts_never_enclosed_as_the_episode_length() -> None:
    cfg = HuntingConfig(max_cycles=250, dt=0.1)
    assert survival_time({"enclosed": False, "time_to_enclose": float("nan")}, cfg) == 25.0
    assert survival_time({"enclosed": True, "time_to_enclose": 12.5}, cfg) == 12.5
    # a run whose episodes are too short to enclose anything: every survival is the length
    out = run_benchmark("easy", predators=["deviated"], episodes=3, max_cycles=20)
    rows = [r for r in out["predators"] if r["cell"] == "random"]
    assert rows and all(r["enclosure_rate"] == 0.0 and r["survival_mean"] == 2.0 for r in rows)
    assert all(e["survival"] == 2.0 for e in out["episodes"])


# -- entries -----------------------------------------------------------------------------------
class MyCollisionCourse:
    """A user's predictor: the collision-course controller behind a class of one's own."""

    def __init__(self) -> None:
        self.inner = CollisionCourse()

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.inner.predict(observation, state, episode_start, deterministic)


def test_a_user_predictor_runs_through_the_suite() -> None:
    """An object with predict() meets the same opponents on the same seeds as the built-in
    entries: the collision-course controller from observations reproduces the built-in one
    episode for episode, and the paired comparison against the reference is there."""
    out = run_benchmark("easy", predators=[MyCollisionCourse(), "collision_course"], **TINY)
    mine = {(r["cell"], r["prey"], r["seed"]): r["survival"] for r in out["episodes"]
            if r["predator"] == "MyCollisionCourse"}
    theirs = {(r["cell"], r["prey"], r["seed"]): r["survival"] for r in out["episodes"]
              if r["predator"] == "collision_course"}
    assert mine and mine == theirs
    assert {r["prey"] for r in out["predators"] if r["predator"] == "MyCollisionCourse"} == \
        set(suites.TIERS["easy"].cells[0].prey)
    assert out["settings"]["predators"][0] == "deviated"  # the reference, added
    assert not out["prey"]  # predators only: the predator table
    row = next(r for r in out["predators"] if r["predator"] == "MyCollisionCourse")
    assert row["reference"] == "deviated" and row["won"] + row["tied"] + row["lost"] == \
        pytest.approx(1.0)
    board = {e["predator"]: e for e in out["leaderboard"]["predator"]}
    assert board["MyCollisionCourse"]["command"] is None  # an object has no command line


def test_a_registered_name_runs_by_name() -> None:
    suites.register_entry("predator", "mine-cc", MyCollisionCourse(), about="test")
    try:
        with pytest.raises(ValueError, match="'mine-cc' exists"):
            suites.register_entry("predator", "mine-cc", MyCollisionCourse())
        out = run_benchmark("easy", predators=["mine-cc"], **TINY)
        assert {r["predator"] for r in out["predators"]} == {"deviated", "mine-cc"}
    finally:
        suites.unregister_entry("predator", "mine-cc")
    with pytest.raises(ValueError, match="'deviated' is built in"):
        suites.unregister_entry("predator", "deviated")


def test_a_missing_optional_entry_is_skipped_with_a_note(monkeypatch) -> None:
    missing = suites.Entry("interception", "prey", "scripted", optional=True,
                           factory="hunting_env.baselines.no_such_module:make")
    monkeypatch.setitem(suites.PREY_ENTRIES, "interception", missing)
    with pytest.raises(suites.EntryUnavailable, match="no_such_module is not in this"):
        missing.make(HuntingConfig())
    out = run_benchmark("medium", predators=["deviated"], episodes=1, max_cycles=10)
    assert "skipped prey 'interception': hunting_env.baselines.no_such_module is not in this " \
           "installation yet (an optional entry)" in out["notes"]
    assert {r["prey"] for r in out["predators"]} == {"jink", "gap", "breakout"}
    # a factory entry that is there runs, made afresh per cell from the cell's config
    seen = []

    def make(cfg: HuntingConfig) -> str:
        seen.append(cfg.n_robots)
        return "breakout"

    monkeypatch.setitem(suites.PREY_ENTRIES, "interception",
                        suites.Entry("interception", "prey", "scripted", factory=make,
                                     optional=True))
    out = run_benchmark("expert", predators=["deviated"], episodes=1, max_cycles=10)
    assert sorted(set(seen)) == [3, 4] and not any("interception" in n for n in out["notes"])
    assert "interception" in {r["prey"] for r in out["predators"]}


def test_bad_names_are_refused_naming_what_is_allowed() -> None:
    with pytest.raises(ValueError, match=r"tier 'impossible' is invalid: allowed one of "
                                         r"\['easy', 'medium', 'hard', 'expert', 'all'\]"):
        run_benchmark("impossible")
    with pytest.raises(ValueError, match=r"predator entry 'wolf' is invalid: allowed one of "
                                         r"\['deviated', 'deviated-paper', 'pure'"):
        run_benchmark("easy", predators=["wolf"])
    with pytest.raises(ValueError, match=r"prey entry 'fox' is invalid: allowed one of "
                                         r"\['straight'"):
        run_benchmark("easy", prey=["fox"])
    with pytest.raises(ValueError, match=r"prey entry 'nope' is invalid"):
        run_benchmark("easy", predators=["pure"], reference_prey="nope")
    with pytest.raises(ValueError, match="'deviated' is a registered entry's name"):
        run_benchmark("easy", predators=[f"deviated={ROOT / 'no.zip'}"])
    with pytest.raises(ValueError, match=r"held-out seeds 7000-7299"):
        run_benchmark("easy", predators=["pure"], episodes=301, held_out=True)
    with pytest.raises(ValueError, match=r"confidence=1.5 is invalid: allowed a number in "
                                         r"\(0, 1\)"):
        run_benchmark("easy", confidence=1.5)
    with pytest.raises(TypeError, match="held_out=1 is invalid"):
        run_benchmark("easy", held_out=1)


# -- the command -------------------------------------------------------------------------------
def test_the_cli_writes_its_files(tmp_path: Path, capsys) -> None:
    out = tmp_path / "bench"
    rc = cli.main(["--tier", "easy", "--predator", "deviated", "pure", "--prey", "breakout",
                   "--episodes", "2", "--max-cycles", "30", "--held-out", "--out", str(out),
                   "--no-progress"])
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(report.OUTPUT_FILES)
    data = json.loads((out / "benchmark.json").read_text())
    assert data["settings"]["seeds"] == {"easy": "7000–7001"}
    assert data["settings"]["suite_digest"] == suites.suite_digest()
    with (out / "episodes.csv").open() as f:
        episodes = list(csv.DictReader(f))
    assert len(episodes) == len(data["episodes"]) == data["timing"]["episodes"]
    assert {e["seed"] for e in episodes if e["cell"] == "random"} == {"7000", "7001"}
    with (out / "predators.csv").open() as f:
        assert {r["predator"] for r in csv.DictReader(f)} == {"deviated", "pure"}
    with (out / "prey.csv").open() as f:
        assert {r["prey"] for r in csv.DictReader(f)} == {"breakout"}
    board = (out / "leaderboard.md").read_text()
    assert "`hunting-env benchmark --tier easy --predator pure --held-out`" in board
    assert "| tier | strongest scripted prey |" in board
    printed = capsys.readouterr().out
    assert "| pure | scripted |" in printed and "results in" in printed
    # the leaderboard re-rendered from the JSON is the one the run wrote
    assert cli.main(["--render", str(out / "benchmark.json")]) == 0
    assert report.leaderboard_markdown(data) in capsys.readouterr().out
    assert report.leaderboard_markdown(data) in board


def test_the_cli_refuses_in_one_line(tmp_path: Path, capsys) -> None:
    assert cli.main(["--tier", "nightmare", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "tier 'nightmare' is invalid: allowed one of" in err
    from hunting_env import cli as top

    assert top.main(["benchmark", "--list"]) == 0
    assert suites.suite_digest() in capsys.readouterr().out


def test_worker_processes_give_the_same_results() -> None:
    kw = {"predators": ["deviated", "pure"], "prey": ["gap", "random"], "episodes": 2,
          "max_cycles": 25}
    one = run_benchmark("easy", jobs=1, **kw)
    two = run_benchmark("easy", jobs=2, **kw)
    assert len(one["episodes"]) > 0
    for part in ("episodes", "predators", "prey", "leaderboard", "headroom"):
        np.testing.assert_equal(one[part], two[part])  # NaN equals NaN here
    import sys

    if "torch" in sys.modules:  # loaded by an earlier test: forked workers could hang on it
        assert two["timing"]["jobs"] == 1 and any("ran in one process" in n
                                                  for n in two["notes"])
    else:
        assert two["timing"]["jobs"] == 2
    with pytest.raises(ValueError, match="jobs=0 is invalid"):
        run_benchmark("easy", jobs=0, **kw)


def test_headroom_finds_the_strongest_prey_and_the_separations() -> None:
    """Made-up combinations: prey Y is the strongest (its best predator, B, encloses it 3/10
    pooled over two cells; C, 5/5 in only one of them, is not compared); A and B are separated
    on cell c1 × X, A and C on c2 × Y (disjoint intervals)."""
    from types import SimpleNamespace

    from hunting_env.baselines.benchmark.run import Combo

    def combo(cell: str, p: str, q: str, hits: int, lo: float, hi: float) -> Combo:
        records = [{"cell": cell, "predator": p, "prey": q, "enclosed": i < hits}
                   for i in range(5)]
        summary = {"enclosure_rate": hits / 5, "enclosure_rate_ci_low": lo,
                   "enclosure_rate_ci_high": hi, "survival_mean": 10.0,
                   "survival_mean_ci_low": 5.0, "survival_mean_ci_high": 15.0}
        return Combo("t", cell, p, q, HuntingConfig(), False, records, summary)

    combos = {("t", c, p, q): combo(c, p, q, h, lo, hi) for c, p, q, h, lo, hi in (
        ("c1", "A", "X", 5, 0.6, 1.0), ("c1", "B", "X", 0, 0.0, 0.4),
        ("c1", "A", "Y", 1, 0.0, 0.6), ("c1", "B", "Y", 2, 0.1, 0.8),
        ("c2", "A", "Y", 0, 0.0, 0.4), ("c2", "B", "Y", 1, 0.0, 0.6),
        ("c2", "L", "Y", 5, 0.6, 1.0),  # L is learned: not counted
        ("c2", "C", "Y", 5, 0.6, 1.0))}  # C meets Y in one of its two cells: not compared
    kinds = {("predator", "A"): "scripted", ("predator", "B"): "scripted",
             ("predator", "L"): "learned", ("predator", "C"): "scripted",
             ("prey", "X"): "scripted", ("prey", "Y"): "scripted"}
    plan = SimpleNamespace(tiers=[SimpleNamespace(name="t")], confidence=0.95)
    h = report.headroom(combos, kinds, plan)["t"]
    st = h["strongest"]
    assert (st["prey"], st["best_predator"], st["episodes"]) == ("Y", "B", 10)
    assert st["enclosure_rate"] == 0.3 and st["ci_low"] < 0.3 < st["ci_high"]
    assert st["cells"] == ["c1", "c2"]
    assert sorted((x["cell"], x["prey"], x["a"], x["b"]) for x in h["separated"]) == [
        ("c1", "X", "A", "B"), ("c2", "Y", "A", "C")]


def test_a_registered_controller_runs_its_own_predictor() -> None:
    """``encircle`` (a registered controller factory) runs SlotEncirclement, not the config's
    compiled controller: its episodes are those of ``robot_policy=make_strong_predator(cfg)``
    on the same seeds (and differ from ``deviated``'s)."""
    from hunting_env.baselines.evaluate import run_episodes
    from hunting_env.baselines.strong_predators import make_strong_predator

    out = run_benchmark("medium", predators=["encircle", "deviated"], prey=None, episodes=3,
                        max_cycles=250)
    cell = suites.TIERS["medium"].cell("random-fast")
    cfg = cell.config(max_cycles=250).replace(prey="breakout")
    ref = run_episodes(cfg, 3, suites.TIERS["medium"].seed_base,
                       robot_policy=make_strong_predator(cfg))
    rows = {r["predator"]: r for r in out["predators"]
            if r["cell"] == "random-fast" and r["prey"] == "breakout"}
    assert rows["encircle"]["enclosure_rate"] == np.mean([r["enclosed"] for r in ref.records])
    assert rows["encircle"]["survival_mean"] == pytest.approx(
        np.mean([survival_time(r, cfg) for r in ref.records]))
    summary = {(r["predator"], r["cell"], r["prey"]): (r["enclosure_rate"], r["survival_mean"])
               for r in out["predators"]}
    assert any(v != summary[("deviated", c, q)] for (p, c, q), v in summary.items()
               if p == "encircle")
