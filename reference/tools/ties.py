"""Where `--ties paper` goes quadratic, found before the build.

The paper's rule gives a tie (equal distances) to the lowest index. Where many clusters tie, as
identical primitives do and so do boxes on an evenly spaced line, each points at its left
neighbour, the pointers form a chain, and only its end is a mutual pair: one merge per iteration,
so n tied clusters cost about n iterations of n clusters each (time and trace grow as n^2).

The pre-pass runs the first few iterations of the vectorized specification on the cluster boxes
alone (no tree, no trace: O(N r) each, in numpy) and measures at each the longest chain of
nearest-neighbour links ending in a mutual pair. A chain of L links resolves from its mutual end,
a pair or so per iteration, and a cluster passed by a merge can fall up to r slots back down the
chain, so it can take up to min(L r, clusters) iterations; more than MAX_PAPER_TIES of them is
refused. Ties that only appear after merging (pairs of boxes, evenly spaced) show at the second
iteration. Grids in two and three dimensions, the built-in city and random scenes have chains of
a few links (Morton order pairs their ties up). It stops once fewer clusters remain than the
limit (what is left then costs at most the limit squared). What it cannot see: chains that
appear only after more than LEVELS iterations of merging.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec import vectorized as V
from ploc.reference.spec.geometry import frame_exponent, frame_scale

LEVELS = 4  # iterations examined: each costs one nearest-neighbour search over the clusters left


def paper_tie_iterations(boxes: np.ndarray, config, limit: int) -> tuple[int, int, int] | None:
    """(iteration, chain links, iterations the chain may take) of the first iteration examined whose
    longest nearest-neighbour chain may take more than `limit` iterations under the paper's rule;
    None when there is none."""
    s = frame_scale(frame_exponent(boxes))
    lo, hi = boxes[:, 0] * s, boxes[:, 1] * s
    _frame, codes = V.morton_codes(lo, hi, config)
    order = V.sort(codes)
    lo, hi = lo[order], hi[order]
    for k in range(LEVELS):
        n = len(lo)
        if n <= max(limit, 1):
            return None
        radius = config.radius_at(k)
        nn, _best = V.nearest_neighbours(lo, hi, radius, "paper")
        chain = longest_chain(nn)
        predicted = min(chain * radius, n)
        if predicted > limit:
            return k, chain, predicted
        merging, _ids, _merges = V.mutual_merges(nn, n)
        i = np.flatnonzero(merging)
        lo[i], hi[i] = np.minimum(lo[i], lo[nn[i]]), np.maximum(hi[i], hi[nn[i]])
        kept = V.compaction(nn, merging) >= 0
        lo, hi = lo[kept], hi[kept]
    return None


def longest_chain(nn: np.ndarray) -> int:
    """The most nearest-neighbour links from any cluster to a mutual pair, by pointer doubling:
    each round, depth(i) += depth(up(i)) and up(i) = up(up(i)); a mutual slot is its own root."""
    slots = np.arange(len(nn))
    mutual = nn[nn] == slots
    up = np.where(mutual, slots, nn)
    depth = (~mutual).astype(np.int64)
    for _ in range(64):  # 2^64 links: every chain of an array in memory ends well before
        if mutual[up].all():
            break
        depth = depth + depth[up]
        up = up[up]
    return int(depth.max())
