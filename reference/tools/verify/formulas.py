"""The formulas the checker recomputes, written out here and nowhere imported from.

This module, like every module of the checker but fresh.py, imports no formula of the
specification's builders (ploc.reference.spec.geometry, morton, collapse, sequential,
vectorized; an import-linter contract in pyproject.toml holds it to that). A misunderstanding
shared by every execution that mirrors those files therefore still shows here.

The float32 formulas, each in one evaluation order (numpy float32, no FMA):
    SA(box)          = 2 * ((dx*dy + dy*dz) + dz*dx),   d = hi - lo
    centroid         = lo*0.5 + hi*0.5                   (in the normalised frame)
    cost_leaf(v)     = (c_I * SA(v)) * n(v)
    cost_interior(v) = ((c_T * SA(v)) + C(left)) + C(right)    (inf for a primitive's own leaf)
Tie rules, smaller key wins among equal distances:
    "robust": (|j - i|, 0 if j is on i's preferred side else 1); even i prefers i+1, odd i i-1
    "paper":  j, the lowest slot index
"""

from __future__ import annotations

import math

import numpy as np

F = np.float32


def surface_area(lo: np.ndarray, hi: np.ndarray, dtype=F) -> np.ndarray:
    """SA = 2*((dx*dy + dy*dz) + dz*dx), every operation in `dtype`, in this order."""
    lo, hi = np.asarray(lo, dtype), np.asarray(hi, dtype)
    dx, dy, dz = hi[..., 0] - lo[..., 0], hi[..., 1] - lo[..., 1], hi[..., 2] - lo[..., 2]
    return dtype(2.0) * ((dx * dy + dy * dz) + dz * dx)


def union_area(lo_a, hi_a, lo_b, hi_b, dtype=F) -> np.ndarray:
    return surface_area(np.minimum(lo_a, lo_b), np.maximum(hi_a, hi_b), dtype)


def exponent_of(boxes: np.ndarray) -> int:
    largest = float(np.max(np.abs(boxes))) if boxes.size else 0.0
    if largest == 0.0:
        return 0
    _, e = math.frexp(largest)  # largest = m * 2^e with m in [0.5, 1)
    return max(-126, min(126, e))


def tie_key(i: np.ndarray, j: np.ndarray, ties: str) -> np.ndarray:
    """An integer key per candidate: smaller wins among equal distances."""
    if ties == "paper":
        return np.asarray(j, np.int64)
    preferred = np.where(i % 2 == 0, j > i, j < i)
    return 2 * np.abs(j - i).astype(np.int64) + np.where(preferred, 0, 1)


def same_bits(a, b) -> bool:
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def first_bit_difference(a: np.ndarray, b: np.ndarray) -> int | None:
    """The first row where a and b differ bit for bit (same shapes assumed), or None."""
    n = len(a)
    if n == 0:
        return None
    x = np.ascontiguousarray(a).view(np.uint8).reshape(n, -1)
    y = np.ascontiguousarray(np.asarray(b, a.dtype)).view(np.uint8).reshape(n, -1)
    hits = np.flatnonzero((x != y).any(axis=1))
    return int(hits[0]) if hits.size else None


def scale_for(extent: np.ndarray, k: int) -> np.ndarray:
    """2^k / extent per axis in float32; 0 for a flat axis or where the division overflows."""
    with np.errstate(over="ignore", divide="ignore"):
        scale = np.where(extent > 0, F(2.0**k) / extent, F(0.0)).astype(F)
    return np.where(np.isfinite(scale), scale, F(0.0)).astype(F)


def interleave(cells: list[np.ndarray], k: int) -> np.ndarray:
    """The first axis first: with m axes, code bit m*b + (m-1-j) is bit b of the j-th axis's cell."""
    m = len(cells)
    code = np.zeros(len(cells[0]) if cells else 0, np.uint64)
    for b in range(k):
        for j, q in enumerate(cells):
            code |= ((q >> np.uint64(b)) & np.uint64(1)) << np.uint64(m * b + (m - 1 - j))
    return code


def expected_codes(c, lo, hi, frame_boxes, config: dict):
    """(frame scale, codes) of the three layouts, as docs/design and the Config state them:
    plain: k = bits/3 per axis; cell q = min(floor((c - lo) * 2^k/extent), 2^k - 1), x first.
    "nonflat": the m axes with a non-zero plain scale get k = bits // m each (clamped on
        integers, cells may exceed float32's exact range); flat axes contribute nothing.
    extended (Vinkler et al. 2017): S = 3 (30-bit) or 6 (63-bit) size bits, k = (bits - S)/3;
        the size (dx + dy) + dz of each box, quantised by 2^S / size(scene box) into S bits, one
        bit after every 6 spatial bits from the top of the code, the low 3k - 6S bits untouched."""
    n, bits = len(c), int(config["morton_bits"])
    if config["morton_extended"]:
        size_bits = {30: 3, 63: 6}[bits]
        k = (bits - size_bits) // 3
        scale = scale_for(hi - lo, k)
        q = np.minimum(np.floor((c - lo) * scale), F(2**k - 1)).astype(np.uint64)
        spatial = interleave([q[:, 0], q[:, 1], q[:, 2]], k)
        d = frame_boxes[:, 1] - frame_boxes[:, 0]
        size = (d[:, 0] + d[:, 1]) + d[:, 2]
        scene = frame_boxes[:, 1].max(axis=0) - frame_boxes[:, 0].min(axis=0)
        size_scale = scale_for(np.array([(scene[0] + scene[1]) + scene[2]], F), size_bits)[0]
        cell = np.minimum(np.floor(size * size_scale), F(2**size_bits - 1)).astype(np.uint64)
        low_bits = 3 * k - 6 * size_bits
        high, low = spatial >> np.uint64(low_bits), spatial & np.uint64((1 << low_bits) - 1)
        out = np.zeros(n, np.uint64)
        for g in range(size_bits):  # group g from the least significant: 6 spatial bits, then a size bit
            group = (((high >> np.uint64(6 * g)) & np.uint64(63)) << np.uint64(1)) | ((cell >> np.uint64(g)) & np.uint64(1))
            out |= group << np.uint64(7 * g)
        return scale, (out << np.uint64(low_bits)) | low
    k = bits // 3
    scale = scale_for(hi - lo, k)
    axes = [a for a in range(3) if scale[a] > 0]
    if config["morton_axes"] == "nonflat" and len(axes) < 3:
        if not axes:
            return np.zeros(3, F), np.zeros(n, np.uint64)
        k = bits // len(axes)
        scale = np.array([scale_for(np.array([hi[a] - lo[a]], F), k)[0] if a in axes else F(0.0) for a in range(3)], F)
        cells = [np.minimum(np.floor((c[:, a] - lo[a]) * scale[a]).astype(np.uint64), np.uint64(2**k - 1)) for a in axes]
        return scale, cells[0] if len(axes) == 1 else interleave(cells, k)
    q = np.minimum(np.floor((c - lo) * scale), F(2**k - 1)).astype(np.uint64)
    return scale, interleave([q[:, 0], q[:, 1], q[:, 2]], k)
