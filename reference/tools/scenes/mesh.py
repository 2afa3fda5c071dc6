"""Positions and triangle indices into the float32 (T, 3, 3) array a Scene takes, checked.

Every mesh reader ends here: indices in range, then each referenced position finite and within
float32, each problem named by the first primitive it reaches (the readers of text formats check
their numbers line by line before, so what reaches here from them is already finite).
"""

from __future__ import annotations

import numpy as np

from ploc.reference.io.limits import MAX_PRIMITIVES
from ploc.reference.spec.errors import SceneError
from ploc.reference.spec.scene import AXES, first_nonfinite


def fan(corners: np.ndarray) -> np.ndarray:
    """(k - 2, 3) triangles (a, b, c), (a, c, d), ... of one polygon's k corners, in order."""
    return np.stack([np.full(len(corners) - 2, corners[0]), corners[1:-1], corners[2:]], axis=1)


def gather(vertices: np.ndarray, faces: np.ndarray, source: str, what: str = "vertex index") -> np.ndarray:
    """float32 triangles vertices[faces]; SceneError naming the first bad index or value."""
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        raise SceneError(f"{source}: no triangles (empty, or points only)")
    MAX_PRIMITIVES.check(len(faces), source, "triangle count", SceneError)
    bad = (faces < 0) | (faces >= len(vertices))
    if bad.any():
        t, corner = np.unravel_index(int(np.argmax(bad.reshape(-1))), bad.shape)
        raise SceneError(f"{source}: primitive {t}: {what} {int(faces[t, corner])} is out of range "
                         f"({len(vertices)} vertices)")
    return to_float32(np.asarray(vertices)[faces], source)


def to_float32(triangles: np.ndarray, source: str) -> np.ndarray:
    """float32 triangles; a NaN, an infinity or a finite value beyond float32 names its primitive."""
    where = first_nonfinite(triangles)
    if where is not None:
        raise SceneError(f"{source}: {where}")
    if triangles.dtype == np.float32:
        return np.ascontiguousarray(triangles)
    with np.errstate(over="ignore"):
        result = triangles.astype(np.float32)
    overflow = np.isinf(result)
    if overflow.any():
        i, vertex, axis = np.unravel_index(int(np.argmax(overflow.reshape(-1))), overflow.shape)
        raise SceneError(f"{source}: primitive {i}, vertex {vertex}, {AXES[axis]} = "
                         f"{float(triangles[i, vertex, axis])!r} overflows float32")
    return result
