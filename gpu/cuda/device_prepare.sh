#!/usr/bin/env bash
# Stage what gpu/cuda/device_check.sh needs on a GPU machine that reaches no network and has no
# ../shared: run HERE (the development machine) before the device call, then carry build/device.
#   build/device/scenes/   teapot, bunny, dragon_res2 (.npy) from the shared scenes: the smoke
#                          run, the sanitizers, the CUDA tests (PLOC_SHARED_SCENES) and the benchmark
#   build/device/builtin/  every built-in scene at its default size, as .npy (the GPU machine has
#                          neither pyvista nor trimesh, which make airplane, ant, nut and room)
#   build/device/wheels/   Python wheels for what the device image may lack, built for its python
#                          (3.12, PLOC_DEVICE_PYTHON_VERSION): the CUDA steps need none (numpy,
#                          pytest, pytest-xdist, nanobind, cmake and ninja are in it;
#                          PLOC_DEVICE_WHEELS="name==version ..." adds some), the gl step moderngl
#                          and glcontext
#   build/device/deb/      glvnd's EGL loaders, for the gl step where the image lacks libEGL.so.1
# The last two and sponza_dabrovic are gpu/gl/device_prepare.sh's, run at the end. About 14 MiB,
# well inside the 64 MiB a device call may carry (8 paths at most: this is one).
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${PY:-.venv/bin/python}
rm -rf build/device && mkdir -p build/device/scenes build/device/builtin build/device/wheels
scenes=$($PY -c "from ploc.reference.tools.scenes import shared_scenes_dir; print(shared_scenes_dir() or '')")
[ -n "$scenes" ] || { echo "no shared scenes folder (../shared/scenes or \$PLOC_SHARED_SCENES)" >&2; exit 1; }
for s in teapot bunny dragon_res2; do cp "$scenes/$s.npy" build/device/scenes/; done
$PY - <<'PY'
import numpy as np
from ploc.reference import load_scene
from ploc.reference.tools.scenes.builtin import builtin_names

for name in builtin_names():
    scene = load_scene(f"builtin:{name}")
    np.save(f"build/device/builtin/{name}.npy", np.ascontiguousarray(scene.primitives))
    print(f"builtin:{name}: {len(scene)} {scene.kind}")
PY
for wheel in ${PLOC_DEVICE_WHEELS:-}; do
  $PY -m pip download -q --no-deps --only-binary=:all: --python-version "${PLOC_DEVICE_PYTHON_VERSION:-3.12}" --implementation cp \
    --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
    -d build/device/wheels "$wheel"
done
PY=$PY bash gpu/gl/device_prepare.sh
du -sh build/device
