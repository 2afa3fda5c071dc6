"""H-PLOC, the numpy twin of sequential.py: every LBVH node of one height in lock-step.

Each node's clusters are a row of a (k, w) array (left child's clusters, then right child's,
padded), and one PLOC iteration is one set of array operations over all rows that still hold
more than their target, as one GPU warp per subtree would run it:
- nearest neighbours: offsets o = 1..r, d(i, i+o) for every row and slot at once, offered to
  both ends in the tie rule's visiting order (mirrors spec.vectorized.nearest_neighbours, which
  reproduces sequential.nearest_neighbour's minimum of (distance, tie key));
- mutual merges: slot i < nn(i) with nn(nn(i)) = i merges, the new box the exact union;
- compaction: a prefix scan over the surviving slots of each row.
Only nodes of more than `budget` primitives (and the root) are visited: below them no merge
happens, so a node's clusters are its primitives, already in order in the store (slot k of the
store is the primitive at sorted position k). Bit-equal to sequential.py: the same float32
formulas, the same tie rule, the same order of clusters.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.geometry import surface_area
from ploc.reference.tools.baselines.agglomerate import concat_rows
from ploc.reference.tools.baselines.hierarchy import heights, height_order, radix_hierarchy
from ploc.reference.tools.baselines.hploc import BUDGET, check
from ploc.reference.tools.baselines.tree import canonical_binary, finish, no_trace, single_primitive


def nearest_neighbours(lo: np.ndarray, hi: np.ndarray, count: np.ndarray, radius: int, ties: str) -> np.ndarray:
    """(k, w) nearest-neighbour slot of every cluster of every row (-1 in padding)."""
    k, w = count.shape[0], lo.shape[1]
    best = np.full((k, w), np.inf, np.float32)
    nn = np.full((k, w), -1, np.int64)
    slots = np.arange(w)
    rows = np.arange(k)[:, None]

    def offer(targets, candidates, d, keep):
        """Row r's slot targets[j] takes candidates[j] where keep and d is strictly smaller."""
        t = np.broadcast_to(targets, d.shape)
        better = keep & (d < best[rows, t])
        r_idx, c_idx = np.nonzero(better)
        best[r_idx, t[r_idx, c_idx]] = d[r_idx, c_idx]
        nn[r_idx, t[r_idx, c_idx]] = np.broadcast_to(candidates, d.shape)[r_idx, c_idx]

    reach = min(radius, w - 1)
    forward, inside = [], []
    for o in range(1, reach + 1):  # d(i, i+o), valid where i+o is a cluster of the row
        forward.append(surface_area(np.minimum(lo[:, :-o], lo[:, o:]), np.maximum(hi[:, :-o], hi[:, o:])))
        inside.append(slots[None, o:] < count[:, None])
    if ties == "paper":
        for o in range(reach, 0, -1):  # j = i-r .. i-1: cluster i+o looks back at i
            offer(slots[None, o:], slots[None, :-o], forward[o - 1], inside[o - 1])
        for o in range(1, reach + 1):  # j = i+1 .. i+r
            offer(slots[None, :-o], slots[None, o:], forward[o - 1], inside[o - 1])
        return nn
    even = slots % 2 == 0
    for o in range(1, reach + 1):
        d, ok = forward[o - 1], inside[o - 1]
        ahead, behind = slots[None, :-o], slots[None, o:]  # i sees i+o; i+o sees i
        for prefer_ahead in (True, False):  # the preferred side first: even slots look ahead
            offer(ahead, behind, d, ok & (even[None, :-o] == prefer_ahead))
            offer(behind, ahead, d, ok & (even[None, o:] != prefer_ahead))
    return nn


