"""The exercise of lesson 3, the nearest-neighbour search in the window i-r .. i+r.

Boundary cases: n = 2 and 3, a radius larger than the array, windows at both ends whose nearest
candidate sits exactly at offset r (and a nearer one just outside), exact distance ties at offsets
1 and 2 under both tie rules, and the float32 contract: a tie in float32 that exact (and float64)
arithmetic breaks, and an order that float32's intermediate rounding inverts, so a search that
computes its distances in another precision picks another neighbour and is told so.

The learner's function gets the tie rule as its `tie_key` argument (the rule itself is lesson 7's
exercise), so the plug passes the specification's.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ploc.lessons.checker.probes import F32, MAX_SHOWN, Probe, attempt, box, f32
from ploc.lessons.declaration import Exercise, cases
from ploc.reference.spec import sequential
from ploc.reference.spec.sequential import distance, nearest_neighbour, tie_key


def plug(learner) -> sequential.Steps:
    return sequential.Steps(nearest_neighbour=lambda i, boxes, radius, ties: learner(i, boxes, radius, ties, tie_key))


def _row(xs, width=1.0) -> list[tuple]:
    return [box(x, 0.0, x + width, 1.0) for x in xs]


def exact_distance(a, b) -> Fraction:
    """SA of the union with no rounding at all: what float64 (nearly) and exact arithmetic decide by."""
    lo = [min(Fraction(float(a[k])), Fraction(float(b[k]))) for k in range(3)]
    hi = [max(Fraction(float(a[k])), Fraction(float(b[k]))) for k in range(3, 6)]
    dx, dy, dz = (hi[k] - lo[k] for k in range(3))
    return 2 * ((dx * dy + dy * dz) + dz * dx)


def float32_cases():
    """Three boxes each; cluster 1 between two candidates at offsets -1 and +1.

    A tie that exact arithmetic breaks: slot 0's union is (1 + 2^-12)^2 x 0, slot 2's (1 + 2^-11) x 1 x 0.
    In float32 both areas are 2 + 2^-10 (the product 1 + 2^-11 + 2^-24 rounds to even), so the tie
    rule decides (slot 0); exactly, slot 2 is nearer by 2^-23.
    An order float32 inverts: the unions' sides (0.500244140625, 0.50018310546875, 0.5) for slot 0
    and (0.50006103515625, 0.5001220703125, 0.500244140625) for slot 2: exactly slot 0 is nearer,
    but the float32 sums round slot 0's area up and slot 2's down (found by a search over sides
    1 + k·2^-13 and 0.5 + k·2^-14)."""
    u = 2.0 ** -12
    tie = [box(0, 0, 1 + u, 1 + u), box(0, 0, 0.5, 0.5), box(0, 0, 1 + 2 * u, 1)]
    small = box(0, 0, 0.25, 0.25, 0, 0.25)
    inverted = [box(0, 0, 0.500244140625, 0.50018310546875, 0, 0.5), small,
                box(0, 0, 0.50006103515625, 0.5001220703125, 0, 0.500244140625)]
    return [("float32 tie that exact arithmetic breaks: d(1, 0) and d(1, 2) are the same float32 (2 + 2^-10), "
             "exactly d(1, 2) is 2^-23 smaller, so the tie rule decides", tie, 1, "robust", (1,)),
            ("an order that float32 rounding inverts: exactly (and in float64) d(1, 0) < d(1, 2), but the float32 "
             "sums of the union's areas round the other way", inverted, 1, "robust", (1,))]


def search_inputs():
    """(case, boxes, radius, ties, slots asked) of the direct search cases."""
    same = [box(0, 0, 1, 1)] * 3
    # Slot 2 is a unit box at 0; slots 0 and 4 are the same box at 1 (equal distance, offset 2);
    # slots 1 and 3 are far away: the tie between offsets -2 and +2 decides.
    offset_two = [box(1, 0, 2, 1), box(40, 0, 41, 1), box(0, 0, 1, 1), box(50, 0, 51, 1), box(1, 0, 2, 1)]
    # Window edges, r = 2: slot 0's nearest in its window is slot 2 (offset exactly r); slot 3
    # is nearer still but outside. The same mirrored at the upper end (slot 5).
    edges = _row([0, 30, 3, 2, 35, 6])
    edges[4] = box(30, 5, 31, 6)
    rows = [
        ("n = 2: the only other slot", _row([0, 5]), 1, "robust", (0, 1)),
        ("n = 2 with a radius larger than the array (the window is clipped to slots 0 .. n-1)", _row([0, 5]), 6,
         "robust", (0, 1)),
        ("n = 3, all boxes equal (every distance ties), robust rule", same, 2, "robust", (0, 1, 2)),
        ("n = 3, all boxes equal (every distance ties), paper rule", same, 2, "paper", (0, 1, 2)),
        ("a tie between offsets -2 and +2 (slots 0 and 4 are the same box), robust rule", offset_two, 2,
         "robust", (2,)),
        ("a tie between offsets -2 and +2 (slots 0 and 4 are the same box), paper rule", offset_two, 2,
         "paper", (2,)),
        ("the window's ends, r = 2: the nearest candidate in the window is at offset exactly r, a nearer "
         "box lies just outside", edges, 2, "robust", tuple(range(6))),
        ("n = 3 with a radius larger than the array", _row([0, 3, 1]), 9, "paper", (0, 1, 2)),
    ]
    rows += float32_cases()
    rng = np.random.default_rng(3)
    for n, r, ties in ((7, 3, "robust"), (9, 2, "paper")):
        xs = rng.integers(0, 6, n).astype(float)  # small integers: exact ties happen
        rows.append((f"random boxes on a grid (ties likely), n = {n}, r = {r}, {ties} rule", _row(xs), r, ties,
                     tuple(range(n))))
    return rows


RULE = ("Rule: the j in max(0, i-r) .. min(n-1, i+r), j != i, with the smallest d(i, j) = SA(box_i ∪ box_j) "
        "computed in float32 (the distance helper); at equal float32 distance the smaller tie_key(i, j, ties) wins")


def probe(learner) -> list[Probe]:
    failures = []
    for rule, boxes, radius, ties, slots in search_inputs():
        for i in slots:
            want_j, want_d = nearest_neighbour(i, list(boxes), radius, ties)
            got, error = attempt(lambda: learner(i, list(boxes), radius, ties, tie_key))
            ok = False
            if error is None:
                try:
                    j, d = got
                    ok = int(j) == want_j and np.float32(d).view(np.uint32) == np.float32(want_d).view(np.uint32)
                except (TypeError, ValueError):
                    ok = False
            if ok:
                continue
            shown = error or _pair_text(got) + _precision(i, boxes, radius, ties, got)
            candidates = {j: float(distance(boxes[i], boxes[j])) for j in range(len(boxes)) if j != i}
            failures.append(Probe(
                f"{rule}. {RULE}",
                f"nearest_neighbour({i}, boxes=<{len(boxes)} boxes>, radius={radius}, ties={ties!r}, tie_key); "
                f"float32 d(i, j) for every j: " + ", ".join(f"{j}: {d:.9g}" for j, d in candidates.items()),
                f"(j = {want_j}, d = {f32(want_d)})", shown,
                {"kind": "window", "boxes": [list(map(float, b)) for b in boxes], "i": i, "radius": radius,
                 "reference": want_j, "yours": _j_of(got)}))
            break
        if len(failures) >= MAX_SHOWN:
            break
    return failures


def _precision(i, boxes, radius, ties, got) -> str:
    """Say so when the learner's neighbour is the one exact (or float64) distances would choose."""
    j = _j_of(got)
    window = [k for k in range(max(0, i - radius), min(len(boxes), i + radius + 1)) if k != i]
    if j is None or j not in window:
        return ""
    exact = min(window, key=lambda k: (exact_distance(boxes[i], boxes[k]), tie_key(i, k, ties)))
    want, _ = nearest_neighbour(i, list(boxes), radius, ties)
    if j == exact != want:
        return ("; that is the neighbour exact or float64 distances choose: the specification decides by the "
                "float32 distance (every operation rounded to float32), so compute d with the distance helper")
    return ""


