"""The house plan holds: the import layers of design.md and the one `ploc` namespace.

The contracts live in pyproject.toml ([tool.importlinter]); `lint-imports` (import-linter, a real
tool for exactly this) checks them on the import graph of the installed `ploc` packages, so a spec
module importing a tool, or a visualizer reaching into the scene loaders, fails `make test`.
`make contracts` prints the same report.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TOP_LEVEL = {"ploc.reference": "reference", "ploc.gpu": "gpu", "ploc.viz": "viz", "ploc.lessons": "lessons"}


def test_import_contracts_are_kept():
    lint = Path(sys.executable).with_name("lint-imports")
    result = subprocess.run([str(lint), "--config", str(ROOT / "pyproject.toml"), "--no-cache"], cwd=ROOT,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert "0 broken" in result.stdout, result.stdout[-2000:]


def test_the_wheel_maps_every_folder_under_ploc():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["scikit-build"]
    assert config["wheel"]["packages"] == {name.replace(".", "/"): folder for name, folder in TOP_LEVEL.items()}


@pytest.mark.slow
def test_a_built_wheel_installs_only_ploc_with_the_native_module(tmp_path):
    """`pip wheel .` runs the real package build (scikit-build-core, CMake): the wheel holds `ploc`
    and its metadata at the top and nothing else, the compiled native backend beside native.py, the
    shaders and the lessons; and installed into a fresh folder it builds a tree natively."""
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation",
                          "-w", str(tmp_path), "-q"], capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    (wheel,) = tmp_path.glob("ploc_lab-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    dist_info = next(n.split("/")[0] for n in names if n.split("/")[0].endswith(".dist-info"))
    assert {n.split("/")[0] for n in names} == {"ploc", dist_info}
    assert any(re.fullmatch(r"ploc/gpu/cuda/_ploc_native\..*\.so", n) for n in names), "no native module"
    assert "ploc/gpu/gl/shaders/nearest_neighbours.comp" in names
    assert "ploc/lessons/02_agglomerative_clustering/lesson.md" in names
    assert not any("/egui/" in n or "__pycache__" in n for n in names)
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    # -S: no site processing, so the project's own editable install (a .pth finder) stays out of
    # the way; the wheel's folder comes first, then the venv's packages for numpy and friends.
    code = ("import ploc.gpu.cuda.native as n, ploc.reference as r; assert n.__file__.startswith(%r), n.__file__;"
            "assert n.unavailable() is None, n.unavailable();"
            "print(r.build(r.load_scene('builtin:teaching'), impl='native').digest)") % str(site)
    packages = next(p for p in sys.path if p.endswith("site-packages"))
    env = {**os.environ, "PYTHONPATH": f"{site}{os.pathsep}{packages}"}
    env.pop("PLOC_CUDA_MODULES", None)
    built = subprocess.run([sys.executable, "-S", "-c", code], capture_output=True, text=True, timeout=300,
                           cwd=tmp_path, env=env)
    assert built.returncode == 0, built.stderr[-3000:]
    from ploc.reference import build, load_scene

    assert built.stdout.strip() == build(load_scene("builtin:teaching"), impl="vectorized").digest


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
