"""Lesson 4: the PLOC loop (search, merge, compaction), sequential and data-parallel.

Prints one iteration of the teaching scene as the arrays it reads and writes (the drawing the
lesson explains), runs the sequential specification and its numpy twin and shows that their
traces agree on every step, and times the two. Run it with `ploc lesson run 4`.
"""

from __future__ import annotations

import numpy as np

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.spec.compare import compare_traces


# --8<-- [start:one_iteration]
def one_iteration(trace, k: int, slots: slice) -> None:
    """Iteration k's arrays, column per slot: what each step reads and writes."""
    it = trace.iteration(k)
    nn = it["nn"]
    i = np.arange(len(nn))
    mutual = nn[nn] == i
    merging = mutual & (i < nn)
    kept = ~(mutual & (i > nn))
    rows = [("slot i", i), ("clusters[i]", it["clusters"]), ("nn(i)", nn), ("nn(nn(i)) == i", mutual),
            ("merges (i < nn)", merging), ("new_node[i]", it["new_node"]), ("kept", kept),
            ("scan of kept", np.cumsum(kept) - kept), ("next_position", it["next_position"])]
    for name, values in rows:
        cells = " ".join(f"{('x' if v else '.') if values.dtype == bool else v:>4}" for v in values[slots])
        print(f"  {name:16s} {cells}")
# --8<-- [end:one_iteration]


def per_iteration(trace) -> list[tuple[int, int]]:
    """(clusters at the start, merges) of every iteration."""
    return [(int(c), int(np.count_nonzero(trace.iteration(k)["new_node"] >= 0)))
            for k, c in enumerate(trace.cluster_counts())]


def main() -> None:
    scene = load_scene("builtin:teaching")
    trace = build(scene, Config(radius=3), impl="sequential", record=True).trace
    print("builtin:teaching, r = 3, iteration 0, slots 0 .. 15 (x = true):")
    one_iteration(trace, 0, slice(0, 16))
    print("clusters and merges per iteration:", per_iteration(trace))

    print("sequential against vectorized, at the default radius r = 14 with adaptive leaves (not the r = 3 above):")
    for spec in ("builtin:teaching", "builtin:city"):
        runs = {impl: build(load_scene(spec), Config(radius=14, leaves="adaptive"), impl=impl, record=True)
                for impl in ("sequential", "vectorized")}
        divergence = compare_traces(runs["sequential"].trace, runs["vectorized"].trace)
        assert divergence is None, divergence
        seq, vec = runs["sequential"], runs["vectorized"]
        print(f"  {spec}: sequential and vectorized traces identical over {seq.iterations} iterations "
              f"(digest {seq.digest[:12]}); build {seq.build_seconds * 1e3:.0f} ms vs "
              f"{vec.build_seconds * 1e3:.0f} ms, {seq.build_seconds / vec.build_seconds:.0f}x")


if __name__ == "__main__":
    main()