def _pair_text(got) -> str:
    try:
        j, d = got
        return f"(j = {j!r}, d = {f32(d)})"
    except (TypeError, ValueError):
        return f"{got!r} (not a pair (j, distance))"


def _j_of(got):
    try:
        return int(got[0])
    except (TypeError, ValueError, IndexError):
        return None


def hints(divergence, reference, config) -> list[str]:
    if divergence.field == "distance":
        return ["your distance differs from the float32 one in its last bits: use the distance(a, b) helper (float32, "
                "the specification's order of operations) and return it unchanged"]
    return []


EXERCISE = Exercise(
    function="nearest_neighbour",
    summary="the nearest-neighbour search in the window i-r .. i+r",
    solution="lesson03_nearest_neighbour.py",
    plug=plug,
    runs=cases(("builtin:teaching", dict(radius=3)), ("builtin:random:n=200", dict(radius=8, ties="paper")),
               ("builtin:copies:n=33", dict(radius=4)), ("builtin:city:n=6", dict(radius=14))),
    probe=probe,
    quoted_wrong="lesson03_window_one_short.py",
    covers=lambda: (f"{len(search_inputs())} searches (both array ends, n = 2 and 3, ties at offsets 1 and 2, both "
                    "rules, a float32 tie and a float32 order that exact arithmetic decides otherwise)"),
    hints=hints,
    answers=(r"for j in range\(max\(0, i - radius\), min\(len\(boxes\), i \+ radius \+ 1\)\)",),
)
