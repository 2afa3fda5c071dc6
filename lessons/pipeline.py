"""The sequential PLOC build with swappable steps: where the lessons' exercises run.

A copy of the specification (reference/sequential.py, and the sequential collapse of
reference/collapse.py) in which every step a lesson teaches is a parameter: the tie key, the
nearest-neighbour search, the packed 64-bit key of the GPU search, the merge rule, the
compaction and the collapse decision. With the default `Steps` it records the reference's trace
bit for bit (tests/test_lessons.py checks that on several scenes, both tie rules and all leaf
policies), so a learner's function that replaces one step is judged against the reference by
comparing two traces.

It differs from the specification in one way, on purpose: it checks each step's output before
using it, so a wrong function stops with a `StepError` naming the iteration and the cluster
(a nearest neighbour outside the array, two clusters merging into one slot, a compaction that
loses a cluster, an iteration without a merge that would loop forever) instead of building a
broken tree. The reference keeps no such hooks, so the specification stays plain loops.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ploc.reference.spec.geometry import F32, frame_exponent, frame_scale, surface_area_xyz, to_frame
from ploc.reference.spec.result import BuildOutput, binary_bvh
from ploc.reference.spec.sequential import distance, morton_codes, tie_key, union
from ploc.reference.spec.trace import STATE_INTERIOR, STATE_INVALID, STATE_LEAF
from ploc.reference.spec.bvh import Bvh

INF = F32(np.inf)


class StepError(Exception):
    """A replaced step returned something the pipeline cannot continue from."""

    def __init__(self, step: str, message: str, iteration: int | None = None, index: int | None = None,
                 what: str = "cluster"):
        where = []
        if iteration is not None:
            where.append(f"iteration {iteration}")
        if index is not None:
            where.append(f"{what} {index}")
        super().__init__(f"{', '.join(where)}: {message}" if where else message)
        self.step, self.iteration, self.index, self.what = step, iteration, index, what


# The reference steps, one function each (the specification writes them inline in its loop).

def merges_at(i: int, nn: list[int]) -> bool:
    """Slot i creates a node when i and nn(i) are each other's nearest neighbour and i is the lower."""
    return nn[nn[i]] == i and i < nn[i]


def compaction(clusters: list[int], nn: list[int], new_node: list[int]) -> tuple[list[int], list[int]]:
    """(next_position per slot, -1 if emptied; the next cluster array): an exclusive scan, in order."""
    next_position, next_clusters = [-1] * len(clusters), []
    for i in range(len(clusters)):
        # Slot i is emptied when its partner in a mutual pair created the pair's node (the
        # reference writes i > nn(i); asking the merge flags instead keeps this step right
        # whatever merge rule a lesson plugs in, so a wrong rule shows as a wrong merge).
        emptied = nn[nn[i]] == i and new_node[nn[i]] >= 0
        if not emptied:
            next_position[i] = len(next_clusters)
            next_clusters.append(new_node[i] if new_node[i] >= 0 else clusters[i])
    return next_position, next_clusters


def collapse_decision(area, n, cost_left, cost_right, c_t, c_i, max_leaf):
    """(cost_leaf, cost_interior, collapsible) of one interior node, float32 in this order."""
    cost_leaf = (c_i * area) * n
    cost_interior = ((c_t * area) + cost_left) + cost_right
    collapsible = (n <= max_leaf) if max_leaf is not None else (cost_leaf < cost_interior)
    return cost_leaf, cost_interior, collapsible


def window_search(i: int, boxes: list, radius: int, ties: str, tie_key=tie_key):
    """The j in [i-r, i+r], j != i, minimising (d(i, j), tie key): reference.sequential.nearest_neighbour."""
    best_j, best_key = -1, None
    for j in range(max(0, i - radius), min(len(boxes), i + radius + 1)):
        if j == i:
            continue
        key = (distance(boxes[i], boxes[j]), tie_key(i, j, ties))
        if best_key is None or key < best_key:
            best_j, best_key = j, key
    return best_j, best_key[0]


def tie_code(i: int, j: int, ties: str) -> int:
    """The tie rule as a small integer, smaller wins (lesson 6): the low 32 bits of a packed key.

    robust: 2·|j - i|, plus 1 when j is on the side i does not prefer (even i prefers i+1);
    paper:  j, so the lowest slot wins. The same codes as gpu/cuda (block/window.h) and gpu/gl.
    """
    if ties == "paper":
        return j
    preferred = (j > i) == (i % 2 == 0)
    return 2 * abs(j - i) + (0 if preferred else 1)


