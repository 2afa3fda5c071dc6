"""AAC: approximate agglomerative clustering (Gu, He, Fatahalian and Blelloch, "Efficient BVH
construction via approximate agglomerative clustering", HPG 2013).

Top down, the Morton-sorted primitives are partitioned by the highest bit in which their codes
differ, down to sets of at most delta primitives; bottom up, each set is clustered greedily
(merge the closest pair, d = SA(union)) until f(n) clusters remain, and those are passed to the
parent, which clusters its two children's clusters down to f(its primitive count); the root
clusters down to one. The reduction function is the paper's

    f(n) = c · n^α,  c = δ^(0.5+ε) / 2,  α = 0.5 − ε      (so f(δ) = δ/2),

rounded up to an integer (at least 1). The paper's presets: AAC-fast δ = 4, ε = 0.2 and
AAC-HQ δ = 20, ε = 0.1. Where the paper writes "if |P| < δ" for the base case we take
|P| <= δ, so that δ >= n is one greedy clustering of the whole scene: exact agglomerative
clustering (exact.py), which the tests check on tie-free scenes.

The partition tree is LBVH's radix tree on the same keys (code, index) (hierarchy.py): the
split "by the highest differing bit" is Karras' split, and equal codes are split by position as
LBVH splits them. Every node of one height runs in lock-step in agglomerate.py; the greedy
merges use PLOC's float32 distance in the normalised frame and agglomerate.py's tie rule, the
clusters of a node keep Morton order (left child's, then right child's).
"""

from __future__ import annotations


import numpy as np

from ploc.reference.tools.baselines.agglomerate import agglomerate, concat_rows, ragged_gather
from ploc.reference.tools.baselines.hierarchy import heights, height_order, radix_hierarchy
from ploc.reference.tools.baselines.tree import canonical_binary, finish, no_trace, single_primitive

PRESETS = {"aac-fast": (4, 0.2), "aac-hq": (20, 0.1)}  # name: (delta, epsilon), Gu et al. 2013


def reduction(n: np.ndarray, delta: int, epsilon: float) -> np.ndarray:
    """f(n) = ceil(c · n^α) (at least 1), computed in float64; a tiny margin keeps f(δ) = δ/2
    exact where the float64 power rounds a hair above an integer."""
    c = delta ** (0.5 + epsilon) / 2.0
    alpha = 0.5 - epsilon
    value = c * np.power(np.asarray(n, np.float64), alpha)
    return np.maximum(1, np.ceil(value - 1e-9)).astype(np.int64)


def build_aac(boxes: np.ndarray, config, record=None, progress=None, delta: int = 20, epsilon: float = 0.1):
    no_trace(record)
    if delta < 1 or not 0.0 <= epsilon < 0.5:
        from ploc.reference.spec.errors import ConfigError

        raise ConfigError(f"AAC needs delta >= 1 and 0 <= epsilon < 0.5, got delta={delta}, epsilon={epsilon}")
    n = len(boxes)
    if n == 1:
        return single_primitive(boxes, config)
    h = radix_hierarchy(boxes, config)
    size = h.size
    m_nodes = 2 * n - 1

    # Top down: the partition stops at nodes of at most delta primitives (the base sets).
    parent_size = np.full(m_nodes, max(n, delta) + 1, np.int64)  # the root has no parent
    inner = np.flatnonzero(h.left >= 0)
    parent_size[h.left[inner]] = size[inner]
    parent_size[h.right[inner]] = size[inner]
    base = np.flatnonzero((size <= delta) & (parent_size > delta))
    upper = np.flatnonzero(size > delta)

    # Output tree: leaf p is primitive p, merges create ids n, n+1, ...
    left, right = np.full(m_nodes, -1, np.int64), np.full(m_nodes, -1, np.int64)
    leaf_prim = np.full(m_nodes, -1, np.int64)
    leaf_prim[:n] = np.arange(n)
    next_id = n

    # Each processed node leaves its clusters in a flat store: ids and frame boxes. Nodes of one
    # height are disjoint, so a round stores at most n clusters.
    store = {"id": np.empty(0, np.int64), "lo": np.empty((0, 3), np.float32), "hi": np.empty((0, 3), np.float32)}
    start, count = np.zeros(m_nodes, np.int64), np.zeros(m_nodes, np.int64)
    stored = 0

    def cluster(ids, lo, hi, valid, nodes, target):
        """Greedy merges down to `target` per row; the survivors go to the store for `nodes`."""
        nonlocal next_id, stored
        for rows, a, b in agglomerate(lo, hi, valid, target):
            new = next_id + np.arange(len(rows))
            next_id += len(rows)
            left[new], right[new] = ids[rows, a], ids[rows, b]
            ids[rows, a] = new
        counts = valid.sum(axis=1)
        start[nodes] = stored + np.cumsum(counts) - counts
        count[nodes] = counts
        end = stored + int(counts.sum())
        if end > len(store["id"]):
            grow = max(end, 2 * len(store["id"]))
            for key, value in store.items():
                bigger = np.empty((grow, *value.shape[1:]), value.dtype)
                bigger[: len(value)] = value
                store[key] = bigger
        store["id"][stored:end], store["lo"][stored:end], store["hi"][stored:end] = ids[valid], lo[valid], hi[valid]
        stored = end

    # The base sets: their primitives in Morton order, clustered to f(delta).
    index, valid = ragged_gather(h.first[base], size[base])
    prims = h.order[index]
    top = size[base] == n  # delta >= n: the base set is the root
    target = np.where(top, 1, reduction(np.full(len(base), delta), delta, epsilon))
    cluster(prims, h.frame_lo[prims], h.frame_hi[prims], valid.copy(), base, target)

    for nodes in height_order(heights(h.left, h.right, 0), upper):
        l, r = h.left[nodes], h.right[nodes]
        index, valid = concat_rows(start[l], count[l], start[r], count[r])
        target = np.where(nodes == 0, 1, reduction(size[nodes], delta, epsilon))
        cluster(store["id"][index], store["lo"][index], store["hi"][index], valid, nodes, target)
        if progress is not None:
            progress(int(count[nodes].sum()))
    assert count[0] == 1, "the root clusters down to one"
    root = int(store["id"][start[0]])
    binary = canonical_binary(left[:next_id], right[:next_id], leaf_prim[:next_id], root, boxes)
    return finish(binary, boxes, config, extra={"delta": delta, "epsilon": epsilon})


def build_aac_fast(boxes, config, record=None, progress=None):
    """AAC-fast: delta 4, epsilon 0.2 (Gu et al. 2013)."""
    return build_aac(boxes, config, record, progress, *PRESETS["aac-fast"])


def build_aac_hq(boxes, config, record=None, progress=None):
    """AAC-HQ: delta 20, epsilon 0.1 (Gu et al. 2013)."""
    return build_aac(boxes, config, record, progress, *PRESETS["aac-hq"])
