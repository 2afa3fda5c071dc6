"""ATRBVH: agglomerative treelet restructuring (Domingues and Pedrini, "Bounding volume hierarchy
optimization through agglomerative treelet restructuring", HPG 2015), on LBVH.

LBVH (hierarchy.py) is optimised by `passes` bottom-up passes. In each pass every node whose
subtree holds at least `treelet_size` primitives (Karras and Aila's γ, here equal to the treelet
size as in the authors' code) is visited after all nodes below it, and its treelet is rebuilt:

1. Form the treelet: start from the node's two children as treelet leaves and repeatedly
   replace the treelet leaf of largest surface area (an interior node) by its two children,
   until there are `treelet_size` leaves (Karras and Aila 2013). The expanded nodes are the
   treelet's internal nodes, the visited node first.
2. Cluster the treelet leaves agglomeratively: merge the closest pair, d = SA(union), until one
   remains (agglomerate.py: PLOC's float32 distance, tie rule lowest pair). The k-th merge of
   the t-1 merges reuses internal node t-2-k, so the last merge is the visited node itself.
3. Keep the new topology only if its SAH cost is lower: cost(leaf) = c_I · SA,
   cost(node) = (c_T · SA + cost(left)) + cost(right), float32 in the normalised frame, as in the
   authors' code (which compares the treelet root's new cost with its old one).

Because a treelet is replaced only when its cost falls, a pass never increases the binary tree's
SAH cost (up to the float32 rounding of the two costs compared); the tests check it pass by pass. With one pass and treelet_size = n only the root
qualifies and its treelet is every primitive, so the result is exact agglomerative clustering
whenever that is cheaper than LBVH (the tests' oracle). Nodes of one height run in lock-step;
the visiting order (by height, then id) serialises the authors' atomic-counter traversal
deterministically, which is valid because a treelet lies inside its root's subtree.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.geometry import F32, surface_area
from ploc.reference.tools.baselines.agglomerate import agglomerate
from ploc.reference.tools.baselines.hierarchy import heights, height_order, levels, radix_hierarchy
from ploc.reference.tools.baselines.tree import canonical_binary, finish, no_trace, single_primitive

TREELET_SIZE = 9
PASSES = 2


def subtree_sizes(left: np.ndarray, right: np.ndarray, root: int) -> np.ndarray:
    size = np.zeros(len(left), np.int64)
    for level in reversed(levels(left, right, root)):
        inner = left[level] >= 0
        size[level[~inner]] = 1
        v = level[inner]
        size[v] = size[left[v]] + size[right[v]]
    return size


def form_treelets(roots, t, left, right, area):
    """Step 1 for k roots at once: (k, t) treelet leaves and (k, t-1) internal nodes."""
    k = len(roots)
    leaves = np.zeros((k, t), np.int64)
    internal = np.zeros((k, t - 1), np.int64)
    leaves[:, 0], leaves[:, 1] = left[roots], right[roots]
    internal[:, 0] = roots
    rows = np.arange(k)
    for count in range(2, t):
        current = leaves[:, :count]
        expandable = left[current] >= 0
        score = np.where(expandable, area[current], -np.inf)
        j = np.argmax(score, axis=1)  # largest area first; ties: the first slot
        x = current[rows, j]
        assert np.all(expandable[rows, j]), "a subtree of at least t primitives always fills the treelet"
        leaves[rows, j], leaves[:, count] = left[x], right[x]
        internal[:, count - 1] = x
    return leaves, internal


def build_atrbvh(boxes: np.ndarray, config, record=None, progress=None, treelet_size: int = TREELET_SIZE,
                 passes: int = PASSES):
    no_trace(record)
    if treelet_size < 3 or passes < 0:
        raise ConfigError(f"ATRBVH needs treelet_size >= 3 and passes >= 0, got {treelet_size}, {passes}")
    n = len(boxes)
    if n == 1:
        return single_primitive(boxes, config)
    h = radix_hierarchy(boxes, config)
    left, right = h.left.copy(), h.right.copy()
    m = 2 * n - 1
    lo, hi = np.empty((m, 3), np.float32), np.empty((m, 3), np.float32)
    lo[n - 1:], hi[n - 1:] = h.frame_lo[h.order], h.frame_hi[h.order]
    for level in reversed(levels(left, right, 0)):
        v = level[left[level] >= 0]
        lo[v], hi[v] = np.minimum(lo[left[v]], lo[right[v]]), np.maximum(hi[left[v]], hi[right[v]])
    area = surface_area(lo, hi)
    c_t, c_i = F32(config.c_t), F32(config.c_i)
    t = treelet_size
    restructured = 0
    for _ in range(passes):
        cost = np.zeros(m, np.float32)
        cost[n - 1:] = c_i * area[n - 1:]
        size = subtree_sizes(left, right, 0)
        height = heights(left, right, 0)
        for nodes in height_order(height, np.arange(n - 1)):
            cost[nodes] = (c_t * area[nodes] + cost[left[nodes]]) + cost[right[nodes]]
            roots = nodes[size[nodes] >= t]
            if not roots.size:
                continue
            leaves, internal = form_treelets(roots, t, left, right, area)
            k = len(roots)
            s_lo, s_hi, active = lo[leaves], hi[leaves], np.ones((k, t), bool)
            s_node, s_cost = leaves.copy(), cost[leaves]
            new_left, new_right = np.zeros((k, t - 1), np.int64), np.zeros((k, t - 1), np.int64)
            new_lo, new_hi = np.zeros((k, t - 1, 3), np.float32), np.zeros((k, t - 1, 3), np.float32)
            new_cost = np.zeros((k, t - 1), np.float32)
            for step, (rows, a, b) in enumerate(agglomerate(s_lo, s_hi, active, np.ones(k, np.int64))):
                assert len(rows) == k, "every treelet merges once per step"
                slot = t - 2 - step
                new_left[:, slot], new_right[:, slot] = s_node[rows, a], s_node[rows, b]
                new_lo[:, slot], new_hi[:, slot] = s_lo[rows, a], s_hi[rows, a]
                merged = (c_t * surface_area(s_lo[rows, a], s_hi[rows, a]) + s_cost[rows, a]) + s_cost[rows, b]
                new_cost[:, slot] = merged
                s_node[rows, a] = internal[:, slot]
                s_cost[rows, a] = merged
            better = new_cost[:, 0] < cost[roots]  # step 3: only a cheaper treelet replaces the old one
            ids = internal[better].reshape(-1)
            left[ids], right[ids] = new_left[better].reshape(-1), new_right[better].reshape(-1)
            lo[ids], hi[ids] = new_lo[better].reshape(-1, 3), new_hi[better].reshape(-1, 3)
            area[ids] = surface_area(lo[ids], hi[ids])
            cost[ids] = new_cost[better].reshape(-1)
            restructured += int(better.sum())
        if progress is not None:
            progress(restructured)
    leaf_prim = np.full(m, -1, np.int64)
    leaf_prim[n - 1:] = h.order
    binary = canonical_binary(left, right, leaf_prim, 0, boxes)
    return finish(binary, boxes, config, iterations=passes,
                  extra={"treelet_size": t, "passes": passes, "treelets_restructured": restructured})
