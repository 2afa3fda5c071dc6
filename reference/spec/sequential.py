"""Sequential PLOC: the executable specification (Meister and Bittner, TVCG 2018, Algorithm 1).

Plain loops over clusters, one function per step in the order of Algorithm 1 (morton_codes, sort,
nearest_neighbours, mutual_merges, compaction; then the collapse), each named as the paper names it
(the vocabulary of steps.py). Options are decided outside the main line (morton.frame_for picks the
code layout once). Every float is a numpy float32 and every formula comes from geometry.py, so the
other executions can mirror this file operation for operation. Where it differs from the paper, and why:
- distances and Morton codes are computed in a normalised frame (geometry.py), so no finite input
  overflows; node boxes stay exact in input coordinates;
- ties are broken by a named rule ("robust" by default, "paper" as the original code), and the
  sort key is (code, index), so every choice is deterministic;
- new node ids come from a prefix scan over the merge flags in cluster order, counting down from
  N-2 so the last merge is the root, node 0 (never from an atomic counter).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ploc.reference.spec import morton
from ploc.reference.spec.collapse import collapse_decision, collapse_sequential
from ploc.reference.spec.geometry import F32, centroid, frame_exponent, frame_scale, surface_area_xyz
from ploc.reference.spec.result import BuildOutput, binary_bvh

Box = tuple  # (lx, ly, lz, hx, hy, hz), six float32 scalars


def union(a: Box, b: Box) -> Box:
    return (a[0] if a[0] < b[0] else b[0], a[1] if a[1] < b[1] else b[1], a[2] if a[2] < b[2] else b[2],
            a[3] if a[3] > b[3] else b[3], a[4] if a[4] > b[4] else b[4], a[5] if a[5] > b[5] else b[5])


def distance(a: Box, b: Box) -> np.float32:
    """d(i, j) = SA(box_i ∪ box_j), both boxes in the normalised frame."""
    return surface_area_xyz(*union(a, b))


def morton_codes(frame_boxes: list[Box], config) -> tuple[morton.MortonFrame, list[int]]:
    """Step 2: quantise each centroid inside the centroid bounds and interleave its bits."""
    centroids = [tuple(centroid(b[a], b[a + 3]) for a in range(3)) for b in frame_boxes]
    lo = np.array([min(c[a] for c in centroids) for a in range(3)], np.float32)
    hi = np.array([max(c[a] for c in centroids) for a in range(3)], np.float32)
    box_lo = np.array([min(b[a] for b in frame_boxes) for a in range(3)], np.float32)
    box_hi = np.array([max(b[a + 3] for b in frame_boxes) for a in range(3)], np.float32)
    frame = morton.frame_for(config, lo, hi, box_lo, box_hi)  # the code layout, chosen once
    return frame, [morton.code(frame, c, b) for b, c in zip(frame_boxes, centroids)]


def sort(codes: list[int]) -> list[int]:
    """Step 3: primitive indices sorted by (Morton code, index), so equal codes keep input order."""
    return sorted(range(len(codes)), key=lambda p: (codes[p], p))


def tie_key(i: int, j: int, ties: str) -> tuple:
    """What decides between candidates at equal distance (smaller wins)."""
    if ties == "paper":
        return (j,)
    preferred_side = 1 if i % 2 == 0 else -1  # even i prefers i+1, odd i prefers i-1
    return (abs(j - i), 0 if (j - i) * preferred_side > 0 else 1)


def nearest_neighbour(i: int, boxes: list[Box], radius: int, ties: str, tie_key=tie_key) -> tuple[int, np.float32]:
    """Step 4a for cluster i: the j in [i-r, i+r], j != i, minimising (d(i, j), tie key)."""
    best_j, best_key = -1, None
    for j in range(max(0, i - radius), min(len(boxes), i + radius + 1)):
        if j == i:
            continue
        key = (distance(boxes[i], boxes[j]), tie_key(i, j, ties))
        if best_key is None or key < best_key:
            best_j, best_key = j, key
    return best_j, best_key[0]


def merges_at(i: int, nn: list[int]) -> bool:
    """Step 4b's rule: slot i creates a node when i and nn(i) are each other's nearest neighbour
    and i is the lower slot of the pair (so each mutual pair merges exactly once)."""
    return nn[nn[i]] == i and i < nn[i]


def mutual_merges(tree: "BinaryTree", clusters: list[int], nn: list[int], merging: list[bool]) -> list[int]:
    """Step 4b: each merging slot i gets a new interior node with children (cluster i, cluster
    nn(i)). Ids come from an exclusive prefix scan over the merge flags in slot order, counting
    down so that the last merge of the build is the root, node 0:

        merging   .  M  .  M  M       (3 merges, tree.next_free = 7)
        new_node  -  4  -  5  6       (next_free - merges + rank; next_free becomes 4)
    """
    merges = sum(merging)
    assert merges >= 1, "both tie rules guarantee a mutual pair in every iteration"
    rank, new_node = 0, [-1] * len(clusters)
    for i, m in enumerate(merging):
        if m:
            new_node[i] = tree.merge(tree.next_free - merges + rank, clusters[i], clusters[nn[i]])
            rank += 1
    tree.next_free -= merges
    return new_node


def compaction(clusters: list[int], nn: list[int], new_node: list[int]) -> tuple[list[int], list[int]]:
    """Step 4c: an exclusive prefix scan over the slots that still hold a cluster, in order.
    Slot i is emptied when its mutual partner nn(i) created their node; a merging slot now holds
    its new node:

        clusters       a  b  c  d  e      (b, c merged at slot 1 into node x)
        new_node       -  x  -  -  -
        next_position  0  1 -1  2  3      ->  next clusters  a  x  d  e
    """
    next_position, next_clusters = [-1] * len(clusters), []
    for i in range(len(clusters)):
        emptied = nn[nn[i]] == i and new_node[nn[i]] >= 0
        if not emptied:
            next_position[i] = len(next_clusters)
            next_clusters.append(new_node[i] if new_node[i] >= 0 else clusters[i])
    return next_position, next_clusters


class BinaryTree:
    """The binary tree as it grows: the leaf of the i-th sorted primitive at N-1+i; interior
    nodes fill N-2 .. 0 as they merge. Boxes are kept twice: exact in input coordinates (the
    BVH's) and in the normalised frame (what distances are computed from)."""

    def __init__(self, raw: list[Box], in_frame: list[Box], order: list[int]) -> None:
        n = len(order)
        self.box, self.frame_box = [None] * (2 * n - 1), [None] * (2 * n - 1)
        self.left, self.right = [-1] * (2 * n - 1), [-1] * (2 * n - 1)
        for i, p in enumerate(order):
            self.box[n - 1 + i], self.frame_box[n - 1 + i] = raw[p], in_frame[p]
        self.next_free = n - 1  # interior ids still unassigned: 0 .. next_free-1

    def merge(self, node: int, a: int, b: int) -> int:
        self.left[node], self.right[node] = a, b
        self.box[node] = union(self.box[a], self.box[b])
        self.frame_box[node] = union(self.frame_box[a], self.frame_box[b])
        return node


@dataclass(frozen=True)
class Steps:
    """The steps a build calls, by the paper's names: the specification's own functions by
    default. The lessons replace one at a time (ploc.lessons.pipeline) and the build runs the
    learner's function in this very loop."""

    nearest_neighbour: Callable = nearest_neighbour
    merges_at: Callable = merges_at
    compaction: Callable = compaction
    collapse_decision: Callable = collapse_decision


SPEC = Steps()


def build_sequential(boxes: np.ndarray, config, record=None, progress=None, steps: Steps = SPEC,
                     observe=None) -> BuildOutput:
    """PLOC on (N, 2, 3) float32 boxes. `observe(step, iteration, **arrays)`, when given, sees each
    step's output before the next step uses it (the lessons' checker stops a wrong step there)."""
    n = len(boxes)
    exponent = frame_exponent(boxes)
    s = frame_scale(exponent)
    raw = [tuple(F32(v) for v in (*b[0], *b[1])) for b in boxes]
    in_frame = [tuple(v * s for v in b) for b in raw]

    frame, codes = morton_codes(in_frame, config)  # step 2
    order = sort(codes)                              # step 3: the sorted primitives are the first clusters
    if record is not None:
        record.morton(exponent, frame, np.array(codes, np.uint64), np.array(order, np.int32))

    tree = BinaryTree(raw, in_frame, order)
    clusters = [n - 1 + i for i in range(n)]
    iterations = 0
    while len(clusters) > 1:  # step 4: iterate until one cluster remains
        cluster_boxes = [tree.frame_box[node] for node in clusters]
        radius = config.radius_at(iterations)  # Config.radius_schedule ("fixed": config.radius)
        found = [steps.nearest_neighbour(i, cluster_boxes, radius, config.ties) for i in range(len(clusters))]
        nn, dist = [j for j, _ in found], [d for _, d in found]
        if observe is not None:
            observe("nearest_neighbours", iterations, clusters=clusters, nn=nn, distance=dist)
        merging = [bool(steps.merges_at(i, nn)) for i in range(len(clusters))]
        if observe is not None:
            observe("mutual_merges", iterations, merging=merging)
        new_node = mutual_merges(tree, clusters, nn, merging)
        next_position, next_clusters = steps.compaction(list(clusters), list(nn), list(new_node))
        if observe is not None:
            observe("compaction", iterations, new_node=new_node, next_position=next_position,
                    next_clusters=next_clusters, merging=merging)
        if record is not None:
            record.iteration(clusters, nn, dist, new_node, next_position)
        clusters = [int(x) for x in next_clusters]
        iterations += 1
        if progress is not None:
            progress(len(clusters))
    assert tree.next_free == 0 and clusters == [0]

    lo = np.array([b[:3] for b in tree.box], np.float32).reshape(-1, 3)
    hi = np.array([b[3:] for b in tree.box], np.float32).reshape(-1, 3)
    binary = binary_bvh(lo, hi, np.array(tree.left, np.int32), np.array(tree.right, np.int32),
                        np.array(order, np.int32))
    if record is not None:
        record.nodes(lo, hi, binary.left, binary.right)
    if observe is not None:
        observe("collapse", None)
    bvh = collapse_sequential(binary, s, config, record, steps.collapse_decision) if config.collapses else binary
    return BuildOutput(bvh=bvh, binary=binary, iterations=iterations, frame_exponent=exponent)
