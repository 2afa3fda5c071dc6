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

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ploc.reference.spec.archive import read_archive, write_archive
from ploc.reference.spec.bvh import ARRAYS as BVH_ARRAYS
from ploc.reference.spec.bvh import Bvh
from ploc.reference.spec.config import Config

FORMAT = "ploc-trace"
VERSION = 1
ITERATION_FIELDS = ("clusters", "nn", "distance", "new_node", "next_position")
COLLAPSE_FIELDS = ("primitives", "area", "cost_leaf", "cost_interior", "cost", "collapsible", "state", "new_id")
STATE_INVALID, STATE_INTERIOR, STATE_LEAF = 0, 1, 2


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

    def save(self, path: str | os.PathLike) -> Path:
        return write_archive(path, self.meta, self.arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Trace":
        meta, arrays = read_archive(path, FORMAT, VERSION)
        return cls(meta, arrays)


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
