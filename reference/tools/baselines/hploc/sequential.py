"""H-PLOC, the specification (package docstring: what H-PLOC is): plain loops.

The LBVH is visited children first. A node's clusters are its left child's followed by its right
child's; while there are more than the node's target (the budget, or 1 at the root), one PLOC
iteration runs over them with PLOC's own sequential steps: every cluster's nearest neighbour in
the window of radius r (sequential.nearest_neighbour, with the tie rule), merges of mutual pairs
(sequential.merges_at: the lower slot creates the node, left child = its cluster), and the
compaction that keeps the survivors in order, the merged cluster in the lower slot.

Node ids: primitive p is node p, new nodes count up from n in creation order; tree.py then
renumbers the tree canonically, so the ids do not reach the result.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.geometry import F32
from ploc.reference.spec.sequential import merges_at, nearest_neighbour, union
from ploc.reference.tools.baselines.hierarchy import radix_hierarchy
from ploc.reference.tools.baselines.hploc import BUDGET, check
from ploc.reference.tools.baselines.tree import canonical_binary, finish, no_trace, single_primitive


def children_first(left: list[int], right: list[int], root: int) -> list[int]:
    """Every node after both its children (a reversed root-right-left preorder)."""
    out, stack = [], [root]
    while stack:
        v = stack.pop()
        out.append(v)
        if left[v] >= 0:
            stack.append(left[v])
            stack.append(right[v])
    return out[::-1]


def ploc_iteration(clusters: list, radius: int, ties: str, new_node) -> tuple[list, int]:
    """One PLOC iteration over a node's clusters [(node, frame box)]: (survivors, distances
    evaluated; window_pairs)."""
    boxes = [box for _, box in clusters]
    nn = [nearest_neighbour(i, boxes, radius, ties)[0] for i in range(len(clusters))]
    out = []
    for i, (node, box) in enumerate(clusters):
        if merges_at(i, nn):
            partner, partner_box = clusters[nn[i]]
            merged = union(box, partner_box)
            out.append((new_node(node, partner), merged))
        elif not (nn[nn[i]] == i and nn[i] < i):  # else its partner's merge emptied slot i
            out.append((node, box))
    return out, window_pairs(len(boxes), radius)


def window_pairs(c: int, radius: int) -> int:
    """Distances one iteration evaluates over c clusters: the pairs (i, i+o), 1 <= o <= r (each
    once, as the vectorized twin and a GPU evaluate them)."""
    return sum(c - o for o in range(1, min(radius, c - 1) + 1))


def build_hploc_sequential(boxes: np.ndarray, config, record=None, progress=None, budget: int = BUDGET):
    no_trace(record)
    check(config, budget)
    n = len(boxes)
    if n == 1:
        return single_primitive(boxes, config)
    h = radix_hierarchy(boxes, config)
    lbvh_left, lbvh_right = h.left.tolist(), h.right.tolist()
    order = h.order.tolist()
    frame_box = [tuple(F32(v) for v in (*h.frame_lo[p], *h.frame_hi[p])) for p in range(n)]

    left, right = [-1] * (2 * n - 1), [-1] * (2 * n - 1)

    def new_node(a: int, b: int) -> int:
        node = n + new_node.count
        new_node.count += 1
        left[node], right[node] = a, b
        return node

    new_node.count = 0
    clusters_of, iterations, evaluated = {}, 0, 0
    for v in children_first(lbvh_left, lbvh_right, 0):
        if lbvh_left[v] < 0:
            p = order[v - (n - 1)]
            clusters_of[v] = [(p, frame_box[p])]
            continue
        clusters = clusters_of.pop(lbvh_left[v]) + clusters_of.pop(lbvh_right[v])
        target = 1 if v == 0 else budget
        while len(clusters) > target:
            clusters, work = ploc_iteration(clusters, config.radius, config.ties, new_node)
            iterations += 1
            evaluated += work
        clusters_of[v] = clusters
        if progress is not None and v == 0:
            progress(1)
    (root, _), = clusters_of[0]
    leaf_prim = np.full(2 * n - 1, -1, np.int64)
    leaf_prim[:n] = np.arange(n)
    binary = canonical_binary(np.array(left), np.array(right), leaf_prim, root, boxes)
    return finish(binary, boxes, config, iterations=iterations,
                  extra={"budget": budget, "distance_evaluations": evaluated})
