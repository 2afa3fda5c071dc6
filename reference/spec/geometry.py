"""Float32 geometry: every formula of PLOC written once, in one evaluation order.

All executions mirror these functions operation for operation (float32, round to nearest, no FMA
contraction), which is what makes their trees bit-identical. The functions accept numpy float32
arrays or scalars alike, so the sequential reference and the vectorized twin call the same code.

The normalised frame (docs/design.md §7). Distances and costs are surface areas, and the surface
area of a box spanning +-1e38 overflows float32, while a scene of extent 1e-30 underflows to zero.
So every derived quantity (centroids, Morton codes, distances, collapse costs) is computed on the
boxes scaled by one power of two `s` per scene, chosen so the largest coordinate magnitude lands
in [0.5, 1). Scaling by a power of two is exact in the normal range and commutes with min, max and
with rounding, so it changes no comparison there; it only removes overflow and underflow. Node
boxes themselves stay exact, in input coordinates.
"""

from __future__ import annotations

import numpy as np

F32 = np.float32
HALF = F32(0.5)
TWO = F32(2.0)

# The frame exponent is clamped so the scale itself is a normal float32 (2^-126 .. 2^126).
FRAME_EXPONENT_LIMIT = 126


def frame_exponent(boxes: np.ndarray) -> int:
    """E such that max |coordinate| * 2^-E lies in [0.5, 1) (clamped to +-126); 0 for all zeros."""
    largest = float(np.max(np.abs(boxes))) if boxes.size else 0.0
    if largest == 0.0:
        return 0
    exponent = int(np.frexp(largest)[1])
    return max(-FRAME_EXPONENT_LIMIT, min(FRAME_EXPONENT_LIMIT, exponent))


def frame_scale(exponent: int) -> np.float32:
    """The frame scale s = 2^-E as a float32 (exact: E is clamped to the normal range)."""
    return F32(np.ldexp(1.0, -exponent))


def to_frame(values, scale):
    """Coordinates in the normalised frame: one exact (or correctly rounded) multiplication."""
    return values * scale


def centroid(lo, hi):
    """Box centre as lo*0.5 + hi*0.5: never overflows, unlike (lo + hi) * 0.5."""
    return lo * HALF + hi * HALF


def surface_area(lo, hi):
    """SA = 2·((dx·dy + dy·dz) + dz·dx) of boxes given in the normalised frame (last axis: x, y, z)."""
    d = hi - lo
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    return TWO * ((dx * dy + dy * dz) + dz * dx)


def surface_area_xyz(lx, ly, lz, hx, hy, hz):
    """The same formula on six float32 scalars (the sequential reference's form)."""
    dx, dy, dz = hx - lx, hy - ly, hz - lz
    return TWO * ((dx * dy + dy * dz) + dz * dx)


def surface_area_f64(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Surface areas in float64, input coordinates: for reported metrics only, never for decisions."""
    d = hi.astype(np.float64) - lo.astype(np.float64)
    return 2.0 * ((d[..., 0] * d[..., 1] + d[..., 1] * d[..., 2]) + d[..., 2] * d[..., 0])
