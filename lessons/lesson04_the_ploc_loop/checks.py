"""The exercise of lesson 4, the compaction: every surviving cluster's slot in the next array.

Boundary cases: n = 2 and 3, pairs at both ends, pairs at offsets above 1, untouched slots
between; node ids unlike slot numbers, so a slot mixed up with a node shows.
"""

from __future__ import annotations

from ploc.lessons.checker.probes import MAX_SHOWN, Probe, attempt, call_text
from ploc.lessons.declaration import Exercise, cases, replace_step
from ploc.reference.spec.sequential import compaction, merges_at

ARRAYS = (
    ("n = 2: one pair, the array becomes the new node alone", [1, 0]),
    ("n = 3: the pair at the lower end, slot 2 kept", [1, 0, 1]),
    ("n = 3: the pair at the upper end, slot 0 kept", [1, 2, 1]),
    ("pairs at offset 2: (0, 2) and (1, 3)", [2, 3, 0, 1]),
    ("pairs at both ends, an untouched slot between", [1, 0, 1, 4, 3]),
    ("a pair at offset 3 around a pair at offset 1, then a pair", [3, 2, 1, 0, 5, 4]),
    ("one pair in the middle of untouched slots", [1, 2, 1, 2, 3]),
)
RULE = ("Rule: the upper slot of each mutual pair is emptied (-1); every other slot keeps its order and takes "
        "the next position, holding its new node if it made one")


def merged(nn: list[int], first_id: int) -> list[int]:
    """new_node as the mutual merges make it: ids by an exclusive scan over the merge flags."""
    new_node, rank = [-1] * len(nn), 0
    for i in range(len(nn)):
        if merges_at(i, nn):
            new_node[i] = first_id + rank
            rank += 1
    return new_node


def probe(learner) -> list[Probe]:
    failures = []
    for rule, nn in ARRAYS:
        n = len(nn)
        clusters = [100 + 2 * i for i in range(n)]  # node ids unlike slot numbers, so a mix-up shows
        new_node = merged(nn, 20)
        want = tuple(list(x) for x in compaction(list(clusters), list(nn), list(new_node)))
        got, error = attempt(lambda: learner(list(clusters), list(nn), list(new_node)))
        if error is None:
            try:
                mine = tuple([int(v) for v in x] for x in got)
                if len(mine) == 2 and mine == want:
                    continue
            except (TypeError, ValueError):
                pass
        failures.append(Probe(
            f"{rule}. {RULE}", call_text("compaction", clusters, nn, new_node), _text(want), error or _text(got),
            {"kind": "strip", "n": n, "i": None, "nn": list(nn), "clusters": clusters, "new_node": new_node,
             "next_position": want[0], "yours": _first_list(got)}))
        if len(failures) >= MAX_SHOWN:
            break
    return failures


def _text(got) -> str:
    try:
        position, clusters = got
        return f"next_position = {list(position)!r}, next_clusters = {list(clusters)!r}"
    except (TypeError, ValueError):
        return f"{got!r} (not a pair (next_position, next_clusters))"


def _first_list(got):
    try:
        return [int(v) for v in got[0]]
    except (TypeError, ValueError, IndexError):
        return None


EXERCISE = Exercise(
    function="compaction",
    summary="the compaction: every surviving cluster's slot in the next array",
    solution="lesson04_compaction.py",
    plug=replace_step("compaction"),
    runs=cases(("builtin:teaching", dict(radius=3)), ("builtin:random:n=200", dict(radius=14))),
    probe=probe,
    quoted_wrong="lesson04_forgets_new_node.py",
    covers=lambda: f"{len(ARRAYS)} arrays (n = 2 and 3, pairs at both ends and at offsets above 1)",
    answers=(r"next_position\[i\] = len\(next_clusters\)",),
)
