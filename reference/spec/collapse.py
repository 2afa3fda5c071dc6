"""Subtree collapsing (docs/design.md §1, step 5): turn the binary tree into one with multi-primitive leaves.

Bottom-up SAH costs (c_T, c_I from the Config, areas in the normalised frame, float32):

    cost_leaf(v)     = (c_I · SA(v)) · n(v)
    cost_interior(v) = ((c_T · SA(v)) + C(left)) + C(right)
    collapsible(v)   = cost_leaf < cost_interior      (adaptive: no size cap)
                     | n(v) <= k                       (fixed maximum leaf size k)
    C(v)             = cost_leaf if collapsible else cost_interior

A primitive's own leaf is always collapsible (cost_interior = inf). Top-down, the final leaves are
the highest collapsible nodes on each root path; the root is never a leaf (unless N = 1); nodes
below a leaf become invalid. The surviving nodes are compacted in index order (an exclusive scan
over the valid flags, so the root stays 0), leaves take their primitive ranges by an exclusive
scan over their sizes in that order, and each leaf lists its primitives in left-to-right order of
its binary subtree.

The sequential form walks nodes one at a time; the vectorized form does the same per batch of
nodes created by one PLOC iteration (a batch depends only on earlier batches), so it needs the
batch boundaries, which `creation_batches` derives from the tree.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.bvh import Bvh, ragged_arange
from ploc.reference.spec.geometry import F32, surface_area, surface_area_xyz, to_frame

# A binary node's state after the collapse (the trace's collapse/state): below a leaf, a collapsed
# leaf, or an interior node of the collapsed tree.
STATE_INVALID, STATE_INTERIOR, STATE_LEAF = 0, 1, 2

INF = F32(np.inf)


def collapse_decision(area, n, cost_l, cost_r, c_t, c_i, max_leaf):
    """(cost_leaf, cost_interior, collapsible) of one interior node, float32 in this order."""
    cost_leaf = (c_i * area) * n
    cost_interior = ((c_t * area) + cost_l) + cost_r
    collapsible = (n <= max_leaf) if max_leaf is not None else (cost_leaf < cost_interior)
    return cost_leaf, cost_interior, collapsible


def collapse_sequential(binary: Bvh, scale: np.float32, config, record=None, decide=collapse_decision) -> Bvh:
    m = binary.node_count
    n_prims = binary.primitive_count
    c_t, c_i, max_leaf = F32(config.c_t), F32(config.c_i), config.max_leaf_size
    left, right = binary.left.tolist(), binary.right.tolist()
    lo, hi = to_frame(binary.lo, scale), to_frame(binary.hi, scale)
    size = [0] * m
    area = [F32(0)] * m
    cost_leaf, cost_interior, cost = [F32(0)] * m, [INF] * m, [F32(0)] * m
    collapsible = [True] * m

    # Bottom-up: children have larger indices than their parent.
    for v in reversed(range(m)):
        area[v] = surface_area_xyz(*lo[v], *hi[v])
        if left[v] < 0:
            size[v] = 1
            cost_leaf[v] = (c_i * area[v]) * F32(1)
            cost[v] = cost_leaf[v]
            continue
        l, r = left[v], right[v]
        size[v] = size[l] + size[r]
        leaf, interior, decision = decide(area[v], F32(size[v]), cost[l], cost[r], c_t, c_i, max_leaf)
        cost_leaf[v], cost_interior[v], collapsible[v] = F32(leaf), F32(interior), bool(decision)
        cost[v] = cost_leaf[v] if collapsible[v] else cost_interior[v]

    # Top-down: the highest collapsible node on each root path becomes a leaf.
    state = [STATE_INVALID] * m
    state[0] = STATE_LEAF if m == 1 else STATE_INTERIOR
    for v in range(m):
        if left[v] < 0:
            continue
        for child in (left[v], right[v]):
            if state[v] == STATE_INTERIOR:
                state[child] = STATE_LEAF if collapsible[child] else STATE_INTERIOR

    # Compaction of the nodes, then the primitive ranges of the leaves in their new order.
    new_id, kept = [-1] * m, 0
    for v in range(m):
        if state[v] != STATE_INVALID:
            new_id[v] = kept
            kept += 1
    out = dict(lo=np.zeros((kept, 3), np.float32), hi=np.zeros((kept, 3), np.float32),
               left=np.full(kept, -1, np.int32), right=np.full(kept, -1, np.int32),
               first=np.full(kept, -1, np.int32), count=np.zeros(kept, np.int32), prims=[])
    for v in range(m):
        if state[v] == STATE_INVALID:
            continue
        u = new_id[v]
        out["lo"][u], out["hi"][u] = binary.lo[v], binary.hi[v]
        if state[v] == STATE_INTERIOR:
            out["left"][u], out["right"][u] = new_id[left[v]], new_id[right[v]]
        else:
            out["first"][u], out["count"][u] = len(out["prims"]), size[v]
            out["prims"].extend(_primitives_left_to_right(binary, v))
    assert len(out["prims"]) == n_prims
    if record is not None:
        record.collapse(primitives=size, area=area, cost_leaf=cost_leaf, cost_interior=cost_interior, cost=cost,
                        collapsible=collapsible, state=state, new_id=new_id)
    return Bvh(**out)


def _primitives_left_to_right(binary: Bvh, v: int) -> list[int]:
    prims, stack = [], [v]
    while stack:
        u = stack.pop()
        if binary.left[u] < 0:
            prims.append(int(binary.prims[binary.first[u]]))
        else:
            stack += [int(binary.right[u]), int(binary.left[u])]
    return prims


def height_batches(binary: Bvh) -> list[np.ndarray]:
    """Interior nodes grouped by height above the leaves, lowest first: each group's children lie
    in earlier groups or are leaves. For trees whose builder did not record its own batches."""
    interior = np.flatnonzero(binary.left >= 0)
    height = np.zeros(binary.node_count, np.int64)
    while True:  # one relaxation pass per level of the tree
        h = np.maximum(height[binary.left[interior]], height[binary.right[interior]]) + 1
        if np.array_equal(h, height[interior]):
            break
        height[interior] = h
    order = np.argsort(height[interior], kind="stable")
    bounds = np.flatnonzero(np.diff(height[interior][order])) + 1
    return np.split(interior[order], bounds) if interior.size else []


def collapse_vectorized(binary: Bvh, scale: np.float32, config, batches: list[np.ndarray], record=None) -> Bvh:
    """The same collapse, one numpy step per batch; `batches` lists interior ids bottom-up."""
    m, leaves = binary.node_count, binary.left < 0
    c_t, c_i, max_leaf = F32(config.c_t), F32(config.c_i), config.max_leaf_size
    left, right = binary.left, binary.right
    area = surface_area(to_frame(binary.lo, scale), to_frame(binary.hi, scale))
    size = np.where(leaves, 1, 0).astype(np.int64)
    cost_leaf = np.where(leaves, (c_i * area) * F32(1), F32(0)).astype(np.float32)
    cost_interior = np.full(m, INF, np.float32)
    cost = cost_leaf.copy()
    collapsible = np.ones(m, bool)

    for ids in batches:  # bottom-up
        l, r = left[ids], right[ids]
        size[ids] = size[l] + size[r]
        cost_leaf[ids], cost_interior[ids], collapsible[ids] = collapse_decision(
            area[ids], size[ids].astype(np.float32), cost[l], cost[r], c_t, c_i, max_leaf)
        cost[ids] = np.where(collapsible[ids], cost_leaf[ids], cost_interior[ids])

    # Top-down: states, and each node's first position in the left-to-right order of primitives.
    state = np.full(m, STATE_INVALID, np.uint8)
    state[0] = STATE_LEAF if m == 1 else STATE_INTERIOR
    start = np.zeros(m, np.int64)
    for ids in reversed(batches):
        l, r = left[ids], right[ids]
        inner = state[ids] == STATE_INTERIOR
        for child in (l, r):
            state[child] = np.where(inner, np.where(collapsible[child], STATE_LEAF, STATE_INTERIOR), STATE_INVALID)
        start[l] = start[ids]
        start[r] = start[ids] + size[l]
    left_to_right = np.empty(binary.primitive_count, np.int32)
    left_to_right[start[leaves]] = binary.prims[binary.first[leaves]]

    # Compaction of the nodes; leaf ranges by an exclusive scan over the leaf sizes.
    valid = state != STATE_INVALID
    new_id = np.where(valid, np.cumsum(valid) - 1, -1).astype(np.int32)
    kept = np.flatnonzero(valid)
    is_leaf = state[kept] == STATE_LEAF
    count = np.where(is_leaf, size[kept], 0).astype(np.int32)
    first = np.where(is_leaf, np.cumsum(count) - count, -1).astype(np.int32)
    leaf_nodes = kept[is_leaf]
    prims = left_to_right[np.repeat(start[leaf_nodes], size[leaf_nodes]) + ragged_arange(size[leaf_nodes])]
    if record is not None:
        record.collapse(primitives=size, area=area, cost_leaf=cost_leaf, cost_interior=cost_interior, cost=cost,
                        collapsible=collapsible, state=state, new_id=new_id)
    return Bvh(lo=binary.lo[kept], hi=binary.hi[kept],
               left=np.where(is_leaf, -1, new_id[left[kept]]), right=np.where(is_leaf, -1, new_id[right[kept]]),
               first=first, count=count, prims=prims)
