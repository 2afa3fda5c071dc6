"""Morton codes (design step 2): centroids quantised inside their bounds and bit-interleaved.

Each axis of a centroid (in the normalised frame, see geometry.py) is mapped to an integer cell
q = min(floor((c - c_min) * scale), 2^k - 1) with scale = 2^k / extent, k = 10 bits per axis for
30-bit codes and 21 for 63-bit codes. A zero-extent (flat) axis gets scale 0, so every q is 0 and
nothing divides by zero; so does an extent so small that 2^k / extent overflows. The bits of
(qx, qy, qz) are interleaved x-first, Karras style:

    code bit 3b+2 = bit b of qx,  code bit 3b+1 = bit b of qy,  code bit 3b = bit b of qz

Both codes are held in uint64. The sort key is (code, primitive index), so equal codes keep their
input order. `MortonFrame` holds the per-scene numbers every execution must agree on; the trace
records them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import F32


def bits_per_axis(morton_bits: int) -> int:
    return morton_bits // 3


@dataclass(frozen=True)
class MortonFrame:
    """Centroid bounds and per-axis quantisation scales (float32, in the normalised frame)."""

    lo: np.ndarray     # (3,) smallest centroid per axis
    hi: np.ndarray     # (3,) largest centroid per axis
    scale: np.ndarray  # (3,) 2^k / (hi - lo), or 0 for a flat or degenerate axis


def quantisation_scale(extent: np.float32, k: int) -> np.float32:
    """2^k / extent in float32; 0 where the axis is flat or the division overflows."""
    if not extent > 0:
        return F32(0.0)
    with np.errstate(over="ignore"):
        scale = F32(2.0**k) / extent
    return scale if np.isfinite(scale) else F32(0.0)


def make_frame(centroid_lo: np.ndarray, centroid_hi: np.ndarray, morton_bits: int) -> MortonFrame:
    k = bits_per_axis(morton_bits)
    # + 0.0 turns a -0.0 bound into +0.0: executions may pick either zero as the minimum.
    lo = np.asarray(centroid_lo, dtype=np.float32) + F32(0.0)
    hi = np.asarray(centroid_hi, dtype=np.float32) + F32(0.0)
    extent = hi - lo
    scale = np.array([quantisation_scale(extent[a], k) for a in range(3)], dtype=np.float32)
    return MortonFrame(lo=lo, hi=hi, scale=scale)


# Sequential form: one centroid at a time, plain loops over bits.

def quantise(c: np.float32, lo: np.float32, scale: np.float32, k: int) -> int:
    cell = int(np.floor((c - lo) * scale))
    return min(cell, (1 << k) - 1)


def interleave(qx: int, qy: int, qz: int, k: int) -> int:
    code = 0
    for b in range(k):
        code |= ((qx >> b) & 1) << (3 * b + 2)
        code |= ((qy >> b) & 1) << (3 * b + 1)
        code |= ((qz >> b) & 1) << (3 * b)
    return code


# Vectorized form: the same quantisation per array, bits spread with the usual magic masks.

_SPREAD_MASKS = (
    (32, 0x001F00000000FFFF),
    (16, 0x001F0000FF0000FF),
    (8, 0x100F00F00F00F00F),
    (4, 0x10C30C30C30C30C3),
    (2, 0x1249249249249249),
)


def spread_bits(q: np.ndarray) -> np.ndarray:
    """Insert two zero bits after each of the low 21 bits of q (uint64)."""
    x = q.astype(np.uint64) & np.uint64(0x1FFFFF)
    for shift, mask in _SPREAD_MASKS:
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def quantise_array(c: np.ndarray, frame: MortonFrame, k: int) -> np.ndarray:
    """(N, 3) centroids -> (N, 3) uint64 cells."""
    cells = np.floor((c - frame.lo) * frame.scale)
    return np.minimum(cells, F32((1 << k) - 1)).astype(np.uint64)


def codes_array(c: np.ndarray, frame: MortonFrame, morton_bits: int) -> np.ndarray:
    k = bits_per_axis(morton_bits)
    q = quantise_array(c, frame, k)
    return (spread_bits(q[:, 0]) << np.uint64(2)) | (spread_bits(q[:, 1]) << np.uint64(1)) | spread_bits(q[:, 2])
