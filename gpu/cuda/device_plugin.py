"""pytest plugin for GPU machines without pyvista (gpu/cuda/device_check.sh loads it with -p).

builtin:airplane, ant and nut are pyvista's bundled meshes; gpu/cuda/device_prepare.sh saves them
as .npy into build/device/builtin, and this plugin makes ploc.reference.tools.scenes.builtin read them from
there instead of importing pyvista. The arrays are the ones pyvista gives, so the scenes, and every
test on them, are unchanged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

FOLDER = Path(__file__).resolve().parents[2] / "build" / "device" / "builtin"


def pytest_configure(config):
    from ploc.reference.tools.scenes import builtin

    original = builtin._pyvista_mesh

    def from_folder(loader: str) -> np.ndarray:
        path = FOLDER / f"{loader}.npy"
        return np.load(path) if path.exists() else original(loader)

    builtin._pyvista_mesh = from_folder
