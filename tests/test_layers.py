"""The package table of DESIGN.md, enforced: no import runs back up the layers.

Every ``import`` in petriflow's own modules is read with :mod:`ast` (those inside
functions too: a lazy import is still a dependency), and each one from a petriflow package
to another must be allowed by :data:`MAY_IMPORT`.  A new package has to be entered here,
which is where its place in the architecture is decided.
"""

from __future__ import annotations

import ast
from pathlib import Path

import petriflow

ROOT = Path(petriflow.__file__).parent

BOTTOM = {"errors", "geometry", "messages"}
#: the notebook displays (``_repr_svg_`` and friends must be methods of the value types, so
#: ``Net``, ``Graph`` and ``Result`` import the presentation module lazily, on first display)
DISPLAY = "_display"
#: package -> the petriflow packages it may import (besides itself and BOTTOM)
MAY_IMPORT: dict[str, set[str]] = {
    "errors": set(),
    "geometry": set(),
    "messages": set(),
    "nets": set(),
    "graph": {"nets"},
    "compile": {"graph", "nets"},
    "check": {"nets"},
    "runtime": {"graph", "compile", "nets"},
    "nodes": {"graph"},
    "sim": set(),
    "robots": {"nodes", "sim", "graph"},
    "equiv": {"graph", "compile", "check", "nets"},
    "deploy": {"nets", "graph", "compile", "runtime"},
    "ros": {"graph"},
    "view": {"nets", "graph", "compile", "check", "runtime", "nodes", "sim", "robots", "equiv"},
    "cli": {"nets", "graph", "compile", "check", "runtime", "nodes", "sim", "robots", "equiv",
            "view", "deploy"},
    "_display": {"nets", "graph", "compile", "check"},
    "testing": {"nets", "graph", "compile", "check", "runtime"},
    "__init__": {"nets", "graph", "compile", "check", "runtime", "equiv"},
    "__main__": {"cli"},
}


def _package(path: Path) -> str:
    part = path.relative_to(ROOT).parts[0]
    return part.removesuffix(".py")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[0] == "petriflow" and len(parts) > 1:
                found.add(parts[1])
    return found


def test_every_package_is_in_the_table() -> None:
    packages = {_package(p) for p in ROOT.rglob("*.py")}
    assert packages <= set(MAY_IMPORT), f"add {sorted(packages - set(MAY_IMPORT))} to MAY_IMPORT"


def test_no_import_runs_back_up_the_layers() -> None:
    wrong = []
    for path in sorted(ROOT.rglob("*.py")):
        package = _package(path)
        allowed = MAY_IMPORT.get(package, set()) | BOTTOM | {package, DISPLAY}
        # a bare ``from petriflow import x`` names a package too: the names checked are
        # those of petriflow's modules only
        for target in _imports(path) - allowed:
            if (ROOT / target).is_dir() or (ROOT / f"{target}.py").exists():
                wrong.append(f"{path.relative_to(ROOT.parent)} imports petriflow.{target}")
    assert not wrong, "\n".join(wrong)


def test_the_bottom_modules_import_only_each_other() -> None:
    assert _imports(ROOT / "geometry.py") <= {"errors"}
    assert _imports(ROOT / "messages.py") <= {"errors", "geometry"}
    assert _imports(ROOT / "errors.py") == set()
