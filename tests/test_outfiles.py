"""Output files never follow a symlink planted where they go (``hunting_env.outfiles``)."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np
import pytest

from hunting_env import outfiles


def _plant(folder: Path, names: list[str], tmp_path: Path) -> Path:
    """Symlinks ``folder/name -> victim`` for each name; returns the victim file."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    folder.mkdir(parents=True, exist_ok=True)
    for name in names:
        os.symlink(victim, folder / name)
    return victim


def test_replacing_replaces_a_planted_link_and_leaves_its_target(tmp_path: Path) -> None:
    victim = _plant(tmp_path / "out", ["a.json"], tmp_path)
    outfiles.write_text(tmp_path / "out" / "a.json", "{}")
    assert victim.read_text() == "precious"
    assert not (tmp_path / "out" / "a.json").is_symlink()
    assert (tmp_path / "out" / "a.json").read_text() == "{}"
    mode = stat.S_IMODE((tmp_path / "out" / "a.json").stat().st_mode)
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask  # as open(path, "w") would make it, not mkstemp's 0600


def test_a_failed_write_leaves_no_temporary_file(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError), outfiles.replacing(tmp_path / "x.csv") as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_evaluate_writes_through_no_planted_link(tmp_path: Path) -> None:
    from hunting_env.baselines import evaluate as ev

    out = tmp_path / "out"
    names = ["results.json", "results.csv", "episodes.csv"]
    victim = _plant(out, names, tmp_path)
    ev.evaluate(predators=["pure"], prey=["straight"], scenarios=["paper"], episodes=1,
                max_cycles=20, out=out, gif=False, plots=False)
    assert victim.read_text() == "precious"
    for name in names:
        assert (out / name).is_file() and not (out / name).is_symlink()
    assert sorted(p.name for p in out.iterdir()) == sorted(names)  # no temporary file left


def test_exported_policy_and_run_records_write_through_no_planted_link(tmp_path: Path) -> None:
    from hunting_env.train.runs import write_json

    from hunting_env.policies.mlp import MLPPolicy

    victim = _plant(tmp_path / "run", ["p.npz", "args.json"], tmp_path)
    MLPPolicy([np.ones((3, 2))], [np.zeros(2)], ["linear"], "robot", output="mean").save(
        tmp_path / "run" / "p.npz")
    write_json(tmp_path / "run" / "args.json", {"a": 1})
    assert victim.read_text() == "precious"
    assert MLPPolicy.load(tmp_path / "run" / "p.npz").obs_dim == 3
    assert not (tmp_path / "run" / "args.json").is_symlink()
