"""The trace: a recorded PLOC run, step by step (format version 1, see docs/trace-format.md).

Every execution can record one; the visualizers and the debugger only read traces, and two traces
are compared to the first step, iteration and cluster where they diverge. A trace is a zip of
`.npy` arrays and a `meta.json` (archive.py). Per-iteration arrays are concatenated over all
iterations with an offsets array, so a million-primitive run stays a handful of flat arrays.

    frame/exponent            (1,)   int32   E: the normalised frame scales by 2^-E (geometry.py)
    morton/frame_lo, _hi      (3,)   float32 centroid bounds in the normalised frame
    morton/frame_scale        (3,)   float32 quantisation scale per axis (0 = flat axis)
    morton/codes              (N,)   uint64  Morton code of each primitive, input order
    sort/order                (N,)   int32   primitive indices sorted by (code, index)
    nodes/lo, nodes/hi        (2N-1, 3) float32  the binary tree's node boxes
    nodes/left, nodes/right   (2N-1,) int32  its children (-1 for the N leaves at N-1 ..)
    iterations/offsets        (K+1,) int64   iteration k owns entries offsets[k] : offsets[k+1]
    iterations/clusters       (sum,) int32   the cluster array: node id per slot, at the start
    iterations/nn             (sum,) int32   nearest neighbour of each slot (a slot index)
    iterations/distance       (sum,) float32 d(i, nn(i)) = SA of the union, normalised frame
    iterations/new_node       (sum,) int32   node id created at slot i by a merge, else -1
    iterations/next_position  (sum,) int32   slot in the next cluster array, -1 if emptied
    collapse/*                (2N-1,)        per binary node (only when leaves != 1):
        primitives int32, area float32, cost_leaf float32, cost_interior float32 (inf for a
        primitive leaf), cost float32, collapsible uint8, state uint8 (0 invalid, 1 interior,
        2 leaf), new_id int32 (-1 for invalid nodes)
    bvh/*                     the final canonical BVH (bvh.py)
    scene/triangles           (N, 3, 3) float32, optional: the input, for 3D views
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ploc.reference.spec.bvh import ARRAYS as BVH_ARRAYS
from ploc.reference.spec.bvh import Bvh, check_bvh_arrays, check_tree_links
from ploc.reference.spec.collapse import STATE_INTERIOR, STATE_INVALID, STATE_LEAF  # noqa: F401 (the trace's collapse/state values)
from ploc.reference.spec.config import Config
from ploc.reference.spec.errors import TraceError

FORMAT = "ploc-trace"
VERSION = 1
ITERATION_FIELDS = ("clusters", "nn", "distance", "new_node", "next_position")
COLLAPSE_FIELDS = ("primitives", "area", "cost_leaf", "cost_interior", "cost", "collapsible", "state", "new_id")
# Which step (steps.py) records each array: the trace is the steps' output, in their vocabulary.
STEP_OF = {
    "frame/exponent": "boxes",
    "morton/frame_lo": "morton_codes", "morton/frame_hi": "morton_codes", "morton/frame_scale": "morton_codes",
    "morton/codes": "morton_codes",
    "sort/order": "sort",
    "iterations/offsets": "compaction", "iterations/clusters": "compaction",
    "iterations/nn": "nearest_neighbours", "iterations/distance": "nearest_neighbours",
    "iterations/new_node": "mutual_merges", "nodes/lo": "mutual_merges", "nodes/hi": "mutual_merges",
    "nodes/left": "mutual_merges", "nodes/right": "mutual_merges",
    "iterations/next_position": "compaction",
    **{f"collapse/{f}": "collapse" for f in COLLAPSE_FIELDS},
}


@dataclass
class Trace:
    meta: dict
    arrays: dict[str, np.ndarray]

    @property
    def config(self) -> Config:
        return Config.from_json(self.meta["config"])

    @property
    def primitives(self) -> int:
        return int(self.meta["primitives"])

    @property
    def iterations(self) -> int:
        return len(self.arrays["iterations/offsets"]) - 1

    @property
    def execution(self) -> str:
        return self.meta["execution"]

    def iteration(self, k: int) -> dict[str, np.ndarray]:
        """The arrays of iteration k (0-based), each of length = clusters at its start."""
        off = self.arrays["iterations/offsets"]
        a, b = int(off[k]), int(off[k + 1])
        return {f: self.arrays[f"iterations/{f}"][a:b] for f in ITERATION_FIELDS}

    def cluster_counts(self) -> np.ndarray:
        return np.diff(self.arrays["iterations/offsets"])

    def binary_tree(self) -> dict[str, np.ndarray]:
        return {f: self.arrays[f"nodes/{f}"] for f in ("lo", "hi", "left", "right")}

    def collapse(self) -> dict[str, np.ndarray] | None:
        if "collapse/state" not in self.arrays:
            return None
        return {f: self.arrays[f"collapse/{f}"] for f in COLLAPSE_FIELDS}

    def bvh(self) -> Bvh:
        return Bvh(**{name: self.arrays[f"bvh/{name}"] for name, _ in BVH_ARRAYS})



# The schema every reader relies on (docs/trace-format.md): dtypes and lengths by N (primitives),
# M = 2N - 1 (binary nodes), K (iterations) and S (the iteration entries); checked before any
# array is used, so a viewer may index and walk the arrays without bounds checks or a cycle guard.
def _schema(n: int, k: int, s: int) -> dict[str, tuple[str, tuple[int, ...]]]:
    m = 2 * n - 1
    schema = {"frame/exponent": ("<i4", (1,)), "morton/frame_lo": ("<f4", (3,)), "morton/frame_hi": ("<f4", (3,)),
              "morton/frame_scale": ("<f4", (3,)), "morton/codes": ("<u8", (n,)), "sort/order": ("<i4", (n,)),
              "nodes/lo": ("<f4", (m, 3)), "nodes/hi": ("<f4", (m, 3)), "nodes/left": ("<i4", (m,)),
              "nodes/right": ("<i4", (m,)), "iterations/offsets": ("<i8", (k + 1,))}
    schema.update({f"iterations/{f}": ("<f4" if f == "distance" else "<i4", (s,)) for f in ITERATION_FIELDS})
    return schema


COLLAPSE_DTYPES = dict(primitives="<i4", area="<f4", cost_leaf="<f4", cost_interior="<f4", cost="<f4",
                       collapsible="|u1", state="|u1", new_id="<i4")


def _fail(source: str, text: str):
    raise TraceError(f"{source}: {text}")


def _first(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


def _check_array(arrays, name, dtype, shape, source) -> np.ndarray:
    if name not in arrays:
        _fail(source, f"trace lacks array {name}")
    a = arrays[name]
    if a.dtype.str != dtype or a.shape != shape:
        _fail(source, f"array {name} is {a.dtype.str}{list(a.shape)}, the trace format needs {dtype}{list(shape)}")
    return a


def _check_range(a: np.ndarray, low, high, name: str, source: str, what: str = "entry") -> None:
    """low <= a < high elementwise (low, high scalars or arrays); names the first entry outside."""
    bad = (a < low) | (a >= high)
    if bad.any():
        i = _first(bad)
        lo = low if np.ndim(low) == 0 else low[i]
        hi = high if np.ndim(high) == 0 else high[i]
        _fail(source, f"array {name}: {what} {i} is {int(a[i])}, outside [{int(lo)}, {int(hi)})")


def check_trace(meta: dict, arrays: dict[str, np.ndarray], source: str) -> None:
    """Check a trace's meta and arrays against the format before anything reads them (TraceError)."""
    from ploc.reference.spec.errors import ConfigError

    for key, kind in (("primitives", int), ("iterations", int), ("execution", str), ("digest", str), ("config", dict)):
        value = meta.get(key)
        if type(value) is not kind:
            _fail(source, f"meta.json {key!r} is {value!r}, expected a {kind.__name__}")
    n, k = meta["primitives"], meta["iterations"]
    if n < 1 or k < 0:
        _fail(source, f"meta.json says {n} primitives and {k} iterations")
    try:
        Config.from_json(meta["config"])
    except (ConfigError, TypeError) as e:
        _fail(source, f"meta.json config: {e}")
    if "iterations/offsets" not in arrays:
        _fail(source, "trace lacks array iterations/offsets")
    offsets = arrays["iterations/offsets"]
    s = int(offsets[-1]) if offsets.ndim == 1 and len(offsets) and offsets.dtype.kind == "i" else -1
    for name, (dtype, shape) in _schema(n, k, max(s, 0)).items():
        _check_array(arrays, name, dtype, shape, source)
    counts = np.diff(offsets)
    if offsets[0] != 0 or np.any(counts < 2):
        _fail(source, f"array iterations/offsets {offsets[:8].tolist()}... must start at 0 and grow by at "
                      f"least 2 clusters per iteration")
    if k and counts[0] != n:
        _fail(source, f"array iterations/offsets: iteration 0 has {int(counts[0])} clusters for {n} primitives")
    _check_range(arrays["sort/order"], 0, n, "sort/order", source, "position")
    if np.any(np.bincount(arrays["sort/order"], minlength=n) != 1):
        _fail(source, "array sort/order is not a permutation of the primitives")
    check_tree_links(arrays["nodes/left"], arrays["nodes/right"], "nodes", source)
    if np.any(arrays["nodes/left"][: n - 1] < 0) or np.any(arrays["nodes/left"][n - 1:] >= 0):
        _fail(source, f"array nodes/left: nodes 0 .. {n - 2} must be interior and {n - 1} .. {2 * n - 2} leaves")
    if k:
        count = np.repeat(counts, counts)
        following = np.repeat(np.append(counts[1:], 1), counts)
        _check_range(arrays["iterations/clusters"], 0, 2 * n - 1, "iterations/clusters", source)
        _check_range(arrays["iterations/nn"], -1, count, "iterations/nn", source)
        _check_range(arrays["iterations/new_node"], -1, 2 * n - 1, "iterations/new_node", source)
        _check_range(arrays["iterations/next_position"], -1, following, "iterations/next_position", source)
    present = [f for f in COLLAPSE_FIELDS if f"collapse/{f}" in arrays]
    if present:
        for f in COLLAPSE_FIELDS:
            _check_array(arrays, f"collapse/{f}", COLLAPSE_DTYPES[f], (2 * n - 1,), source)
        _check_range(arrays["collapse/state"], 0, 3, "collapse/state", source, "node")
        _check_range(arrays["collapse/new_id"], -1, 2 * n - 1, "collapse/new_id", source, "node")
    if "scene/triangles" in arrays:
        _check_array(arrays, "scene/triangles", "<f4", (n, 3, 3), source)
    check_bvh_arrays({name: arrays.get(f"bvh/{name}") for name, _ in BVH_ARRAYS}, source, prefix="bvh/")


