"""Morton codes (docs/design.md §1, step 2): centroids quantised inside their bounds and bit-interleaved.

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

from ploc.reference.spec.geometry import F32


SIZE_BITS = {30: 3, 63: 6}  # extended codes only


def bits_per_axis(morton_bits: int, extended: bool = False) -> int:
    return (morton_bits - SIZE_BITS[morton_bits]) // 3 if extended else morton_bits // 3


@dataclass(frozen=True)
class MortonFrame:
    """Centroid bounds and per-axis quantisation scales (float32, in the normalised frame)."""

    lo: np.ndarray     # (3,) smallest centroid per axis
    hi: np.ndarray     # (3,) largest centroid per axis
    scale: np.ndarray  # (3,) 2^k / (hi - lo), or 0 for a flat or degenerate axis
    size_scale: np.float32 = F32(0.0)  # extended codes: 2^S / size of the scene box, else 0
    axes: tuple = (0, 1, 2)  # the axes whose bits make the code, x first (Config.morton_axes)
    bits: int = 10           # k, the bits of each axis in `axes`
    morton_bits: int = 30    # the code width (Config.morton_bits)
    extended: bool = False   # the box size's bits are inserted (Config.morton_extended)


def quantisation_scale(extent: np.float32, k: int) -> np.float32:
    """2^k / extent in float32; 0 where the axis is flat or the division overflows."""
    if not extent > 0:
        return F32(0.0)
    with np.errstate(over="ignore"):
        scale = F32(2.0**k) / extent
    return scale if np.isfinite(scale) else F32(0.0)


def make_frame(centroid_lo: np.ndarray, centroid_hi: np.ndarray, morton_bits: int, extended: bool = False,
               box_lo: np.ndarray | None = None, box_hi: np.ndarray | None = None) -> MortonFrame:
    """The frame; extended codes also need the scene box (box_lo, box_hi) for the size scale."""
    k = bits_per_axis(morton_bits, extended)
    # + 0.0 turns a -0.0 bound into +0.0: executions may pick either zero as the minimum.
    lo = np.asarray(centroid_lo, dtype=np.float32) + F32(0.0)
    hi = np.asarray(centroid_hi, dtype=np.float32) + F32(0.0)
    extent = hi - lo
    scale = np.array([quantisation_scale(extent[a], k) for a in range(3)], dtype=np.float32)
    size_scale = F32(0.0)
    if extended:
        d = np.asarray(box_hi, np.float32) - np.asarray(box_lo, np.float32)
        size_scale = quantisation_scale(box_size(d[0], d[1], d[2]), SIZE_BITS[morton_bits])
    return MortonFrame(lo=lo, hi=hi, scale=scale, size_scale=size_scale, bits=k, morton_bits=morton_bits,
                       extended=extended)


def frame_for(config, centroid_lo, centroid_hi, box_lo=None, box_hi=None) -> MortonFrame:
    """The code layout of a build, chosen once from its Config and the scene's bounds.

    Every option of step 2 is decided here, so the step itself stays the paper's three lines:
    plain codes (`morton_bits // 3` bits per axis); extended codes (Config.morton_extended: the
    scene box's size sets the size scale); flat axes left out (Config.morton_axes = "nonflat": their
    bits go to the axes that spread). GPU executions compute the bounds themselves and call this
    on the host, so every execution quantises with the same float32 scales."""
    if config.morton_extended:
        return make_frame(centroid_lo, centroid_hi, config.morton_bits, True, box_lo, box_hi)
    frame = make_frame(centroid_lo, centroid_hi, config.morton_bits)
    return without_flat_axes(frame, config.morton_bits) if config.morton_axes == "nonflat" else frame


def code(frame: MortonFrame, c, box) -> int:
    """Step 2 for one primitive: centroid `c` quantised per axis and interleaved (sequential form).
    `box` (lx, ly, lz, hx, hy, hz) is read only for extended codes."""
    q = [quantise(c[a], frame.lo[a], frame.scale[a], frame.bits) for a in frame.axes]
    value = interleave_axes(q, frame.bits)
    if frame.extended:  # the box size's cell, its bits inserted into the code
        size = box_size(box[3] - box[0], box[4] - box[1], box[5] - box[2])
        value = insert_size_bits(value, quantise(size, F32(0.0), frame.size_scale, SIZE_BITS[frame.morton_bits]),
                                 frame.morton_bits)
    return value


def codes(frame: MortonFrame, c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Step 2 for every primitive (vectorized form of `code`): (N, 3) centroids -> (N,) uint64."""
    if len(frame.axes) < 3:
        return codes_array_axes(c, frame)
    out = codes_array(c, frame, frame.morton_bits, frame.extended)
    if frame.extended:
        d = hi - lo
        cells = size_cells_array(box_size(d[:, 0], d[:, 1], d[:, 2]), frame, frame.morton_bits)
        out = insert_size_bits_array(out, cells, frame.morton_bits)
    return out


def box_size(dx, dy, dz):
    """The size measure of extended codes: (dx + dy) + dz, float32, scalars or arrays."""
    return (dx + dy) + dz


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


