"""Greedy agglomerative clustering of many small cluster sets at once (numpy), for AAC and ATRBVH.

Both builders cluster small sets greedily (Walter et al. 2008): merge the closest pair,
d(A, B) = SA(box_A ∪ box_B) in float32 in the normalised frame, until a target count remains.
AAC does it for every node of its partition tree (Gu et al. 2013, CombineClusters), ATRBVH for
every treelet (Domingues and Pedrini 2015). Here the sets of one bottom-up round are padded
into (k, m) slots and run in lock-step, one merge per set per step, so a round costs
O(steps · k · m^2) array work and no Python loop over sets.

Tie rule: the pair (a, b), a < b, with the smallest d, then the smallest a, then the smallest b
(the first minimum of the distance matrix's upper triangle in row-major order). The merged
cluster takes slot a (its box the exact union), slot b empties: slot order, and so the order
a caller gave its clusters (Morton order), is kept.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.geometry import surface_area

INF = np.float32(np.inf)


def pair_distances(lo: np.ndarray, hi: np.ndarray, active: np.ndarray) -> np.ndarray:
    """(k, m, m) float32: d(a, b) above the diagonal for active pairs, +inf elsewhere."""
    d = surface_area(np.minimum(lo[:, :, None], lo[:, None]), np.maximum(hi[:, :, None], hi[:, None]))
    m = lo.shape[1]
    upper = np.triu(np.ones((m, m), bool), 1)
    return np.where(upper[None] & active[:, :, None] & active[:, None, :], d, INF)


def agglomerate(lo: np.ndarray, hi: np.ndarray, active: np.ndarray, target: np.ndarray):
    """Merge greedily in every set until at most target[k] clusters remain (or one).

    lo, hi (k, m, 3) float32 slot boxes and active (k, m) are updated in place. Yields one
    (rows, a, b) per step: the sets that merged and their slot pairs, a < b, in merge order."""
    k, m = active.shape
    if m < 2:
        return
    d = pair_distances(lo, hi, active)
    slots = np.arange(m)
    while True:
        rows = np.flatnonzero(active.sum(axis=1) > np.maximum(target, 1))
        if not rows.size:
            return
        flat = np.argmin(d[rows].reshape(len(rows), m * m), axis=1)  # first minimum: lowest (a, b)
        a, b = flat // m, flat % m
        lo[rows, a] = np.minimum(lo[rows, a], lo[rows, b])
        hi[rows, a] = np.maximum(hi[rows, a], hi[rows, b])
        active[rows, b] = False
        # Row and column b leave; row and column a get the merged cluster's distances.
        d[rows, b, :] = INF
        d[rows, :, b] = INF
        da = surface_area(np.minimum(lo[rows, a][:, None], lo[rows]), np.maximum(hi[rows, a][:, None], hi[rows]))
        da = np.where(active[rows] & (slots[None] != a[:, None]), da, INF)
        d[rows, a, :] = np.where(slots[None] > a[:, None], da, INF)
        d[rows, :, a] = np.where(slots[None] < a[:, None], da, INF)
        yield rows, a, b


def ragged_gather(starts: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k, m) indices start[i] + j for j < counts[i] (0 elsewhere) and the (k, m) validity mask,
    m = max(counts): pads k ranges of a flat array into rows."""
    m = int(counts.max()) if counts.size else 0
    j = np.arange(m)[None]
    valid = j < counts[:, None]
    return np.where(valid, starts[:, None] + j, 0), valid


def concat_rows(starts_a, counts_a, starts_b, counts_b) -> tuple[np.ndarray, np.ndarray]:
    """Like ragged_gather for two ranges per row, the first followed by the second (a node's
    left child's clusters, then its right child's)."""
    total = counts_a + counts_b
    m = int(total.max()) if total.size else 0
    j = np.arange(m)[None]
    in_a = j < counts_a[:, None]
    index = np.where(in_a, starts_a[:, None] + j, starts_b[:, None] + (j - counts_a[:, None]))
    valid = j < total[:, None]
    return np.where(valid, index, 0), valid
