"""Vectorized PLOC: the numpy twin of sequential.py, one array operation per step.

Each step is a function named as in sequential.py (morton_codes, sort, nearest_neighbours,
mutual_merges, compaction) and does per array what one GPU thread does per cluster, so this file is also the map from
the specification to the GPU kernels. It must stay bit-identical to sequential.py: the same
float32 formulas from geometry.py in the same order, the same tie rules, the same scans.

The neighbour search runs one offset o = 1..r at a time: d(i, i+o) for every i at once is one
array; cluster i sees it as its "+o" candidate and cluster i+o as its "-o" candidate. Visiting the
candidates in the tie rule's order and replacing the best only on a strictly smaller distance
reproduces the sequential minimum of (distance, tie key):
- robust: offsets nearest first, and at each offset the preferred side first (even i: +o);
- paper: candidates in increasing slot order, i-r .. i-1 then i+1 .. i+r.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec import morton
from ploc.reference.spec.collapse import collapse_vectorized
from ploc.reference.spec.geometry import F32, centroid, frame_exponent, frame_scale, surface_area
from ploc.reference.spec.result import BuildOutput, binary_bvh


def union_area(lo_a, hi_a, lo_b, hi_b):
    return surface_area(np.minimum(lo_a, lo_b), np.maximum(hi_a, hi_b))


def morton_codes(frame_lo: np.ndarray, frame_hi: np.ndarray, config) -> tuple[morton.MortonFrame, np.ndarray]:
    """Step 2 (sequential.morton_codes): the layout chosen once, then every code at once."""
    c = centroid(frame_lo, frame_hi)
    frame = morton.frame_for(config, c.min(axis=0), c.max(axis=0), frame_lo.min(axis=0), frame_hi.max(axis=0))
    return frame, morton.codes(frame, c, frame_lo, frame_hi)


def sort(codes: np.ndarray) -> np.ndarray:
    """Step 3 (sequential.sort): indices by (code, index); a GPU does this with a stable radix sort."""
    return np.lexsort((np.arange(len(codes)), codes)).astype(np.int32)


def nearest_neighbours(lo: np.ndarray, hi: np.ndarray, radius: int, ties: str):
    """Step 4a for every cluster: (nn slot, distance) arrays."""
    c = len(lo)
    best = np.full(c, np.inf, np.float32)
    nn = np.full(c, -1, np.int64)
    slots = np.arange(c)
    even = slots % 2 == 0

    def offer(targets: np.ndarray, candidates: np.ndarray, d: np.ndarray) -> None:
        better = d < best[targets]
        best[targets[better]] = d[better]
        nn[targets[better]] = candidates[better]

    reach = min(radius, c - 1)
    forward = [union_area(lo[:-o], hi[:-o], lo[o:], hi[o:]) for o in range(1, reach + 1)]  # d(i, i+o)
    if ties == "paper":
        for o in range(reach, 0, -1):  # j = i-r .. i-1: cluster i+o looks back at i
            offer(slots[o:], slots[:-o], forward[o - 1])
        for o in range(1, reach + 1):  # j = i+1 .. i+r
            offer(slots[:-o], slots[o:], forward[o - 1])
        return nn, best
    for o in range(1, reach + 1):
        d = forward[o - 1]
        ahead, behind = slots[:-o], slots[o:]  # i sees i+o; i+o sees i
        for prefer_ahead in (True, False):  # the preferred side first: even slots look ahead
            keep_a = even[ahead] == prefer_ahead
            offer(ahead[keep_a], behind[keep_a], d[keep_a])
            keep_b = even[behind] != prefer_ahead
            offer(behind[keep_b], ahead[keep_b], d[keep_b])
    return nn, best


def mutual_merges(nn: np.ndarray, next_free: int):
    """Step 4b (sequential.mutual_merges): merge flags, then ids by an exclusive prefix scan."""
    slots = np.arange(len(nn))
    merging = (nn[nn] == slots) & (slots < nn)
    merges = int(np.count_nonzero(merging))
    assert merges >= 1, "both tie rules guarantee a mutual pair in every iteration"
    rank = np.cumsum(merging) - merging
    return merging, np.where(merging, next_free - merges + rank, -1), merges


def compaction(nn: np.ndarray, merging: np.ndarray) -> np.ndarray:
    """Step 4c (sequential.compaction): next_position, an exclusive scan over the kept slots."""
    kept = np.ones(len(nn), bool)
    kept[nn[merging]] = False  # slot nn(i) of each merging slot i is emptied
    return np.where(kept, np.cumsum(kept) - 1, -1)


def build_vectorized(boxes: np.ndarray, config, record=None, progress=None) -> BuildOutput:
    n = len(boxes)
    exponent = frame_exponent(boxes)
    s = frame_scale(exponent)
    lo, hi = boxes[:, 0], boxes[:, 1]
    frame_lo, frame_hi = lo * s, hi * s

    frame, codes = morton_codes(frame_lo, frame_hi, config)  # step 2
    order = sort(codes)                                        # step 3
    if record is not None:
        record.morton(exponent, frame, codes, order)

    m = 2 * n - 1
    node_lo, node_hi = np.empty((m, 3), np.float32), np.empty((m, 3), np.float32)
    left, right = np.full(m, -1, np.int32), np.full(m, -1, np.int32)
    node_lo[n - 1:], node_hi[n - 1:] = lo[order], hi[order]
    clusters = np.arange(n - 1, m, dtype=np.int64)
    c_lo, c_hi = frame_lo[order], frame_hi[order]  # cluster boxes in the normalised frame
    next_free, batches = n - 1, []

    while len(clusters) > 1:  # step 4
        # Config.radius_schedule: the radius of this iteration ("fixed": config.radius).
        nn, dist = nearest_neighbours(c_lo, c_hi, config.radius_at(len(batches)), config.ties)
        merging, new_node, merges = mutual_merges(nn, next_free)
        i = np.flatnonzero(merging)
        ids, a, b = new_node[i], clusters[i], clusters[nn[i]]
        left[ids], right[ids] = a, b
        node_lo[ids], node_hi[ids] = np.minimum(node_lo[a], node_lo[b]), np.maximum(node_hi[a], node_hi[b])
        c_lo[i], c_hi[i] = np.minimum(c_lo[i], c_lo[nn[i]]), np.maximum(c_hi[i], c_hi[nn[i]])
        batches.append(ids)
        next_free -= merges

        next_position = compaction(nn, merging)
        if record is not None:
            record.iteration(clusters, nn, dist, new_node, next_position)
        kept = next_position >= 0
        clusters = np.where(merging, new_node, clusters)[kept]
        c_lo, c_hi = c_lo[kept], c_hi[kept]
        if progress is not None:
            progress(len(clusters))
    assert next_free == 0 and clusters.tolist() == [0]

    binary = binary_bvh(node_lo, node_hi, left, right, order)
    if record is not None:
        record.nodes(node_lo, node_hi, left, right)
    bvh = collapse_vectorized(binary, s, config, batches, record) if config.collapses else binary
    return BuildOutput(bvh=bvh, binary=binary, iterations=len(batches), frame_exponent=exponent)
