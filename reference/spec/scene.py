"""The scene contract: a `Scene` and the one gate every primitive array passes before a build.

A `Scene` is a name and one validated float32 array of primitives: (N, 3, 3) triangles or
(N, 2, 3) axis-aligned boxes (lo, hi). Builders see only `scene.boxes` (and centroids computed
from them), never the file the scene came from; the loaders (ploc.reference.tools.scenes) fill it.


Every scene, built-in or read from a file, goes through `check_primitives` (the `Scene`
constructor calls it), so the builders may assume clean input: float32, shape (N, 3, 3) triangles
or (N, 2, 3) boxes (lo, hi), N > 0, finite values, lo <= hi, and no negative zeros. The last
matters because the executions compare boxes bit for bit, and min(+0.0, -0.0) returns either zero
depending on the implementation (Python, CUDA, GLSL). Each error names the source and the FIRST
bad primitive, so the user can find it in their file. Degenerate (zero-area) triangles are valid.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ploc.reference.spec.errors import SceneError

AXES = "xyz"
TRIANGLES, BOXES = "triangles", "boxes"

# Corner counts per primitive kind: 3 vertices for a triangle, lo and hi for a box.
KIND_OF_CORNERS = {3: TRIANGLES, 2: BOXES}


def check_layout(dtype: np.dtype, shape: tuple[int, ...], source: str) -> None:
    """Check dtype and shape only; the .npy reader calls it on the header, before reading data."""
    dtype = np.dtype(dtype)
    # Any float32 byte order is float32 data; check_primitives converts it to native order.
    if not (dtype.kind == "f" and dtype.itemsize == 4):
        raise SceneError(f"{source}: dtype {dtype}, expected float32")
    if len(shape) != 3 or tuple(shape[1:]) not in ((3, 3), (2, 3)):
        raise SceneError(
            f"{source}: shape {tuple(shape)}, expected (N, 3, 3) triangles or (N, 2, 3) boxes"
        )
    if shape[0] == 0:
        raise SceneError(f"{source}: no primitives (shape {tuple(shape)})")


def corner_name(kind: str, corner: int) -> str:
    """'vertex 2' for a triangle corner, 'lo' or 'hi' for a box corner."""
    return f"vertex {corner}" if kind == TRIANGLES else ("lo", "hi")[corner]


def first_nonfinite(array: np.ndarray) -> str | None:
    """Where the first NaN or infinity sits, e.g. 'primitive 17, vertex 2, y is nan'; else None."""
    bad = ~np.isfinite(array)
    if not bad.any():
        return None
    # argmax on the flat mask finds the first bad value in C order: primitive, corner, axis.
    i, corner, axis = np.unravel_index(int(np.argmax(bad.reshape(-1))), array.shape)
    kind = KIND_OF_CORNERS[array.shape[1]]
    value = float(array[i, corner, axis])
    return f"primitive {i}, {corner_name(kind, corner)}, {AXES[axis]} is {value}"


def _check_box_order(boxes: np.ndarray, source: str) -> None:
    bad = boxes[:, 0, :] > boxes[:, 1, :]
    if bad.any():
        i, axis = np.unravel_index(int(np.argmax(bad.reshape(-1))), bad.shape)
        a = AXES[axis]
        lo, hi = boxes[i, 0, axis], boxes[i, 1, axis]
        raise SceneError(f"{source}: primitive {i}, lo.{a} = {lo} > hi.{a} = {hi}")


def check_primitives(array: object, source: str) -> np.ndarray:
    """Validate a primitive array and return a new canonical copy (C-contiguous float32, no -0.0).

    Raises SceneError naming `source` and the first bad primitive. Never modifies `array`.
    """
    try:
        array = np.asarray(array)
    except (ValueError, TypeError) as error:
        raise SceneError(f"{source}: not an array ({error})") from error
    check_layout(array.dtype, array.shape, source)
    # May alias the input when it is already native C-contiguous; it is only read until the add.
    native = np.ascontiguousarray(array, dtype=np.float32)
    where = first_nonfinite(native)
    if where is not None:
        raise SceneError(f"{source}: {where}")
    if native.shape[1] == 2:
        _check_box_order(native, source)
    # -0.0 + +0.0 is +0.0 in round-to-nearest, and the add always writes a fresh array.
    return np.add(native, np.float32(0.0), dtype=np.float32)


# eq=False: identity equality and hashing, since comparing arrays elementwise has no single truth.
@dataclass(frozen=True, eq=False)
class Scene:
    """A validated scene. Constructing one validates `primitives` (raising SceneError)."""

    name: str  # "builtin:city", or the file path as given
    primitives: np.ndarray  # float32, C-contiguous, read-only: (N, 3, 3) or (N, 2, 3)

    def __post_init__(self) -> None:
        # The canonical copy is read-only, so no execution can change a scene another one uses.
        canonical = check_primitives(self.primitives, self.name)
        canonical.flags.writeable = False
        object.__setattr__(self, "primitives", canonical)

    @property
    def kind(self) -> str:
        """'triangles' or 'boxes'."""
        return TRIANGLES if self.primitives.shape[1] == 3 else BOXES

    @cached_property
    def boxes(self) -> np.ndarray:
        """(N, 2, 3) float32 bounds: lo = min over the vertices, hi = max (exact in float32)."""
        if self.kind == BOXES:
            return self.primitives
        bounds = np.stack([self.primitives.min(axis=1), self.primitives.max(axis=1)], axis=1)
        bounds.flags.writeable = False
        return bounds

    def __len__(self) -> int:
        return self.primitives.shape[0]

    def __repr__(self) -> str:
        return f"Scene({self.name!r}, {len(self)} {self.kind})"


# A box as triangles (to draw box primitives, or to build box-shaped scenes).
# The 8 corners of a box, corner c taking hi on axis k when bit k of c is set:
#        6-------7
#       /|      /|     z
#      4-------5 |     |  y
#      | 2-----|-3     | /
#      |/      |/      |/
#      0-------1       +---- x
# and its 12 triangles, two per face, wound counter-clockwise seen from outside.
_CORNER_BITS = (np.arange(8)[:, None] >> np.arange(3)[None, :]) & 1 == 1
_BOX_TRIANGLES = np.array([
    [0, 2, 1], [1, 2, 3],  # z = lo
    [4, 5, 6], [5, 7, 6],  # z = hi
    [0, 1, 4], [1, 5, 4],  # y = lo
    [2, 6, 3], [3, 6, 7],  # y = hi
    [0, 4, 2], [2, 4, 6],  # x = lo
    [1, 3, 5], [3, 7, 5],  # x = hi
])


def box_triangles(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(M, 3) lo and hi corners -> (12 M, 3, 3) triangles, 12 per box, box by box."""
    lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
    corners = np.where(_CORNER_BITS[None], hi[:, None, :], lo[:, None, :])  # (M, 8, 3)
    return corners[:, _BOX_TRIANGLES].reshape(-1, 3, 3)
