"""From any builder's binary tree to the canonical BVH, then the shared collapse.

A builder describes its binary tree in its own numbering: `left`/`right` per node (-1 for a
leaf), `leaf_prim` per node (the primitive of a leaf, -1 for an interior node) and the root.
`canonical_binary` renumbers it breadth-first from the root (root 0, each level after the one
above, left child before right), which gives the canonical layout's one rule, children after
parents, and a numbering that depends only on the tree's shape. Node boxes are recomputed
bottom-up as exact float32 unions (min/max only), so the validator's tight check holds whatever
boxes the builder used internally. `finish` applies `Config.leaves` with PLOC's own vectorized
collapse, batched by height.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.bvh import Bvh
from ploc.reference.spec.collapse import collapse_vectorized, height_batches
from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.geometry import frame_exponent, frame_scale
from ploc.reference.spec.result import BuildOutput


def no_trace(record) -> None:
    """Baselines have no PLOC iterations to record; say so instead of writing an empty trace."""
    if record is not None:
        raise ConfigError("trace recording is only for PLOC executions (this builder is a baseline)")


def canonical_binary(left: np.ndarray, right: np.ndarray, leaf_prim: np.ndarray, root: int,
                     boxes: np.ndarray) -> Bvh:
    """Renumber a binary tree (one primitive per leaf) breadth-first from `root`, exact boxes."""
    leaf_prim = np.asarray(leaf_prim, np.int64)
    bvh = canonical_tree(left, right, np.maximum(leaf_prim, 0), (leaf_prim >= 0).astype(np.int64),
                         np.arange(len(leaf_prim)), root, boxes)
    if bvh.node_count != 2 * len(boxes) - 1:
        raise AssertionError(f"a binary tree over {len(boxes)} primitives has {2 * len(boxes) - 1} nodes, "
                             f"got {bvh.node_count}")
    return bvh


def canonical_leaves(children: dict[int, list[int]], leaves: dict[int, list[int]], root: int,
                     boxes: np.ndarray) -> Bvh:
    """The same for a tree given as {interior node: [left, right]} and {leaf: [primitives]} (any
    hashable node ids, e.g. the pointers a callback API hands out)."""
    ids = {node: k for k, node in enumerate([*children, *leaves])}
    m = len(ids)
    left, right = np.full(m, -1, np.int64), np.full(m, -1, np.int64)
    for node, kids in children.items():
        if len(kids) != 2:
            raise ValueError(f"node {node} has {len(kids)} children; the canonical BVH is binary")
        left[ids[node]], right[ids[node]] = ids[kids[0]], ids[kids[1]]
    flat, first, count = [], np.zeros(m, np.int64), np.zeros(m, np.int64)
    for node, prims in leaves.items():
        first[ids[node]], count[ids[node]] = len(flat), len(prims)
        flat.extend(prims)
    return canonical_tree(left, right, first, count, np.array(flat, np.int64), ids[root], boxes)


def canonical_tree(left, right, leaf_first, leaf_count, leaf_prims, root: int, boxes: np.ndarray) -> Bvh:
    """Core of both: leaf v holds leaf_prims[leaf_first[v] : leaf_first[v] + leaf_count[v]]."""
    left, right = np.asarray(left, np.int64), np.asarray(right, np.int64)
    leaf_first, leaf_count = np.asarray(leaf_first, np.int64), np.asarray(leaf_count, np.int64)
    levels, frontier = [], np.array([root], np.int64)
    while frontier.size:  # one breadth-first level per step, left child before right
        levels.append(frontier)
        inner = frontier[left[frontier] >= 0]
        frontier = np.stack([left[inner], right[inner]], axis=1).reshape(-1)
    old = np.concatenate(levels)
    m = len(old)
    new_id = np.full(len(left), -1, np.int64)
    new_id[old] = np.arange(m)
    is_leaf = left[old] < 0
    out_left = np.where(is_leaf, -1, new_id[np.maximum(left[old], 0)])
    out_right = np.where(is_leaf, -1, new_id[np.maximum(right[old], 0)])
    count = np.where(is_leaf, leaf_count[old], 0)
    first = np.where(is_leaf, np.cumsum(count) - count, -1)
    leaf_nodes = old[is_leaf]
    within = np.arange(count.sum()) - np.repeat(first[is_leaf], count[is_leaf])
    prims = leaf_prims[np.repeat(leaf_first[leaf_nodes], count[is_leaf]) + within]
    if np.any(count[is_leaf] < 1) or len(prims) != len(boxes) or np.any(np.bincount(prims, minlength=len(boxes)) != 1):
        raise AssertionError("the builder's leaves do not hold every primitive exactly once")

    lo = np.empty((m, 3), np.float32)
    hi = np.empty((m, 3), np.float32)
    starts = first[is_leaf]
    lo[is_leaf] = np.minimum.reduceat(boxes[prims, 0], starts, axis=0)
    hi[is_leaf] = np.maximum.reduceat(boxes[prims, 1], starts, axis=0)
    end = m
    for level in reversed(levels):  # bottom-up: a level's children lie in the levels below it
        ids = np.arange(end - len(level), end)
        end -= len(level)
        inner = ids[~is_leaf[ids]]
        lo[inner] = np.minimum(lo[out_left[inner]], lo[out_right[inner]])
        hi[inner] = np.maximum(hi[out_left[inner]], hi[out_right[inner]])
    return Bvh(lo=lo, hi=hi, left=out_left, right=out_right, first=first, count=count, prims=prims)


def finish(binary: Bvh, boxes: np.ndarray, config, iterations: int = 0, extra: dict | None = None) -> BuildOutput:
    """Apply the leaf policy with PLOC's collapse and wrap the result as an execution's output."""
    exponent = frame_exponent(boxes)
    if config.collapses:
        bvh = collapse_vectorized(binary, frame_scale(exponent), config, height_batches(binary))
    else:
        bvh = binary
    return BuildOutput(bvh=bvh, binary=binary, iterations=iterations, frame_exponent=exponent, extra=extra or {})


def single_primitive(boxes: np.ndarray, config) -> BuildOutput:
    """N = 1: the tree is one leaf (every builder's trivial path)."""
    binary = Bvh(lo=boxes[:, 0], hi=boxes[:, 1], left=[-1], right=[-1], first=[0], count=[1], prims=[0])
    return finish(binary, boxes, config)
