"""The exercise of lesson 6, the packed 64-bit key that the GPU search's atomicMin compares.

Boundary cases: the bit boundary pack_key(d, 2^32 - 1) < pack_key(nextafter(d), 0), zero,
subnormal and infinite distances, tie codes at 2^31 and 2^32 - 1, every pair of them compared
both ways. A key's value need not equal the reference's; the order it induces must. In the
pipeline the learner's key runs inside a search that keeps only the minimum key, as a GPU does.
"""

from __future__ import annotations

import itertools

import numpy as np

from ploc.lessons.checker.probes import F32, MAX_SHOWN, Probe, attempt, f32, key_hex
from ploc.lessons.declaration import Exercise, cases
from ploc.lessons.pipeline import StepError
from ploc.reference.spec import sequential
from ploc.reference.spec.sequential import distance


def tie_code(i: int, j: int, ties: str) -> int:
    """The tie rule as a small integer, smaller wins: what gpu/cuda (block/window.h) and gpu/gl pack
    into the low 32 bits of a key (the same ranking as the specification's tie key)."""
    if ties == "paper":
        return j
    preferred = (j > i) == (i % 2 == 0)
    return 2 * abs(j - i) + (0 if preferred else 1)


def packed_search(pack_key):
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


def plug(learner) -> sequential.Steps:
    return sequential.Steps(nearest_neighbour=packed_search(learner))


def key_inputs():
    one = F32(1.0)
    distances = [F32(0.0), F32(np.finfo(np.float32).smallest_subnormal), np.nextafter(F32(2.0 ** -126), F32(0)),
                 F32(2.0 ** -126), F32(0.5), one, np.nextafter(one, F32(2)), F32(3.0e38), F32(np.inf)]
    codes = [0, 1, 2, 3, 2 ** 31 - 1, 2 ** 31, 2 ** 32 - 2, 2 ** 32 - 1]
    return distances, codes


RULE = ("Rule: comparing keys as unsigned 64-bit integers must order exactly like (distance, tie code): "
        "the distance decides, the tie code only breaks ties")


def probe(learner) -> list[Probe]:
    distances, codes = key_inputs()
    # The bit boundary first: the largest tie code must lose to the next larger distance.
    one, up = F32(1.0), np.nextafter(F32(1.0), F32(2))
    pairs = [((one, 2 ** 32 - 1), (up, 0)), ((F32(0.0), 2 ** 32 - 1), (distances[1], 0)),
             ((one, 2 ** 31), (up, 0))]
    points = [(d, t) for d in distances for t in codes]
    pairs += list(itertools.combinations(points, 2))
    keys = {}
    for p in points + [q for pair in pairs[:3] for q in pair]:
        if p in keys:
            continue
        got, error = attempt(lambda: learner(p[0], p[1]))
        if error is not None or not isinstance(got, (int, np.integer)) or not 0 <= int(got) < 2 ** 64:
            return [Probe(f"one key. {RULE}", f"pack_key({f32(p[0])}, {p[1]})", "an int in [0, 2^64)",
                          error or key_hex(got), {"kind": "keys"})]
        keys[p] = int(got)
    failures = []
    for a, b in pairs:
        want = int(bool(a > b)) - int(bool(a < b))
        got = (keys[a] > keys[b]) - (keys[a] < keys[b])
        if want == got:
            continue
        sign = {-1: "<", 0: "==", 1: ">"}
        failures.append(Probe(
            f"the order of two candidates: ({float(a[0])!r}, {a[1]}) {sign[want]} ({float(b[0])!r}, {b[1]}). {RULE}",
            f"pack_key({f32(a[0])}, {a[1]}) vs pack_key({f32(b[0])}, {b[1]})",
            f"first key {sign[want]} second key",
            f"{key_hex(keys[a])} {sign[got]} {key_hex(keys[b])}",
            {"kind": "keys", "a": [float(a[0]), a[1], keys[a]], "b": [float(b[0]), b[1], keys[b]],
             "distance_bits": [int(np.float32(a[0]).view(np.uint32)), int(np.float32(b[0]).view(np.uint32))]}))
        if len(failures) >= MAX_SHOWN:
            break
    return failures


def covers() -> str:
    distances, codes = key_inputs()
    points = len(distances) * len(codes)
    return (f"{points * (points - 1) // 2 + 3} key comparisons (the bit boundary at tie code 2^32 - 1, zero, "
            "subnormal and infinite distances)")


EXERCISE = Exercise(
    function="pack_key",
    summary="the packed 64-bit key (distance bits, tie code) that atomicMin compares",
    solution="lesson06_pack_key.py",
    plug=plug,
    runs=cases(("builtin:teaching", dict(radius=3)), ("builtin:copies:n=33", dict(radius=4)),
               ("builtin:random:n=200", dict(radius=8, ties="paper"))),
    probe=probe,
    quoted_wrong="lesson06_tie_code_high.py",
    covers=covers,
    answers=(r"(bits|distance)[^\n]{0,40}<<\s*(np\.uint64\()?32", r"<<\s*32\s*\)?\s*\|\s*tie"),
)