class TraceRecorder:
    """Collects what an execution did; `finish` turns it into a Trace. Executions call it in order."""

    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}
        self._iterations: list[tuple[np.ndarray, ...]] = []

    def morton(self, exponent: int, frame, codes: np.ndarray, order: np.ndarray) -> None:
        self.arrays["frame/exponent"] = np.array([exponent], dtype=np.int32)
        self.arrays["morton/frame_lo"] = np.asarray(frame.lo, dtype=np.float32)
        self.arrays["morton/frame_hi"] = np.asarray(frame.hi, dtype=np.float32)
        self.arrays["morton/frame_scale"] = np.asarray(frame.scale, dtype=np.float32)
        self.arrays["morton/codes"] = np.asarray(codes, dtype=np.uint64)
        self.arrays["sort/order"] = np.asarray(order, dtype=np.int32)

    def iteration(self, clusters, nn, distance, new_node, next_position) -> None:
        dtypes = (np.int32, np.int32, np.float32, np.int32, np.int32)
        row = tuple(np.asarray(a, dtype=t) for a, t in zip((clusters, nn, distance, new_node, next_position), dtypes))
        self._iterations.append(row)

    def nodes(self, lo, hi, left, right) -> None:
        self.arrays["nodes/lo"] = np.asarray(lo, dtype=np.float32)
        self.arrays["nodes/hi"] = np.asarray(hi, dtype=np.float32)
        self.arrays["nodes/left"] = np.asarray(left, dtype=np.int32)
        self.arrays["nodes/right"] = np.asarray(right, dtype=np.int32)

    def collapse(self, **fields: np.ndarray) -> None:
        dtypes = dict(primitives=np.int32, area=np.float32, cost_leaf=np.float32, cost_interior=np.float32,
                      cost=np.float32, collapsible=np.uint8, state=np.uint8, new_id=np.int32)
        for name in COLLAPSE_FIELDS:
            self.arrays[f"collapse/{name}"] = np.asarray(fields[name], dtype=dtypes[name])

    def finish(self, execution: str, config: Config, bvh: Bvh, scene_triangles: np.ndarray | None = None) -> Trace:
        counts = [len(row[0]) for row in self._iterations]
        self.arrays["iterations/offsets"] = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        for f, column in zip(ITERATION_FIELDS, zip(*self._iterations) if self._iterations else [[]] * 5):
            dtype = np.float32 if f == "distance" else np.int32
            self.arrays[f"iterations/{f}"] = np.concatenate(column).astype(dtype) if counts else np.zeros(0, dtype)
        for name, a in bvh.arrays().items():
            self.arrays[f"bvh/{name}"] = a
        if scene_triangles is not None:
            self.arrays["scene/triangles"] = np.asarray(scene_triangles, dtype=np.float32)
        from ploc.reference.spec import __version__

        meta = {
            "format": FORMAT,
            "version": VERSION,
            "created_by": f"ploc-lab {__version__}",
            "execution": execution,
            "config": config.to_json(),
            "primitives": int(bvh.primitive_count),
            "iterations": len(counts),
            "digest": bvh.digest(),
        }
        return Trace(meta, self.arrays)
