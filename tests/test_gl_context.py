"""The GL execution's context and shaders: what a machine without GL 4.3 is told, the X11
backend, and the limits core GL 4.3 guarantees (no extensions, 32 KB of shared memory, 8 storage
blocks per shader).

The failure cases are real, not mocked: a child process is started with an EGL vendor list that
names no driver, or with Mesa told to offer only OpenGL 3.3.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ploc.gpu.gl import programs
from ploc.gpu.gl.context import describe, get_context, unavailable
from ploc.gpu.gl.iterations import SHARED_RADII
from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.spec.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
PROBE = "from ploc.gpu.gl.context import unavailable; print(unavailable())"


def child(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT,
                          env={**os.environ, **env})


def test_a_gl_43_context_exists_here():
    assert unavailable() is None
    assert describe(get_context())["gl"] >= 430


def test_no_egl_driver_is_named():
    out = child(PROBE, __EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent/vendor.json").stdout
    assert "no OpenGL context through EGL" in out and "libegl-mesa0" in out and "libgl1-mesa-dri" in out


MESA_EGL = [p for p in ("/usr/share/glvnd/egl_vendor.d/50_mesa.json", "/etc/glvnd/egl_vendor.d/50_mesa.json")
            if Path(p).exists()]


def test_an_old_gl_version_is_named():
    if not MESA_EGL:  # a GPU machine's vendor driver ignores Mesa's version override
        pytest.skip("Mesa's EGL vendor file (libegl-mesa0, in .ci/apt-packages.txt) is not installed")
    out = child(PROBE, __EGL_VENDOR_LIBRARY_FILENAMES=MESA_EGL[0], MESA_GL_VERSION_OVERRIDE="3.3",
                MESA_GLSL_VERSION_OVERRIDE="330").stdout
    assert "needs OpenGL 4.3" in out and "offers OpenGL 3.3" in out


def test_the_cli_reports_an_unavailable_gl_as_an_error():
    out = subprocess.run([sys.executable, "-m", "ploc.reference.cli.main", "build", "builtin:teaching", "--impl", "gl"],
                         capture_output=True, text=True, timeout=120, cwd=ROOT,
                         env={**os.environ, "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/vendor.json"})
    assert out.returncode == 2 and "no OpenGL context through EGL" in out.stderr + out.stdout


def test_unknown_backend_is_refused():
    from ploc.gpu.gl.context import backend_from_env

    with pytest.raises(ConfigError, match="PLOC_GL_BACKEND must be one of egl, x11"):
        backend_from_env("wayland")


def test_ploc_build_impl_gl_gives_the_reference_digest():
    out = subprocess.run([sys.executable, "-m", "ploc.reference.cli.main", "build", "builtin:city", "--impl", "gl",
                          "--leaves", "adaptive", "--json"], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["impl"] == "gl" and report["valid"]
    expected = build(load_scene("builtin:city"), Config(leaves="adaptive"), impl="vectorized").digest
    assert report["digest"] == expected


def test_x11_backend_on_a_virtual_display():
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        pytest.skip("Xvfb not installed (the xvfb Debian package, in .ci/apt-packages.txt)")
    read, write = os.pipe()
    server = subprocess.Popen([xvfb, "-displayfd", str(write), "-nolisten", "tcp", "-screen", "0", "64x64x24"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    try:
        with os.fdopen(read) as f:
            display = f.readline().strip()
        assert display, "Xvfb did not report its display"
        code = ("from ploc.reference import build, load_scene, Config; from ploc.gpu.gl.context import get_context, describe;"
                "r = build(load_scene('builtin:teaching'), Config(leaves='adaptive'), impl='gl');"
                "print(r.digest, describe(get_context())['gl'])")
        out = child(code, PLOC_GL_BACKEND="x11", DISPLAY=f":{display}")
        assert out.returncode == 0, out.stderr
        digest, version = out.stdout.split()
        assert int(version) >= 430
        assert digest == build(load_scene("builtin:teaching"), Config(leaves="adaptive"), impl="sequential").digest
    finally:
        server.terminate()
        server.wait(timeout=30)


# Shaders --------------------------------------------------------------------------------------

def variants():
    """Every (shader, defines) the GL build compiles."""
    names = sorted(p.name for p in programs.SHADERS.glob("*.comp"))
    with_variants = ("nearest_neighbours.comp", "radix_scatter.comp", "compaction.comp")
    out = [(name, ()) for name in names if name not in with_variants]
    out += [("nearest_neighbours.comp", (("WINDOW_CAPACITY", 256 + 2 * r),)) for r in SHARED_RADII]
    out += [("nearest_neighbours.comp", (("WINDOW_IN_BUFFER", 1),)),
            ("radix_scatter.comp", ()), ("radix_scatter.comp", (("HIGH_WORDS", 1),)),
            ("compaction.comp", ()), ("compaction.comp", (("RECORD", 1),))]
    return out


SIZES = {"float": 4, "int": 4, "uint": 4, "uvec2": 8}


def active_lines(text: str) -> str:
    """The text the GLSL preprocessor keeps: #ifdef / #ifndef / #else / #endif resolved."""
    defined, keep, out = set(), [True], []
    for line in text.splitlines():
        word = line.split()
        if word[:1] == ["#ifdef"] or word[:1] == ["#ifndef"]:
            keep.append(keep[-1] and ((word[1] in defined) == (word[0] == "#ifdef")))
        elif word[:1] == ["#else"]:
            keep[-1] = not keep[-1] and keep[-2]
        elif word[:1] == ["#endif"]:
            keep.pop()
        elif keep[-1]:
            if word[:1] == ["#define"]:
                defined.add(word[1])
            out.append(line)
    return "\n".join(out)


