"""The ``hunting-env`` dispatcher and the missing-extra hints (``hunting_env.extras``)."""

from __future__ import annotations

import sys

import pytest

from hunting_env import extras
from hunting_env.cli import main


def _forget(monkeypatch, *prefixes: str) -> None:
    """Drop already-imported modules so that the next import really runs (and can fail)."""
    for name in [m for m in sys.modules
                 if any(m == p or m.startswith(p + ".") for p in prefixes)]:
        monkeypatch.delitem(sys.modules, name)


def _uninstall(monkeypatch, package: str) -> None:
    """As if ``package`` were not installed, even where other tests imported it already."""
    for name in [m for m in sys.modules if m.split(".")[0] == package]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, package, None)


def test_train_without_sb3_names_the_install_command(monkeypatch, capsys):
    _forget(monkeypatch, "hunting_env.train")
    _uninstall(monkeypatch, "stable_baselines3")
    assert main(["train", "prey", "--total-timesteps", "10"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("hunting-env train needs stable-baselines3 (the [train] extra)")
    assert 'pip install "hunting-env[train]"' in err
    assert "download.pytorch.org/whl/cpu" in err  # and how to keep torch CPU-only


def test_train_usage_needs_no_extra(monkeypatch, capsys):
    _forget(monkeypatch, "hunting_env.train")
    _uninstall(monkeypatch, "stable_baselines3")
    assert main(["train"]) == 0
    assert "prey" in capsys.readouterr().out


def test_an_unrelated_import_error_is_not_disguised(monkeypatch):
    def broken(argv):
        raise ModuleNotFoundError("No module named 'hunting_env.nope'", name="hunting_env.nope")

    import hunting_env.analysis.figures  # where COMMANDS["figures"] points

    monkeypatch.setattr(hunting_env.analysis.figures, "main", broken)
    with pytest.raises(ModuleNotFoundError, match="hunting_env.nope"):
        main(["figures"])


def test_unknown_command_and_help(capsys):
    assert main(["fly"]) == 2
    assert "unknown command 'fly'" in capsys.readouterr().err
    assert main([]) == 0 and "evaluate" in capsys.readouterr().out


def test_require_and_check_installed(monkeypatch):
    assert extras.require("math", "arithmetic").sqrt(4.0) == 2.0
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(extras.MissingExtraError, match=r'plotting needs matplotlib \(the '
                       r'\[render\] extra\): pip install "hunting-env\[render\]"'):
        extras.require("matplotlib", "plotting")
    with pytest.raises(ImportError, match="hunting-env"):
        extras.check_installed(["math", "matplotlib"], "plotting")
    extras.check_installed(["math", "json"], "nothing")


def test_require_does_not_hide_a_broken_installed_package(monkeypatch, tmp_path):
    (tmp_path / "brokenpkg").mkdir()
    (tmp_path / "brokenpkg" / "__init__.py").write_text("import no_such_module_xyz\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ModuleNotFoundError, match="no_such_module_xyz"):
        extras.require("brokenpkg", "something")


def test_hint():
    assert extras.hint(ValueError("x")) is None
    assert extras.hint(ModuleNotFoundError("no", name="somethingelse")) is None
    line = extras.hint(ModuleNotFoundError("no", name="imageio.v3"), "hunting-env evaluate")
    assert line == ('hunting-env evaluate needs imageio (the [render] extra): '
                    'pip install "hunting-env[render]"')
