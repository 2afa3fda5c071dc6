"""The exercise of lesson 7, the tie rules: which candidate wins at equal distance.

Boundary cases: the ranking of all candidates at equal distance for every slot of a short array
(both ends included) and offsets 1 .. 4, both rules. A key's value need not equal the
reference's; the ranking it induces must, and no two candidates may share a key. Integers only:
no float is computed or compared, so the float32 contract has nothing to test here.
"""

from __future__ import annotations

import functools

from ploc.lessons.checker.probes import MAX_SHOWN, Probe, attempt
from ploc.lessons.declaration import Exercise, cases
from ploc.reference.spec import sequential
from ploc.reference.spec.sequential import nearest_neighbour, tie_key

N, RADIUS = 10, 4


def plug(learner) -> sequential.Steps:
    return sequential.Steps(nearest_neighbour=functools.partial(nearest_neighbour, tie_key=learner))


def probe(learner) -> list[Probe]:
    failures = []
    for ties in ("robust", "paper"):
        for i in range(N):
            window = [j for j in range(max(0, i - RADIUS), min(N, i + RADIUS + 1)) if j != i]
            want = sorted(window, key=lambda j: tie_key(i, j, ties))
            mine, error = {}, None
            for j in window:
                got, error = attempt(lambda: learner(i, j, ties))
                if error is not None:
                    break
                mine[j] = got
            if error is None:
                try:
                    ranked = sorted(window, key=lambda j: mine[j])
                    unique = len({repr(mine[j]) for j in window}) == len(window)
                    if ranked == want and unique:
                        continue
                except TypeError as e:
                    error = f"keys that cannot be compared: {e}"
            parity = "even" if i % 2 == 0 else "odd"
            where = "the lower end" if i < RADIUS else ("the upper end" if i > N - 1 - RADIUS else "the middle")
            failures.append(Probe(
                f"cluster {i} ({parity}, at {where} of an array of {N}), r = {RADIUS}, every candidate at the same "
                f"distance, {ties} rule. Rule: " + ("the lowest slot wins" if ties == "paper" else
                "the nearer offset |j - i| wins; at equal offsets (every offset, not only 1) an even i prefers "
                "the side i+1, i+2, ... and an odd i the side i-1, i-2, ..."),
                f"tie_key({i}, j, {ties!r}) for j in {window}",
                "candidates best first: " + ", ".join(str(j) for j in want),
                error or ("candidates best first: " + ", ".join(str(j) for j in sorted(window, key=lambda j: mine[j]))
                          + "; keys: " + ", ".join(f"{j}: {mine[j]!r}" for j in window)
                          + ("" if len({repr(mine[j]) for j in window}) == len(window) else
                             " (two candidates share a key: the rule must decide every tie)")),
                {"kind": "ranking", "n": N, "i": i, "radius": RADIUS, "reference": want,
                 "yours": sorted(window, key=lambda j: mine[j]) if error is None else None}))
            break
        if len(failures) >= MAX_SHOWN:
            break
    return failures


EXERCISE = Exercise(
    function="tie_key",
    summary="the tie rules: which candidate wins at equal distance",
    solution="lesson07_tie_key.py",
    plug=plug,
    runs=cases(("builtin:copies:n=33", dict(radius=4)), ("builtin:copies:n=33", dict(radius=4, ties="paper")),
               ("builtin:city:n=6", dict(radius=4)), ("builtin:teaching", dict(radius=3, ties="paper"))),
    probe=probe,
    quoted_wrong="lesson07_parity_swapped.py",
    covers=lambda: f"{2 * N} rankings ({N} slots x 2 rules, offsets 1 .. {RADIUS})",
    answers=(r"even (slot |i )?prefers", r"i % 2", r"2\s*[·*]\s*\|j\s*[−-]\s*i\|", r"2 \* abs\(j - i\)",
             r"preferred_side"),
)
