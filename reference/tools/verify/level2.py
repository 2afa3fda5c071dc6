"""Level 2: agglomerative clustering. Every node is the union of its children; each iteration
merges disjoint pairs of the clusters it started from, and the run ends at the root.

Nothing here asks how the pairs were chosen (that is level 3): only that the recorded clusters,
merges and nodes are one consistent bottom-up clustering of the sorted primitives.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.tools.verify.data import TraceData
from ploc.reference.tools.verify.formulas import first_bit_difference
from ploc.reference.tools.verify.report import LevelResult, Violation


def _first(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


def check_level2(t: TraceData, boxes: np.ndarray | None, boxes_from: str, leaves: str, result: LevelResult,
                 progress=None) -> None:
    n, checked = t.n, 0
    if not t.has_nodes():
        result.unchecked.append("node boxes and the merges' nodes (the trace lacks nodes/*)")
    else:
        checked += 1
        _check_tree(t, boxes, boxes_from, result)
    if t.has("iterations/offsets", "iterations/clusters") and t.has_nodes():
        checked += 1
        _check_iterations(t, progress)
    else:
        result.unchecked.append("the cluster arrays and their merges (needs iterations/offsets, iterations/clusters and nodes/*)")
    if t.has_bvh() and t.has("sort/order"):
        checked += 1
        _check_bvh_from_tree(t, leaves, result)
    else:
        result.unchecked.append("the final BVH against the binary tree (needs bvh/* and sort/order)")
    result.status = "absent" if not checked else ("partial" if result.unchecked else "pass")


def _check_tree(t: TraceData, boxes, boxes_from, result) -> None:
    n = t.n
    lo, hi, left, right = t["nodes/lo"], t["nodes/hi"], t["nodes/left"].astype(np.int64), t["nodes/right"].astype(np.int64)
    if boxes is not None and boxes_from != "the trace's leaf boxes" and t.has("sort/order"):
        order = t["sort/order"].astype(np.int64)
        for side, name in ((0, "lo"), (1, "hi")):
            got = (lo if side == 0 else hi)[n - 1:]
            i = first_bit_difference(got, boxes[order, side])
            if i is not None:
                raise Violation("tree.leaves", f"leaf {n - 1 + i} ({name}) is {got[i].tolist()}, primitive {int(order[i])} "
                                f"(position {i} of the sort) has {boxes[order[i], side].tolist()} ({boxes_from})",
                                node=n - 1 + i, primitive=int(order[i]), values={name: got[i], "primitive": boxes[order[i], side]},
                                array=f"nodes/{name}[{n - 1 + i}]")
    else:
        result.unchecked.append("leaf boxes against the input (no scene given or no sort/order)")
    inner = np.arange(max(n - 1, 0))
    l, r = left[inner], right[inner]
    for name, a, want in (("lo", lo, np.minimum(lo[l], lo[r])), ("hi", hi, np.maximum(hi[l], hi[r]))):
        i = first_bit_difference(a[inner], want)
        if i is not None:
            raise Violation("tree.union", f"node {i}'s {name} is {a[i].tolist()}, the union of children {int(l[i])} and "
                            f"{int(r[i])} gives {want[i].tolist()}", node=i, values={name: a[i], "union": want[i]},
                            array=f"nodes/{name}[{i}]")


def _check_iterations(t: TraceData, progress) -> None:
    n = t.n
    m = 2 * n - 1
    left, right = t["nodes/left"].astype(np.int64), t["nodes/right"].astype(np.int64)
    offsets = t["iterations/offsets"]
    made = np.zeros(m, np.int64)
    current = t.iteration(0, "clusters").astype(np.int64) if t.iterations else np.zeros(0, np.int64)
    if t.iterations:
        expected = np.arange(n - 1, 2 * n - 1)
        if not np.array_equal(np.sort(current), expected):
            i = _first(np.sort(current) != expected)
            raise Violation("iteration.clusters", f"the first cluster array is not the N leaves {n - 1} .. {2 * n - 2}",
                            iteration=0, slot=i, array=f"iterations/clusters[{i}]")
    for k in range(t.iterations):
        if progress:
            progress(int(offsets[k + 1]) - int(offsets[k]))
        mask = np.zeros(m, bool)
        mask[current] = True
        new_node = t.iteration(k, "new_node")
        nxt = t.iteration(k + 1, "clusters").astype(np.int64) if k + 1 < t.iterations else None
        if new_node is not None:
            slots = np.flatnonzero(new_node >= 0)
            new = new_node[slots].astype(np.int64)
            bad = left[new] < 0
            if bad.any():
                s = int(slots[_first(bad)])
                raise Violation("merge.disjoint", f"slot {s}'s new node {int(new_node[s])} is a leaf", iteration=k, slot=s,
                                node=int(new_node[s]), array=f"iterations/new_node[{int(offsets[k]) + s}]")
        else:
            if nxt is None:
                new = np.zeros(0, np.int64)  # the last iteration leaves the root; checked below
                slots = None
            else:
                next_mask = np.zeros(m, bool)
                next_mask[nxt] = True
                new = np.flatnonzero(next_mask & ~mask)
        children = np.concatenate([left[new], right[new]])
        owner = np.concatenate([new, new])
        bad = ~mask[children]
        if bad.any():
            j = _first(bad)
            where = dict(slot=int(slots[j % len(new)])) if slots is not None else {}
            raise Violation("merge.disjoint", f"node {int(owner[j])} merges node {int(children[j])}, which is not a cluster of "
                            f"the iteration", iteration=k, node=int(owner[j]), values={"child": int(children[j])}, **where)
        uses = np.bincount(children, minlength=m)
        bad = uses[children] > 1
        if bad.any():
            j = _first(bad)
            raise Violation("merge.disjoint", f"cluster {int(children[j])} takes part in {int(uses[children[j]])} merges",
                            iteration=k, node=int(children[j]), values={"merges": int(uses[children[j]])})
        made[new] += 1
        want = mask.copy()
        want[children] = False
        want[new] = True
        if nxt is not None:
            got = np.zeros(m, bool)
            got[nxt] = True
            if len(nxt) != int(want.sum()) or not np.array_equal(got, want):
                diff = np.flatnonzero(got != want)
                v = int(diff[0]) if diff.size else int(nxt[0])
                raise Violation("iteration.clusters", f"node {v} is {'in' if got[v] else 'not in'} iteration {k + 1}'s "
                                f"clusters, the merges of iteration {k} leave it {'in' if want[v] else 'out'}"
                                + ("" if diff.size else f" ({len(nxt)} clusters for {int(want.sum())})"),
                                iteration=k + 1, node=v)
            current = nxt
        else:
            current = np.flatnonzero(want)
    if t.iterations and new_node is None:
        return  # the last iteration's merges are not recorded: run.root is judged by level 3 from nn
    if t.iterations and current.tolist() != [0]:
        raise Violation("run.root", f"the run ends with clusters {current[:8].tolist()}, not the root [0]",
                        iteration=t.iterations - 1)
    bad = made[: n - 1] != 1
    if bad.any():
        v = _first(bad)
        raise Violation("run.root", f"interior node {v} is made {int(made[v])} times", node=v, values={"made": int(made[v])})


def _check_bvh_from_tree(t: TraceData, size: str, result) -> None:
    n = t.n
    count = t["bvh/count"]
    leaves = t["bvh/left"] < 0
    if size == "1":
        bad = leaves & (count != 1)
        if bad.any():
            v = _first(bad)
            raise Violation("bvh.from_tree", f"leaf {v} holds {int(count[v])} primitives, no collapse was declared (leaves 1)",
                            node=v, values={"count": int(count[v])})
        if len(count) != 2 * n - 1:
            raise Violation("bvh.from_tree", f"the BVH has {len(count)} nodes, the binary tree {2 * n - 1}")
    elif not t.has_collapse():
        result.unchecked.append("which subtrees the collapsed BVH's leaves are (no collapse/* recorded)")
    # with collapse/* recorded, level 4 rebuilds the collapsed BVH from the tree and compares it whole
