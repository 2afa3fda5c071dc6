"""The trace: a recorded PLOC run, step by step (format version 1, see docs/trace-format.md).

Every execution can record one; the visualizers and the debugger only read traces, and two traces
are compared to the first step, iteration and cluster where they diverge. A trace is a zip of
`.npy` arrays and a `meta.json` (archive.py). Per-iteration arrays are concatenated over all
iterations with an offsets array, so a million-primitive run stays a handful of flat arrays.

The arrays, their dtypes, shapes (in N primitives, M = 2N - 1 binary nodes, K iterations, S
iteration entries, B BVH nodes), the step that records each and when it is present are declared
once, in schema/trace.py; this module checks and records traces by that table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ploc.reference.spec.bvh import ARRAYS as BVH_ARRAYS
from ploc.reference.spec.bvh import Bvh, check_bvh_arrays, check_tree_links
from ploc.reference.spec.bvh import first_true as _first
from ploc.reference.spec.bvh import schema_fail as _fail
from ploc.reference.spec.collapse import STATE_INTERIOR, STATE_INVALID, STATE_LEAF  # noqa: F401 (the trace's collapse/state values)
from ploc.reference.spec.config import Config
from ploc.reference.spec.errors import TraceError
from ploc.reference.spec.schema import trace as schema
from ploc.reference.spec.schema.trace import FORMAT, VERSION  # noqa: F401 (meta.json's format and version)

ITERATION_FIELDS = tuple(a.field for a in schema.group("iterations") if a.name != "iterations/offsets")
COLLAPSE_FIELDS = tuple(a.field for a in schema.group("collapse"))
# Which step (steps.py) records each array: the trace is the steps' output, in their vocabulary.
STEP_OF = {a.name: a.step for a in schema.ARRAYS if a.step is not None}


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


# The table's arrays every reader relies on, with their shapes for N = n, K = k, S = s; checked
# before any array is used, so a viewer may index and walk the arrays without bounds checks or a
# cycle guard. The BVH's arrays are checked by bvh.py, the optional ones where present.
def _schema(n: int, k: int, s: int) -> dict[str, tuple[str, tuple[int, ...]]]:
    return {a.name: (a.dtype, schema.shape(a, n, k, s)) for a in schema.ARRAYS
            if a.presence == "always" and a.group != "bvh"}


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
            a = schema.BY_NAME[f"collapse/{f}"]
            _check_array(arrays, a.name, a.dtype, schema.shape(a, n, k, max(s, 0)), source)
        _check_range(arrays["collapse/state"], 0, 3, "collapse/state", source, "node")
        _check_range(arrays["collapse/new_id"], -1, 2 * n - 1, "collapse/new_id", source, "node")
    if "scene/triangles" in arrays:
        a = schema.BY_NAME["scene/triangles"]
        _check_array(arrays, a.name, a.dtype, schema.shape(a, n, k, max(s, 0)), source)
    check_bvh_arrays({name: arrays.get(f"bvh/{name}") for name, _ in BVH_ARRAYS}, source, prefix="bvh/")


_DTYPE = {a.name: np.dtype(a.dtype) for a in schema.ARRAYS}


class TraceRecorder:
    """Collects what an execution did; `finish` turns it into a Trace. Executions call it in order."""

    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}
        self._iterations: list[tuple[np.ndarray, ...]] = []

    def _put(self, name: str, values) -> None:
        self.arrays[name] = np.asarray(values, dtype=schema.BY_NAME[name].dtype)

    def morton(self, exponent: int, frame, codes: np.ndarray, order: np.ndarray) -> None:
        self._put("frame/exponent", [exponent])
        self._put("morton/frame_lo", frame.lo)
        self._put("morton/frame_hi", frame.hi)
        self._put("morton/frame_scale", frame.scale)
        self._put("morton/codes", codes)
        self._put("sort/order", order)

    def iteration(self, clusters, nn, distance, new_node, next_position) -> None:
        values = (clusters, nn, distance, new_node, next_position)
        self._iterations.append(tuple(np.asarray(a, dtype=_DTYPE[f"iterations/{f}"])
                                      for a, f in zip(values, ITERATION_FIELDS)))

    def nodes(self, lo, hi, left, right) -> None:
        for name, values in (("lo", lo), ("hi", hi), ("left", left), ("right", right)):
            self._put(f"nodes/{name}", values)

    def collapse(self, **fields: np.ndarray) -> None:
        for name in COLLAPSE_FIELDS:
            self._put(f"collapse/{name}", fields[name])

    def finish(self, execution: str, config: Config, bvh: Bvh, scene_triangles: np.ndarray | None = None) -> Trace:
        counts = [len(row[0]) for row in self._iterations]
        self.arrays["iterations/offsets"] = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        for f, column in zip(ITERATION_FIELDS, zip(*self._iterations) if self._iterations else [[]] * 5):
            dtype = _DTYPE[f"iterations/{f}"]
            self.arrays[f"iterations/{f}"] = np.concatenate(column).astype(dtype) if counts else np.zeros(0, dtype)
        for name, a in bvh.arrays().items():
            self.arrays[f"bvh/{name}"] = a
        if scene_triangles is not None:
            self._put("scene/triangles", scene_triangles)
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