def packed_search(pack_key: Callable) -> Callable:
    """A nearest-neighbour search that keeps only the minimum packed key, as a GPU's atomicMin does."""

    def search(i: int, boxes: list, radius: int, ties: str):
        best_j, best_key, best_d = -1, None, None
        for j in range(max(0, i - radius), min(len(boxes), i + radius + 1)):
            if j == i:
                continue
            d = distance(boxes[i], boxes[j])
            key = pack_key(d, tie_code(i, j, ties))
            if not isinstance(key, (int, np.integer)) or not 0 <= int(key) < 2**64:
                raise StepError("pack_key", f"pack_key({d!r}, {tie_code(i, j, ties)}) returned {key!r}, "
                                "not an integer in [0, 2^64)")
            if best_key is None or int(key) < best_key:
                best_j, best_key, best_d = j, int(key), d
        return best_j, best_d

    return search


@dataclass(frozen=True)
class Steps:
    """The steps of one build; replace one to run a learner's function in the reference pipeline."""

    tie_key: Callable = tie_key
    nearest_neighbour: Callable | None = None   # None: the window search with `tie_key`
    pack_key: Callable | None = None            # set: the GPU-style search over packed keys
    merges_at: Callable = merges_at
    compaction: Callable = compaction
    collapse_decision: Callable = collapse_decision

    def search(self, i, boxes, radius, ties):
        if self.nearest_neighbour is not None:
            return self.nearest_neighbour(i, boxes, radius, ties)
        if self.pack_key is not None:
            return packed_search(self.pack_key)(i, boxes, radius, ties)
        return window_search(i, boxes, radius, ties, self.tie_key)


@dataclass
class Progress:
    """What the build recorded so far, kept when a step fails: iterations as trace rows."""

    iterations: list[dict] = field(default_factory=list)
    stage: str = "iterations"   # then "collapse"


def build(boxes: np.ndarray, config, steps: Steps = Steps(), record=None, progress: Progress | None = None) -> BuildOutput:
    """ploc.reference.spec.sequential.build_sequential with `steps` in place of the reference's steps."""
    progress = progress if progress is not None else Progress()
    n = len(boxes)
    exponent = frame_exponent(boxes)
    s = frame_scale(exponent)
    raw = [tuple(F32(v) for v in (*b[0], *b[1])) for b in boxes]
    in_frame = [tuple(v * s for v in b) for b in raw]
    frame, codes = morton_codes(in_frame, config.morton_bits, config.morton_extended, config.morton_axes)
    order = sorted(range(n), key=lambda p: (codes[p], p))
    if record is not None:
        record.morton(exponent, frame, np.array(codes, np.uint64), np.array(order, np.int32))

    node_box, node_frame_box = [None] * (2 * n - 1), [None] * (2 * n - 1)
    left, right = [-1] * (2 * n - 1), [-1] * (2 * n - 1)
    for i, p in enumerate(order):
        node_box[n - 1 + i], node_frame_box[n - 1 + i] = raw[p], in_frame[p]
    clusters = [n - 1 + i for i in range(n)]
    next_free, k = n - 1, 0

    while len(clusters) > 1:
        c = len(clusters)
        row = {"clusters": list(clusters)}
        progress.iterations.append(row)
        cluster_boxes = [node_frame_box[node] for node in clusters]

        # A row gets each field once the step that makes it has finished (Progress keeps rows).
        nn, dist = [0] * c, [F32(0)] * c
        radius = config.radius_at(k)  # Config.radius_schedule ("fixed": config.radius)
        for i in range(c):
            j, d = steps.search(i, cluster_boxes, radius, config.ties)
            if not isinstance(j, (int, np.integer)) or not 0 <= j < c or j == i:
                raise StepError("nearest_neighbour", f"the nearest neighbour is {j!r}, not a slot of this "
                                f"iteration's {c} clusters other than {i}", k, i)
            nn[i], dist[i] = int(j), d
        row["nn"], row["distance"] = nn, dist

        merging = [bool(steps.merges_at(i, list(nn))) for i in range(c)]
        _check_merges(merging, nn, k)
        merges = sum(merging)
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
        row["new_node"] = new_node

        next_position, next_clusters = steps.compaction(list(clusters), list(nn), list(new_node))
        row["next_position"] = list(next_position)
        _check_compaction(clusters, nn, new_node, merging, next_position, next_clusters, k)
        if record is not None:
            record.iteration(clusters, nn, dist, new_node, next_position)
        clusters = [int(x) for x in next_clusters]
        k += 1

    lo = np.array([b[:3] for b in node_box], np.float32).reshape(-1, 3)
    hi = np.array([b[3:] for b in node_box], np.float32).reshape(-1, 3)
    binary = binary_bvh(lo, hi, np.array(left, np.int32), np.array(right, np.int32), np.array(order, np.int32))
    if record is not None:
        record.nodes(lo, hi, binary.left, binary.right)
    progress.stage = "collapse"
    bvh = collapse(binary, s, config, steps, record) if config.collapses else binary
    return BuildOutput(bvh=bvh, binary=binary, iterations=k, frame_exponent=exponent)


