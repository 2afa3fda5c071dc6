"""Level 1: the final BVH is a valid BVH of the scene (boxes enclose, every primitive once)."""

from __future__ import annotations

import numpy as np

from ploc.reference.tools.verify.data import TraceData
from ploc.reference.tools.verify.report import LevelResult, Violation


def _first(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


def check_level1(t: TraceData, boxes: np.ndarray | None, boxes_from: str, result: LevelResult) -> None:
    if not t.has_bvh():
        result.status = "absent"
        result.unchecked.append(f"the final BVH (the trace lacks {', '.join(t.missing(*(f'bvh/{f}' for f in ('lo', 'hi', 'left', 'right', 'first', 'count', 'prims'))))})")
        return
    lo, hi = t["bvh/lo"], t["bvh/hi"]
    left, right, first, count, prims = (t[f"bvh/{f}"].astype(np.int64) for f in ("left", "right", "first", "count", "prims"))
    b, n = len(left), t.n
    own = np.arange(b)
    leaf = left < 0
    bad = leaf != (right < 0)
    if bad.any():
        v = _first(bad)
        raise Violation("bvh.tree", f"node {v} has one child (left {left[v]}, right {right[v]})", node=v, array=f"bvh/left[{v}]")
    for side, child in (("left", left), ("right", right)):
        bad = ~leaf & ((child <= own) | (child >= b))
        if bad.any():
            v = _first(bad)
            raise Violation("bvh.tree", f"node {v}'s {side} child is {child[v]}, not in ({v}, {b}) (a child's index is larger than its parent's)",
                            node=v, values={side: int(child[v])}, array=f"bvh/{side}[{v}]")
    parents = np.bincount(np.concatenate([left[~leaf], right[~leaf]]), minlength=b)
    bad = parents[1:] != 1
    if bad.any():
        v = _first(bad) + 1
        raise Violation("bvh.tree", f"node {v} has {int(parents[v])} parents", node=v, values={"parents": int(parents[v])})
    bad = leaf & ((count < 1) | (first < 0) | (first + count > n))
    if bad.any():
        v = _first(bad)
        raise Violation("bvh.tree", f"leaf {v} names primitives [{first[v]}, {first[v] + count[v]}) of {n}",
                        node=v, values={"first": int(first[v]), "count": int(count[v])}, array=f"bvh/first[{v}]")
    leaves = np.flatnonzero(leaf)
    counts = count[leaves]
    if int(counts.sum()) != n:  # before expanding the ranges: a hostile count must not cost N * B memory
        raise Violation("bvh.primitives", f"the leaves hold {int(counts.sum())} primitive entries for {n} primitives",
                        values={"entries": int(counts.sum()), "primitives": n})
    positions = np.repeat(first[leaves] - np.cumsum(counts) + counts, counts) + np.arange(int(counts.sum()))
    covered = np.bincount(positions, minlength=n)
    bad = covered != 1
    if bad.any():
        p = _first(bad)
        raise Violation("bvh.primitives", f"position {p} of bvh/prims is in {int(covered[p])} leaves", values={"leaves": int(covered[p])},
                        array=f"bvh/prims[{p}]")
    bad = (prims < 0) | (prims >= n)
    if bad.any():
        p = _first(bad)
        raise Violation("bvh.primitives", f"bvh/prims[{p}] is {prims[p]}, not a primitive of {n}", primitive=int(prims[p]), array=f"bvh/prims[{p}]")
    seen = np.bincount(prims, minlength=n)
    bad = seen != 1
    if bad.any():
        p = _first(bad)
        raise Violation("bvh.primitives", f"primitive {p} is in {int(seen[p])} leaves", primitive=p, values={"times": int(seen[p])})
    for side, child in (("left", left), ("right", right)):
        c = np.where(leaf, 0, child)
        bad = ~leaf & ((lo[c] < lo).any(axis=1) | (hi[c] > hi).any(axis=1))
        if bad.any():
            v = _first(bad)
            raise Violation("bvh.enclose", f"node {v}'s box {lo[v].tolist()}..{hi[v].tolist()} does not enclose its {side} child "
                            f"{int(child[v])}'s {lo[child[v]].tolist()}..{hi[child[v]].tolist()}", node=v,
                            values={"box": [lo[v], hi[v]], "child": int(child[v])}, array=f"bvh/lo[{v}]")
    if boxes is None:
        result.unchecked.append("leaf boxes against the primitives' boxes (no scene given, no scene/triangles, no leaf boxes)")
        result.status = "partial"
        return
    owner = np.repeat(leaves, counts)  # the leaf of each position of bvh/prims
    order_of_position = np.argsort(positions, kind="stable")
    owner = owner[order_of_position]
    p = prims
    bad = (boxes[p, 0] < lo[owner]).any(axis=1) | (boxes[p, 1] > hi[owner]).any(axis=1)
    if bad.any():
        i = _first(bad)
        v, q = int(owner[i]), int(p[i])
        raise Violation("bvh.leaf_boxes", f"leaf {v}'s box {lo[v].tolist()}..{hi[v].tolist()} does not enclose primitive {q}'s "
                        f"{boxes[q, 0].tolist()}..{boxes[q, 1].tolist()} ({boxes_from})", node=v, primitive=q,
                        values={"leaf": [lo[v], hi[v]], "primitive": boxes[q]})
    result.status = "pass"
    if boxes_from != "the scene":
        result.note = f"leaf boxes checked against {boxes_from}"