def shared_bytes(text: str) -> int:
    """Bytes of the `shared` declarations, with the shader's #defines evaluated."""
    text = active_lines(text)
    macros = dict(re.findall(r"^#define\s+(\w+)\s+(.+?)\s*(?://.*)?$", text, re.M))

    def value(expr: str) -> int:
        for _ in range(10):
            expr = re.sub(r"\b([A-Z_][A-Z0-9_]*)\b", lambda m: f"({macros[m.group(1)]})", expr)
        return int(eval(re.sub(r"(\d+)u\b", r"\1", expr)))  # the shader's own integer constants

    total = 0
    for kind, _, dims in re.findall(r"^shared\s+(\w+)\s+(\w+)((?:\[[^\]]+\])*)\s*;", text, re.M):
        assert kind in SIZES, f"shared {kind}: only scalar and uvec2 types are budgeted (vec3 padding varies)"
        count = 1
        for dim in re.findall(r"\[([^\]]+)\]", dims):
            count *= value(dim)
        total += SIZES[kind] * count
    return total


@pytest.mark.parametrize("name, defines", variants())
def test_every_shader_compiles_within_core_gl_43_limits(name, defines):
    text = programs.source(name, defines)
    assert "#extension" not in text, "core GL 4.3 only: extensions must sit behind a check"
    assert not re.search(r"\bsubgroup[A-Z]\w*\(|gl_Subgroup|ARB\(", text), "no subgroup operations"
    assert shared_bytes(text) <= 32 * 1024, f"{name} declares {shared_bytes(text)} bytes of shared memory"
    blocks = set(re.findall(r"layout\(std430, binding = (\d+)\)", text))
    assert len(blocks) <= 8 and all(int(b) < 8 for b in blocks), "GL 4.3 guarantees 8 storage blocks per shader"
    ctx = get_context()
    with ctx:
        ctx.compute_shader(text).release()  # llvmpipe's shared memory limit is exactly GL's 32 KB


def test_the_driver_keeps_subnormal_floats():
    """Bit exactness on tiny coordinates needs them (llvmpipe keeps them; a driver that flushes
    them fails here, and tests/test_gl.py::test_subnormal_frame_coordinates shows the effect)."""
    from ploc.gpu.gl.context import denormals_preserved

    assert denormals_preserved(get_context())


def test_context_survives_a_pyvista_render():
    """VTK's EGL render window terminates the EGL display it shares with our context; the next
    build must notice and make a new context instead of failing with 'cannot create buffer'."""
    from ploc.reference import Config, load_scene
    from ploc.reference import build
    from ploc.viz.pyvista3d import render_png

    scene = load_scene("builtin:teaching")
    first = build(scene, Config(), impl="gl")
    trace = build(scene, Config(), impl="vectorized", record=True).trace
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(2):
            render_png(trace, Path(tmp) / "scene.png")
            assert build(scene, Config(), impl="gl").digest == first.digest
