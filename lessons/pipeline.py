"""The lessons' pipeline: the specification's own build, with the step an exercise replaces swapped in.

A table of the steps of ploc.reference.spec.sequential (the tie key, the nearest-neighbour search,
the packed 64-bit key of the GPU search, the merge rule, the compaction and the collapse decision)
with the specification's functions as defaults. `build` hands the table to the specification's
`build_sequential`, so a learner's function runs inside the very loop it is judged against, and the
two traces are compared (there is no second copy of the loop here).

What this file adds is a check of each step's output before the next step uses it, so a wrong
function stops with a `StepError` naming the iteration and the cluster (a nearest neighbour outside
the array, two clusters merging into one slot, a compaction that loses a cluster, an iteration
without a merge that would loop forever) instead of building a broken tree.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ploc.reference.spec import sequential
from ploc.reference.spec.collapse import collapse_decision
from ploc.reference.spec.result import BuildOutput
from ploc.reference.spec.sequential import compaction, distance, merges_at, nearest_neighbour, tie_key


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


def tie_code(i: int, j: int, ties: str) -> int:
    """The tie rule as a small integer, smaller wins (lesson 6): the low 32 bits of a packed key.

    robust: 2·|j - i|, plus 1 when j is on the side i does not prefer (even i prefers i+1);
    paper:  j, so the lowest slot wins. The same codes as gpu/cuda (block/window.h) and gpu/gl.
    """
    if ties == "paper":
        return j
    preferred = (j > i) == (i % 2 == 0)
    return 2 * abs(j - i) + (0 if preferred else 1)


def packed_search(pack_key: Callable) -> Callable:
    """A nearest-neighbour search that keeps only the minimum packed key, as a GPU's atomicMin does."""

    def search(i: int, boxes: list, radius: int, ties: str):
        best_j, best_key, best_d = -1, None, None
        for j in range(max(0, i - radius), min(len(boxes), i + radius + 1)):
            if j == i:
                continue
            d = distance(boxes[i], boxes[j])
            key = pack_key(d, tie_code(i, j, ties))
            if not isinstance(key, (int, np.integer)) or not 0 <= int(key) < 2**64:
                raise StepError("pack_key", f"pack_key({d!r}, {tie_code(i, j, ties)}) returned {key!r}, "
                                "not an integer in [0, 2^64)")
            if best_key is None or int(key) < best_key:
                best_j, best_key, best_d = j, int(key), d
        return best_j, best_d

    return search


@dataclass(frozen=True)
class Steps:
    """The steps of one build; replace one to run a learner's function in the specification's loop."""

    tie_key: Callable = tie_key
    nearest_neighbour: Callable | None = None   # None: the window search with `tie_key`
    pack_key: Callable | None = None            # set: the GPU-style search over packed keys
    merges_at: Callable = merges_at
    compaction: Callable = compaction
    collapse_decision: Callable = collapse_decision

    def search(self) -> Callable:
        if self.nearest_neighbour is not None:
            return self.nearest_neighbour
        if self.pack_key is not None:
            return packed_search(self.pack_key)
        return functools.partial(nearest_neighbour, tie_key=self.tie_key)


@dataclass
class Progress:
    """What the build recorded so far, kept when a step fails: iterations as trace rows."""

    iterations: list[dict] = field(default_factory=list)
    stage: str = "iterations"   # then "collapse"


def build(boxes: np.ndarray, config, steps: Steps = Steps(), record=None, progress: Progress | None = None) -> BuildOutput:
    """ploc.reference.spec.sequential.build_sequential with `steps` in place of the specification's."""
    checker = _Checker(progress if progress is not None else Progress())
    table = sequential.Steps(nearest_neighbour=checker.search(steps.search()), merges_at=steps.merges_at,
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
    for i in range(c):
        p = next_position[i]
        if p is None or p < 0:
            continue
        now = new_node[i] if new_node[i] >= 0 else clusters[i]
        if not p < len(next_clusters) or next_clusters[p] != now:
            held = next_clusters[p] if 0 <= p < len(next_clusters) else "nothing"
            raise StepError("compaction", f"next_position sends slot {i} to position {p}, which holds {held}; "
                            f"slot {i}'s cluster is now node {now}", k, i)
    emptied = {nn[i] for i in range(c) if merging[i]}
    alive = sorted(new_node[i] if merging[i] else clusters[i] for i in range(c) if i not in emptied)
    if sorted(int(x) for x in next_clusters) != alive:
        lost = sorted(set(alive) - {int(x) for x in next_clusters})
        raise StepError("compaction", "the next cluster array must hold every merged node and every untouched "
                        f"cluster once; it lacks node(s) {lost[:5]}" if lost else
                        "the next cluster array holds a node twice", k)
