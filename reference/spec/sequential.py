"""Sequential PLOC: the executable specification (Meister and Bittner, TVCG 2018, Algorithm 1).

Plain loops over clusters, one step per function, each named as the paper names it. Every float is
a numpy float32 and every formula comes from geometry.py, so the other executions can mirror this
file operation for operation. Where it differs from the paper, and why:
- distances and Morton codes are computed in a normalised frame (geometry.py), so no finite input
  overflows; node boxes stay exact in input coordinates;
- ties are broken by a named rule ("robust" by default, "paper" as the original code), and the
  sort key is (code, index), so every choice is deterministic;
- new node ids come from a prefix scan over the merge flags in cluster order, counting down from
  N-2 so the last merge is the root, node 0 (never from an atomic counter).
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec import morton
from ploc.reference.spec.collapse import collapse_sequential
from ploc.reference.spec.geometry import F32, centroid, frame_exponent, frame_scale, surface_area_xyz
from ploc.reference.spec.result import BuildOutput, binary_bvh

Box = tuple  # (lx, ly, lz, hx, hy, hz), six float32 scalars


def union(a: Box, b: Box) -> Box:
    return (a[0] if a[0] < b[0] else b[0], a[1] if a[1] < b[1] else b[1], a[2] if a[2] < b[2] else b[2],
            a[3] if a[3] > b[3] else b[3], a[4] if a[4] > b[4] else b[4], a[5] if a[5] > b[5] else b[5])


def distance(a: Box, b: Box) -> np.float32:
    """d(i, j) = SA(box_i ∪ box_j), both boxes in the normalised frame."""
    return surface_area_xyz(*union(a, b))


def morton_codes(frame_boxes: list[Box], morton_bits: int, extended: bool = False, axes: str = "all"):
    """Step 2: quantise each centroid inside the centroid bounds and interleave its bits."""
    centroids = [tuple(centroid(b[a], b[a + 3]) for a in range(3)) for b in frame_boxes]
    lo = [min(c[a] for c in centroids) for a in range(3)]
    hi = [max(c[a] for c in centroids) for a in range(3)]
    # Config.morton_extended (Vinkler et al. 2017, morton.py) also needs the scene box.
    box_lo = [min(b[a] for b in frame_boxes) for a in range(3)] if extended else None
    box_hi = [max(b[a + 3] for b in frame_boxes) for a in range(3)] if extended else None
    frame = morton.make_frame(np.array(lo, np.float32), np.array(hi, np.float32), morton_bits, extended,
                              box_lo, box_hi)
    k = morton.bits_per_axis(morton_bits, extended)
    if axes == "nonflat":  # Config.morton_axes: a flat axis's bits go to the other axes (morton.py)
        frame = morton.without_flat_axes(frame, morton_bits)
        k = morton.axis_bits(frame, morton_bits) if len(frame.axes) < 3 else k
    codes = []
    for b, c in zip(frame_boxes, centroids):
        if len(frame.axes) < 3:  # flat axes left out: only the spreading axes are interleaved
            q = [morton.quantise(c[a], frame.lo[a], frame.scale[a], k) for a in frame.axes]
            codes.append(morton.interleave_axes(q, k))
            continue
        q = [morton.quantise(c[a], frame.lo[a], frame.scale[a], k) for a in range(3)]
        code = morton.interleave(q[0], q[1], q[2], k)
        if extended:  # the box size's cell, its bits inserted into the code
            size = morton.box_size(b[3] - b[0], b[4] - b[1], b[5] - b[2])
            cell = morton.quantise(size, F32(0.0), frame.size_scale, morton.SIZE_BITS[morton_bits])
            code = morton.insert_size_bits(code, cell, morton_bits)
        codes.append(code)
    return frame, codes


def tie_key(i: int, j: int, ties: str) -> tuple:
    """What decides between candidates at equal distance (smaller wins)."""
    if ties == "paper":
        return (j,)
    preferred_side = 1 if i % 2 == 0 else -1  # even i prefers i+1, odd i prefers i-1
    return (abs(j - i), 0 if (j - i) * preferred_side > 0 else 1)


def nearest_neighbour(i: int, boxes: list[Box], radius: int, ties: str) -> tuple[int, np.float32]:
    """Step 4a: the j in [i-r, i+r], j != i, minimising (d(i, j), tie key)."""
    best_j, best_key = -1, None
    for j in range(max(0, i - radius), min(len(boxes), i + radius + 1)):
        if j == i:
            continue
        key = (distance(boxes[i], boxes[j]), tie_key(i, j, ties))
        if best_key is None or key < best_key:
            best_j, best_key = j, key
    return best_j, best_key[0]


def build_sequential(boxes: np.ndarray, config, record=None, progress=None) -> BuildOutput:
    n = len(boxes)
    exponent = frame_exponent(boxes)
    s = frame_scale(exponent)
    raw = [tuple(F32(v) for v in (*b[0], *b[1])) for b in boxes]
    in_frame = [tuple(v * s for v in b) for b in raw]

    # Steps 2 and 3: Morton codes, then the stable sort by (code, primitive index).
    frame, codes = morton_codes(in_frame, config.morton_bits, config.morton_extended, config.morton_axes)
    order = sorted(range(n), key=lambda p: (codes[p], p))
    if record is not None:
        record.morton(exponent, frame, np.array(codes, np.uint64), np.array(order, np.int32))

    # The binary tree: leaf of the i-th sorted primitive at N-1+i; interior nodes fill N-2 .. 0.
    node_box = [None] * (2 * n - 1)
    node_frame_box = [None] * (2 * n - 1)
    left = [-1] * (2 * n - 1)
    right = [-1] * (2 * n - 1)
    for i, p in enumerate(order):
        node_box[n - 1 + i], node_frame_box[n - 1 + i] = raw[p], in_frame[p]
    clusters = [n - 1 + i for i in range(n)]
    next_free = n - 1  # interior ids still unassigned: 0 .. next_free-1
    iterations = 0

    # Step 4: iterate until one cluster remains.
    while len(clusters) > 1:
        c = len(clusters)
        cluster_boxes = [node_frame_box[node] for node in clusters]

        # Nearest-neighbour search in the window of radius r.
        nn, dist = [0] * c, [F32(0)] * c
        radius = config.radius_at(iterations)  # Config.radius_schedule: "fixed" is config.radius
        for i in range(c):
            nn[i], dist[i] = nearest_neighbour(i, cluster_boxes, radius, config.ties)

        # Mutual merges: i and nn(i) merge when each is the other's nearest neighbour; the
        # lower slot does it. New ids by an exclusive prefix scan over the merge flags.
        merging = [nn[nn[i]] == i and i < nn[i] for i in range(c)]
        merges = sum(merging)
        assert merges >= 1, "both tie rules guarantee a mutual pair in every iteration"
        rank, new_node = 0, [-1] * c
        for i in range(c):
            if merging[i]:
                node = next_free - merges + rank
                a, b = clusters[i], clusters[nn[i]]
                left[node], right[node] = a, b
                node_box[node] = union(node_box[a], node_box[b])
                node_frame_box[node] = union(node_frame_box[a], node_frame_box[b])
                new_node[i] = node
                rank += 1
        next_free -= merges

        # Compaction: an exclusive prefix scan over the slots that still hold a cluster.
        next_position, next_clusters = [-1] * c, []
        for i in range(c):
            emptied = nn[nn[i]] == i and i > nn[i]
            if not emptied:
                next_position[i] = len(next_clusters)
                next_clusters.append(new_node[i] if merging[i] else clusters[i])
        if record is not None:
            record.iteration(clusters, nn, dist, new_node, next_position)
        clusters = next_clusters
        iterations += 1
        if progress is not None:
            progress(len(clusters))
    assert next_free == 0 and clusters == [0]

    lo = np.array([b[:3] for b in node_box], np.float32).reshape(-1, 3)
    hi = np.array([b[3:] for b in node_box], np.float32).reshape(-1, 3)
    binary = binary_bvh(lo, hi, np.array(left, np.int32), np.array(right, np.int32), np.array(order, np.int32))
    if record is not None:
        record.nodes(lo, hi, binary.left, binary.right)
    bvh = collapse_sequential(binary, s, config, record) if config.collapses else binary
    return BuildOutput(bvh=bvh, binary=binary, iterations=iterations, frame_exponent=exponent)
