"""A first-principles checker of a recorded PLOC run (Meister and Bittner 2018, Algorithm 1).

It reads a trace (the format of ploc.reference.spec.trace is the contract) and the input boxes,
and recomputes every decision from the rules as the paper and docs/design state them, with its
own float32 arithmetic: nothing is imported from ploc.reference.spec.geometry, morton, collapse,
sequential or vectorized. So a bug in those files, shared by every execution that mirrors them,
still shows here. What is checked, step by step:

- frame: E with max|x| * 2^-E in [0.5, 1) (clamped to +-126, 0 for all zeros); the centroid
  bounds in that frame with a -0.0 bound written as +0.0; the quantisation scales 2^k / extent;
- Morton codes in each layout (plain, flat axes left out, extended with size bits; see
  expected_codes): cell q = min(floor((c - lo) * scale), 2^k - 1), bits interleaved x first; the
  order sorts by (code, primitive index);
- leaves: node N-1+i holds the box of the i-th sorted primitive, bit for bit;
- per iteration k: every nn lies in the window |nn - i| <= radius_at(k) (the schedule read from
  the Config, GROW's formula stated here), its distance is SA(box_i u box_nn) and no candidate
  of the window is smaller under the tie rule; the mutual pairs merge into the ids a prefix scan
  counting down from N-2 gives (so the last merge is the root, node 0); the new node's children
  and box follow; the compaction keeps order and the next iteration starts from it;
- collapse: sizes, areas, both SAH costs with the Config's c_T and c_I, the decisions, the
  top-down states and the node compaction; then the final BVH arrays.

The float32 formulas, each in one evaluation order (numpy float32, no FMA):
    SA(box)          = 2 * ((dx*dy + dy*dz) + dz*dx),   d = hi - lo
    centroid         = lo*0.5 + hi*0.5                   (in the normalised frame)
    cost_leaf(v)     = (c_I * SA(v)) * n(v)
    cost_interior(v) = ((c_T * SA(v)) + C(left)) + C(right)    (inf for a primitive's own leaf)
Tie rules, smaller key wins among equal distances:
    "robust": (|j - i|, 0 if j is on i's preferred side else 1); even i prefers i+1, odd i i-1
    "paper":  j, the lowest slot index
"""

from __future__ import annotations

import math

import numpy as np

F = np.float32


class TraceViolation(AssertionError):
    """The trace breaks a rule of the algorithm; the message names the step and the place."""


def fail(step: str, message: str) -> None:
    raise TraceViolation(f"{step}: {message}")


# ---- the float32 formulas, written out here -------------------------------------------------

