"""Compare two traces (or two builds) to the first step, iteration and cluster where they diverge.

The walk follows the pipeline, so the first difference reported is the earliest cause: the
normalised frame, the Morton codes, the sort, then for each iteration the cluster array, the
nearest-neighbour search, the merges (with the new nodes' boxes and children) and the compaction,
then the collapse and the final BVH.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ploc.reference.spec.trace import COLLAPSE_FIELDS, ITERATION_FIELDS, Trace

STEP_OF_FIELD = {"clusters": "clusters", "nn": "search", "distance": "search",
                 "new_node": "merge", "next_position": "compaction"}


@dataclass(frozen=True)
class Divergence:
    step: str
    field: str
    index: int | None = None       # cluster slot, node, primitive or sorted position
    iteration: int | None = None
    a: object = None
    b: object = None
    what: str = "cluster"

    def __str__(self) -> str:
        where = [f"step {self.step}"]
        if self.iteration is not None:
            where.insert(0, f"iteration {self.iteration}")
        if self.index is not None:
            where.append(f"{self.what} {self.index}")
        return f"first divergence at {', '.join(where)}: {self.field} is {self.a!r} in A, {self.b!r} in B"


def _value(x):
    x = np.asarray(x)
    return x.tolist() if x.ndim else x.item()


def _first_difference(a: np.ndarray, b: np.ndarray) -> int | None:
    """Index of the first differing row (bit-wise for floats), the shorter length if only lengths differ."""
    n = min(len(a), len(b))
    av, bv = np.ascontiguousarray(a[:n]), np.ascontiguousarray(b[:n])
    if av.dtype.kind == "f":
        av, bv = av.view(np.uint8).reshape(n, -1), bv.view(np.uint8).reshape(n, -1)
    diff = av != bv
    if diff.ndim > 1:
        diff = diff.reshape(n, -1).any(axis=1)
    hits = np.flatnonzero(diff)
    if hits.size:
        return int(hits[0])
    return None if len(a) == len(b) else n


def _check(step, field, a, b, what, iteration=None, index_map=None) -> Divergence | None:
    i = _first_difference(a, b)
    if i is None:
        return None
    va = _value(a[i]) if i < len(a) else "<missing>"
    vb = _value(b[i]) if i < len(b) else "<missing>"
    index = int(index_map[i]) if index_map is not None else i
    return Divergence(step, field, index, iteration, va, vb, what)


def compare_traces(a: Trace, b: Trace) -> Divergence | None:
    """None when the traces record the same run, bit for bit; else the first divergence."""
    for key in ("config", "primitives"):
        if a.meta[key] != b.meta[key]:
            return Divergence("input", key, None, None, a.meta[key], b.meta[key])
    A, B = a.arrays, b.arrays
    n = a.primitives
    for name in ("frame/exponent", "morton/frame_lo", "morton/frame_hi", "morton/frame_scale"):
        if (d := _check("morton", name, A[name], B[name], "axis")):
            return d
    if (d := _check("morton", "code", A["morton/codes"], B["morton/codes"], "primitive")):
        return d
    if (d := _check("sort", "order", A["sort/order"], B["sort/order"], "position")):
        return d
    leaves = slice(n - 1, 2 * n - 1)
    for name in ("lo", "hi"):
        if (d := _check("boxes", f"leaf {name}", A[f"nodes/{name}"][leaves], B[f"nodes/{name}"][leaves], "position")):
            return d
    for k in range(min(a.iterations, b.iterations)):
        ia, ib = a.iteration(k), b.iteration(k)
        for f in ITERATION_FIELDS:
            if (d := _check(STEP_OF_FIELD[f], f, ia[f], ib[f], "cluster", k)):
                return d
            if f == "new_node":
                slots = np.flatnonzero(ia[f] >= 0)
                ids = ia[f][slots]
                for name in ("left", "right", "lo", "hi"):
                    if (d := _check("merge", f"node {name}", A[f"nodes/{name}"][ids], B[f"nodes/{name}"][ids],
                                    "cluster", k, slots)):
                        return d
    if a.iterations != b.iterations:
        return Divergence("iterations", "count", None, min(a.iterations, b.iterations), a.iterations, b.iterations)
    ca, cb = a.collapse(), b.collapse()
    if (ca is None) != (cb is None):
        return Divergence("collapse", "present", None, None, ca is not None, cb is not None)
    if ca is not None:
        for f in COLLAPSE_FIELDS:
            if (d := _check("collapse", f, ca[f], cb[f], "node")):
                return d
    return compare_bvh_arrays(a.bvh().arrays(), b.bvh().arrays())


def compare_bvh_arrays(a: dict, b: dict) -> Divergence | None:
    for name in a:
        if (d := _check("bvh", name, a[name], b[name], "prims entry" if name == "prims" else "node")):
            return d
    return None
