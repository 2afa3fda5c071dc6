"""Level 3: PLOC. Per iteration, each cluster's nearest neighbour is the minimum of the declared
distance over the declared window under the declared tie rule; exactly the mutual pairs merge;
the compaction keeps the slot order; the Morton order follows the recorded codes.

One pass over the iterations, each checked whole with numpy: the window is walked by offset
(1 .. r), each offset one vectorized surface area for every slot at once, and a distance
d(i, i+o) serves both i and i+o. Memory is a few arrays of one iteration's cluster count.

Where the trace lacks the cluster arrays, they are rebuilt from nn by the rules themselves (the
mutual pairs merge into the lower slot, the compaction keeps the order; the new node ids by the
format's scan where iterations/new_node is absent too), and the boxes from the unions.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.tools.verify.choices import Choices
from ploc.reference.tools.verify.data import TraceData
from ploc.reference.tools.verify.formulas import F, tie_key, union_area
from ploc.reference.tools.verify.report import LevelResult, Violation

# Level 3 allows for another evaluation order of the same formula: distances within these
# relative tolerances count as equal (and either choice between them is accepted). Level 4
# (the specification's float32) allows nothing.
RECORDED_TOLERANCE = 2.0**-20   # the recorded float32 distance against the recomputed one
COMPARE_TOLERANCE = {"float32": 2.0**-20, "float64": 2.0**-40}


def _first(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


def frame_factor(t: TraceData, boxes, choices: Choices, exponent_of) -> float:
    if choices.frame == "input":
        return 1.0
    if t.has("frame/exponent"):
        return 2.0 ** -int(t["frame/exponent"][0])
    return 2.0 ** -exponent_of(boxes)


def check_sort(t: TraceData, choices: Choices, result: LevelResult) -> None:
    if choices.morton == "unrecorded" or not t.has("morton/codes", "sort/order"):
        result.unchecked.append("the Morton order (no morton/codes recorded)" if choices.morton == "unrecorded" or not t.has("morton/codes")
                                else "the Morton order (no sort/order)")
        return
    codes = t["morton/codes"][t["sort/order"].astype(np.int64)]
    bad = codes[1:] < codes[:-1]
    if bad.any():
        i = _first(bad)
        order = t["sort/order"]
        raise Violation("sort.codes", f"positions {i} and {i + 1} hold codes {int(codes[i]):#x} > {int(codes[i + 1]):#x} "
                        f"(primitives {int(order[i])}, {int(order[i + 1])})", slot=i, primitive=int(order[i]),
                        values={"codes": [int(codes[i]), int(codes[i + 1])]}, array=f"sort/order[{i}]")


def check_level3(t: TraceData, choices: Choices, leaf_lo, leaf_hi, factor: float, result: LevelResult,
                 progress=None, strict: bool = False) -> None:
    """`leaf_lo`, `leaf_hi`: the sorted primitives' boxes (input coordinates), where known.
    `strict`: the specification's float32, exact (level 4's nn.float32 runs this walk so)."""
    n = t.n
    if not t.has("iterations/offsets", "iterations/nn"):
        result.unchecked.append("the nearest-neighbour search, merges and compaction (the trace lacks iterations/nn)")
        return
    if t.iterations == 0:
        if n != 1:
            raise Violation("run.root", f"no iteration recorded for {n} primitives: the loop runs while more than one cluster remains")
        return
    has_clusters = t.has("iterations/clusters")
    nodes = t.has_nodes()
    if not (has_clusters and nodes) and leaf_lo is None:
        result.unchecked.append("the nearest-neighbour search (no cluster boxes: needs nodes/*, or the leaf boxes from the scene and sort/order)")
        return
    if not has_clusters:
        result.unchecked.append("iterations/clusters: rebuilt from nn by the merge and compaction rules")
    if not t.has("iterations/distance"):
        result.unchecked.append("the recorded distances (no iterations/distance)")
    dtype = np.float64 if choices.distance == "float64" and not strict else F
    tol = 0.0 if strict else COMPARE_TOLERANCE[choices.distance]
    ties = choices.ties
    offsets = t["iterations/offsets"]
    node_lo, node_hi = (t["nodes/lo"], t["nodes/hi"]) if nodes else (None, None)
    clusters = t.iteration(0, "clusters").astype(np.int64) if has_clusters else np.arange(n - 1, 2 * n - 1)
    lo_state, hi_state = leaf_lo, leaf_hi
    next_free = n - 1
    rebuilt_left = np.full(2 * n - 1, -1, np.int64) if not has_clusters else None
    rebuilt_right = rebuilt_left.copy() if rebuilt_left is not None else None
    K = t.iterations
    for k in range(K):
        c = int(offsets[k + 1] - offsets[k])
        base = int(offsets[k])
        if progress:
            progress(c)
        if has_clusters:
            clusters = t.iteration(k, "clusters").astype(np.int64)
        from_nodes = has_clusters and nodes
        if from_nodes:
            lo, hi = node_lo[clusters], node_hi[clusters]
        else:
            lo, hi = lo_state, hi_state
        if len(clusters) != c:
            raise Violation("compaction.order", f"iteration {k} holds {c} entries, the compaction left {len(clusters)} clusters",
                            iteration=k, values={"entries": c, "clusters": len(clusters)})
        r = choices.radius_at(k)
        slots = np.arange(c)
        nn = t.iteration(k, "nn").astype(np.int64)
        bad = (nn < 0) | (nn >= c) | (nn == slots) | (np.abs(nn - slots) > r)
        if bad.any():
            i = _first(bad)
            raise Violation("nn.window", f"nn {int(nn[i])} is outside the window of radius {r} (or the slot itself) among {c} clusters",
                            iteration=k, slot=i, node=int(clusters[i]), values={"nn": int(nn[i]), "radius": r, "clusters": c},
                            array=f"iterations/nn[{base + i}]")
        flo, fhi = (lo.astype(dtype) * dtype(factor), hi.astype(dtype) * dtype(factor))
        d_nn = union_area(flo, fhi, flo[nn], fhi[nn], dtype)
        recorded = t.iteration(k, "distance")
        if recorded is not None:
            if strict:
                wrong = np.flatnonzero(d_nn.view(np.uint32) != recorded.view(np.uint32))
            else:
                wrong = np.flatnonzero(~(np.abs(recorded.astype(np.float64) - d_nn) <= RECORDED_TOLERANCE * np.abs(d_nn.astype(np.float64))))
            if wrong.size:
                i = int(wrong[0])
                rule = "nn.float32" if strict else "nn.distance"
                raise Violation(rule, f"distance {recorded[i]} to nn {int(nn[i])}, the {np.dtype(dtype).name} surface area of the "
                                f"union is {d_nn[i]}", iteration=k, slot=i, node=int(clusters[i]),
                                values={"recorded": float(recorded[i]), "recomputed": float(d_nn[i]), "nn": int(nn[i])},
                                array=f"iterations/distance[{base + i}]")
        key_nn = tie_key(slots, nn, ties) if ties != "unspecified" else None
        limit = d_nn * dtype(1.0 - tol) if tol else d_nn
        reach = min(r, c - 1)
        found = None  # (slot, candidate, distance): the lowest slot that a candidate beats
        for o in range(1, reach + 1):
            d = union_area(flo[:-o], fhi[:-o], flo[o:], fhi[o:], dtype)  # d(i, i+o) for i < c - o
            for mine, other in ((slice(0, c - o), slice(o, c)), (slice(o, c), slice(0, c - o))):  # i -> i+o, then i+o -> i
                beats = d < limit[mine]
                if ties != "unspecified":
                    equal = np.flatnonzero(d == d_nn[mine])  # the tie rule decides only among equal distances
                    if equal.size:
                        i, j = slots[mine][equal], slots[other][equal]
                        beats[equal] |= tie_key(i, j, ties) < key_nn[i]
                if beats.any():
                    x = _first(beats)
                    s_, cand = int(slots[mine][x]), int(slots[other][x])
                    if found is None or s_ < found[0]:
                        found = (s_, cand, d[x])
        if found is not None:
            s, cand, dc = found
            rule = "nn.float32" if strict else "nn.minimum"
            raise Violation(rule, f"candidate {cand} (distance {dc}) beats nn {int(nn[s])} (distance {d_nn[s]}) "
                            f"under the {ties} tie rule, radius {r}", iteration=k, slot=s, node=int(clusters[s]),
                            values={"candidate": cand, "candidate_distance": float(dc), "nn": int(nn[s]),
                                    "nn_distance": float(d_nn[s]), "radius": r, "ties": ties},
                            array=f"iterations/nn[{base + s}]")
        if strict and from_nodes:
            continue  # level 4 re-walks only the search; the merges were judged at level 3 (and pass again)
        mutual = nn[nn] == slots
        merging = mutual & (slots < nn)
        kept = ~(mutual & (slots > nn))
        m = int(merging.sum())
        new_node = t.iteration(k, "new_node")
        if new_node is not None:
            bad = (new_node >= 0) != merging
            if bad.any():
                i = _first(bad)
                what = (f"slot {i} merges with {int(nn[i])}, whose nn is {int(nn[nn[i]])}: not a mutual pair" if new_node[i] >= 0 and not mutual[i]
                        else f"slot {i} and {int(nn[i])} are a mutual pair but slot {i} records no merge" if merging[i]
                        else f"slot {i} records a merge, but it is the upper slot of its pair")
                raise Violation("merge.mutual", what, iteration=k, slot=i, node=int(clusters[i]),
                                values={"nn": int(nn[i]), "nn_of_nn": int(nn[nn[i]]), "new_node": int(new_node[i])},
                                array=f"iterations/new_node[{base + i}]")
        if m == 0:
            raise Violation("run.progress", f"no mutual pair among {c} clusters", iteration=k, values={"clusters": c})
        next_position = t.iteration(k, "next_position")
        if next_position is not None:
            want = np.where(kept, np.cumsum(kept) - 1, -1)
            bad = want != next_position
            if bad.any():
                i = _first(bad)
                raise Violation("compaction.order", f"next_position {int(next_position[i])}, keeping the slot order gives {int(want[i])}",
                                iteration=k, slot=i, node=int(clusters[i]), values={"next_position": int(next_position[i]), "order": int(want[i])},
                                array=f"iterations/next_position[{base + i}]")
        ids = new_node.astype(np.int64) if new_node is not None else np.where(merging, next_free - m + np.cumsum(merging) - 1, -1)
        following = np.where(merging, ids, clusters)[kept]
        if rebuilt_left is not None:
            v = ids[merging]
            rebuilt_left[v], rebuilt_right[v] = clusters[merging], clusters[nn[merging]]
        next_free -= m
        if k + 1 < K:
            if int(offsets[k + 2] - offsets[k + 1]) != len(following):
                raise Violation("compaction.order", f"iteration {k + 1} holds {int(offsets[k + 2] - offsets[k + 1])} clusters, "
                                f"iteration {k}'s {m} merges of {c} leave {len(following)}", iteration=k + 1)
            if has_clusters:
                got = t.iteration(k + 1, "clusters").astype(np.int64)
                bad = got != following
                if bad.any() and new_node is not None:
                    i = _first(bad)
                    raise Violation("compaction.order", f"slot {i} of iteration {k + 1} holds node {int(got[i])}, compacting "
                                    f"iteration {k} in slot order gives {int(following[i])}", iteration=k + 1, slot=i,
                                    node=int(got[i]), values={"recorded": int(got[i]), "order": int(following[i])},
                                    array=f"iterations/clusters[{int(offsets[k + 1]) + i}]")
        elif len(following) != 1:
            raise Violation("run.root", f"the last iteration leaves {len(following)} clusters, not one", iteration=k)
        if not from_nodes:
            ulo, uhi = np.minimum(lo, lo[nn]), np.maximum(hi, hi[nn])
            lo_state = np.where(merging[:, None], ulo, lo)[kept]
            hi_state = np.where(merging[:, None], uhi, hi)[kept]
        clusters = following
    if rebuilt_left is not None and nodes:
        inner = np.arange(n - 1)
        a = np.minimum(rebuilt_left[inner], rebuilt_right[inner])
        b = np.maximum(rebuilt_left[inner], rebuilt_right[inner])
        la, lb = t["nodes/left"][inner], t["nodes/right"][inner]
        bad = (a != np.minimum(la, lb)) | (b != np.maximum(la, lb))
        if bad.any():
            v = _first(bad)
            raise Violation("tree.matches_merges", f"node {v} has children ({int(la[v])}, {int(lb[v])}), the merges rebuilt from nn "
                            f"make ({int(rebuilt_left[v])}, {int(rebuilt_right[v])})", node=v, array=f"nodes/left[{v}]")