def insert_size_bits(code: int, size_cell: int, morton_bits: int) -> int:
    """Extended codes: one bit of `size_cell` after every 6 spatial bits, from the top."""
    groups = SIZE_BITS[morton_bits]
    low_bits = 3 * bits_per_axis(morton_bits, True) - 6 * groups
    high, low = code >> low_bits, code & ((1 << low_bits) - 1)
    out = 0
    for g in range(groups):  # group g from the least significant: 6 spatial bits, then a size bit
        out |= ((((high >> (6 * g)) & 63) << 1) | ((size_cell >> g) & 1)) << (7 * g)
    return (out << low_bits) | low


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


def codes_array(c: np.ndarray, frame: MortonFrame, morton_bits: int, extended: bool = False) -> np.ndarray:
    k = bits_per_axis(morton_bits, extended)
    q = quantise_array(c, frame, k)
    return (spread_bits(q[:, 0]) << np.uint64(2)) | (spread_bits(q[:, 1]) << np.uint64(1)) | spread_bits(q[:, 2])


def size_cells_array(sizes: np.ndarray, frame: MortonFrame, morton_bits: int) -> np.ndarray:
    """Extended codes: each box size quantised like an axis whose minimum is 0."""
    cells = np.floor(sizes * frame.size_scale)
    return np.minimum(cells, F32((1 << SIZE_BITS[morton_bits]) - 1)).astype(np.uint64)


def insert_size_bits_array(codes: np.ndarray, size_cells: np.ndarray, morton_bits: int) -> np.ndarray:
    """insert_size_bits for arrays of uint64."""
    groups = SIZE_BITS[morton_bits]
    low_bits = np.uint64(3 * bits_per_axis(morton_bits, True) - 6 * groups)
    high, low = codes >> low_bits, codes & ((np.uint64(1) << low_bits) - np.uint64(1))
    out = np.zeros_like(codes)
    for g in range(groups):
        spatial = (high >> np.uint64(6 * g)) & np.uint64(63)
        bit = (size_cells >> np.uint64(g)) & np.uint64(1)
        out |= ((spatial << np.uint64(1)) | bit) << np.uint64(7 * g)
    return (out << low_bits) | low


# Flat axes left out (Config.morton_axes = "nonflat"). An axis whose scale is 0 (a flat or
# degenerate centroid extent) contributes only zero bits, so its share of the code is wasted. Here
# its bits go to the m axes that spread instead: each gets k = morton_bits // m bits (15 or 30
# for 30-bit codes, 31 or 63 for 63-bit codes) and the scale 2^k / extent, and the m cells are
# interleaved x-first as before (code bit m*b + (m-1-j) = bit b of the j-th axis). With no flat
# axis this is exactly the default code. Cells may exceed 2^24, so the clamp to 2^k - 1 is done
# on integers, never on float32 (where 2^k - 1 would round up to 2^k).

def without_flat_axes(frame: MortonFrame, morton_bits: int) -> MortonFrame:
    axes = tuple(a for a in range(3) if frame.scale[a] > 0)
    if len(axes) == 3:
        return frame
    k = morton_bits // len(axes) if axes else 0
    extent = frame.hi - frame.lo
    scale = np.array([quantisation_scale(extent[a], k) if a in axes else F32(0.0) for a in range(3)], np.float32)
    return MortonFrame(lo=frame.lo, hi=frame.hi, scale=scale, size_scale=frame.size_scale, axes=axes, bits=k,
                       morton_bits=morton_bits, extended=frame.extended)


def interleave_axes(q: list[int], k: int) -> int:
    """Sequential form: the cells of the code's axes, k bits each, interleaved first axis first."""
    m, code = len(q), 0
    for b in range(k):
        for j, cell in enumerate(q):
            code |= ((cell >> b) & 1) << (m * b + (m - 1 - j))
    return code


_SPREAD2_MASKS = (
    (16, 0x0000FFFF0000FFFF),
    (8, 0x00FF00FF00FF00FF),
    (4, 0x0F0F0F0F0F0F0F0F),
    (2, 0x3333333333333333),
    (1, 0x5555555555555555),
)


def spread_bits_2(q: np.ndarray) -> np.ndarray:
    """Insert one zero bit after each of the low 32 bits of q (uint64)."""
    x = q.astype(np.uint64) & np.uint64(0xFFFFFFFF)
    for shift, mask in _SPREAD2_MASKS:
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def codes_array_axes(c: np.ndarray, frame: MortonFrame) -> np.ndarray:
    """Vectorized form of interleave_axes over quantise, for a frame from without_flat_axes."""
    axes, k = list(frame.axes), frame.bits
    if not axes:
        return np.zeros(len(c), np.uint64)
    cells = np.floor((c[:, axes] - frame.lo[axes]) * frame.scale[axes]).astype(np.uint64)
    cells = np.minimum(cells, np.uint64((1 << k) - 1))
    if len(axes) == 1:
        return cells[:, 0]
    return (spread_bits_2(cells[:, 0]) << np.uint64(1)) | spread_bits_2(cells[:, 1])
