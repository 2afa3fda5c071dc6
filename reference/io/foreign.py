"""Open a trace from another implementation for the visualizers: the arrays it lacks derived or filled.

The views draw every array of the format; a foreign trace may hold only some (docs/trace-format.md,
"Traces from other implementations"). As in the debugger (viz/egui/src/foreign.rs), the absent
ones are derived where the rules of PLOC determine them: the cluster arrays, new nodes and next
positions from nn (the mutual pairs merge into the lower slot, ids by the format's scan, the
compaction keeps the order) and the final BVH as the binary tree with one primitive per leaf; the
rest are placeholders (frame exponent 0, i.e. distances in the input's coordinates; Morton frame and
codes 0; distances 0). meta.json's "absent" lists them, so a view can say what it shows is not
recorded. sort/order, nodes/* and iterations/offsets and nn must be there. `ploc verify` judges
what the trace holds; this only opens it.
"""

from __future__ import annotations

import os

import numpy as np

from ploc.reference.io.archive import read_archive
from ploc.reference.spec.errors import TraceError
from ploc.reference.spec.schema import trace as schema
from ploc.reference.spec.trace import Trace, check_trace

REQUIRED = ("sort/order", "nodes/lo", "nodes/hi", "nodes/left", "nodes/right", "iterations/offsets", "iterations/nn")


def load_any_trace(path: str | os.PathLike) -> Trace:
    """A trace file, PLOC Lab's or a partial foreign one (then meta['absent'] names what was filled)."""
    meta, arrays = read_archive(path, schema.FORMAT, schema.VERSION)
    meta, arrays = complete(meta, arrays, os.fspath(path))
    check_trace(meta, arrays, os.fspath(path))
    return Trace(meta, arrays)


def absent(trace: Trace) -> list[str]:
    return list(trace.meta.get("absent", []))


def complete(meta: dict, arrays: dict, source: str) -> tuple[dict, dict]:
    always = [a.name for a in schema.ARRAYS if a.presence == "always"]
    keys = ("execution", "digest", "config", "iterations")
    if all(name in arrays for name in always) and all(k in meta for k in keys):
        return meta, arrays
    lacking = [name for name in REQUIRED if name not in arrays]
    if lacking:
        raise TraceError(f"{source}: trace lacks array {lacking[0]} (the views need at least {', '.join(REQUIRED)}; "
                         f"`ploc verify` checks what it holds)")
    n = meta.get("primitives")
    if type(n) is not int or n < 1:
        raise TraceError(f"{source}: meta.json 'primitives' is {n!r}, expected a positive integer")
    arrays, meta = dict(arrays), dict(meta)
    filled: list[str] = []
    offsets, nn = arrays["iterations/offsets"], arrays["iterations/nn"]
    if offsets.dtype.str != "<i8" or offsets.ndim != 1 or offsets[0] != 0 or np.any(np.diff(offsets) < 2) or offsets[-1] != len(nn):
        raise TraceError(f"{source}: array iterations/offsets must start at 0, grow by at least 2 and end at len(iterations/nn)")
    s, m = len(nn), 2 * n - 1

    def put(name, value):
        if name not in arrays:
            arrays[name] = value
            filled.append(name)

    put("frame/exponent", np.zeros(1, "<i4"))
    for name in ("morton/frame_lo", "morton/frame_hi", "morton/frame_scale"):
        put(name, np.zeros(3, "<f4"))
    put("morton/codes", np.zeros(n, "<u8"))
    put("iterations/distance", np.zeros(s, "<f4"))
    if any(f"iterations/{f}" not in arrays for f in ("clusters", "new_node", "next_position")):
        clusters, new_node, next_position = _rebuild(n, offsets, nn.astype(np.int64), source)
        put("iterations/clusters", clusters)
        put("iterations/new_node", new_node)
        put("iterations/next_position", next_position)
    if "bvh/lo" not in arrays:
        left = arrays["nodes/left"]
        leaf = left < 0
        for to, frm in (("lo", "lo"), ("hi", "hi"), ("left", "left"), ("right", "right")):
            put(f"bvh/{to}", arrays[f"nodes/{frm}"])
        put("bvh/first", np.where(leaf, np.arange(m) - (n - 1), -1).astype("<i4"))
        put("bvh/count", leaf.astype("<i4"))
        put("bvh/prims", arrays["sort/order"])
    for key, value in (("execution", "foreign"), ("digest", ""), ("config", {}), ("iterations", len(offsets) - 1)):
        if key not in meta:
            meta[key] = value
            filled.append(f"meta.json {key}")
    meta["absent"] = filled
    return meta, arrays


def _rebuild(n: int, offsets: np.ndarray, nn: np.ndarray, source: str):
    """The per-iteration clusters, new nodes and next positions the recorded nn make by PLOC's rules."""
    out = {f: [] for f in ("clusters", "new_node", "next_position")}
    clusters = np.arange(n - 1, 2 * n - 1)
    next_free = n - 1
    for k in range(len(offsets) - 1):
        near = nn[offsets[k]:offsets[k + 1]]
        c = len(near)
        if len(clusters) != c or np.any((near < 0) | (near >= c)):
            raise TraceError(f"{source}: iterations/nn of iteration {k} is not a search of the {len(clusters)} clusters "
                             f"its merges leave")
        slots = np.arange(c)
        mutual = near[near] == slots
        merging, kept = mutual & (slots < near), ~(mutual & (slots > near))
        m = int(merging.sum())
        ids = np.where(merging, next_free - m + np.cumsum(merging) - 1, -1)
        out["clusters"].append(clusters)
        out["new_node"].append(ids)
        out["next_position"].append(np.where(kept, np.cumsum(kept) - 1, -1))
        clusters = np.where(merging, ids, clusters)[kept]
        next_free -= m
    return tuple(np.concatenate(out[f]).astype("<i4") if out[f] else np.zeros(0, "<i4") for f in out)
