"""The exercise of lesson 2, the merge rule: its cases and how it enters the build.

Boundary cases: n = 2 and 3, chains that are not mutual, pairs at offsets above 1, pairs at both
ends of the array, and random nearest-neighbour arrays; every slot of each is asked.
"""

from __future__ import annotations

import numpy as np

from ploc.lessons.checker.probes import MAX_SHOWN, Probe, attempt, call_text
from ploc.lessons.declaration import Exercise, cases, replace_step
from ploc.reference.spec.sequential import merges_at

ARRAYS = (
    ("n = 2: the one pair; only the lower slot creates the node", [1, 0]),
    ("n = 3: slots 0 and 1 are mutual, slot 2 points at 1 but 1 does not point back", [1, 0, 1]),
    ("n = 3: slots 1 and 2 are mutual (the pair at the upper end); slot 0 chose 1, not chosen back", [1, 2, 1]),
    ("a chain 0 -> 1 -> 2 -> 3 <-> 2: only the end of the chain is mutual", [1, 2, 3, 2]),
    ("pairs at offset 2: (0, 2) and (1, 3) are mutual", [2, 3, 0, 1]),
    ("pairs at both ends, a lone slot between", [1, 0, 1, 4, 3]),
    ("a pair at offset 3 around a pair at offset 1", [3, 2, 1, 0, 5, 4]),
)
RANDOM = ((8, 2), (9, 3), (12, 1))
RULE = ("Rule: two clusters merge when each is the other's nearest neighbour, and of the two slots the "
        "lower one creates the node (each pair merges once)")


def _random_nn(n: int, radius: int, rng) -> list[int]:
    nn = []
    for i in range(n):
        window = [j for j in range(max(0, i - radius), min(n, i + radius + 1)) if j != i]
        nn.append(int(rng.choice(window)))
    return nn


def probe(learner) -> list[Probe]:
    rng = np.random.default_rng(12)
    arrays = list(ARRAYS) + [(f"random nearest neighbours, n = {n}, r = {r}", _random_nn(n, r, rng)) for n, r in RANDOM]
    failures = []
    for rule, nn in arrays:
        for i in range(len(nn)):
            want = bool(merges_at(i, list(nn)))
            got, error = attempt(lambda: learner(i, list(nn)))
            if error is None and isinstance(got, (bool, np.bool_)) and bool(got) == want:
                continue
            shown = error or (f"{got!r}" if isinstance(got, (bool, np.bool_)) else f"{got!r} (not a bool)")
            failures.append(Probe(
                f"{rule}. {RULE}", call_text("merges_at", i, nn), repr(want), shown,
                {"kind": "strip", "n": len(nn), "i": i, "nn": list(nn),
                 "marks": {"reference": [j for j in range(len(nn)) if merges_at(j, list(nn))]}}))
            break
        if len(failures) >= MAX_SHOWN:
            break
    return failures


EXERCISE = Exercise(
    function="merges_at",
    summary="the merge rule: does slot i create the node of a mutual pair?",
    solution="lesson02_merges_at.py",
    plug=replace_step("merges_at"),
    runs=cases(("builtin:teaching", dict(radius=3)), ("builtin:random:n=200", dict(radius=14, ties="paper")),
               ("builtin:copies:n=33", dict(radius=2))),
    probe=probe,
    quoted_wrong="lesson02_upper_slot_merges.py",
    covers=lambda: f"{len(ARRAYS) + len(RANDOM)} nearest-neighbour arrays, every slot",
    answers=(r"nn\s*\[\s*nn\s*\[\s*i\s*\]\s*\]\s*==\s*i\s*and", r"i\s*<\s*nn\s*\[\s*i\s*\]\s*and\s*nn\s*\["),
)
