"""Top-down full-sweep SAH: the quality reference of greedy top-down BVH construction
(MacDonald and Booth 1990; the "full sweep" builder of Wald 2007, without binning).

Each node's primitives are split by the plane that minimises SA(L)·|L| + SA(R)·|R| over every
position of every axis of the centroid-sorted primitives (ties: the lowest axis, then the split
nearest the middle, so identical primitives still give a balanced tree). The builder splits down
to one primitive per leaf; `Config.leaves` is then applied by PLOC's own collapse, so the leaf
policy is the same for every builder (a classic sweep builder stops early by comparing with the
leaf cost; the collapse makes the same decision bottom-up).

Vectorized breadth-first: one level of the tree per round, all its nodes at once. The three
centroid orders are sorted once and stably partitioned at every split, so they stay sorted within
each node. Prefix and suffix boxes within nodes are segmented running min/max, exact: each
float32 is mapped to an order-preserving integer and each node's values are lifted by its own
offset, so one np.maximum.accumulate never crosses a node boundary. Split costs are float64 on
the boxes in the normalised frame (geometry.py), which cannot overflow. Nodes are numbered
breadth-first as they are created, which is the canonical layout (parents before children).
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.geometry import centroid, frame_exponent, frame_scale, surface_area_f64
from ploc.reference.tools.baselines.tree import canonical_binary, finish, no_trace, single_primitive

SPAN = np.int64(1) << np.int64(32)


def ordered_keys(x: np.ndarray) -> np.ndarray:
    """float32 -> int64 in [0, 2^32) with the same order (sign-magnitude to two's complement)."""
    bits = np.ascontiguousarray(x, np.float32).view(np.int32)
    return (bits ^ ((bits >> 31) & np.int32(0x7FFFFFFF))).astype(np.int64) + (np.int64(1) << 31)


def from_keys(k: np.ndarray) -> np.ndarray:
    bits = (k - (np.int64(1) << 31)).astype(np.int32)
    return (bits ^ ((bits >> 31) & np.int32(0x7FFFFFFF))).view(np.float32)


def segmented_running(keys: np.ndarray, segment: np.ndarray, segments: int, op: str) -> np.ndarray:
    """Running min or max of `keys` (A, 3) restarting at each segment (segments ascend along A)."""
    lift = (segment if op == "max" else segments - 1 - segment).astype(np.int64)[:, None] * SPAN
    ufunc = np.maximum if op == "max" else np.minimum
    return ufunc.accumulate(keys + lift, axis=0) - lift


def build_sweep(boxes: np.ndarray, config, record=None, progress=None):
    no_trace(record)
    n = len(boxes)
    if n == 1:
        return single_primitive(boxes, config)
    s = frame_scale(frame_exponent(boxes))
    frame_lo, frame_hi = boxes[:, 0] * s, boxes[:, 1] * s
    lo_keys, hi_keys = ordered_keys(frame_lo), ordered_keys(frame_hi)
    c = centroid(frame_lo, frame_hi)
    index = np.arange(n)
    orders = [np.lexsort((index, c[:, a])) for a in range(3)]  # per axis: (centroid, index)

    m = 2 * n - 1
    left, right, leaf_prim = np.full(m, -1, np.int64), np.full(m, -1, np.int64), np.full(m, -1, np.int64)
    node = np.array([0])                 # active nodes (>= 2 primitives), in level order
    start, size = np.array([0]), np.array([n])
    next_id, levels = 1, 0
    while len(node):
        a_len, k = int(size.sum()), len(node)
        segment = np.repeat(np.arange(k), size)
        pos = np.arange(a_len)
        first = start[segment]
        best_cost, best_key = None, None
        for axis in range(3):
            perm = orders[axis]
            pre_lo = segmented_running(lo_keys[perm], segment, k, "min")
            pre_hi = segmented_running(hi_keys[perm], segment, k, "max")
            # Suffix boxes: the same running min/max from the right (segments ascend reversed).
            back = (k - 1 - segment)[::-1]
            suf_lo = segmented_running(lo_keys[perm][::-1], back, k, "min")[::-1]
            suf_hi = segmented_running(hi_keys[perm][::-1], back, k, "max")[::-1]
            area_l = surface_area_f64(from_keys(pre_lo), from_keys(pre_hi))
            area_r = np.zeros(a_len)
            area_r[:-1] = surface_area_f64(from_keys(suf_lo[1:]), from_keys(suf_hi[1:]))
            n_left = pos - first + 1
            n_right = size[segment] - n_left
            cost = np.where(n_right > 0, area_l * n_left + area_r * n_right, np.inf)
            seg_min = np.minimum.reduceat(cost, start)
            # Among the cheapest positions, the one nearest the middle (then the lowest).
            balance = np.abs(2 * n_left - size[segment])
            key = np.where(cost == seg_min[segment], balance * (a_len + 1) + pos, np.iinfo(np.int64).max)
            seg_key = np.minimum.reduceat(key, start)
            if best_cost is None:
                best_cost, best_key, best_axis = seg_min, seg_key, np.zeros(k, np.int64)
            else:
                better = seg_min < best_cost
                best_cost = np.where(better, seg_min, best_cost)
                best_key = np.where(better, seg_key, best_key)
                best_axis = np.where(better, axis, best_axis)
        split = best_key % (a_len + 1)           # last position of the left child
        n_left = split - start + 1

        # Which side each primitive goes to, read off the chosen axis' order.
        chosen = np.stack(orders)[best_axis[segment], pos]
        goes_left = np.zeros(n, bool)
        goes_left[chosen] = pos <= split[segment]

        # Children, numbered breadth-first: left then right of each node, in node order.
        child_l = next_id + 2 * np.arange(k)
        child_r = child_l + 1
        next_id += 2 * k
        left[node], right[node] = child_l, child_r

        # Stable partition of the three orders within each node, keeping them sorted.
        for axis in range(3):
            perm = orders[axis]
            flag = goes_left[perm]
            before = np.cumsum(flag) - flag
            rank_l = before - before[start][segment]
            target = np.where(flag, first + rank_l, first + n_left[segment] + (pos - first - rank_l))
            out = np.empty_like(perm)
            out[target] = perm
            orders[axis] = out

        # Children of one primitive are leaves; the others are the next level's active nodes.
        child_start = np.stack([start, start + n_left], axis=1).reshape(-1)
        child_size = np.stack([n_left, size - n_left], axis=1).reshape(-1)
        child_id = np.stack([child_l, child_r], axis=1).reshape(-1)
        single = child_size == 1
        leaf_prim[child_id[single]] = orders[0][child_start[single]]
        keep = ~single
        member = np.repeat(keep, child_size)
        orders = [o[member] for o in orders]
        node, size = child_id[keep], child_size[keep]
        start = np.cumsum(size) - size
        levels += 1
    binary = canonical_binary(left, right, leaf_prim, 0, boxes)
    return finish(binary, boxes, config, iterations=levels)
