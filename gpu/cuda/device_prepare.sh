#!/usr/bin/env bash
# Stage what gpu/cuda/device_check.sh needs on a GPU machine that reaches no network and has no
# ../shared: run HERE (the development machine) before the device call, then carry build/device.
#   build/device/scenes/   teapot, bunny, dragon_res2 (.npy) from the shared scenes
#   build/device/builtin/  pyvista's bundled meshes behind builtin:airplane/ant/nut (the GPU
#                          machine has no pyvista; gpu/cuda/device_plugin.py serves these)
#   build/device/wheels/   trimesh (builtin:room uses it), pure Python
# About 11 MB, well inside the 64 MiB a device call may carry.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${PY:-.venv/bin/python}
rm -rf build/device && mkdir -p build/device/scenes build/device/builtin build/device/wheels
scenes=$($PY -c "from ploc.reference.tools.scenes import shared_scenes_dir; print(shared_scenes_dir() or '')")
[ -n "$scenes" ] || { echo "no shared scenes folder (../shared/scenes or \$PLOC_SHARED_SCENES)" >&2; exit 1; }
for s in teapot bunny dragon_res2; do cp "$scenes/$s.npy" build/device/scenes/; done
$PY - <<'PY'
import numpy as np
from ploc.reference.tools.scenes import builtin
for loader in ("load_airplane", "load_ant", "load_nut"):
    np.save(f"build/device/builtin/{loader}.npy", builtin._pyvista_mesh(loader))
PY
version=$($PY -c "import trimesh; print(trimesh.__version__)")
$PY -m pip download -q --no-deps --only-binary=:all: -d build/device/wheels "trimesh==$version"
du -sh build/device
