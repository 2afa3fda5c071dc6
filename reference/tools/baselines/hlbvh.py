"""HLBVH: the hierarchical linear BVH (Pantaleoni and Luebke, HPG 2010; Garanzha, Pantaleoni and
McAllister, "Simpler and faster HLBVH with work queues", HPG 2011).

The primitives are sorted by PLOC's Morton codes (hierarchy.py). The top `top_bits` bits of the
code cut the sorted array into coarse clusters (the primitives of one cell of a 2^top_bits grid
along the Morton curve). Below the cut, each cluster is LBVH's radix tree over its own keys
(spatial median splits: the subtree of Karras' tree whose range is exactly the cluster, which
exists because the keys of a cluster share a prefix). Above the cut, the clusters are treated as
primitives and split top-down by binned SAH, as Garanzha et al. do.

Binned SAH over a node's clusters: per axis, BINS bins across the bounds of the clusters' box
centroids, a cluster's bin floor((c - lo) · (BINS / extent)) clamped to BINS-1 (float32); each
split between bins j and j+1 costs SA(L) · n_L + SA(R) · n_R, with n the primitive counts and
SA float32 in the normalised frame. The cheapest split wins (ties: lowest axis, then lowest j);
a node whose clusters all fall in one bin on every axis is split at the middle cluster of its
Morton order. All nodes of one level are split at once (numpy).

top_bits = 0 is LBVH itself; top_bits = the code width (30 or 63) makes every distinct code a
cluster, so on scenes without equal codes the whole tree is binned SAH over single primitives.
The tests check both ends. The default, 15 bits (a 32^3 grid), is our choice: Garanzha et al.
leave the cut a parameter; 15 of 30 bits keeps the SAH part at thousands of clusters on our
scenes.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.geometry import F32, centroid, surface_area
from ploc.reference.tools.baselines.hierarchy import radix_hierarchy
from ploc.reference.tools.baselines.tree import canonical_binary, finish, no_trace, single_primitive

BINS = 16
TOP_BITS = 15


def cluster_roots(h, top_bits: int, code_bits: int) -> np.ndarray:
    """The radix-tree node of every coarse cluster, in Morton order: the first node on each
    root path whose range holds one cluster only."""
    cell = h.codes >> np.uint64(code_bits - top_bits)
    roots, frontier = [], np.array([0], np.int64)
    while frontier.size:
        inside = cell[h.first[frontier]] == cell[h.last[frontier]]
        roots.append(frontier[inside])
        rest = frontier[~inside]  # spans two cells, so it is an interior node
        frontier = np.stack([h.left[rest], h.right[rest]], axis=1).reshape(-1)
    roots = np.concatenate(roots)
    return roots[np.argsort(h.first[roots], kind="stable")]


def binned_sah_split(c, lo, hi, prims, seg, k):
    """For k nodes (clusters grouped by `seg`, ascending): the best (axis, last left bin) per node
    and each cluster's bin on every axis; axis -1 where no split separates the clusters."""
    seg_lo = np.full((k, 3), np.inf, np.float32)
    seg_hi = np.full((k, 3), -np.inf, np.float32)
    np.minimum.at(seg_lo, seg, c)
    np.maximum.at(seg_hi, seg, c)
    extent = seg_hi - seg_lo
    with np.errstate(over="ignore", divide="ignore"):
        scale = np.where(extent > 0, F32(BINS) / extent, F32(0))
    scale = np.where(np.isfinite(scale), scale, F32(0)).astype(np.float32)
    bins = np.minimum(np.floor((c - seg_lo[seg]) * scale[seg]).astype(np.int64), BINS - 1)  # (A, 3)
    best_cost = np.full(k, np.inf, np.float32)
    best_axis, best_bin = np.full(k, -1, np.int64), np.zeros(k, np.int64)
    for axis in range(3):
        key = seg * BINS + bins[:, axis]
        b_lo = np.full((k * BINS, 3), np.inf, np.float32)
        b_hi = np.full((k * BINS, 3), -np.inf, np.float32)
        b_n = np.zeros(k * BINS, np.int64)
        np.minimum.at(b_lo, key, lo)
        np.maximum.at(b_hi, key, hi)
        np.add.at(b_n, key, prims)
        b_lo, b_hi, b_n = b_lo.reshape(k, BINS, 3), b_hi.reshape(k, BINS, 3), b_n.reshape(k, BINS)
        l_lo, l_hi = np.minimum.accumulate(b_lo, axis=1), np.maximum.accumulate(b_hi, axis=1)
        r_lo = np.minimum.accumulate(b_lo[:, ::-1], axis=1)[:, ::-1]
        r_hi = np.maximum.accumulate(b_hi[:, ::-1], axis=1)[:, ::-1]
        n_l, n_r = np.cumsum(b_n, axis=1), np.cumsum(b_n[:, ::-1], axis=1)[:, ::-1]
        with np.errstate(invalid="ignore", over="ignore"):
            cost = (surface_area(l_lo[:, :-1], l_hi[:, :-1]) * n_l[:, :-1].astype(np.float32)
                    + surface_area(r_lo[:, 1:], r_hi[:, 1:]) * n_r[:, 1:].astype(np.float32))
        cost = np.where((n_l[:, :-1] > 0) & (n_r[:, 1:] > 0), cost, np.inf).astype(np.float32)
        j = np.argmin(cost, axis=1)
        cheapest = cost[np.arange(k), j]
        better = cheapest < best_cost
        best_cost = np.where(better, cheapest, best_cost)
        best_axis = np.where(better, axis, best_axis)
        best_bin = np.where(better, j, best_bin)
    return best_axis, best_bin, bins


