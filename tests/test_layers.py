"""The house plan holds: the import layers of design.md and the one `ploc` namespace.

The contracts live in pyproject.toml ([tool.importlinter]); `lint-imports` (import-linter, a real
tool for exactly this) checks them on the import graph of the installed `ploc` packages, so a spec
module importing a tool, or a visualizer reaching into the scene loaders, fails `make test`.
`make contracts` prints the same report.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOP_LEVEL = {"ploc.reference": "reference", "ploc.gpu": "gpu", "ploc.viz": "viz", "ploc.lessons": "lessons"}


def test_import_contracts_are_kept():
    lint = Path(sys.executable).with_name("lint-imports")
    result = subprocess.run([str(lint), "--config", str(ROOT / "pyproject.toml"), "--no-cache"], cwd=ROOT,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert "0 broken" in result.stdout, result.stdout[-2000:]


def test_every_python_package_is_installed_under_ploc():
    """pyproject's explicit package list (setuptools maps each folder under `ploc`) names every folder
    with an __init__.py, so no subpackage is silently missing from a wheel."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert config["package-dir"] == TOP_LEVEL
    found = set()
    for package, folder in TOP_LEVEL.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            parts = init.parent.relative_to(ROOT / folder).parts
            if "egui" in parts or "target" in parts:
                continue
            found.add(".".join((package, *parts)))
    assert set(config["packages"]) == found
    assert all(p.startswith("ploc.") for p in config["packages"])


def test_the_spec_imports_no_tool_at_run_time():
    """Importing the whole specification loads no tool, execution, visualizer or lesson (the lazy
    facade in ploc/reference/__init__.py keeps it so; import-linter sees only static imports)."""
    code = ("import sys, pkgutil, importlib, ploc.reference.spec as s\n"
            "for m in pkgutil.iter_modules(s.__path__): importlib.import_module('ploc.reference.spec.' + m.name)\n"
            "bad = sorted(n for n in sys.modules if n.startswith(('ploc.reference.tools', 'ploc.reference.cli',"
            " 'ploc.gpu', 'ploc.viz', 'ploc.lessons', 'matplotlib', 'trimesh', 'pyvista')))\n"
            "print(bad)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd="/")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout
