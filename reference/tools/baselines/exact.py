"""Exact agglomerative clustering (Walter, Bala, Kulkarni and Pingali, "Fast agglomerative
clustering for rendering", 2008): always merge the globally closest pair of clusters,
d(A, B) = SA(box_A ∪ box_B), until one cluster remains. The oracle PLOC approximates.

The distance is PLOC's own, to the bit: float32 surface area in the normalised frame
(vectorized.union_area), so on a tie-free scene PLOC with r >= n - 1 builds exactly this hierarchy
(Walter's lemma: d never decreases as a cluster grows, so merging every mutual pair at once
gives the greedy result). Ties are broken by a rule that depends only on the clusters as sets:
the pair with the smallest (d, min(mp_A, mp_B), max(mp_A, mp_B)) merges first, mp being a
cluster's smallest primitive index; the left child is the cluster with the smaller mp.

The search keeps every cluster's nearest neighbour (smallest (d, mp)) and a heap of
(d, pair) candidates. After A and B merge into C, only C and the clusters whose neighbour was A
or B need a new search (O(n) each, one numpy pass): for any other cluster X,
d(X, C) >= d(X, A) >= d(X, nn(X)), and on equality mp(nn(X)) < mp(C) (float32 SA is monotone in
the box, so the sandwich holds bit for bit). Stale heap entries are skipped when popped. The cost
is O(n^2) distance evaluations in numpy: a few thousand primitives take about a second.
"""

from __future__ import annotations

import heapq

import numpy as np

from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.geometry import frame_exponent, frame_scale
from ploc.reference.spec.vectorized import union_area
from ploc.reference.tools.baselines.tree import canonical_binary, finish, no_trace, single_primitive

# O(n^2) work: 6,320 primitives take about 5 s here, 20,000 about a minute; beyond, refuse.
MAX_PRIMITIVES = 20_000


def build_exact(boxes: np.ndarray, config, record=None, progress=None):
    no_trace(record)
    n = len(boxes)
    if n > MAX_PRIMITIVES:
        raise ConfigError(f"exact clustering is O(n^2) and limited to {MAX_PRIMITIVES} primitives ({n} given); "
                          "use sweep, or PLOC with a large radius")
    if n == 1:
        return single_primitive(boxes, config)
    s = frame_scale(frame_exponent(boxes))
    lo, hi = boxes[:, 0] * s, boxes[:, 1] * s           # cluster boxes, one slot per cluster
    mp = np.arange(n)                                   # smallest primitive of each cluster
    node = np.arange(n)                                 # tree node of each slot (leaf k = primitive k)
    alive = np.ones(n, bool)
    nn = np.full(n, -1, np.int64)
    version = np.zeros(n, np.int64)
    m = 2 * n - 1
    left, right, leaf_prim = np.full(m, -1, np.int64), np.full(m, -1, np.int64), np.full(m, -1, np.int64)
    leaf_prim[:n] = np.arange(n)
    heap, ties = [], 0

    def search(x: int, slots: np.ndarray) -> None:
        """nn(x): the smallest (d, mp) over the other live clusters; push the candidate pair."""
        nonlocal ties
        others = slots[slots != x]
        d = union_area(lo[x], hi[x], lo[others], hi[others])
        best = d.min()
        tied = others[d == best]
        ties += len(tied) > 1
        y = int(tied[np.argmin(mp[tied])])
        nn[x] = y
        version[x] += 1
        a, b = sorted((int(mp[x]), int(mp[y])))
        heapq.heappush(heap, (float(best), a, b, x, y, int(version[x])))

    slots = np.arange(n)
    for x in range(n):
        search(x, slots)
    next_node, clusters = n, n
    while clusters > 1:
        _, _, _, x, y, ver = heapq.heappop(heap)
        if not (alive[x] and alive[y] and nn[x] == y and version[x] == ver):
            continue  # stale: x merged or found a new neighbour since this entry was pushed
        keep, gone = (x, y) if mp[x] < mp[y] else (y, x)
        left[next_node], right[next_node] = node[keep], node[gone]
        node[keep] = next_node
        next_node += 1
        lo[keep], hi[keep] = np.minimum(lo[keep], lo[gone]), np.maximum(hi[keep], hi[gone])
        alive[gone] = False
        clusters -= 1
        if clusters == 1:
            break
        slots = np.flatnonzero(alive)
        search(keep, slots)
        for z in slots[(nn[slots] == x) | (nn[slots] == y)]:
            if z != keep:
                search(int(z), slots)
        if progress is not None and clusters % 1024 == 0:
            progress(clusters)
    binary = canonical_binary(left, right, leaf_prim, next_node - 1, boxes)
    return finish(binary, boxes, config, iterations=n - 1, extra={"distance_ties": ties})