def build_hlbvh(boxes: np.ndarray, config, record=None, progress=None, top_bits: int = TOP_BITS):
    no_trace(record)
    code_bits = config.morton_bits
    if not 0 <= top_bits <= code_bits:
        raise ConfigError(f"HLBVH top_bits must be in 0..{code_bits}, got {top_bits}")
    n = len(boxes)
    if n == 1:
        return single_primitive(boxes, config)
    h = radix_hierarchy(boxes, config)
    roots = cluster_roots(h, top_bits, code_bits)
    q = len(roots)
    # Cluster boxes and primitive counts: exact unions over each cluster's sorted range.
    sorted_lo, sorted_hi = h.frame_lo[h.order], h.frame_hi[h.order]
    cl_lo = np.minimum.reduceat(sorted_lo, h.first[roots], axis=0)
    cl_hi = np.maximum.reduceat(sorted_hi, h.first[roots], axis=0)
    cl_n = h.size[roots]
    cl_c = centroid(cl_lo, cl_hi)

    # The output tree: the radix tree's ids below the cut (0 .. 2n-2), top nodes after them.
    m = 2 * n - 1
    left, right = np.concatenate([h.left, np.full(q, -1, np.int64)]), np.concatenate([h.right, np.full(q, -1, np.int64)])
    leaf_prim = np.full(m + q, -1, np.int64)
    leaf_prim[n - 1: m] = h.order
    next_id = m

    def top_node(members: np.ndarray) -> int:
        """The id a set of clusters will have: the cluster's own root, or a new top node."""
        nonlocal next_id
        if len(members) == 1:
            return int(roots[members[0]])
        next_id += 1
        return next_id - 1

    root = top_node(np.arange(q))
    # Breadth-first over the top: `members` lists the active nodes' clusters, node after node.
    node, members, size = np.array([root]), np.arange(q), np.array([q])
    while len(node) and q > 1:
        k = len(node)
        seg = np.repeat(np.arange(k), size)
        axis, split_bin, bins = binned_sah_split(cl_c[members], cl_lo[members], cl_hi[members], cl_n[members], seg, k)
        chosen = bins[np.arange(len(members)), np.maximum(axis, 0)[seg]]
        goes_left = chosen <= split_bin[seg]
        # No bin boundary separates the clusters: the Morton-order median.
        start = np.cumsum(size) - size
        rank = np.arange(len(members)) - start[seg]
        goes_left = np.where(axis[seg] < 0, rank < size[seg] // 2, goes_left)
        # Stable partition within each node keeps the clusters in Morton order.
        order = np.lexsort((np.arange(len(members)), ~goes_left, seg))
        n_left = np.bincount(seg, weights=goes_left, minlength=k).astype(np.int64)
        members = members[order]
        child_size = np.stack([n_left, size - n_left], axis=1).reshape(-1)
        child_start = np.cumsum(child_size) - child_size
        child_id = np.array([top_node(members[s: s + c]) for s, c in zip(child_start, child_size)], np.int64)
        left[node], right[node] = child_id[0::2], child_id[1::2]
        keep = child_size > 1
        members = members[np.repeat(keep, child_size)]
        node, size = child_id[keep], child_size[keep]
    binary = canonical_binary(left[:next_id], right[:next_id], leaf_prim[:next_id], root, boxes)
    return finish(binary, boxes, config, extra={"top_bits": top_bits, "clusters": q})
