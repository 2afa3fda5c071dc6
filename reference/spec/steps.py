"""The names of PLOC's steps: one vocabulary for every execution, view, lesson and page.

The paper's steps, in the order of Algorithm 1 (Meister and Bittner 2018), then the collapse:

    boxes               each primitive's box and centroid (the input of everything else)
    morton_codes        centroids quantised in the centroid bounds and bit-interleaved
    sort                primitives sorted by (code, index): the first cluster array
    nearest_neighbours  per cluster, the nearest neighbour in the window i-r .. i+r
    mutual_merges       mutual pairs merge; the lower slot's new node gets a scan-assigned id
    compaction          an exclusive scan packs the surviving clusters into the next array
    collapse            subtrees collapsed into multi-primitive leaves by SAH (optional)

Every execution's per-stage timers are keyed by these names (plus "total"); a pass that fuses
consecutive steps is named by joining them with "+", e.g. "mutual_merges+compaction" (CUDA's
merge kernel and GL's compaction shader). A trace records every step but `boxes` (the input), so
the visualizers walk `TRACE_STEPS`, and the egui debugger spells the same list in Rust
(viz/egui/src/steps.rs). tests/test_vocabulary.py holds all of them to this file.
"""

from __future__ import annotations

STEPS = ("boxes", "morton_codes", "sort", "nearest_neighbours", "mutual_merges", "compaction", "collapse")
ITERATION_STEPS = ("nearest_neighbours", "mutual_merges", "compaction")  # once per iteration of the loop
TRACE_STEPS = STEPS[1:]  # what a trace records and the visualizers show, in order

LABELS = {
    "boxes": "boxes and centroids",
    "morton_codes": "Morton codes",
    "sort": "sort",
    "nearest_neighbours": "nearest-neighbour search",
    "mutual_merges": "mutual merges",
    "compaction": "compaction",
    "collapse": "subtree collapsing",
}

TOTAL = "total"  # the whole build, from boxes to the final tree
FUSED = "+"      # "a+b": one pass doing consecutive steps a and b


def fused(*steps: str) -> str:
    """The name of one pass that does `steps` (consecutive, in order)."""
    check_pass_name(FUSED.join(steps))
    return FUSED.join(steps)


def check_pass_name(name: str) -> None:
    """A timer or pass name must be a step, "total", or consecutive steps joined by "+"."""
    if name == TOTAL or name in STEPS:
        return
    parts = name.split(FUSED)
    if len(parts) < 2 or any(p not in STEPS for p in parts):
        raise ValueError(f"{name!r} is not a step name ({', '.join(STEPS)}), {TOTAL!r}, or steps joined by '+'")
    first = STEPS.index(parts[0])
    if parts != list(STEPS[first:first + len(parts)]):
        raise ValueError(f"{name!r} fuses steps that are not consecutive in {STEPS}")
