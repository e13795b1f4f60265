"""The dependency rules of ARCHITECTURE.md, checked on the installed packages' sources."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest


def _imported_modules(package: str) -> dict[str, set[str]]:
    root = Path(importlib.import_module(package).__file__).parent
    found: dict[str, set[str]] = {}
    for path in sorted(root.rglob("*.py")):
        names: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names.add(node.module.split(".")[0])
        found[str(path.relative_to(root.parent))] = names
    return found


@pytest.mark.parametrize(
    ("package", "forbidden"),
    [
        ("systems", {"jsbsim", "pymavlink", "jsbsim_bridge", "gcs", "matplotlib"}),
        ("gcs", {"jsbsim", "jsbsim_bridge"}),
        ("aircraft", {"jsbsim", "pymavlink", "jsbsim_bridge", "gcs"}),
    ],
)
def test_package_does_not_import(package, forbidden):
    offenders = {
        f: sorted(mods & forbidden)
        for f, mods in _imported_modules(package).items()
        if mods & forbidden
    }
    assert not offenders, f"layer rule broken: {offenders}"


def test_only_the_bridge_imports_jsbsim():
    for package in ("systems", "gcs", "aircraft"):
        for path, mods in _imported_modules(package).items():
            assert "jsbsim" not in mods, path


def test_the_checker_sees_imports():
    """The rule test would be vacuous if the scan found nothing: the bridge does import jsbsim."""
    mods = set().union(*_imported_modules("jsbsim_bridge").values())
    assert "jsbsim" in mods
    assert "systems" in mods
