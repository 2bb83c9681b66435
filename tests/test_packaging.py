"""Packaging: nothing installs under a top-level name another well-known package owns."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

ROOT = Path(__file__).resolve().parents[1]


def test_only_hunting_env_is_installed_at_top_level() -> None:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    packages = cfg["packages"]
    assert packages and all(p == "hunting_env" or p.startswith("hunting_env.") for p in packages)
    # baselines/ and train/ stay at the repository's top level, installed inside the package
    assert cfg["package-dir"] == {"hunting_env.baselines": "baselines",
                                  "hunting_env.train": "train"}


def test_no_code_imports_the_old_top_level_names() -> None:
    old = re.compile(r"^\s*(from|import)\s+(baselines|train)\b", re.M)
    offenders = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*.py")
                 if not any(part.startswith(".") for part in p.relative_to(ROOT).parts)
                 and old.search(p.read_text(encoding="utf-8"))]
    assert offenders == []


def test_the_shipped_policies_are_package_data() -> None:
    import hunting_env.baselines as baselines

    shipped = sorted(p.name for p in (Path(baselines.__file__).parent / "policies").glob("*.zip"))
    assert shipped == ["predators_ppo.zip", "predators_residual.zip", "prey_ppo.zip"]
