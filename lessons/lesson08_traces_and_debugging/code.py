"""Lesson 8: reading a trace, and debugging a build with it.

Records a trace with `ploc trace`, reads it back with the Python API (and shows it is only a zip
of .npy files), follows one primitive up the tree through the iterations, then debugs a build
with a planted bug: `ploc compare` finds the first divergence, and the trace shows why. Run it
with `ploc lesson run 8`.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from ploc.lessons import pipeline
from ploc.lessons.helpers import distance
from ploc.reference import Config, Trace, build, load_scene
from ploc.reference.io import load_trace, save_trace
from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec.geometry import frame_scale
from ploc.reference.spec.sequential import tie_key
from ploc.reference.spec.trace import TraceRecorder
from ploc.reference.spec.validate import validate
from ploc.reference.tools.build import primitive_boxes

FOLDER = Path("ploc-lesson-08")  # where `ploc lesson run 8` leaves its traces, in the current folder


# --8<-- [start:read]
def read_back(path) -> str:
    """A trace file back in Python: meta, arrays, and one iteration's slices."""
    trace = load_trace(path)
    it = trace.iteration(3)              # {"clusters", "nn", "distance", "new_node", "next_position"}
    merged = int(np.count_nonzero(it["new_node"] >= 0))
    return (f"{trace.execution} run of {trace.primitives} primitives, {trace.iterations} iterations; "
            f"iteration 3 starts with {len(it['clusters'])} clusters and merges {merged} pairs; "
            f"clusters per iteration: {trace.cluster_counts().tolist()}")
# --8<-- [end:read]


# --8<-- [start:lineage]
def lineage(trace: Trace, primitive: int) -> list[tuple[int, int, int]]:
    """(iteration, slot, node id) of the cluster holding `primitive` at the start of each iteration."""
    n = trace.primitives
    position = int(np.flatnonzero(trace.arrays["sort/order"] == primitive)[0])
    node = n - 1 + position                            # the primitive's leaf
    parent = np.full(2 * n - 1, -1)
    parent[trace.arrays["nodes/left"][: n - 1]] = np.arange(n - 1)
    parent[trace.arrays["nodes/right"][: n - 1]] = np.arange(n - 1)
    path = []
    for k in range(trace.iterations):
        clusters = trace.iteration(k)["clusters"]
        while node not in clusters:                    # merged in an earlier iteration: go up
            node = int(parent[node])
        path.append((k, int(np.flatnonzero(clusters == node)[0]), node))
    return path
# --8<-- [end:lineage]


# --8<-- [start:bug]
def search_with_a_bug(i: int, boxes: list, radius: int, ties: str):
    """The window search with a classic bug: both ends of the window are exclusive."""
    best_j, best_key = -1, None
    for j in range(max(0, i - radius + 1), min(len(boxes), i + radius)):   # should be i-r .. i+r
        if j != i:
            key = (distance(boxes[i], boxes[j]), tie_key(i, j, ties))
            if best_key is None or key < best_key:
                best_j, best_key = j, key
    return best_j, best_key[0]


def buggy_trace(spec: str, config: Config) -> Trace:
    recorder = TraceRecorder()
    boxes = primitive_boxes(load_scene(spec).primitives)
    output = pipeline.build(boxes, config, pipeline.Steps(nearest_neighbour=search_with_a_bug), recorder)
    return recorder.finish("buggy", config, output.bvh)
# --8<-- [end:bug]


# --8<-- [start:inspect]
def inspect_search(trace: Trace, k: int, i: int) -> list[tuple[int, float]]:
    """Cluster i's window at iteration k, (slot, distance) nearest first, recomputed from the trace."""
    it = trace.iteration(k)
    s = frame_scale(int(trace.arrays["frame/exponent"][0]))
    box = lambda j: (*(trace.arrays["nodes/lo"][it["clusters"][j]] * s),  # noqa: E731
                     *(trace.arrays["nodes/hi"][it["clusters"][j]] * s))
    r = trace.config.radius
    window = [j for j in range(max(0, i - r), min(len(it["clusters"]), i + r + 1)) if j != i]
    return sorted(((j, float(distance(box(i), box(j)))) for j in window), key=lambda x: (x[1], abs(x[0] - i)))
# --8<-- [end:inspect]


def record(spec: str, config: Config, path: Path) -> dict:
    """What `ploc trace SPEC --impl sequential -o PATH` does, through the tools the CLI calls."""
    scene = load_scene(spec)
    result = build(scene, config, impl="sequential", record=True)
    save_trace(result.trace, path)
    return {"iterations": result.trace.iterations, "nodes": result.bvh.node_count,
            "valid": validate(result.bvh, scene.boxes).valid, "digest": result.bvh.digest()}


def compare_text(a: Trace, b: Trace) -> str:
    """The line `ploc compare A B` prints."""
    d = compare_traces(a, b)
    if d is None:
        return f"identical: {a.execution} and {b.execution} traces agree on every step"
    return f"{a.execution} (A) vs {b.execution} (B): {d}" + (f" [{d.location}]" if d.location else "")


def main(folder: Path = FOLDER) -> None:
    spec, config = "builtin:random:n=300", Config(radius=4)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    good, bad = folder / "good.trace", folder / "buggy.trace"
    print(f"$ ploc trace {spec} --impl sequential --radius 4 -o {good}")
    report = record(spec, config, good)
    print("  " + ", ".join(f"{key} {report[key]}" for key in ("iterations", "nodes", "valid")) +
          f", digest {report['digest'][:16]}")
    with zipfile.ZipFile(good) as z:
        meta = json.loads(z.read("meta.json"))
        print(f"{good.name}: a zip of {len(z.namelist()) - 1} .npy arrays and meta.json "
              f"(format {meta['format']} v{meta['version']}, {meta['primitives']} primitives, "
              f"{meta['iterations']} iterations)")
    print(read_back(good))
    trace = load_trace(good)
    path = lineage(trace, primitive=0)
    print("primitive 0 at the start of each iteration, (slot, node):",
          " ".join(f"({slot},{node})" for _, slot, node in path))

    save_trace(buggy_trace(spec, config), bad)
    buggy = load_trace(bad)
    print(f"$ ploc compare {good} {bad}")
    print(compare_text(trace, buggy))
    divergence = compare_traces(trace, buggy)
    k, i = divergence.iteration, divergence.index
    print(f"cluster {i}'s window at iteration {k}, recomputed from the good trace, nearest first: "
          + ", ".join(f"{j}: {d:.5f}" for j, d in inspect_search(trace, k, i)[:4]))
    nn = int(trace.iteration(k)["nn"][i])
    print(f"the reference chose slot {nn}, at offset {nn - i:+d}: the buggy window stops at offset "
          f"±{config.radius - 1}")
    print(f"both traces are in {folder}/: open them with `ploc view {good}`, `ploc compare {good} {bad}` "
          f"or `ploc debug {good} {bad}`")


if __name__ == "__main__":
    main()
