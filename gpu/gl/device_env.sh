# Sourced (bash, from the repository root) by gpu/gl/device_check.sh and by the gl step of
# gpu/cuda/device_check.sh: makes the GL build runnable on the bare, offline GPU machine from what
# gpu/gl/device_prepare.sh staged in build/device, and says why not where it cannot.
#   in:  PY, the python that will run the check
#   out: PYTHONPATH (the staged moderngl and glcontext, where PY lacks them), PLOC_GL_BACKEND=egl,
#        __EGL_VENDOR_LIBRARY_FILENAMES (NVIDIA's vendor file, so that glvnd cannot pick Mesa's
#        llvmpipe, also a valid EGL vendor), GL_SKIP: empty, or why the GL check cannot run there
GL_PREP=build/device
GL_SKIP=""

# glvnd's loaders, unpacked into / only where libEGL.so.1 is missing (the device image runs as root).
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL\.so\.1 '; then
  if ls "$GL_PREP"/deb/*.deb >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    for f in "$GL_PREP"/deb/*.deb; do dpkg -x "$f" /; done
    ldconfig
  fi
  ldconfig -p 2>/dev/null | grep -q 'libEGL\.so\.1 ' || GL_SKIP="no libEGL.so.1 and no glvnd loaders staged in $GL_PREP/deb"
fi

if ! "$PY" -c "import moderngl, glcontext" >/dev/null 2>&1 && ls "$GL_PREP"/wheels/moderngl-*.whl >/dev/null 2>&1; then
  gl_site=$(mktemp -d /tmp/ploc-gl-site.XXXXXX)
  "$PY" -m pip install -q --no-index --find-links "$GL_PREP/wheels" --no-compile --no-cache-dir \
    --target "$gl_site" moderngl glcontext >/dev/null 2>&1 \
    && export PYTHONPATH="$gl_site${PYTHONPATH:+:$PYTHONPATH}"
fi
if ! "$PY" -c "import moderngl, glcontext" >/dev/null 2>&1; then
  GL_SKIP=${GL_SKIP:-"no moderngl/glcontext for $("$PY" --version 2>&1) (none staged in $GL_PREP/wheels for it: gpu/gl/device_prepare.sh, PLOC_DEVICE_PYTHON_VERSION)"}
fi

export PLOC_GL_BACKEND=egl
for f in /usr/local/nvidia/share/glvnd/egl_vendor.d/*nvidia*.json /usr/share/glvnd/egl_vendor.d/*nvidia*.json \
         /etc/glvnd/egl_vendor.d/*nvidia*.json; do
  if [ -f "$f" ]; then export __EGL_VENDOR_LIBRARY_FILENAMES="$f"; break; fi
done
if [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ] && nvidia-smi -L 2>/dev/null | grep -q '^GPU'; then
  GL_SKIP=${GL_SKIP:-"no NVIDIA EGL vendor file (glvnd egl_vendor.d/*nvidia*.json): EGL would give Mesa's llvmpipe"}
fi
