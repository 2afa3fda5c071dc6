"""The step model: the order in which every visualizer walks a PLOC trace.

A trace (docs/trace-format.md) is shown as a list of steps, each a pair (name, iteration):

    ("morton", None)        Morton codes of the primitives' centroids (design step 2)
    ("sort", None)          primitives sorted by (code, index): the first cluster array (step 3)
    for each iteration k = 0 .. K-1 (step 4):
        ("search", k)       nearest-neighbour search in the window of radius r
        ("merge", k)        mutual pairs merged into new nodes
        ("compaction", k)   the exclusive prefix scan packing the survivors into the next array
    ("collapse", None)      subtree collapsing (step 5), only when the trace has `collapse/*` arrays

So a trace of K iterations has 2 + 3K steps, plus one with collapsing. The matplotlib views, the
animations, the pyvista pictures and the egui debugger (viz/egui, the same list in Rust) all use
this order and these names, which are the paper's and the trace schema's. What each step shows:
`search` and `merge` look at the cluster array at the start of iteration k; `compaction` ends
with the array iteration k+1 starts from (one cluster, the root, after the last iteration).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ploc.reference.spec.errors import TraceError

NAMES = ("morton", "sort", "search", "merge", "compaction", "collapse")
ITERATION_STEPS = ("search", "merge", "compaction")


class Step(NamedTuple):
    name: str
    iteration: int | None

    def __str__(self) -> str:
        return self.name if self.iteration is None else f"{self.name}:{self.iteration}"


def steps(trace) -> list[Step]:
    """Every step of the trace, in order."""
    out = [Step("morton", None), Step("sort", None)]
    for k in range(trace.iterations):
        out += [Step(name, k) for name in ITERATION_STEPS]
    if trace.collapse() is not None:
        out.append(Step("collapse", None))
    return out


def index_of(trace, step: Step) -> int:
    """Position of `step` in `steps(trace)`; a TraceError names a step the trace does not have."""
    for i, s in enumerate(steps(trace)):
        if s == step:
            return i
    raise TraceError(f"step {step} is not in this trace ({trace.iterations} iterations"
                     f"{', with collapse' if trace.collapse() is not None else ', no collapse'})")


def parse(text: str) -> Step:
    """'morton', 'sort', 'collapse' or 'NAME:K' (e.g. 'merge:3'); a bare integer K means 'search:K'."""
    text = text.strip()
    if text.lstrip("-").isdigit():
        return Step("search", int(text))
    name, _, k = text.partition(":")
    if name not in NAMES:
        raise TraceError(f"unknown step {text!r}: expected one of {', '.join(NAMES)} (iteration steps as NAME:K)")
    if name in ITERATION_STEPS:
        if not k.lstrip("-").isdigit():
            raise TraceError(f"step {name} needs an iteration, e.g. {name}:0")
        return Step(name, int(k))
    if k:
        raise TraceError(f"step {name} has no iteration (got {text!r})")
    return Step(name, None)


def as_step(step_or_iteration, default: str = "search") -> Step:
    """A view's argument: a Step, a (name, iteration) pair, a 'name:k' string, or an iteration k."""
    if isinstance(step_or_iteration, Step):
        return step_or_iteration
    if isinstance(step_or_iteration, str):
        return parse(step_or_iteration)
    if isinstance(step_or_iteration, tuple):
        return Step(*step_or_iteration)
    return Step(default, int(step_or_iteration))


def iteration_shown(trace, step: Step) -> int | None:
    """The iteration whose arrays a per-iteration view draws for `step`: k for iteration steps,
    0 for morton and sort (the sorted primitives are iteration 0's array), the last iteration
    for collapse; None when the trace has no iteration (a single primitive)."""
    if trace.iterations == 0:
        return None
    if step.iteration is not None:
        if not 0 <= step.iteration < trace.iterations:
            raise TraceError(f"iteration {step.iteration} is out of range: the trace has {trace.iterations} "
                             f"(0 .. {trace.iterations - 1})")
        return step.iteration
    return trace.iterations - 1 if step.name == "collapse" else 0


def describe(trace, step: Step) -> str:
    """The step's name and numbers, one line (window titles, frame titles)."""
    n = trace.primitives
    if step.name == "morton":
        codes = trace.arrays["morton/codes"]
        distinct = len(np.unique(codes))
        return (f"Morton codes: {n:,} centroids quantised to {trace.config.morton_bits}-bit codes"
                f" ({distinct:,} distinct)")
    if step.name == "sort":
        return f"sort: {n:,} primitives in Morton order form the first cluster array"
    if step.name == "collapse":
        c = trace.collapse()
        leaves = int((c["state"] == 2).sum())
        kept = int((c["state"] != 0).sum())
        return (f"collapse ({trace.config.leaves} leaves): {len(c['state']):,} binary nodes -> {kept:,}, "
                f"{leaves:,} leaves")
    k = step.iteration
    it = trace.iteration(k)
    c = len(it["clusters"])
    merges = int((it["new_node"] >= 0).sum())
    head = f"iteration {k} (of {trace.iterations}) · {step.name}: "
    if step.name == "search":
        return head + f"nearest neighbour of each of {c:,} clusters within ±{trace.config.radius} slots"
    if step.name == "merge":
        new = it["new_node"][it["new_node"] >= 0]
        ids = f" (nodes {new.min()}..{new.max()})" if merges else ""
        return head + f"{merges:,} mutual pairs merge into {merges:,} new nodes{ids}"
    if step.name == "compaction":
        return head + f"{c:,} slots -> {c - merges:,} clusters (exclusive prefix scan over the kept slots)"
    raise TraceError(f"unknown step {step.name!r}")
