"""Vectorized PLOC: the numpy twin of sequential.py, one array operation per step.

Each step does per array what one GPU thread does per cluster, so this file is also the map from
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


def morton_codes(frame_lo: np.ndarray, frame_hi: np.ndarray, morton_bits: int, extended: bool = False,
                 axes: str = "all"):
    c = centroid(frame_lo, frame_hi)
    if not extended:
        frame = morton.make_frame(c.min(axis=0), c.max(axis=0), morton_bits)
        if axes == "nonflat":  # Config.morton_axes: mirrors sequential.morton_codes
            frame = morton.without_flat_axes(frame, morton_bits)
            if len(frame.axes) < 3:
                return frame, morton.codes_array_axes(c, frame, morton_bits)
        return frame, morton.codes_array(c, frame, morton_bits)
    # Config.morton_extended (Vinkler et al. 2017): mirrors sequential.morton_codes.
    frame = morton.make_frame(c.min(axis=0), c.max(axis=0), morton_bits, True, frame_lo.min(axis=0), frame_hi.max(axis=0))
    d = frame_hi - frame_lo
    cells = morton.size_cells_array(morton.box_size(d[:, 0], d[:, 1], d[:, 2]), frame, morton_bits)
    return frame, morton.insert_size_bits_array(morton.codes_array(c, frame, morton_bits, True), cells, morton_bits)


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


def build_vectorized(boxes: np.ndarray, config, record=None, progress=None) -> BuildOutput:
    n = len(boxes)
    exponent = frame_exponent(boxes)
    s = frame_scale(exponent)
    lo, hi = boxes[:, 0], boxes[:, 1]
    frame_lo, frame_hi = lo * s, hi * s

    frame, codes = morton_codes(frame_lo, frame_hi, config.morton_bits, config.morton_extended, config.morton_axes)
    order = np.lexsort((np.arange(n), codes)).astype(np.int32)
    if record is not None:
        record.morton(exponent, frame, codes, order)

    m = 2 * n - 1
    node_lo, node_hi = np.empty((m, 3), np.float32), np.empty((m, 3), np.float32)
    left, right = np.full(m, -1, np.int32), np.full(m, -1, np.int32)
    node_lo[n - 1:], node_hi[n - 1:] = lo[order], hi[order]
    clusters = np.arange(n - 1, m, dtype=np.int64)
    c_lo, c_hi = frame_lo[order], frame_hi[order]  # cluster boxes in the normalised frame
    next_free, batches = n - 1, []

    while len(clusters) > 1:
        c = len(clusters)
        # Config.radius_schedule: the radius of this iteration ("fixed": config.radius).
        nn, dist = nearest_neighbours(c_lo, c_hi, config.radius_at(len(batches)), config.ties)

        slots = np.arange(c)
        mutual = nn[nn] == slots
        merging = mutual & (slots < nn)
        merges = int(np.count_nonzero(merging))
        assert merges >= 1, "both tie rules guarantee a mutual pair in every iteration"
        rank = np.cumsum(merging) - merging
        new_node = np.where(merging, next_free - merges + rank, -1)
        i = np.flatnonzero(merging)
        ids, a, b = new_node[i], clusters[i], clusters[nn[i]]
        left[ids], right[ids] = a, b
        node_lo[ids], node_hi[ids] = np.minimum(node_lo[a], node_lo[b]), np.maximum(node_hi[a], node_hi[b])
        c_lo[i], c_hi[i] = np.minimum(c_lo[i], c_lo[nn[i]]), np.maximum(c_hi[i], c_hi[nn[i]])
        batches.append(ids)
        next_free -= merges

        kept = ~(mutual & (slots > nn))
        next_position = np.where(kept, np.cumsum(kept) - 1, -1)
        if record is not None:
            record.iteration(clusters, nn, dist, new_node, next_position)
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
