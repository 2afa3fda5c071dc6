"""The lessons' pipeline: the specification's own build, with the step an exercise replaces swapped in.

`build` hands a table of steps (ploc.reference.spec.sequential.Steps: the search, the merge rule,
the compaction and the collapse decision, the specification's functions by default; a lesson's
`checks.py` says how its learner's function enters it) to the specification's `build_sequential`,
so a learner's function runs inside the very loop it is judged against, and the two traces are
compared (there is no second copy of the loop here).

What this file adds is a check of each step's output before the next step uses it, so a wrong
function stops with a `StepError` naming the iteration and the cluster (a nearest neighbour outside
the array, two clusters merging into one slot, a compaction that loses a cluster, an iteration
without a merge that would loop forever) instead of building a broken tree.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ploc.reference.spec import sequential
from ploc.reference.spec.result import BuildOutput
from ploc.reference.spec.sequential import SPEC, Steps

__all__ = ["SPEC", "Progress", "StepError", "Steps", "build"]


class StepError(Exception):
    """A replaced step returned something the pipeline cannot continue from."""

    def __init__(self, step: str, message: str, iteration: int | None = None, index: int | None = None,
                 what: str = "cluster"):
        where = []
        if iteration is not None:
            where.append(f"iteration {iteration}")
        if index is not None:
            where.append(f"{what} {index}")
        super().__init__(f"{', '.join(where)}: {message}" if where else message)
        self.step, self.iteration, self.index, self.what = step, iteration, index, what


@dataclass
class Progress:
    """What the build recorded so far, kept when a step fails: iterations as trace rows."""

    iterations: list[dict] = field(default_factory=list)
    stage: str = "iterations"   # then "collapse"


def build(boxes: np.ndarray, config, steps: Steps = SPEC, record=None, progress: Progress | None = None) -> BuildOutput:
    """ploc.reference.spec.sequential.build_sequential with `steps` in place of the specification's."""
    checker = _Checker(progress if progress is not None else Progress())
    table = Steps(nearest_neighbour=checker.search(steps.nearest_neighbour), merges_at=steps.merges_at,
                  compaction=steps.compaction, collapse_decision=steps.collapse_decision)
    return sequential.build_sequential(boxes, config, record, None, table, observe=checker.observe)


class _Checker:
    """Sees each step's output (the specification's `observe` hook) and stops a wrong one."""

    def __init__(self, progress: Progress) -> None:
        self.progress, self.iteration = progress, 0

    def search(self, search: Callable) -> Callable:
        def checked(i, boxes, radius, ties):
            if len(self.progress.iterations) == self.iteration:  # an iteration starts: its row, filled as
                self.progress.iterations.append({})              # steps finish, is kept if one fails
            found = search(i, boxes, radius, ties)
            j = found[0] if isinstance(found, tuple) and len(found) == 2 else found
            if not isinstance(j, (int, np.integer)) or isinstance(j, bool) or not 0 <= j < len(boxes) or j == i:
                raise StepError("nearest_neighbour", f"the nearest neighbour is {j!r}, not a slot of this "
                                f"iteration's {len(boxes)} clusters other than {i}", self.iteration, i)
            return int(j), found[1]
        return checked

    def observe(self, step: str, k, **arrays) -> None:
        if step == "nearest_neighbours":
            self.progress.iterations[-1].update(clusters=list(arrays["clusters"]), nn=list(arrays["nn"]),
                                                distance=list(arrays["distance"]))
        elif step == "mutual_merges":
            _check_merges(arrays["merging"], self.progress.iterations[-1]["nn"], k)
        elif step == "compaction":
            row = self.progress.iterations[-1]
            row["new_node"], row["next_position"] = list(arrays["new_node"]), list(arrays["next_position"])
            _check_compaction(row["clusters"], row["nn"], row["new_node"], arrays["merging"],
                              arrays["next_position"], arrays["next_clusters"], k)
            self.iteration = k + 1
        elif step == "collapse":
            self.progress.stage = "collapse"


def _check_merges(merging: list[bool], nn: list[int], k: int) -> None:
    """Each merge takes slot i and empties slot nn(i); no slot may be taken twice."""
    taken = {}
    for i, m in enumerate(merging):
        if not m:
            continue
        if nn[nn[i]] != i:
            raise StepError("merges_at", f"slot {i} would merge with its nearest neighbour {nn[i]}, whose own "
                            f"nearest neighbour is {nn[nn[i]]}: only mutual pairs merge", k, i)
        if nn[i] in taken:
            raise StepError("merges_at", f"slots {nn[i]} and {i} are a mutual pair and both would create its node; "
                            "exactly one slot of a pair may", k, i)
        taken[i] = taken[nn[i]] = i
    if not taken:
        raise StepError("merges_at", "no cluster merged, so this iteration would repeat forever "
                        "(every iteration has at least one mutual pair)", k)


def _check_compaction(clusters, nn, new_node, merging, next_position, next_clusters, k) -> None:
    """The trace's consistency rule (docs/trace-format.md), and that no cluster is lost or doubled."""
    c = len(clusters)
    merges = sum(merging)
    if len(next_position) != c:
        raise StepError("compaction", f"next_position has {len(next_position)} entries for {c} clusters", k)
    if len(next_clusters) != c - merges:
        raise StepError("compaction", f"the next cluster array has {len(next_clusters)} clusters; {c} clusters "
                        f"and {merges} merges leave {c - merges}", k)
    emptied = {nn[i]: i for i in range(c) if merging[i]}  # the upper slot of a pair -> the slot that merged it
    for i in range(c):
        p = next_position[i]
        if p is None or p < 0:
            continue
        if i in emptied:  # its cluster lives on inside the pair's new node: the slot has no next position
            j = emptied[i]
            raise StepError("compaction", f"next_position sends slot {i} to position {p}, but slot {i} is emptied: "
                            f"its cluster {clusters[i]} merged with slot {j}'s into node {new_node[j]}, which slot "
                            f"{j} holds; an emptied slot's next_position is -1", k, i)
        now = new_node[i] if new_node[i] >= 0 else clusters[i]
        if not p < len(next_clusters) or next_clusters[p] != now:
            held = next_clusters[p] if 0 <= p < len(next_clusters) else "nothing"
            made = f"it created node {now} this iteration" if new_node[i] >= 0 else f"it still holds node {now}"
            raise StepError("compaction", f"next_position sends slot {i} to position {p}, which holds {held}; "
                            f"{made}", k, i)
    alive = sorted(new_node[i] if merging[i] else clusters[i] for i in range(c) if i not in emptied)
    if sorted(int(x) for x in next_clusters) != alive:
        lost = sorted(set(alive) - {int(x) for x in next_clusters})
        raise StepError("compaction", "the next cluster array must hold every merged node and every untouched "
                        f"cluster once; it lacks node(s) {lost[:5]}" if lost else
                        "the next cluster array holds a node twice", k)