def merge_rows(ids, lo, hi, count, target, radius, ties, new_ids):
    """PLOC iterations on every row until count <= target; `new_ids(k)` hands out node ids in
    (row, slot) order and records the children. Returns (iterations, distances evaluated)."""
    k, w = ids.shape
    slots = np.arange(w)
    iterations = evaluated = 0
    while True:
        rows = np.flatnonzero(count > target)
        if not rows.size:
            return iterations, evaluated
        r_ids, r_lo, r_hi, r_count = ids[rows], lo[rows], hi[rows], count[rows]
        nn = nearest_neighbours(r_lo, r_hi, r_count, radius, ties)
        valid = slots[None] < r_count[:, None]
        partner = np.where(valid, nn, 0)
        mutual = valid & (np.take_along_axis(nn, partner, axis=1) == slots[None])
        merging = mutual & (slots[None] < nn)
        i_r, i_s = np.nonzero(merging)  # row-major: (row, slot) order
        j_s = nn[i_r, i_s]
        r_ids[i_r, i_s] = new_ids(r_ids[i_r, i_s], r_ids[i_r, j_s])
        r_lo[i_r, i_s] = np.minimum(r_lo[i_r, i_s], r_lo[i_r, j_s])
        r_hi[i_r, i_s] = np.maximum(r_hi[i_r, i_s], r_hi[i_r, j_s])
        kept = valid & ~(mutual & (slots[None] > nn))
        position = np.cumsum(kept, axis=1) - 1
        k_r, k_s = np.nonzero(kept)
        out_ids, out_lo, out_hi = np.zeros_like(r_ids), np.zeros_like(r_lo), np.zeros_like(r_hi)
        out_ids[k_r, position[k_r, k_s]] = r_ids[k_r, k_s]
        out_lo[k_r, position[k_r, k_s]] = r_lo[k_r, k_s]
        out_hi[k_r, position[k_r, k_s]] = r_hi[k_r, k_s]
        ids[rows], lo[rows], hi[rows], count[rows] = out_ids, out_lo, out_hi, kept.sum(axis=1)
        iterations += len(rows)
        reach = np.minimum(radius, r_count - 1)
        evaluated += int(np.sum(reach * r_count - reach * (reach + 1) // 2))


def build_hploc(boxes: np.ndarray, config, record=None, progress=None, budget: int = BUDGET):
    no_trace(record)
    check(config, budget)
    n = len(boxes)
    if n == 1:
        return single_primitive(boxes, config)
    h = radix_hierarchy(boxes, config)
    m = 2 * n - 1
    left, right = np.full(m, -1, np.int64), np.full(m, -1, np.int64)
    next_id = n

    def new_ids(a, b):
        nonlocal next_id
        ids = next_id + np.arange(len(a))
        next_id += len(a)
        left[ids], right[ids] = a, b
        return ids

    # The store of clusters: slot k starts as the primitive at sorted position k; a node's
    # clusters are store[start : start + count] (a node never merged: its primitive range).
    store_id = h.order.astype(np.int64)
    store_lo, store_hi = h.frame_lo[h.order], h.frame_hi[h.order]
    start, count = h.first.copy(), h.size.copy()
    size = h.size
    visit = np.flatnonzero((h.left >= 0) & ((size > budget) | (np.arange(m) == 0)))
    iterations = evaluated = 0
    for nodes in height_order(heights(h.left, h.right, 0), visit):
        l, r = h.left[nodes], h.right[nodes]
        index, valid = concat_rows(start[l], count[l], start[r], count[r])
        ids, lo, hi = store_id[index], store_lo[index], store_hi[index]
        rows_count = valid.sum(axis=1)
        target = np.where(nodes == 0, 1, budget)
        its, work = merge_rows(ids, lo, hi, rows_count, target, config.radius, config.ties, new_ids)
        iterations, evaluated = iterations + its, evaluated + work
        # The survivors go back where the node's range starts: it covers its children's slots.
        keep = np.arange(ids.shape[1])[None] < rows_count[:, None]
        k_r, k_s = np.nonzero(keep)
        dest = start[l][k_r] + k_s
        store_id[dest], store_lo[dest], store_hi[dest] = ids[k_r, k_s], lo[k_r, k_s], hi[k_r, k_s]
        start[nodes], count[nodes] = start[l], rows_count
        if progress is not None:
            progress(int(rows_count.sum()))
    assert count[0] == 1
    leaf_prim = np.full(m, -1, np.int64)
    leaf_prim[:n] = np.arange(n)
    binary = canonical_binary(left[:next_id], right[:next_id], leaf_prim[:next_id], int(store_id[start[0]]), boxes)
    return finish(binary, boxes, config, iterations=iterations,
                  extra={"budget": budget, "distance_evaluations": evaluated})
