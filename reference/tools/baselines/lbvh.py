"""LBVH: the linear BVH of Karras ("Maximizing parallelism in the construction of BVHs, octrees
and k-d trees", HPG 2012), on PLOC's own Morton codes.

The primitives are sorted exactly as PLOC sorts them (the same codes from vectorized.py, the same
(code, index) key), and the binary radix tree over the sorted keys is built with Karras'
Algorithm 4: every interior node i independently finds its range [i, j] (direction d from the
longer common prefix with a neighbour, an exponential then a binary search for the far end) and
its split γ (a binary search for the highest differing bit). Equal codes are told apart as Karras
suggests, by appending the sorted position to the key: δ(i, j) = 64 + clz32(i ^ j) when the codes
agree. Every step here is one numpy operation over all interior nodes (what one GPU thread does
per node); the searches run as vectorized loops of O(log N) rounds.

Karras numbers interior node i by the position of one end of its range, so children can precede
their parent; tree.canonical_binary renumbers breadth-first. Node boxes are the exact unions.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.geometry import frame_exponent, frame_scale
from ploc.reference.spec.vectorized import morton_codes
from ploc.reference.tools.baselines.tree import canonical_binary, finish, no_trace, single_primitive


def bit_length(x: np.ndarray) -> np.ndarray:
    """Number of significant bits of each uint64 (0 for 0). The float64 exponent is exact up to
    one: a value just below a power of two may round up to it, which the shift test corrects."""
    x = x.astype(np.uint64)
    length = np.frexp(x.astype(np.float64))[1].astype(np.int64)
    rounded_up = (x >> np.maximum(length - 1, 0).astype(np.uint64)) == 0
    return length - (rounded_up & (x != 0))


def common_prefix(codes: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """δ(i, j): leading bits shared by the keys (code, position) of sorted positions i and j;
    -1 where j is outside [0, n)."""
    n = len(codes)
    inside = (j >= 0) & (j < n)
    jj = np.clip(j, 0, n - 1)
    differ = codes[i] ^ codes[jj]
    same_code = 64 + 32 - bit_length((i ^ jj).astype(np.uint64))
    return np.where(inside, np.where(differ != 0, 64 - bit_length(differ), same_code), -1)


def radix_tree(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Karras' Algorithm 4 for all interior nodes at once: (left, right) child ids, where interior
    node i is id i and the leaf of sorted position k is id n-1+k."""
    n = len(codes)
    i = np.arange(n - 1, dtype=np.int64)
    delta = lambda j: common_prefix(codes, i, j)  # noqa: E731
    d = np.where(delta(i + 1) > delta(i - 1), 1, -1)
    delta_min = delta(i - d)

    # Exponential search for an upper bound of the range length, then binary search for its end.
    l_max = np.full(n - 1, 2, np.int64)
    growing = delta(i + l_max * d) > delta_min
    while growing.any():
        l_max = np.where(growing, l_max * 2, l_max)
        growing &= delta(i + l_max * d) > delta_min
    length = np.zeros(n - 1, np.int64)
    step = l_max // 2
    while (step > 0).any():
        extend = (step > 0) & (delta(i + (length + step) * d) > delta_min)
        length += np.where(extend, step, 0)
        step //= 2
    j = i + length * d

    # Binary search for the split: the last position sharing more than δ(i, j) bits with i.
    delta_node = delta(j)
    split = np.zeros(n - 1, np.int64)
    divisor, done = 2, length <= 0
    while not done.all():
        step = (length + divisor - 1) // divisor
        go = ~done & (delta(i + (split + step) * d) > delta_node)
        split += np.where(go, step, 0)
        done |= step <= 1
        divisor *= 2
    gamma = i + split * d + np.minimum(d, 0)

    left = np.where(np.minimum(i, j) == gamma, n - 1 + gamma, gamma)
    right = np.where(np.maximum(i, j) == gamma + 1, n - 1 + gamma + 1, gamma + 1)
    return left, right


def build_lbvh(boxes: np.ndarray, config, record=None, progress=None):
    no_trace(record)
    n = len(boxes)
    if n == 1:
        return single_primitive(boxes, config)
    s = frame_scale(frame_exponent(boxes))
    _, codes = morton_codes(boxes[:, 0] * s, boxes[:, 1] * s, config)
    order = np.lexsort((np.arange(n), codes))
    left_int, right_int = radix_tree(codes[order])
    m = 2 * n - 1
    left = np.full(m, -1, np.int64)
    right = np.full(m, -1, np.int64)
    left[: n - 1], right[: n - 1] = left_int, right_int
    leaf_prim = np.full(m, -1, np.int64)
    leaf_prim[n - 1:] = order
    binary = canonical_binary(left, right, leaf_prim, 0, boxes)
    return finish(binary, boxes, config)
