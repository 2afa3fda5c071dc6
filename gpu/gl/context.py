"""The headless OpenGL context every GL build runs on, created once per process.

`moderngl.create_standalone_context` with EGL by default: on a machine without a GPU that is Mesa's
llvmpipe (a CPU driver, GL 4.5), where there is a GPU the vendor's EGL driver (glvnd picks it from
its vendor files, e.g. NVIDIA's 10_nvidia.json; `__EGL_VENDOR_LIBRARY_FILENAMES` forces one, and
`GLCONTEXT_DEVICE_INDEX` picks the EGL device on a machine with several). `PLOC_GL_BACKEND=x11`
(or `backend="x11"`) uses GLX on $DISPLAY instead. PLOC needs compute shaders, so anything below
OpenGL 4.3 is refused with a message naming what was found and what to install.
"""

from __future__ import annotations

import os
import threading

from ploc.reference.spec.errors import ConfigError

BACKENDS = ("egl", "x11")
REQUIRED = 430
DEBIAN_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri (Mesa llvmpipe), or a vendor GL driver"

_lock = threading.Lock()
_contexts: dict[str, object] = {}
_failures: dict[str, str] = {}


class GlUnavailable(RuntimeError):
    """No OpenGL 4.3 context could be made; the message says what is missing."""


def backend_from_env(backend: str | None = None) -> str:
    name = (backend or os.environ.get("PLOC_GL_BACKEND") or "egl").strip().lower()
    if name not in BACKENDS:
        raise ConfigError(f"PLOC_GL_BACKEND must be one of {', '.join(BACKENDS)}, got {name!r}")
    return name


def _create(backend: str):
    try:
        import moderngl
    except ImportError as e:
        raise GlUnavailable(f"the moderngl package is not installed ({e}); pip install '.[gl]'") from e
    try:
        # No `require` here: drivers hand out their highest core version, and we want to name it.
        # glcontext names only "egl"; its default backend on Linux is X11 (GLX).
        ctx = moderngl.create_standalone_context(backend="egl") if backend == "egl" \
            else moderngl.create_standalone_context()
    except Exception as e:  # glcontext raises plain Exceptions naming the library or call that failed
        if backend == "egl":
            raise GlUnavailable(f"no OpenGL context through EGL (libEGL.so.1 with a vendor library such as Mesa's "
                                f"libEGL_mesa.so.0): {e}. On Debian install {DEBIAN_PACKAGES}") from e
        raise GlUnavailable(f"no OpenGL context through GLX on DISPLAY={os.environ.get('DISPLAY', '<unset>')}: {e}. "
                            f"Start an X server (e.g. xvfb-run), or use the default PLOC_GL_BACKEND=egl") from e
    if ctx.version_code < REQUIRED:
        found = f"OpenGL {ctx.version_code // 100}.{ctx.version_code % 100 // 10} ({ctx.info['GL_RENDERER']}, " \
                f"{ctx.info['GL_VERSION']})"
        ctx.release()
        raise GlUnavailable(f"PLOC's GL build needs OpenGL 4.3 compute shaders; the {backend} driver offers {found}. "
                            f"Install {DEBIAN_PACKAGES} with OpenGL 4.3 or newer")
    return ctx


def _alive(ctx) -> bool:
    """Whether `ctx` can still allocate: a 4-byte buffer, made and released (microseconds)."""
    try:
        with ctx:
            ctx.buffer(reserve=4).release()
        return True
    except Exception:
        return False


def get_context(backend: str | None = None):
    """The process's context for `backend` (made current); raises GlUnavailable with the reason."""
    name = backend_from_env(backend)
    with _lock:
        if name in _failures:
            raise GlUnavailable(_failures[name])
        if name in _contexts and not _alive(_contexts[name]):
            # Another library in this process tore our context down: VTK's EGL render window
            # (pyvista offscreen) calls eglTerminate on the display it shares with us. Make a new one.
            del _contexts[name]
        if name not in _contexts:
            try:
                _contexts[name] = _create(name)
            except GlUnavailable as e:
                _failures[name] = str(e)
                raise
        return _contexts[name]


def unavailable() -> str | None:
    """The registry's probe: None when a GL 4.3 context can be made here, else why not."""
    try:
        get_context()
    except (GlUnavailable, ConfigError) as e:
        return str(e)
    return None


def describe(ctx) -> dict:
    """What the benchmark and device reports print about the driver."""
    return {"renderer": ctx.info["GL_RENDERER"], "version": ctx.info["GL_VERSION"],
            "vendor": ctx.info["GL_VENDOR"], "gl": ctx.version_code}


_DENORMAL_PROBE = """
#version 430
layout(local_size_x = 1) in;
layout(std430, binding = 0) buffer Probe { float v[]; };
void main() {
    precise float twice = v[0] * 2.0;       // subnormal * 2: subnormal, unless flushed
    precise float sum = v[0] + v[1];        // two subnormals
    precise float product = v[2] * v[3];    // two normals whose product is subnormal
    v[4] = twice; v[5] = sum; v[6] = product;
}
"""


def denormals_preserved(ctx) -> bool:
    """Whether the driver keeps subnormal float32 values in compute shaders (GL allows flushing
    them to zero; PLOC's formulas then diverge on tiny coordinates, see build.py)."""
    import numpy as np

    values = np.array([1e-40, 2e-40, 1e-20, 1e-20, 0, 0, 0], np.float32)
    with ctx:
        buf = ctx.buffer(values.tobytes())
        shader = ctx.compute_shader(_DENORMAL_PROBE)
        buf.bind_to_storage_buffer(0)
        shader.run(1)
        ctx.memory_barrier()
        got = np.frombuffer(buf.read(), np.float32)[4:]
        shader.release()
        buf.release()
    expected = np.array([values[0] * 2, values[0] + values[1], values[2] * values[3]], np.float32)
    return bool(np.array_equal(got.view(np.uint32), expected.view(np.uint32)))
