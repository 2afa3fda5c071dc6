"""Read a trace from any implementation: whichever arrays of the format it holds, each checked.

Stricter readers (ploc.reference.io.traces) need every array; this one needs only meta.json's
`primitives` and accepts any subset of the format's arrays (ploc.reference.spec.schema.trace).
Each array present must have the table's dtype and shape and its indices in range, so the checks
may index with them; a bad file is a TraceError naming the file and the entry (exit status 2).
"""

from __future__ import annotations

import os

import numpy as np

from ploc.reference.io.archive import read_archive
from ploc.reference.io.limits import MAX_PRIMITIVES
from ploc.reference.spec.errors import TraceError
from ploc.reference.spec.schema import trace as schema
from ploc.reference.tools.verify.choices import ChoiceError, declared_choices
from ploc.reference.tools.verify.data import TraceData


def read_trace_data(path: str | os.PathLike) -> TraceData:
    meta, arrays = read_archive(path, schema.FORMAT, schema.VERSION)
    return trace_data(meta, arrays, os.fspath(path))


def trace_data(meta: dict, arrays: dict[str, np.ndarray], source: str) -> TraceData:
    """Check meta and the arrays present against the format (TraceError), then wrap them."""
    def fail(text: str):
        raise TraceError(f"{source}: {text}")

    n = meta.get("primitives")
    if type(n) is not int or n < 1:
        fail(f"meta.json 'primitives' is {n!r}, expected a positive integer")
    MAX_PRIMITIVES.check(n, source, "meta.json primitives")
    try:
        declared_choices(meta)
    except ChoiceError as e:
        fail(str(e))
    unknown = sorted(set(arrays) - set(schema.BY_NAME))
    if unknown:
        fail(f"array {unknown[0]} is not in the trace format (docs/trace-format.md)")
    offsets = arrays.get("iterations/offsets")
    if offsets is not None:
        if offsets.dtype.str != "<i8" or offsets.ndim != 1 or len(offsets) < 1:
            fail(f"array iterations/offsets is {offsets.dtype.str}{list(offsets.shape)}, the format needs <i8[K+1]")
        counts = np.diff(offsets)
        if offsets[0] != 0 or np.any(counts < 2):
            fail(f"array iterations/offsets {offsets[:8].tolist()}... must start at 0 and grow by at least 2 clusters per iteration")
        if len(counts) and counts[0] != n:
            fail(f"array iterations/offsets: iteration 0 has {int(counts[0])} clusters for {n} primitives")
    k = len(offsets) - 1 if offsets is not None else 0
    s = int(offsets[-1]) if offsets is not None else None
    b = len(arrays["bvh/left"]) if "bvh/left" in arrays and arrays["bvh/left"].ndim == 1 else None
    for name, a in arrays.items():
        spec = schema.BY_NAME[name]
        if s is None and "S" in spec.shape:
            fail(f"array {name} needs iterations/offsets to say where each iteration begins")
        want = schema.shape(spec, n, k, s or 0, b)
        if a.dtype.str != spec.dtype or a.shape != want:
            fail(f"array {name} is {a.dtype.str}{list(a.shape)}, the format needs {spec.dtype}{list(want)}")
    present = [a.name for a in schema.ARRAYS if a.presence == "collapse" and a.name in arrays]
    if present and len(present) != sum(a.presence == "collapse" for a in schema.ARRAYS):
        fail("the collapse/* arrays come all together or not at all")

    def in_range(name, low, high, what="entry"):
        if name not in arrays:
            return
        a = arrays[name].astype(np.int64)
        bad = (a < low) | (a >= high)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            lo = low if np.ndim(low) == 0 else low[i]
            hi = high if np.ndim(high) == 0 else high[i]
            fail(f"array {name}: {what} {i} is {int(a[i])}, outside [{int(lo)}, {int(hi)})")

    m = 2 * n - 1
    in_range("sort/order", 0, n, "position")
    if "sort/order" in arrays and np.any(np.bincount(arrays["sort/order"], minlength=n) != 1):
        fail("array sort/order is not a permutation of the primitives")
    if k:
        count = np.repeat(counts, counts)
        following = np.repeat(np.append(counts[1:], 1), counts)
        in_range("iterations/clusters", 0, m)
        in_range("iterations/nn", -1, count)
        in_range("iterations/new_node", -1, m)
        in_range("iterations/next_position", -1, following)
    in_range("collapse/state", 0, 3, "node")
    in_range("collapse/new_id", -1, m, "node")
    if "nodes/left" in arrays or "nodes/right" in arrays:
        if "nodes/left" not in arrays or "nodes/right" not in arrays:
            fail("nodes/left and nodes/right come together")
        _check_tree(arrays["nodes/left"].astype(np.int64), arrays["nodes/right"].astype(np.int64), n, fail)
    bvh = [f"bvh/{f}" for f in ("lo", "hi", "left", "right", "first", "count", "prims")]
    if any(name in arrays for name in bvh) and not all(name in arrays for name in bvh):
        fail(f"the bvh/* arrays come all together (missing {', '.join(x for x in bvh if x not in arrays)})")
    return TraceData(meta, arrays, source)


def _check_tree(left, right, n, fail) -> None:
    """The format's binary tree: interior nodes 0 .. N-2, leaves N-1 .., children after parents, one tree."""
    m = len(left)
    leaf = left < 0
    if np.any(leaf != (right < 0)):
        fail(f"array nodes: node {int(np.flatnonzero(leaf != (right < 0))[0])} has exactly one child")
    if np.any(leaf[: n - 1]) or np.any(~leaf[n - 1:]):
        fail(f"array nodes/left: nodes 0 .. {n - 2} must be interior and {n - 1} .. {2 * n - 2} leaves")
    own = np.arange(m)
    for side, child in (("left", left), ("right", right)):
        bad = ~leaf & ((child <= own) | (child >= m))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            fail(f"array nodes/{side}: node {i} has child {int(child[i])}, not in ({i}, {m}) (children have larger ids than their parent)")
        if np.any(leaf & (child != -1)):
            i = int(np.flatnonzero(leaf & (child != -1))[0])
            fail(f"array nodes/{side}: leaf {i} has child {int(child[i])}, expected -1")
    parents = np.bincount(np.concatenate([left[~leaf], right[~leaf]]), minlength=m)
    if np.any(parents[1:] != 1):
        i = int(np.flatnonzero(parents[1:] != 1)[0]) + 1
        fail(f"array nodes: node {i} has {int(parents[i])} parents (a tree gives each node but the root one)")
