"""The validator (docs/design.md §4): the invariants every execution's tests check.

A tree is valid when it is connected and acyclic with the root at 0 (every other node has exactly
one parent, a larger index than its parent, and is reachable), every primitive is in exactly one leaf, the leaf ranges tile the
primitive array, and every node box is exactly the union of its children's boxes (interior) or of
its primitives' boxes (leaf): containment with no tolerance, and tight, since every builder here
writes exact unions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ploc.reference.spec.bvh import Bvh, ragged_arange


@dataclass
class Verdict:
    errors: list[str] = field(default_factory=list)

    @property
    def valid(self) -> bool:
        return not self.errors

    def __bool__(self) -> bool:
        return self.valid

    def __str__(self) -> str:
        return "valid" if self.valid else "invalid: " + "; ".join(self.errors[:5])


def _first(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


def validate(bvh: Bvh, boxes: np.ndarray, tight: bool = True) -> Verdict:
    """Check `bvh` against the primitive boxes (N, 2, 3); returns every broken invariant found."""
    v = Verdict()
    n = len(boxes)
    m = bvh.node_count
    if m == 0:
        v.errors.append("the tree has no nodes")
        return v
    if bvh.primitive_count != n:
        v.errors.append(f"prims has {bvh.primitive_count} entries for {n} primitives")
        return v
    leaf = bvh.is_leaf
    if np.any(leaf != (bvh.right < 0)):
        v.errors.append(f"node {_first(leaf != (bvh.right < 0))} has exactly one child")
        return v
    interior = ~leaf

    # Structure: every node but the root has one parent; following parents reaches the root.
    children = np.concatenate([bvh.left[interior], bvh.right[interior]])
    if np.any((children < 1) | (children >= m)):
        v.errors.append("a child index is out of range or points at the root")
        return v
    parents = np.bincount(children, minlength=m)
    if parents[0] != 0 or np.any(parents[1:] != 1):
        bad = _first(parents[1:] != 1) + 1 if np.any(parents[1:] != 1) else 0
        v.errors.append(f"node {bad} has {parents[bad]} parents (a tree gives each node but the root one)")
        return v
    if np.any(bvh.left[interior] <= np.flatnonzero(interior)) or np.any(bvh.right[interior] <= np.flatnonzero(interior)):
        v.errors.append("a child index is not larger than its parent's (the canonical layout orders parents first)")
        return v
    # One parent each and m-1 edges: the graph is a tree exactly when every node is reachable
    # from the root. Breadth-first, one level per numpy step.
    reached = np.zeros(m, dtype=bool)
    frontier = np.array([0])
    while frontier.size:
        reached[frontier] = True
        inner = frontier[interior[frontier]]
        frontier = np.concatenate([bvh.left[inner], bvh.right[inner]])
    if not reached.all():
        v.errors.append(f"node {_first(~reached)} is not reachable from the root")
        return v

    # Primitives: leaf ranges tile prims, each primitive exactly once.
    counts, firsts = bvh.count[leaf], bvh.first[leaf]
    if np.any(counts < 1):
        v.errors.append(f"leaf {np.flatnonzero(leaf)[_first(counts < 1)]} is empty")
    if np.any(bvh.count[interior] != 0):
        v.errors.append(f"interior node {np.flatnonzero(interior)[_first(bvh.count[interior] != 0)]} holds primitives")
    order = np.argsort(firsts, kind="stable")
    ends = np.cumsum(counts[order])
    starts = np.concatenate([[0], ends[:-1]])
    if counts.sum() != n or np.any(firsts[order] != starts):
        v.errors.append("leaf ranges do not tile the primitive array")
    if np.any((bvh.prims < 0) | (bvh.prims >= n)) or np.any(np.bincount(bvh.prims.clip(0, n - 1), minlength=n) != 1):
        v.errors.append("prims is not a permutation: some primitive is missing or repeated")
    if v.errors:
        return v

    # Boxes: each node's box is the exact union of what it holds.
    expect_lo = np.empty_like(bvh.lo)
    expect_hi = np.empty_like(bvh.hi)
    leaf_ids = np.flatnonzero(leaf)
    owner = np.repeat(leaf_ids, bvh.count[leaf_ids])
    ranges = np.repeat(bvh.first[leaf_ids], bvh.count[leaf_ids]) + ragged_arange(bvh.count[leaf_ids])
    prim_lo, prim_hi = boxes[bvh.prims[ranges], 0], boxes[bvh.prims[ranges], 1]
    expect_lo[leaf_ids] = np.inf
    expect_hi[leaf_ids] = -np.inf
    np.minimum.at(expect_lo, owner, prim_lo)
    np.maximum.at(expect_hi, owner, prim_hi)
    # Each interior node against its children's stored boxes: a local check suffices, since the
    # leaves are checked against the primitives.
    inner = np.flatnonzero(interior)
    expect_lo[inner] = np.minimum(bvh.lo[bvh.left[inner]], bvh.lo[bvh.right[inner]])
    expect_hi[inner] = np.maximum(bvh.hi[bvh.left[inner]], bvh.hi[bvh.right[inner]])
    loose = np.any(bvh.lo > expect_lo, axis=1) | np.any(bvh.hi < expect_hi, axis=1)
    if np.any(loose):
        v.errors.append(f"node {_first(loose)} does not contain its children's or primitives' boxes")
    elif tight:
        slack = np.any(bvh.lo != expect_lo, axis=1) | np.any(bvh.hi != expect_hi, axis=1)
        if np.any(slack):
            v.errors.append(f"node {_first(slack)} box is not the exact union of what it holds")
    return v
