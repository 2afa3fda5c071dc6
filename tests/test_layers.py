"""The house plan holds: the import layers of docs/design.md and the one `ploc` namespace.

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


def _python_files_outside_packages() -> list[str]:
    """Python files of the four folders that no package holds (import-linter would not see them)."""
    outside = []
    for folder in TOP_LEVEL.values():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT)
            if any(part in ("target", "__pycache__", "build") or part.startswith(".") for part in rel.parts):
                continue
            parents = rel.parents[:-2]  # the folders between the top-level folder and the file
            if any(not (ROOT / p / "__init__.py").is_file() for p in parents):
                outside.append(str(rel))
    return outside


def test_every_python_file_is_inside_a_package_the_contracts_see():
    assert _python_files_outside_packages() == []


def _import_circles() -> list[list[str]]:
    """Strongly connected groups of modules in grimp's graph (imports inside functions included)."""
    import grimp

    graph = grimp.build_graph("ploc", cache_dir=None)
    imports = {m: sorted(graph.find_modules_directly_imported_by(m)) for m in graph.modules}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles = []
    for root in sorted(imports):
        if root in index:
            continue
        # Tarjan's algorithm without recursion: (module, position in its import list)
        work = [(root, 0)]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            module, i = work[-1]
            if i < len(imports[module]):
                work[-1] = (module, i + 1)
                other = imports[module][i]
                if other not in index:
                    index[other] = low[other] = len(index)
                    stack.append(other)
                    on_stack.add(other)
                    work.append((other, 0))
                elif other in on_stack:
                    low[module] = min(low[module], index[other])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[module])
            if low[module] == index[module]:
                group = []
                while True:
                    other = stack.pop()
                    on_stack.discard(other)
                    group.append(other)
                    if other == module:
                        break
                if len(group) > 1:
                    circles.append(sorted(group))
    return circles


def test_no_module_imports_itself_around_a_circle():
    assert _import_circles() == []


def test_the_layer_picture_is_drawn_from_the_import_graph():
    out = subprocess.run([sys.executable, str(ROOT / "docs" / "tools" / "layers.py"), "--check"],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr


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
    assert "ploc/lessons/lesson02_agglomerative_clustering/lesson.md" in names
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
            " 'ploc.reference.io', 'ploc.gpu', 'ploc.viz', 'ploc.lessons', 'matplotlib', 'trimesh', 'pyvista',"
            " 'zipfile', 'tempfile')))\n"
            "print(bad)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd="/")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout
