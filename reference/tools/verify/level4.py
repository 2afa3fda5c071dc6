"""Level 4: the specification's own choices, recomputed from first principles.

The normalised frame and its exponent, the float32 centroid bounds and quantisation scales, the
Morton layout of the Config (plain, "nonflat", extended), the sort's index ties, the float32
distances bit for bit with the Config's tie rule, the scan-assigned node ids and the children's
order, the SAH collapse in float32 and the canonical BVH. With the scene and these, a trace is
what a fresh reference run records (the CLI compares that too, with `ploc compare`'s walk).
"""

from __future__ import annotations

import numpy as np

from ploc.reference.tools.verify.choices import Choices
from ploc.reference.tools.verify.data import TraceData
from ploc.reference.tools.verify.formulas import F, exponent_of, expected_codes, first_bit_difference, same_bits, surface_area
from ploc.reference.tools.verify.level3 import check_level3
from ploc.reference.tools.verify.report import LevelResult, Violation


def _first(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


def check_level4(t: TraceData, config: dict, spec: Choices, boxes, leaf_lo, leaf_hi, result: LevelResult, progress=None) -> None:
    factor = None
    if boxes is not None:
        e = exponent_of(boxes)
        if t.has("frame/exponent") and int(t["frame/exponent"][0]) != e:
            raise Violation("frame.exponent", f"exponent {int(t['frame/exponent'][0])}, max |x| = {float(np.max(np.abs(boxes)))!r} gives {e}",
                            values={"recorded": int(t["frame/exponent"][0]), "expected": e}, array="frame/exponent[0]")
        if not t.has("frame/exponent"):
            result.unchecked.append(f"the recorded frame exponent (no frame/exponent; the scene's is {e})")
        _check_morton(t, boxes * F(2.0**-e), config, result)
        factor = 2.0**-e
    elif t.has("frame/exponent"):
        factor = 2.0 ** -int(t["frame/exponent"][0])
        result.unchecked.append("the frame and the Morton codes against the input (no scene given)")
    else:
        result.unchecked.append("the frame, the Morton codes and the float32 distances (no scene, no frame/exponent)")
    if t.has("morton/codes", "sort/order"):
        codes, order = t["morton/codes"], t["sort/order"].astype(np.int64)
        sorted_codes = codes[order]
        bad = (sorted_codes[1:] == sorted_codes[:-1]) & (order[1:] < order[:-1])
        if bad.any():
            i = _first(bad)
            raise Violation("sort.index_ties", f"positions {i}, {i + 1} hold primitives {int(order[i])}, {int(order[i + 1])} of equal "
                            f"code {int(sorted_codes[i]):#x}", slot=i, primitive=int(order[i]), array=f"sort/order[{i}]")
    if factor is not None:
        check_level3(t, spec, leaf_lo, leaf_hi, factor, result, progress, strict=True)
    if t.has("iterations/offsets", "iterations/clusters", "iterations/nn", "iterations/new_node") and t.has_nodes():
        _check_ids(t)
    else:
        result.unchecked.append("the node ids and the children's order (needs iterations/clusters, nn, new_node and nodes/*)")
    if str(config["leaves"]) != "1" and not t.has_collapse() and not t.has_bvh():
        result.unchecked.append("the collapse (neither collapse/* nor bvh/* recorded)")
    elif t.has_nodes() and t.has("iterations/offsets", "sort/order") and (factor is not None or str(config["leaves"]) == "1"):
        _check_collapse_and_bvh(t, config, factor)
    else:
        result.unchecked.append("the collapse and the canonical BVH (needs nodes/*, iterations/offsets, sort/order and the frame)")


def _check_morton(t: TraceData, frame_boxes, config, result) -> None:
    names = ("morton/frame_lo", "morton/frame_hi", "morton/frame_scale", "morton/codes")
    if not t.has(*names):
        result.unchecked.append(f"the Morton layout's {', '.join(t.missing(*names))} (not recorded)")
    c = frame_boxes[:, 0] * F(0.5) + frame_boxes[:, 1] * F(0.5)
    lo, hi = c.min(axis=0) + F(0.0), c.max(axis=0) + F(0.0)  # x + 0.0 is +0.0 for x = -0.0
    for name, want in (("frame_lo", lo), ("frame_hi", hi)):
        if not t.has(f"morton/{name}"):
            continue
        got = t[f"morton/{name}"]
        if np.signbit(got[got == 0]).any() or not same_bits(got, want):
            raise Violation("frame.bounds", f"{name} {got.tolist()}, the centroid bounds are {want.tolist()}"
                            + (" (a -0.0 is written as +0.0)" if np.signbit(got[got == 0]).any() else ""),
                            values={"recorded": got, "expected": want}, array=f"morton/{name}")
    scale, want = expected_codes(c, lo, hi, frame_boxes, config)
    if t.has("morton/frame_scale") and not same_bits(t["morton/frame_scale"], scale):
        raise Violation("morton.scale", f"frame_scale {t['morton/frame_scale'].tolist()}, the layout gives {scale.tolist()}",
                        values={"recorded": t["morton/frame_scale"], "expected": scale}, array="morton/frame_scale")
    if not t.has("morton/codes"):
        return
    codes = t["morton/codes"]
    if codes.size and int(codes.max()) >> int(config["morton_bits"]):
        p = _first(codes >> np.uint64(int(config["morton_bits"])) != 0)
        raise Violation("morton.codes", f"code {int(codes[p]):#x} exceeds {config['morton_bits']} bits", primitive=p,
                        array=f"morton/codes[{p}]")
    wrong = np.flatnonzero(want != codes)
    if wrong.size:
        p = int(wrong[0])
        raise Violation("morton.codes", f"code {int(codes[p]):#x}, the specification's layout gives {int(want[p]):#x}",
                        primitive=p, values={"recorded": int(codes[p]), "expected": int(want[p])}, array=f"morton/codes[{p}]")


def _check_ids(t: TraceData) -> None:
    n = t.n
    left, right = t["nodes/left"], t["nodes/right"]
    offsets = t["iterations/offsets"]
    next_free = n - 1
    for k in range(t.iterations):
        base = int(offsets[k])
        clusters = t.iteration(k, "clusters").astype(np.int64)
        nn = t.iteration(k, "nn").astype(np.int64)
        new_node = t.iteration(k, "new_node").astype(np.int64)
        merging = new_node >= 0
        m = int(merging.sum())
        want = np.where(merging, next_free - m + np.cumsum(merging) - 1, -1)
        bad = want != new_node
        if bad.any():
            i = _first(bad)
            raise Violation("merge.ids", f"new_node {int(new_node[i])}, the scan counting down from {next_free - 1} gives {int(want[i])}",
                            iteration=k, slot=i, node=int(new_node[i]), values={"recorded": int(new_node[i]), "scan": int(want[i])},
                            array=f"iterations/new_node[{base + i}]")
        v = new_node[merging]
        a, b = clusters[merging], clusters[nn[merging]]
        bad = (left[v] != a) | (right[v] != b)
        if bad.any():
            j = _first(bad)
            i = int(np.flatnonzero(merging)[j])
            raise Violation("merge.children", f"node {int(v[j])} has children ({int(left[v[j]])}, {int(right[v[j]])}), the merge at slot {i} "
                            f"makes ({int(a[j])}, {int(b[j])})", iteration=k, slot=i, node=int(v[j]),
                            values={"recorded": [int(left[v[j]]), int(right[v[j]])], "expected": [int(a[j]), int(b[j])]},
                            array=f"nodes/left[{int(v[j])}]")
        next_free -= m


def _id_ranges(t: TraceData) -> list[tuple[int, int]]:
    """The interior ids each iteration made, first iteration first (its m merges: next-m .. next-1)."""
    counts = np.diff(t["iterations/offsets"]).astype(np.int64)
    merges = np.append(counts[:-1] - counts[1:], counts[-1:] - 1) if len(counts) else counts
    out, next_free = [], t.n - 1
    for m in merges.tolist():
        out.append((next_free - m, next_free))
        next_free -= m
    return out


def _check_collapse_and_bvh(t: TraceData, config: dict, factor: float | None) -> None:
    n = t.n
    m = 2 * n - 1
    left, right = t["nodes/left"].astype(np.int64), t["nodes/right"].astype(np.int64)
    s = F(factor if factor is not None else 1.0)
    lo, hi = t["nodes/lo"] * s, t["nodes/hi"] * s
    order = t["sort/order"].astype(np.int64)
    ranges = _id_ranges(t)
    leaves = str(config["leaves"])
    recorded = {f: t[f"collapse/{f}"] for f in ("primitives", "area", "cost_leaf", "cost_interior", "cost", "collapsible", "state", "new_id")} \
        if t.has_collapse() else None
    if leaves == "1":
        if recorded is not None:
            raise Violation("collapse.costs", "leaves=1 keeps the binary tree, yet a collapse was recorded", array="collapse/state")
        first = np.where(left < 0, np.arange(m) - (n - 1), -1)
        _check_bvh(t, dict(lo=t["nodes/lo"], hi=t["nodes/hi"], left=left, right=right, first=first,
                           count=(left < 0).astype(int), prims=order))
        return
    if recorded is None:
        raise Violation("collapse.costs", f"leaves={leaves} collapses, but no collapse was recorded", array="collapse/state")
    c_t, c_i = F(config["c_t"]), F(config["c_i"])
    cap = None if leaves == "adaptive" else int(leaves)
    area = surface_area(lo, hi)
    size = np.zeros(m, np.int64)
    cost_leaf = np.zeros(m, F)
    cost_interior = np.full(m, np.inf, F)
    cost = np.zeros(m, F)
    collapsible = np.ones(m, bool)
    leaf_ids = np.arange(n - 1, m)
    size[leaf_ids] = 1
    cost_leaf[leaf_ids] = (c_i * area[leaf_ids]) * F(1)
    cost[leaf_ids] = cost_leaf[leaf_ids]
    for a, b in ranges:  # children were made by earlier iterations (or are leaves)
        v = np.arange(a, b)
        l, r = left[v], right[v]
        size[v] = size[l] + size[r]
        cost_leaf[v] = (c_i * area[v]) * size[v].astype(F)
        cost_interior[v] = ((c_t * area[v]) + cost[l]) + cost[r]
        collapsible[v] = size[v] <= cap if cap is not None else cost_leaf[v] < cost_interior[v]
        cost[v] = np.where(collapsible[v], cost_leaf[v], cost_interior[v])
    state = np.zeros(m, np.uint8)  # 0 invalid, 1 interior, 2 leaf
    state[0] = 2 if m == 1 else 1  # the root is never a leaf, unless it is the only node
    start = np.zeros(m, np.int64)  # each node's first position in the tree's left-to-right leaf order
    for a, b in reversed(ranges):  # parents before children
        v = np.arange(a, b)
        l, r = left[v], right[v]
        inner = state[v] == 1
        for child in (l, r):
            state[child[inner]] = np.where(collapsible[child[inner]], 2, 1)
        start[l], start[r] = start[v], start[v] + size[l]
    valid = state != 0
    new_id = np.where(valid, np.cumsum(valid) - 1, -1)
    want = dict(primitives=size, area=area, cost_leaf=cost_leaf, cost_interior=cost_interior, cost=cost,
                collapsible=collapsible.astype(np.uint8), state=state, new_id=new_id)
    for name, values in want.items():
        got = recorded[name]
        bad = got.astype(np.float64) != np.asarray(values, np.float64)
        if bad.any():
            v = _first(bad)
            raise Violation("collapse.costs", f"{name} {got[v]}, recomputed {values[v]} (c_T={config['c_t']}, c_I={config['c_i']}, "
                            f"leaves={leaves})", node=v, values={name: got[v], "recomputed": values[v]}, array=f"collapse/{name}[{v}]")
    sequence = np.empty(n, np.int64)
    sequence[start[leaf_ids]] = order
    kept = np.flatnonzero(valid)
    is_leaf = state[kept] == 2
    count = np.where(is_leaf, size[kept], 0)
    firsts = start[kept[is_leaf]]
    counts = count[is_leaf]
    ends = np.cumsum(counts)
    prims = sequence[np.repeat(firsts - ends + counts, counts) + np.arange(int(ends[-1]) if len(ends) else 0)]
    _check_bvh(t, dict(lo=t["nodes/lo"][kept], hi=t["nodes/hi"][kept],
                       left=np.where(is_leaf, -1, new_id[np.maximum(left[kept], 0)]),
                       right=np.where(is_leaf, -1, new_id[np.maximum(right[kept], 0)]),
                       first=np.where(is_leaf, np.cumsum(count) - count, -1), count=count, prims=prims))


def _check_bvh(t: TraceData, want: dict) -> None:
    if not t.has_bvh():
        return
    for name, values in want.items():
        got = t[f"bvh/{name}"]
        values = np.asarray(values)
        if got.shape != values.shape:
            raise Violation("bvh.canonical", f"bvh/{name} has shape {got.shape}, the collapsed tree's {values.shape}",
                            array=f"bvh/{name}")
        i = first_bit_difference(got, values.astype(got.dtype))
        if i is not None:
            raise Violation("bvh.canonical", f"bvh/{name}[{i}] is {got[i].tolist()}, the collapsed tree's canonical layout has "
                            f"{values[i].tolist()}", node=i if name != "prims" else None, values={"recorded": got[i], "expected": values[i]},
                            array=f"bvh/{name}[{i}]")
