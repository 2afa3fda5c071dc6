"""What the views derive from a trace, computed once per trace and vectorized.

Only reading: cluster arrays of each iteration, mutual pairs (nn[nn[i]] == i, docs/trace-format.md),
the cluster every primitive belongs to at iteration k (by following the node table), tree levels
for "the BVH at depth d". Nothing here re-runs PLOC; the one formula used, the distance of two
clusters for the search view, is the reference's own `geometry.surface_area` in the normalised
frame, so the distance drawn next to the nearest neighbour equals the trace's, bit for bit.

Primitive labels at iteration k: the clusters of one iteration partition the primitives. In a
depth-first layout of the final binary tree every subtree's leaves are contiguous, so iteration
k's labels are one `np.repeat` of the slot numbers over the clusters' depth-first ranges: O(N)
per iteration, no walk up the tree per primitive.
"""

from __future__ import annotations

import functools

import numpy as np

from ploc.reference.spec.geometry import F32, frame_scale, surface_area


class TraceData:
    def __init__(self, trace):
        self.trace = trace
        a = trace.arrays
        self.n = trace.primitives
        self.lo, self.hi = a["nodes/lo"], a["nodes/hi"]
        self.order = a["sort/order"]
        self._mutual: dict[int, np.ndarray] = {}
        self._labels: dict[int, np.ndarray] = {}

    # --- cluster arrays ----------------------------------------------------------------------

    def clusters(self, k: int) -> np.ndarray:
        """Node ids of the cluster array at the start of iteration k; k = K is the root alone."""
        if k >= self.trace.iterations:
            return np.zeros(1, np.int32)
        return self.trace.iteration(k)["clusters"]

    def mutual(self, k: int) -> np.ndarray:
        """Lower slots i of the mutual pairs of iteration k (nn[nn[i]] == i and i < nn[i]), sorted."""
        if k not in self._mutual:
            nn = self.trace.iteration(k)["nn"].astype(np.int64)
            i = np.arange(len(nn))
            self._mutual[k] = np.flatnonzero((nn[nn] == i) & (i < nn))
        return self._mutual[k]

    def centres(self, ids: np.ndarray) -> np.ndarray:
        """Box centres of nodes, in input coordinates (float64: for drawing only)."""
        return (self.lo[ids].astype(np.float64) + self.hi[ids].astype(np.float64)) * 0.5

    @functools.cached_property
    def axes(self) -> tuple[int, int]:
        """Default projection: onto xy (a z-up scene seen from above, a y-up mesh from the front),
        unless the scene is flat along x or y, which is then the axis dropped."""
        extent = self.hi[0].astype(np.float64) - self.lo[0].astype(np.float64)
        drop = 2
        for axis in (0, 1):
            if extent[axis] <= 0.01 * extent.max() and extent[axis] < extent[drop]:
                drop = axis
        return tuple(a for a in range(3) if a != drop)

    # --- distances (the search view) ---------------------------------------------------------

    @functools.cached_property
    def scale(self) -> np.float32:
        return frame_scale(int(self.trace.arrays["frame/exponent"][0]))

    def distances(self, k: int, i: int, js: np.ndarray) -> np.ndarray:
        """d(i, j) = SA(box_i ∪ box_j) in the normalised frame for the slots js of iteration k."""
        ids = self.clusters(k)
        a, b = ids[i], ids[js]
        lo = np.minimum(self.lo[a] * self.scale, self.lo[b] * self.scale)
        hi = np.maximum(self.hi[a] * self.scale, self.hi[b] * self.scale)
        return surface_area(lo.astype(F32), hi.astype(F32))

    # --- the binary tree: levels, depth-first ranges, primitive labels ---------------------------

    @functools.cached_property
    def tree(self) -> "TreeLayout":
        a = self.trace.arrays
        return TreeLayout(a["nodes/left"], a["nodes/right"])

    @functools.cached_property
    def primitives_depth_first(self) -> np.ndarray:
        """Primitive indices in the depth-first leaf order of the binary tree."""
        leaves = self.tree.leaves_depth_first
        return self.order[leaves - (self.n - 1)]

    def primitive_labels(self, k: int) -> np.ndarray:
        """(N,) for each primitive (input order) the slot of its cluster at the start of iteration k."""
        if k not in self._labels:
            ids = self.clusters(k)
            t = self.tree
            by_position = np.argsort(t.position[ids], kind="stable")
            slots = np.repeat(by_position, t.size[ids[by_position]])
            labels = np.empty(self.n, np.int32)
            labels[self.primitives_depth_first] = slots
            self._labels[k] = labels
        return self._labels[k]


class TreeLayout:
    """Depth, subtree size and depth-first position of every node of a tree whose children have
    larger ids than their parent (root 0, -1 for no child), computed level by level."""

    def __init__(self, left: np.ndarray, right: np.ndarray):
        m = len(left)
        self.left, self.right = left, right
        self.depth = np.zeros(m, np.int32)
        self.levels: list[np.ndarray] = []
        frontier = np.zeros(1, np.int64)
        while frontier.size:
            self.levels.append(frontier)
            inner = frontier[left[frontier] >= 0]
            frontier = np.concatenate([left[inner], right[inner]]).astype(np.int64)
            self.depth[frontier] = len(self.levels)
        self.size = np.ones(m, np.int64)
        for level in reversed(self.levels):
            inner = level[left[level] >= 0]
            self.size[inner] = self.size[left[inner]] + self.size[right[inner]]
        self.position = np.zeros(m, np.int64)
        for level in self.levels:
            inner = level[left[level] >= 0]
            self.position[left[inner]] = self.position[inner]
            self.position[right[inner]] = self.position[inner] + self.size[left[inner]]

    @property
    def height(self) -> int:
        return len(self.levels) - 1

    @functools.cached_property
    def leaves_depth_first(self) -> np.ndarray:
        leaves = np.flatnonzero(self.left < 0)
        return leaves[np.argsort(self.position[leaves], kind="stable")]

    def cut(self, depth: int) -> np.ndarray:
        """The nodes at `depth` plus the leaves above it: boxes that together cover the scene."""
        return np.flatnonzero((self.depth == depth) | ((self.depth < depth) & (self.left < 0)))


def data(trace) -> TraceData:
    """The trace's derived data, built on first use and kept with the trace."""
    cached = trace.__dict__.get("_viz_data")
    if cached is None:
        cached = trace.__dict__["_viz_data"] = TraceData(trace)
    return cached
