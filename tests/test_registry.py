"""The registry (``hunting_env.registry``): lazy entries, duplicates refused, clear errors."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from hunting_env.registry import Registry, resolve


def test_lazy_entry_is_imported_on_first_get_only() -> None:
    reg = Registry("thing")
    reg.register("ordered", "collections:OrderedDict", description="an ordered dict")
    entry = reg.entry("ordered")
    assert entry.target == "collections:OrderedDict"  # not imported yet
    from collections import OrderedDict
    assert reg.get("ordered") is OrderedDict
    assert entry.target is OrderedDict
    assert "ordered" in reg and "other" not in reg and 3 not in reg
    assert reg.names() == ("ordered",) and list(reg) == ["ordered"] and len(reg) == 1


def test_dotted_attribute_resolves() -> None:
    import os.path
    assert resolve("os:path.join") is os.path.join


def test_duplicate_names_are_refused() -> None:
    reg = Registry("prey")
    reg.register("zigzag", object())
    with pytest.raises(ValueError, match="'zigzag' is already registered"):
        reg.register("zigzag", object())


@pytest.mark.parametrize("name", ["", "9lives", "has space", "a:b", None, 3, "x" * 65])
def test_bad_names_are_refused(name: object) -> None:
    with pytest.raises(ValueError, match="name .* is invalid: allowed a string matching"):
        Registry("prey").register(name, object())  # type: ignore[arg-type]


@pytest.mark.parametrize("target", ["no_colon", "mod:", ":attr", "a b:c", None])
def test_bad_targets_are_refused(target: object) -> None:
    with pytest.raises(ValueError, match="is invalid"):
        Registry("prey").register("ok", target)


def test_unknown_name_lists_what_is_registered() -> None:
    reg = Registry("scenario")
    reg.register("random", object(), builtin=True)
    reg.register("mine", object())
    with pytest.raises(ValueError, match=r"scenario='nope' is invalid: allowed 'random', 'mine'"):
        reg.get("nope")
    with pytest.raises(ValueError, match="allowed none registered"):
        Registry("x").get("a")
    assert reg.builtin_names() == ("random",)


def test_missing_attribute_is_an_import_error_naming_the_entry() -> None:
    reg = Registry("prey")
    reg.register("ghost", "collections:NoSuchThing")
    with pytest.raises(ImportError, match="entry 'collections:NoSuchThing'"):
        reg.get("ghost")


def test_registry_is_a_leaf() -> None:
    """The registry imports only the standard library: any module may import it, no circle."""
    import ast

    import hunting_env.registry as mod
    tree = ast.parse(Path(mod.__file__).read_text(encoding="utf-8"))
    imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                for a in n.names}
    imported |= {n.module.split(".")[0] for n in ast.walk(tree)
                 if isinstance(n, ast.ImportFrom) and n.module and n.level == 0}
    relative = [n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level]
    assert not relative
    assert imported <= set(sys.stdlib_module_names) | {"__future__"}, imported
