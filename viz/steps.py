"""The step model: the order in which every visualizer walks a PLOC trace.

A trace (docs/trace-format.md) is shown as a list of steps, each a pair (name, iteration), named
by the project's one vocabulary (ploc.reference.spec.steps.TRACE_STEPS, the paper's Algorithm 1):

    ("morton_codes", None)           Morton codes of the primitives' centroids (docs/design.md §1, step 2)
    ("sort", None)                   primitives sorted by (code, index): the first cluster array
    for each iteration k = 0 .. K-1 (step 4):
        ("nearest_neighbours", k)    each cluster's nearest neighbour in the window i-r .. i+r
        ("mutual_merges", k)         mutual pairs merged into new nodes
        ("compaction", k)            the exclusive prefix scan packing the survivors
    ("collapse", None)               subtree collapsing (step 5), only when the trace has `collapse/*`

So a trace of K iterations has 2 + 3K steps, plus one with collapsing. The matplotlib views, the
animations, the docs steppers, the pyvista pictures and the egui debugger (viz/egui) use this
order and these names. Written as text a step is its name, or NAME:K for an iteration step
(`nearest_neighbours:3`); the older short names (morton, search, merge) are read as aliases.
`nearest_neighbours` and `mutual_merges` look at the cluster array at the start of iteration k;
`compaction` ends with the array iteration k+1 starts from (the root alone after the last one).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ploc.reference.spec.errors import TraceError
from ploc.reference.spec.steps import ITERATION_STEPS, LABELS, TRACE_STEPS

MORTON_CODES, SORT, NEAREST_NEIGHBOURS, MUTUAL_MERGES, COMPACTION, COLLAPSE = TRACE_STEPS
NAMES = TRACE_STEPS
# Short names a user may type (older scripts and the debugger's jump box): read, never written.
ALIASES = {"morton": MORTON_CODES, "codes": MORTON_CODES, "search": NEAREST_NEIGHBOURS, "nn": NEAREST_NEIGHBOURS,
           "neighbours": NEAREST_NEIGHBOURS, "merge": MUTUAL_MERGES, "merges": MUTUAL_MERGES}


class Step(NamedTuple):
    name: str
    iteration: int | None

    def __str__(self) -> str:
        return self.name if self.iteration is None else f"{self.name}:{self.iteration}"


def steps(trace) -> list[Step]:
    """Every step of the trace, in order."""
    out = [Step(MORTON_CODES, None), Step(SORT, None)]
    for k in range(trace.iterations):
        out += [Step(name, k) for name in ITERATION_STEPS]
    if trace.collapse() is not None:
        out.append(Step(COLLAPSE, None))
    return out


def index_of(trace, step: Step) -> int:
    """Position of `step` in `steps(trace)`; a TraceError names a step the trace does not have."""
    for i, s in enumerate(steps(trace)):
        if s == step:
            return i
    raise TraceError(f"step {step} is not in this trace ({trace.iterations} iterations"
                     f"{', with collapse' if trace.collapse() is not None else ', no collapse'})")


def step_name(name: str) -> str:
    """The vocabulary's name for `name` (itself, or the step an alias stands for); TraceError else."""
    name = ALIASES.get(name, name)
    if name not in NAMES:
        raise TraceError(f"unknown step {name!r}: expected one of {', '.join(NAMES)} (iteration steps as NAME:K)")
    return name


def parse(text: str) -> Step:
    """'morton_codes', 'sort', 'collapse' or 'NAME:K' (e.g. 'mutual_merges:3'); a bare integer K
    means 'nearest_neighbours:K'; the aliases (morton, search, merge) are accepted."""
    text = text.strip()
    if text.lstrip("-").isdigit():
        return Step(NEAREST_NEIGHBOURS, int(text))
    name, _, k = text.partition(":")
    try:
        name = step_name(name.strip())
    except TraceError:
        raise TraceError(f"unknown step {text!r}: expected one of {', '.join(NAMES)} "
                         f"(iteration steps as NAME:K)") from None
    if name in ITERATION_STEPS:
        if not k.lstrip("-").isdigit():
            raise TraceError(f"step {name} needs an iteration, e.g. {name}:0")
        return Step(name, int(k))
    if k:
        raise TraceError(f"step {name} has no iteration (got {text!r})")
    return Step(name, None)


def as_step(step_or_iteration, default: str = NEAREST_NEIGHBOURS) -> Step:
    """A view's argument: a Step, a (name, iteration) pair, a 'name:k' string, or an iteration k."""
    if isinstance(step_or_iteration, Step):
        return Step(step_name(step_or_iteration.name), step_or_iteration.iteration)
    if isinstance(step_or_iteration, str):
        return parse(step_or_iteration)
    if isinstance(step_or_iteration, tuple):
        name, k = step_or_iteration
        return Step(step_name(name), k)
    return Step(default, int(step_or_iteration))


def iteration_shown(trace, step: Step) -> int | None:
    """The iteration whose arrays a per-iteration view draws for `step`: k for iteration steps,
    0 for morton_codes and sort (the sorted primitives are iteration 0's array), the last iteration
    for collapse; None when the trace has no iteration (a single primitive)."""
    if trace.iterations == 0:
        return None
    if step.iteration is not None:
        if not 0 <= step.iteration < trace.iterations:
            raise TraceError(f"iteration {step.iteration} is out of range: the trace has {trace.iterations} "
                             f"(0 .. {trace.iterations - 1})")
        return step.iteration
    return trace.iterations - 1 if step.name == COLLAPSE else 0


def describe(trace, step: Step) -> str:
    """The step's name and numbers, one line (window titles, frame titles)."""
    n = trace.primitives
    if step.name == MORTON_CODES:
        codes = trace.arrays["morton/codes"]
        distinct = len(np.unique(codes))
        return (f"Morton codes: {n:,} centroids quantised to {trace.config.morton_bits}-bit codes"
                f" ({distinct:,} distinct)")
    if step.name == SORT:
        return f"sort: {n:,} primitives in Morton order form the first cluster array"
    if step.name == COLLAPSE:
        c = trace.collapse()
        leaves = int((c["state"] == 2).sum())
        kept = int((c["state"] != 0).sum())
        return (f"collapse ({trace.config.leaves} leaves): {len(c['state']):,} binary nodes -> {kept:,}, "
                f"{leaves:,} leaves")
    k = step.iteration
    it = trace.iteration(k)
    c = len(it["clusters"])
    merges = int((it["new_node"] >= 0).sum())
    head = f"iteration {k} (of {trace.iterations}) · {LABELS[step.name]}: "
    if step.name == NEAREST_NEIGHBOURS:
        return head + f"nearest neighbour of each of {c:,} clusters within ±{trace.config.radius} slots"
    if step.name == MUTUAL_MERGES:
        new = it["new_node"][it["new_node"] >= 0]
        ids = f" (nodes {new.min()}..{new.max()})" if merges else ""
        return head + f"{merges:,} mutual pairs merge into {merges:,} new nodes{ids}"
    if step.name == COMPACTION:
        return head + f"{c:,} slots -> {c - merges:,} clusters (exclusive prefix scan over the kept slots)"
    raise TraceError(f"unknown step {step.name!r}")
