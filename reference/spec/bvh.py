"""The canonical BVH: one struct-of-arrays layout that every builder writes.

    lo, hi       (M, 3) float32   node boxes in input coordinates (exact unions, never padded)
    left, right  (M,)   int32     child node indices; -1 for a leaf
    first, count (M,)   int32     a leaf's primitive range prims[first : first + count];
                                  interior nodes have first = -1, count = 0
    prims        (N,)   int32     primitive indices, every primitive exactly once

The root is node 0 and every child has a larger index than its parent (so a reversed loop over
the nodes is a bottom-up pass). PLOC's binary tree has M = 2N - 1 nodes: interior nodes 0 .. N-2 (numbered
from the root down, in the order the merges created them, last merge first) and the leaf of the
i-th primitive in Morton order at N-1+i. Collapsing compacts this array, keeping the order.

The digest (sha256 over the arrays in this order, with names, dtypes and shapes) is how two runs
or two executions are compared with one string.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np

from ploc.reference.spec.errors import TraceError
from ploc.reference.spec.geometry import surface_area_f64

ARRAYS = (("lo", "<f4"), ("hi", "<f4"), ("left", "<i4"), ("right", "<i4"),
          ("first", "<i4"), ("count", "<i4"), ("prims", "<i4"))


@dataclass
class Bvh:
    lo: np.ndarray
    hi: np.ndarray
    left: np.ndarray
    right: np.ndarray
    first: np.ndarray
    count: np.ndarray
    prims: np.ndarray

    def __post_init__(self) -> None:
        for name, dtype in ARRAYS:
            setattr(self, name, np.ascontiguousarray(getattr(self, name), dtype=np.dtype(dtype)))

    @property
    def node_count(self) -> int:
        return len(self.left)

    @property
    def primitive_count(self) -> int:
        return len(self.prims)

    @property
    def is_leaf(self) -> np.ndarray:
        return self.left < 0

    @property
    def leaf_count(self) -> int:
        return int(np.count_nonzero(self.is_leaf))

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name, _ in ARRAYS}

    def digest(self) -> str:
        return digest_arrays(self.arrays())

    def depth(self) -> int:
        """Number of levels (a single leaf has depth 1), one breadth-first level per step."""
        levels, frontier = 0, np.array([0])
        while frontier.size:
            levels += 1
            inner = frontier[self.left[frontier] >= 0]
            frontier = np.concatenate([self.left[inner], self.right[inner]])
        return levels

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> "Bvh":
        return cls(**{name: arrays[name] for name, _ in ARRAYS})


def ragged_arange(counts: np.ndarray) -> np.ndarray:
    """[0..c0), [0..c1), ... concatenated: the offsets inside each leaf's primitive range."""
    ends = np.cumsum(counts)
    return np.arange(ends[-1] if len(ends) else 0) - np.repeat(ends - counts, counts)


def digest_arrays(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256(b"ploc-bvh-v1\n")
    for name, dtype in ARRAYS:
        a = np.ascontiguousarray(arrays[name], dtype=np.dtype(dtype))
        h.update(f"{name} {dtype} {a.shape}\n".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def sah_cost(bvh: Bvh, c_t: float = 3.0, c_i: float = 2.0) -> float:
    """(c_T·Σ_interior SA + c_I·Σ_leaves SA·n) / SA(root), in float64 from input coordinates.

    A metric, not a decision: it is computed from the final arrays only, so equal trees report
    equal costs. A root of zero area (every primitive is one point) reports 0.0.
    """
    area = surface_area_f64(bvh.lo, bvh.hi)
    leaf = bvh.is_leaf
    total = math.fsum(c_t * area[~leaf]) + math.fsum(c_i * area[leaf] * bvh.count[leaf])
    root = float(area[0])
    return total / root if root > 0 and math.isfinite(root) else 0.0


def check_bvh_arrays(arrays: dict, source: str, prefix: str = "") -> None:
    """The canonical layout's schema, checked before a Bvh is made from a file (TraceError).

    Exact dtypes (an int64 child above 2^31 is refused, never cast down), shapes (M, 3), (M,) and
    (N,), child links forming one tree with children after parents (no cycle, see the module
    docstring), and leaf ranges inside prims. Whether the tree fits its scene (every primitive in
    one leaf, boxes exact) is the validator's question, not the reader's.
    """
    def fail(text):
        raise TraceError(f"{source}: {text}")

    for name, dtype in ARRAYS:
        a = arrays.get(name)
        if a is None:
            fail(f"lacks array {prefix}{name}")
        if a.dtype.str != dtype:
            fail(f"array {prefix}{name} has dtype {a.dtype.str}, the BVH format needs {dtype}")
    m, n = len(arrays["left"]), len(arrays["prims"])
    for name, shape in (("lo", (m, 3)), ("hi", (m, 3)), ("left", (m,)), ("right", (m,)), ("first", (m,)),
                        ("count", (m,)), ("prims", (n,))):
        if arrays[name].shape != shape:
            fail(f"array {prefix}{name} has shape {list(arrays[name].shape)}, expected {list(shape)} "
                 f"for {m} nodes and {n} primitives")
    check_tree_links(arrays["left"], arrays["right"], prefix.rstrip("/") or "bvh", source)
    leaf = arrays["left"] < 0
    first, count = arrays["first"].astype(np.int64), arrays["count"].astype(np.int64)
    bad = leaf & ((count < 0) | (first < 0) | (first + count > n))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        fail(f"array {prefix}first/count: leaf {i} holds prims[{first[i]} : {first[i] + count[i]}], outside [0, {n})")
    bad = (arrays["prims"] < 0) | (arrays["prims"] >= n)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        fail(f"array {prefix}prims: entry {i} is {int(arrays['prims'][i])}, outside [0, {n})")


def schema_fail(source: str, text: str):
    """Raise the TraceError of a file's schema check: the file, then what is wrong."""
    raise TraceError(f"{source}: {text}")


def first_true(mask: np.ndarray) -> int:
    """The index of the first True entry (the first bad one a schema check names)."""
    return int(np.flatnonzero(mask)[0])


def check_tree_links(left: np.ndarray, right: np.ndarray, name: str, source: str) -> None:
    """Child links that form one tree rooted at 0: -1 on both sides for a leaf, else two children
    with larger indices than their parent (so no cycle), each node but the root with one parent."""
    m = len(left)
    if m == 0:
        schema_fail(source, f"array {name}/left is empty (a tree has a root)")
    leaf = left < 0
    if np.any(leaf != (right < 0)):
        schema_fail(source, f"array {name}: node {first_true(leaf != (right < 0))} has exactly one child")
    own = np.arange(m)
    for side, child in (("left", left), ("right", right)):
        bad = ~leaf & ((child <= own) | (child >= m))
        if bad.any():
            i = first_true(bad)
            schema_fail(source, f"array {name}/{side}: node {i} has child {int(child[i])}, not in ({i}, {m}) "
                          f"(a child index is larger than its parent's; a cycle or an out-of-range link)")
        if np.any(leaf & (child != -1)):
            i = first_true(leaf & (child != -1))
            schema_fail(source, f"array {name}/{side}: leaf {i} has child {int(child[i])}, expected -1")
    parents = np.bincount(np.concatenate([left[~leaf], right[~leaf]]), minlength=m)
    bad = parents[1:] != 1
    if bad.any():
        i = first_true(bad) + 1
        schema_fail(source, f"array {name}: node {i} has {int(parents[i])} parents (a tree gives each node but the root one)")
