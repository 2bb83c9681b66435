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


def test_every_subpackage_is_listed() -> None:
    """setuptools installs only the packages listed: a new subpackage left out of the list
    would import from a checkout and be missing from every installed copy."""
    packages = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "packages"]
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for p in (ROOT / "hunting_env").rglob("__init__.py")
             if "__pycache__" not in p.parts}
    assert found <= set(packages), sorted(found - set(packages))


def test_no_code_imports_the_old_top_level_names() -> None:
    old = re.compile(r"^\s*(from|import)\s+(baselines|train)\b", re.M)
    offenders = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*.py")
                 if not any(part.startswith(".") for part in p.relative_to(ROOT).parts)
                 and old.search(p.read_text(encoding="utf-8"))]
    assert offenders == []


def test_the_shipped_policies_are_package_data() -> None:
    import hunting_env.baselines as baselines

    folder = Path(baselines.__file__).parent / "policies"
    shipped = sorted(p.name for p in folder.iterdir() if p.is_file())
    # code-free files only
    assert shipped == ["predators_residual.npz", "predators_shielded.npz", "prey_ppo.npz"]


# -- the shipped policies by name (hunting_env.policies) ------------------------------------------
def test_shipped_policies_by_name() -> None:
    from hunting_env import policies

    assert policies.list() == ["predators_residual", "predators_shielded", "prey_ppo"]
    assert policies.list("prey") == ["prey_ppo"]
    assert policies.path("residual", "robot") == policies.path("predators_residual")
    assert policies.path("ppo", "prey").name == "prey_ppo.npz"
    with pytest.raises(ValueError, match="shipped robot policy 'ppo'"):
        policies.path("ppo", "robot")  # no longer shipped (it touches obstacles)
    assert policies.path("residual", "robot").is_file()
    with pytest.raises(ValueError,
                       match=r"'wolf' is invalid: allowed one of \['predators_residual'"):
        policies.path("wolf")
    with pytest.raises(ValueError, match="shipped prey policy 'residual'"):
        policies.path("residual", "prey")  # a predator, not a prey


def test_shipped_policies_by_name_in_the_clis(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    from hunting_env.baselines import evaluate as ev
    from hunting_env.train import predators, prey, selfplay

    from hunting_env import policies

    report = ev.evaluate(predators=["residual", "deviated"], prey=["ppo"], scenarios=["paper"],
                         episodes=1, max_cycles=5, out=None)
    assert [(r["predator"], r["prey"]) for r in report["results"]] == [("residual", "ppo"),
                                                                     ("deviated", "ppo")]
    assert prey.PreyArgs(predators="residual").predators == str(policies.path("residual",
                                                                               "robot"))
    assert predators.PredatorArgs(prey="ppo").prey == str(policies.path("prey_ppo"))
    assert predators.PredatorArgs(init="residual", robot_action="residual").init == str(
        policies.path("predators_residual"))
    assert selfplay.SelfPlayArgs(prey_start="ppo").prey_start == str(policies.path("prey_ppo"))


def test_a_built_wheel_holds_the_policies_and_the_one_version(tmp_path: Path) -> None:
    """What pip installs: the shipped policies, hunting_env/policies/ and the views' package
    hunting_env/envs/ (with hunting_env/_aliases.py, the old import paths' hook) are in the
    wheel, and its version is hunting_env.__version__, which is CHANGELOG.md's latest."""
    import shutil
    import subprocess
    import sys
    import zipfile

    import hunting_env

    latest = re.search(r"^## .*?(\d+\.\d+\.\d+)", (ROOT / "CHANGELOG.md").read_text(), re.M)
    assert latest and hunting_env.__version__ == latest.group(1)
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "version" not in project and project["dynamic"] == ["version"]  # one source
    src = tmp_path / "src"  # a copy: building in the checkout would leave build/ there
    skip = shutil.ignore_patterns("__pycache__", "*.egg-info", "build")
    for part in ("hunting_env", "baselines", "train"):
        shutil.copytree(ROOT / part, src / part, ignore=skip)
    for part in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / part, src / part)
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps",
                    "--no-build-isolation", "-q", "-w", str(tmp_path / "dist")], check=True,
                   capture_output=True, timeout=300)
    (wheel,) = (tmp_path / "dist").glob("hunting_env-*.whl")
    assert wheel.name.startswith(f"hunting_env-{hunting_env.__version__}-")
    names = zipfile.ZipFile(wheel).namelist()
    for full in ("predators_residual", "predators_shielded", "prey_ppo"):
        assert f"hunting_env/baselines/policies/{full}.npz" in names
    assert not [n for n in names if n.endswith(".zip")]  # no file that can carry code
    for module in ("policies/sb3_npz", "policies/allowlist", "policies/convert"):
        assert f"hunting_env/{module}.py" in names
    for module in ("policies/__init__", "policies/safe_load", "policies/mlp", "envs/batch",
                   "envs/pettingzoo", "envs/sb3", "_aliases"):
        assert f"hunting_env/{module}.py" in names, module
    assert "hunting_env/render/_font_dejavu.npz" in names  # the renderer's glyph atlas