def surface_area(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """SA = 2*((dx*dy + dy*dz) + dz*dx), every operation a float32 one, in this order."""
    lo, hi = np.asarray(lo, F), np.asarray(hi, F)
    dx, dy, dz = hi[..., 0] - lo[..., 0], hi[..., 1] - lo[..., 1], hi[..., 2] - lo[..., 2]
    xy = dx * dy
    yz = dy * dz
    zx = dz * dx
    return F(2.0) * ((xy + yz) + zx)


def exponent_of(boxes: np.ndarray) -> int:
    largest = float(np.max(np.abs(boxes))) if boxes.size else 0.0
    if largest == 0.0:
        return 0
    _, e = math.frexp(largest)  # largest = m * 2^e with m in [0.5, 1)
    return max(-126, min(126, e))


def grow_radius(radius: int, k: int) -> int:
    """The "grow" schedule: radius 1 in iterations 0, 1 and 2, then k - 1, capped at the radius."""
    return min(radius, max(1, k - 1))


def radius_of(config, k: int) -> int:
    expected = config.radius if config.radius_schedule == "fixed" else grow_radius(config.radius, k)
    if config.radius_at(k) != expected:  # the Config's schedule is read, and held to this statement
        fail("schedule", f"Config.radius_at({k}) = {config.radius_at(k)}, the schedule says {expected}")
    return expected


def tie_key(i: np.ndarray, j: np.ndarray, ties: str) -> np.ndarray:
    """An integer key per candidate: smaller wins among equal distances."""
    if ties == "paper":
        return j.astype(np.int64)
    preferred = np.where(i % 2 == 0, j > i, j < i)
    return 2 * np.abs(j - i).astype(np.int64) + np.where(preferred, 0, 1)


def same_bits(a, b) -> bool:
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


# ---- the checker ----------------------------------------------------------------------------

def check_trace(trace, boxes: np.ndarray, config=None) -> None:
    """Raise TraceViolation at the first rule the recorded run breaks; `boxes` is the (N, 2, 3) input."""
    config = config or trace.config
    A = trace.arrays
    boxes = np.asarray(boxes, F)
    n = len(boxes)
    if trace.primitives != n:
        fail("input", f"trace has {trace.primitives} primitives, the scene {n}")
    e = exponent_of(boxes)
    if int(A["frame/exponent"][0]) != e:
        fail("frame", f"exponent {int(A['frame/exponent'][0])}, expected {e} (max |x| = {np.max(np.abs(boxes))!r})")
    s = F(2.0**-e)
    _check_morton(A, boxes * s, config, n)
    order = A["sort/order"]
    _check_leaves(A, boxes, order, n)
    _check_iterations(trace, config, s, n)
    _check_collapse_and_bvh(trace, config, s, n)


def _check_morton(A, frame_boxes, config, n):
    c = frame_boxes[:, 0] * F(0.5) + frame_boxes[:, 1] * F(0.5)
    lo, hi = c.min(axis=0) + F(0.0), c.max(axis=0) + F(0.0)  # x + 0.0 is +0.0 for x = -0.0
    for name, want in (("frame_lo", lo), ("frame_hi", hi)):
        got = A[f"morton/{name}"]
        if np.signbit(got[got == 0]).any():
            fail("frame", f"{name} {got.tolist()} holds -0.0: a bound is written as +0.0")
        if not same_bits(got, want):
            fail("frame", f"{name} {got.tolist()}, the centroid bounds are {want.tolist()}")
    codes, order = A["morton/codes"].astype(np.uint64), A["sort/order"].astype(np.int64)
    if sorted(order.tolist()) != list(range(n)):
        fail("sort", "order is not a permutation of the primitives")
    key = list(zip(codes[order].tolist(), order.tolist()))
    if key != sorted(key):
        first = next(i for i in range(n - 1) if key[i] > key[i + 1])
        fail("sort", f"positions {first}, {first + 1} are out of (code, index) order: {key[first]} > {key[first + 1]}")
    if codes.size and int(codes.max()) >> config.morton_bits:
        fail("morton", f"a code exceeds {config.morton_bits} bits")
    scale, want = expected_codes(c, lo, hi, frame_boxes, config)
    if not same_bits(A["morton/frame_scale"], scale):
        fail("frame", f"frame_scale {A['morton/frame_scale'].tolist()}, the layout gives {scale.tolist()}")
    wrong = np.flatnonzero(want != codes)
    if wrong.size:
        p = int(wrong[0])
        fail("morton", f"primitive {p}: code {int(codes[p]):#x}, the layout gives {int(want[p]):#x}")


def scale_for(extent: np.ndarray, k: int) -> np.ndarray:
    """2^k / extent per axis in float32; 0 for a flat axis or where the division overflows."""
    with np.errstate(over="ignore", divide="ignore"):
        scale = np.where(extent > 0, F(2.0**k) / extent, F(0.0)).astype(F)
    return np.where(np.isfinite(scale), scale, F(0.0)).astype(F)


def interleave(cells: list[np.ndarray], k: int) -> np.ndarray:
    """The first axis first: with m axes, code bit m*b + (m-1-j) is bit b of the j-th axis's cell."""
    m = len(cells)
    code = np.zeros(len(cells[0]) if cells else 0, np.uint64)
    for b in range(k):
        for j, q in enumerate(cells):
            code |= ((q >> np.uint64(b)) & np.uint64(1)) << np.uint64(m * b + (m - 1 - j))
    return code


def expected_codes(c, lo, hi, frame_boxes, config):
    """(frame scale, codes) of the three layouts, as docs/design.md step 2 and the Config state them:
    plain: k = bits/3 per axis; cell q = min(floor((c - lo) * 2^k/extent), 2^k - 1), x first.
    "nonflat": the m axes with a non-zero plain scale get k = bits // m each (clamped on
        integers, cells may exceed float32's exact range); flat axes contribute nothing.
    extended (Vinkler et al. 2017): S = 3 (30-bit) or 6 (63-bit) size bits, k = (bits - S)/3;
        the size (dx + dy) + dz of each box, quantised by 2^S / size(scene box) into S bits, one
        bit after every 6 spatial bits from the top of the code, the low 3k - 6S bits untouched."""
    n, bits = len(c), config.morton_bits
    if config.morton_extended:
        size_bits = {30: 3, 63: 6}[bits]
        k = (bits - size_bits) // 3
        scale = scale_for(hi - lo, k)
        q = np.minimum(np.floor((c - lo) * scale), F(2**k - 1)).astype(np.uint64)
        spatial = interleave([q[:, 0], q[:, 1], q[:, 2]], k)
        d = frame_boxes[:, 1] - frame_boxes[:, 0]
        size = (d[:, 0] + d[:, 1]) + d[:, 2]
        scene = frame_boxes[:, 1].max(axis=0) - frame_boxes[:, 0].min(axis=0)
        size_scale = scale_for(np.array([(scene[0] + scene[1]) + scene[2]], F), size_bits)[0]
        cell = np.minimum(np.floor(size * size_scale), F(2**size_bits - 1)).astype(np.uint64)
        low_bits = 3 * k - 6 * size_bits
        high, low = spatial >> np.uint64(low_bits), spatial & np.uint64((1 << low_bits) - 1)
        out = np.zeros(n, np.uint64)
        for g in range(size_bits):  # group g from the least significant: 6 spatial bits, then a size bit
            group = (((high >> np.uint64(6 * g)) & np.uint64(63)) << np.uint64(1)) | ((cell >> np.uint64(g)) & np.uint64(1))
            out |= group << np.uint64(7 * g)
        return scale, (out << np.uint64(low_bits)) | low
    k = bits // 3
    scale = scale_for(hi - lo, k)
    axes = [a for a in range(3) if scale[a] > 0]
    if config.morton_axes == "nonflat" and len(axes) < 3:
        if not axes:
            return np.zeros(3, F), np.zeros(n, np.uint64)
        k = bits // len(axes)
        scale = np.array([scale_for(np.array([hi[a] - lo[a]], F), k)[0] if a in axes else F(0.0) for a in range(3)], F)
        cells = [np.minimum(np.floor((c[:, a] - lo[a]) * scale[a]).astype(np.uint64), np.uint64(2**k - 1)) for a in axes]
        return scale, cells[0] if len(axes) == 1 else interleave(cells, k)
    q = np.minimum(np.floor((c - lo) * scale), F(2**k - 1)).astype(np.uint64)
    return scale, interleave([q[:, 0], q[:, 1], q[:, 2]], k)


def _check_leaves(A, boxes, order, n):
    for side, name in ((0, "lo"), (1, "hi")):
        got = A[f"nodes/{name}"][n - 1:]
        if not same_bits(got, boxes[order.astype(np.int64), side]):
            fail("boxes", f"leaf {name} boxes are not the sorted primitives' boxes")
    if (A["nodes/left"][n - 1:] != -1).any() or (A["nodes/right"][n - 1:] != -1).any():
        fail("boxes", "a leaf node has children")


def _check_iterations(trace, config, s, n):
    A = trace.arrays
    node_lo, node_hi = A["nodes/lo"], A["nodes/hi"]
    left, right = A["nodes/left"], A["nodes/right"]
    expected_clusters = np.arange(n - 1, 2 * n - 1)
    next_free = n - 1  # merges take the ids just below the last iteration's, counting down to 0
    made = np.zeros(max(n - 1, 0), int)
    for k in range(trace.iterations):
        it = {f: np.asarray(a) for f, a in trace.iteration(k).items()}
        where = f"iteration {k}"
        clusters = it["clusters"].astype(np.int64)
        if not np.array_equal(clusters, expected_clusters):
            fail("clusters", f"{where}: cluster array {clusters[:8].tolist()}..., the compaction gave "
                             f"{expected_clusters[:8].tolist()}...")
        c = len(clusters)
        if c < 2:
            fail("iterations", f"{where} starts with {c} cluster(s): the loop runs while more than one remains")
        r = radius_of(config, k)
        slots = np.arange(c)
        nn = it["nn"].astype(np.int64)
        bad = np.flatnonzero((nn < 0) | (nn >= c) | (nn == slots) | (np.abs(nn - slots) > r))
        if bad.size:
            i = int(bad[0])
            fail("search", f"{where}, cluster {i}: nn {int(nn[i])} is outside the window of radius {r} "
                           f"(or itself) among {c} clusters")
        lo, hi = node_lo[clusters] * s, node_hi[clusters] * s  # cluster boxes in the normalised frame
        d_nn = surface_area(np.minimum(lo, lo[nn]), np.maximum(hi, hi[nn]))
        wrong = np.flatnonzero(d_nn != it["distance"])
        if wrong.size:
            i = int(wrong[0])
            fail("search", f"{where}, cluster {i}: distance {it['distance'][i]!r} to {int(nn[i])}, SA of the union is {d_nn[i]!r}")
        key_nn = tie_key(slots, nn, config.ties)
        reach = min(r, c - 1)  # a window wider than the array sees the whole array
        for offset in range(-reach, reach + 1):
            j = slots + offset
            inside = (offset != 0) & (j >= 0) & (j < c)
            if not inside.any():
                continue
            i, j = slots[inside], j[inside]
            d = surface_area(np.minimum(lo[i], lo[j]), np.maximum(hi[i], hi[j]))
            beats = (d < d_nn[i]) | ((d == d_nn[i]) & (tie_key(i, j, config.ties) < key_nn[i]))
            if beats.any():
                x = int(np.flatnonzero(beats)[0])
                fail("search", f"{where}, cluster {int(i[x])}: candidate {int(j[x])} (distance {d[x]!r}) beats "
                               f"nn {int(nn[i[x]])} (distance {d_nn[i[x]]!r}) under the {config.ties} rule, radius {r}")
        merging = (nn[nn] == slots) & (slots < nn)
        emptied = (nn[nn] == slots) & (slots > nn)
        m = int(merging.sum())
        if m == 0:
            fail("merge", f"{where}: no mutual pair (both tie rules guarantee one)")
        new_node = np.full(c, -1, np.int64)
        new_node[merging] = next_free - m + np.arange(m)  # exclusive scan over the merge flags
        if not np.array_equal(new_node, it["new_node"]):
            i = int(np.flatnonzero(new_node != it["new_node"])[0])
            fail("merge", f"{where}, cluster {i}: new_node {int(it['new_node'][i])}, the scan gives {int(new_node[i])}")
        for i in np.flatnonzero(merging):
            v, a, b = int(new_node[i]), int(clusters[i]), int(clusters[nn[i]])
            made[v] += 1
            if (left[v], right[v]) != (a, b):
                fail("merge", f"{where}, cluster {int(i)}: node {v} has children ({int(left[v])}, {int(right[v])}), "
                              f"the merge made ({a}, {b})")
            if not (np.array_equal(node_lo[v], np.minimum(node_lo[a], node_lo[b]))
                    and np.array_equal(node_hi[v], np.maximum(node_hi[a], node_hi[b]))):
                fail("merge", f"{where}, cluster {int(i)}: node {v}'s box is not the union of its children's")
        next_free -= m
        kept = ~emptied
        next_position = np.where(kept, np.cumsum(kept) - 1, -1)
        if not np.array_equal(next_position, it["next_position"]):
            i = int(np.flatnonzero(next_position != it["next_position"])[0])
            fail("compaction", f"{where}, cluster {i}: next_position {int(it['next_position'][i])}, "
                               f"the scan gives {int(next_position[i])}")
        expected_clusters = np.where(merging, new_node, clusters)[kept]
    if n >= 1 and expected_clusters.tolist() != [0]:
        fail("iterations", f"the run ends with clusters {expected_clusters[:8].tolist()}, not the root [0]")
    if next_free != 0 or (made != 1).any():
        fail("merge", "the interior ids 0 .. N-2 are not each made exactly once")


def _check_collapse_and_bvh(trace, config, s, n):
    A = trace.arrays
    left, right = A["nodes/left"].astype(np.int64), A["nodes/right"].astype(np.int64)
    lo, hi = A["nodes/lo"] * s, A["nodes/hi"] * s
    order = A["sort/order"]
    m = 2 * n - 1
    recorded = trace.collapse()
    if not config.collapses:
        if recorded is not None:
            fail("collapse", f"leaves={config.leaves} keeps the binary tree, yet a collapse was recorded")
        first = np.where(left < 0, np.arange(m) - (n - 1), -1)
        want = dict(lo=A["nodes/lo"], hi=A["nodes/hi"], left=left, right=right, first=first,
                    count=(left < 0).astype(int), prims=order)
        _check_bvh(trace, want)
        return
    if recorded is None:
        fail("collapse", f"leaves={config.leaves} collapses, but no collapse was recorded")
    c_t, c_i, cap = F(config.c_t), F(config.c_i), config.max_leaf_size
    area = surface_area(lo, hi)
    size = np.zeros(m, np.int64)
    cost_leaf = np.zeros(m, F)
    cost_interior = np.full(m, np.inf, F)
    cost = np.zeros(m, F)
    collapsible = np.ones(m, bool)
    for v in range(m - 1, -1, -1):  # children have larger ids than their parent
        if left[v] < 0:
            size[v] = 1
            cost_leaf[v] = (c_i * area[v]) * F(1)
        else:
            l, r = left[v], right[v]
            size[v] = size[l] + size[r]
            cost_leaf[v] = (c_i * area[v]) * F(size[v])
            cost_interior[v] = ((c_t * area[v]) + cost[l]) + cost[r]
            collapsible[v] = size[v] <= cap if cap is not None else cost_leaf[v] < cost_interior[v]
        cost[v] = cost_leaf[v] if collapsible[v] else cost_interior[v]
    state = np.zeros(m, np.uint8)  # 0 invalid, 1 interior, 2 leaf
    state[0] = 2 if m == 1 else 1  # the root is never a leaf, unless it is the only node
    for v in range(m):
        if left[v] >= 0 and state[v] == 1:
            for child in (left[v], right[v]):
                state[child] = 2 if collapsible[child] else 1
    valid = state != 0
    new_id = np.where(valid, np.cumsum(valid) - 1, -1)
    want = dict(primitives=size, area=area, cost_leaf=cost_leaf, cost_interior=cost_interior, cost=cost,
                collapsible=collapsible.astype(np.uint8), state=state, new_id=new_id)
    for name, values in want.items():
        got = recorded[name]
        ok = np.array_equal(got.astype(np.float64), np.asarray(values, np.float64))
        if not ok:
            v = int(np.flatnonzero(got.astype(np.float64) != np.asarray(values, np.float64))[0])
            fail("collapse", f"node {v}: {name} {got[v]!r}, recomputed {values[v]!r} "
                             f"(c_T={config.c_t}, c_I={config.c_i}, leaves={config.leaves})")
    kept = np.flatnonzero(valid)
    is_leaf = state[kept] == 2
    count = np.where(is_leaf, size[kept], 0)
    prims = []
    for v in kept[is_leaf]:  # each leaf lists its primitives in its subtree's left-to-right order
        stack = [int(v)]
        while stack:
            u = stack.pop()
            if left[u] < 0:
                prims.append(int(order[u - (n - 1)]))
            else:
                stack += [int(right[u]), int(left[u])]
    want = dict(lo=A["nodes/lo"][kept], hi=A["nodes/hi"][kept],
                left=np.where(is_leaf, -1, new_id[np.maximum(left[kept], 0)]),
                right=np.where(is_leaf, -1, new_id[np.maximum(right[kept], 0)]),
                first=np.where(is_leaf, np.cumsum(count) - count, -1), count=count, prims=np.array(prims))
    _check_bvh(trace, want)


def _check_bvh(trace, want: dict) -> None:
    bvh = trace.bvh()
    for name, values in want.items():
        got = getattr(bvh, name)
        if got.shape != np.shape(values) or not np.array_equal(got, values):
            fail("bvh", f"array {name} differs from the tree the trace's steps make "
                        f"(shapes {got.shape} and {np.shape(values)})")