def _check_merges(merging: list[bool], nn: list[int], k: int) -> None:
    """Each merge takes slot i and empties slot nn(i); no slot may be taken twice."""
    taken = {}
    for i, m in enumerate(merging):
        if not m:
            continue
        if nn[nn[i]] != i:
            raise StepError("merges_at", f"slot {i} would merge with its nearest neighbour {nn[i]}, whose own "
                            f"nearest neighbour is {nn[nn[i]]}: only mutual pairs merge", k, i)
        if nn[i] in taken:
            raise StepError("merges_at", f"slots {nn[i]} and {i} are a mutual pair and both would create its node; "
                            "exactly one slot of a pair may", k, i)
        taken[i] = taken[nn[i]] = i
    if not taken:
        raise StepError("merges_at", "no cluster merged, so this iteration would repeat forever "
                        "(every iteration has at least one mutual pair)", k)


def _check_compaction(clusters, nn, new_node, merging, next_position, next_clusters, k) -> None:
    """The trace's consistency rule (docs/trace-format.md), and that no cluster is lost or doubled."""
    c = len(clusters)
    merges = sum(merging)
    if len(next_position) != c:
        raise StepError("compaction", f"next_position has {len(next_position)} entries for {c} clusters", k)
    if len(next_clusters) != c - merges:
        raise StepError("compaction", f"the next cluster array has {len(next_clusters)} clusters; {c} clusters "
                        f"and {merges} merges leave {c - merges}", k)
    for i in range(c):
        p = next_position[i]
        if p is None or p < 0:
            continue
        now = new_node[i] if new_node[i] >= 0 else clusters[i]
        if not p < len(next_clusters) or next_clusters[p] != now:
            held = next_clusters[p] if 0 <= p < len(next_clusters) else "nothing"
            raise StepError("compaction", f"next_position sends slot {i} to position {p}, which holds {held}; "
                            f"slot {i}'s cluster is now node {now}", k, i)
    emptied = {nn[i] for i in range(c) if merging[i]}
    alive = sorted(new_node[i] if merging[i] else clusters[i] for i in range(c) if i not in emptied)
    if sorted(int(x) for x in next_clusters) != alive:
        lost = sorted(set(alive) - {int(x) for x in next_clusters})
        raise StepError("compaction", "the next cluster array must hold every merged node and every untouched "
                        f"cluster once; it lacks node(s) {lost[:5]}" if lost else
                        "the next cluster array holds a node twice", k)


def collapse(binary: Bvh, scale, config, steps: Steps = Steps(), record=None) -> Bvh:
    """ploc.reference.spec.collapse.collapse_sequential with `steps.collapse_decision` deciding each node."""
    m = binary.node_count
    c_t, c_i, max_leaf = F32(config.c_t), F32(config.c_i), config.max_leaf_size
    left, right = binary.left.tolist(), binary.right.tolist()
    lo, hi = to_frame(binary.lo, scale), to_frame(binary.hi, scale)
    size, area = [0] * m, [F32(0)] * m
    cost_leaf, cost_interior, cost = [F32(0)] * m, [INF] * m, [F32(0)] * m
    collapsible = [True] * m

    for v in reversed(range(m)):
        area[v] = surface_area_xyz(*lo[v], *hi[v])
        if left[v] < 0:
            size[v] = 1
            cost_leaf[v] = (c_i * area[v]) * F32(1)
            cost[v] = cost_leaf[v]
        else:
            size[v] = size[left[v]] + size[right[v]]
            leaf, interior, decision = steps.collapse_decision(area[v], F32(size[v]), cost[left[v]], cost[right[v]],
                                                               c_t, c_i, max_leaf)
            cost_leaf[v], cost_interior[v], collapsible[v] = F32(leaf), F32(interior), bool(decision)
            cost[v] = cost_leaf[v] if collapsible[v] else cost_interior[v]

    state = [STATE_INVALID] * m
    state[0] = STATE_LEAF if m == 1 else STATE_INTERIOR
    for v in range(m):
        if left[v] >= 0 and state[v] == STATE_INTERIOR:
            for child in (left[v], right[v]):
                state[child] = STATE_LEAF if collapsible[child] else STATE_INTERIOR

    new_id, kept = [-1] * m, 0
    for v in range(m):
        if state[v] != STATE_INVALID:
            new_id[v], kept = kept, kept + 1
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
