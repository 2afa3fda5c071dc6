"""A trace as a rerun recording (`.rrd`), for scrubbing a run in the rerun viewer.

One "step" timeline follows steps.py: at each step the recording holds the step's title
(`ploc/step`, a text log) and the cluster count (`ploc/clusters`, a scalar); at iteration steps
the cluster boxes (`ploc/clusters_3d`), the nearest-neighbour arrows and the mutual pairs
(`ploc/neighbours`, `ploc/mutual_pairs`) and the new nodes' boxes (`ploc/new_nodes`); the scene
mesh (`scene/mesh`) is static. Large arrays are thinned to `max_items` evenly spaced entries, as
the 2D views do, so a bunny-sized trace stays a few megabytes.

rerun-sdk is an optional extra (`pip install 'ploc-lab[rerun]'`; `make` installs it with `all`),
never needed to import PLOC Lab: without it `export` raises a PlocError that says how to get it.
Written with rerun-sdk 0.41 (`RecordingStream`, `set_time(..., sequence=)`, `Scalars`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ploc.reference.io.files import atomic_path
from ploc.reference.spec.errors import PlocError

from ploc.viz.neighbours import _subsample
from ploc.viz.steps import COMPACTION, MORTON_CODES, MUTUAL_MERGES, NEAREST_NEIGHBOURS, SORT, describe, steps
from ploc.viz.tracedata import data

MAX_ITEMS = 20000
MISSING = ("the rerun export needs the optional rerun-sdk package: pip install 'ploc-lab[rerun]' "
           "(or pip install rerun-sdk)")


def _rerun():
    try:
        import rerun
    except ImportError as e:
        raise PlocError(f"{MISSING} ({e})") from None
    return rerun


def export(trace, path, max_items: int = MAX_ITEMS) -> dict:
    """Write the recording to `path`; returns {"path", "steps", "entities"}."""
    rr = _rerun()
    path = Path(path)
    if path.suffix != ".rrd":
        raise PlocError(f"{path}: a rerun recording is written as a .rrd file")
    d = data(trace)
    entities: set[str] = set()
    # Recorded into memory, then written here: rerun's own file sink writes from a native thread,
    # which on a full disk can block `flush` forever with signals held off, and reports no file name.
    rec = rr.RecordingStream("ploc-lab", recording_id=trace.meta["digest"][:32])
    memory = rec.memory_recording()
    try:

        def log(entity, archetype, static=False):
            rec.log(entity, archetype, static=static)
            entities.add(entity)

        tris = trace.arrays.get("scene/triangles")
        if tris is not None:
            log("scene/mesh", rr.Mesh3D(vertex_positions=tris.reshape(-1, 3),
                                        triangle_indices=np.arange(3 * len(tris), dtype=np.uint32).reshape(-1, 3),
                                        albedo_factor=[200, 200, 200, 120]), static=True)
        for index, step in enumerate(steps(trace)):
            rec.set_time("step", sequence=index)
            log("ploc/step", rr.TextLog(describe(trace, step)))
            if step.iteration is None:
                count = trace.primitives if step.name in (MORTON_CODES, SORT) else int((trace.bvh().left < 0).sum())
                log("ploc/clusters", rr.Scalars(float(count)))
                continue
            k = step.iteration
            ids = d.clusters(k)
            log("ploc/clusters", rr.Scalars(float(len(ids) if step.name != COMPACTION else len(d.clusters(k + 1)))))
            if step.name == NEAREST_NEIGHBOURS:
                shown = _subsample(np.arange(len(ids)), max_items)
                lo, hi = d.lo[ids[shown]], d.hi[ids[shown]]
                log("ploc/clusters_3d", rr.Boxes3D(mins=lo, sizes=hi - lo, class_ids=shown.astype(np.uint16) % 65535))
                nn = trace.iteration(k)["nn"]
                centres = d.centres(ids)
                log("ploc/neighbours", rr.Arrows3D(origins=centres[shown], vectors=centres[nn[shown]] - centres[shown],
                                                   colors=[80, 80, 80]))
            elif step.name == MUTUAL_MERGES:
                lower = _subsample(d.mutual(k), max_items)
                nn = trace.iteration(k)["nn"]
                centres = d.centres(ids)
                log("ploc/mutual_pairs", rr.LineStrips3D(np.stack([centres[lower], centres[nn[lower]]], 1),
                                                         colors=[214, 39, 40]))
                new = trace.iteration(k)["new_node"][lower]
                log("ploc/new_nodes", rr.Boxes3D(mins=d.lo[new], sizes=d.hi[new] - d.lo[new], colors=[214, 39, 40]))
        rec.flush()
    except BaseException:
        memory.drain_as_bytes()  # dropped unread, rerun would warn on stderr at exit (an interrupt is one line)
        raise
    recording = memory.drain_as_bytes()
    with atomic_path(path) as tmp:
        write_bytes(tmp, recording, path)
    return {"path": str(path), "steps": len(steps(trace)), "entities": sorted(entities)}


def write_bytes(tmp: Path, data: bytes, path: Path) -> None:
    """Write `data` to the temporary file; a full disk or any write error names the output `path`."""
    try:
        with open(tmp, "wb") as handle:
            handle.write(data)
    except OSError as e:
        raise OSError(e.errno, e.strerror, str(path)) from None
