"""Direct cases for each exercise: the learner's function called on the inputs where a step is easy
to get wrong, beside the reference's answer.

A run inside the pipeline (checker.CASES) only meets the inputs its scenes happen to produce; a
wrong rule can survive them (a collapse decision with `<=` never meets an exact cost tie there; a
key that shifts the distance by 31 bits only fails for tie codes at bit 31). So each exercise also
gets the boundaries of its step, named after the rule that decides them:

- merges_at: n = 2 and 3, chains that are not mutual, pairs at offsets above 1, pairs at both
  ends of the array;
- nearest_neighbour: n = 2 and 3, a radius larger than the array, windows at both ends whose
  nearest candidate sits exactly at offset r (and a nearer one just outside), exact distance ties
  at offsets 1 and 2, both tie rules;
- compaction: n = 2 and 3, pairs at both ends, pairs at offsets above 1, untouched slots between;
- collapse_decision: exact cost ties (leaf cost == interior cost), one ulp either side, the fixed
  policy at n == max_leaf and max_leaf + 1, and inputs where another evaluation order rounds
  differently (found by a seeded search, so they are real float32 cases);
- pack_key: the bit boundary pack_key(d, 2^32 - 1) < pack_key(nextafter(d), 0), zero, subnormal
  and infinite distances, tie codes at 2^31 and 2^32 - 1, every pair of them compared both ways;
- tie_key: the ranking of all candidates at equal distance for every slot of a short array
  (both ends included) and offsets 1 .. 4, both rules.

Every answer is compared with the reference's: the specification's step functions (the default
`Steps` of lessons/pipeline.py, which are ploc.reference.spec's) or, for pack_key and tie_key
whose values need not equal the reference's, the order they induce. The first failures come back
as `Probe`s: the rule, the call with its inputs, the reference's value and the learner's, in a
readable form (keys in hex, float32 with their bits), and what a picture of it needs.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from ploc.reference.spec.geometry import F32
from ploc.reference.spec.sequential import distance, nearest_neighbour, tie_key

from ploc.lessons import pipeline
from ploc.lessons.limits import LearnerExit, TimeLimit

MAX_SHOWN = 3  # failures reported per exercise: the first shows the picture, the rest the pattern


@dataclass
class Probe:
    rule: str                 # the boundary and the rule that decides it
    call: str                 # the call, with its inputs
    expected: str             # the reference's value, readable
    got: str                  # the learner's value, readable
    picture: dict = field(default_factory=dict)  # what checker_figure.draw needs

    def lines(self) -> list[str]:
        import textwrap

        case, _, rule = self.rule.partition(". Rule: ")
        rows = [("case", case), ("rule", rule), ("call", self.call), ("reference", self.expected), ("yours", self.got)]
        out = []
        for name, text in rows:
            if text:
                wrapped = textwrap.wrap(text, 96, break_long_words=False, break_on_hyphens=False) or [""]
                out += [f"{name + ':':11s}{wrapped[0]}"] + [f"{'':11s}{w}" for w in wrapped[1:]]
        return out


def reference_steps():
    return pipeline.Steps()


# ---------------------------------------------------------------------------------------------
# Readable values

def f32(x) -> str:
    """A float32 with its bit pattern, so values equal to 7 digits but not to the bit show apart."""
    try:
        v = np.float32(x)
    except (TypeError, ValueError):
        return repr(x)
    kind = "" if isinstance(x, np.float32) else f" ({type(x).__name__}, not float32)"
    return f"{float(v)!r} (bits 0x{int(v.view(np.uint32)):08x}){kind}"


def key_hex(k) -> str:
    if isinstance(k, (int, np.integer)) and 0 <= int(k) < 2 ** 64:
        k = int(k)
        return f"0x{k >> 32:08x}_{k & 0xFFFFFFFF:08x}"
    return f"{k!r} (not an integer in [0, 2^64))"


def _box(x0, y0, x1, y1) -> tuple:
    return tuple(F32(v) for v in (x0, y0, 0.0, x1, y1, 0.0))


def _call_text(name: str, *args, **kwargs) -> str:
    parts = [repr(a) if not isinstance(a, list) or len(a) <= 12 else f"[{len(a)} items]" for a in args]
    parts += [f"{k}={v!r}" for k, v in kwargs.items()]
    return f"{name}({', '.join(parts)})"


def _attempt(call):
    """(value, None) or (None, what it raised): a learner's exception is a failure of this case."""
    try:
        return call(), None
    except (TimeLimit, LearnerExit, Exception) as e:  # noqa: BLE001 (the learner's code: show any error)
        return None, f"raised {type(e).__name__}: {e}{_learner_line(e)}"


def _learner_line(e: BaseException) -> str:
    """' at line N (text)' of the deepest frame outside PLOC Lab and the libraries: the learner's."""
    import traceback
    from pathlib import Path

    ours = Path(__file__).resolve().parents[1]
    frames = [f for f in traceback.extract_tb(e.__traceback__)
              if "site-packages" not in f.filename and not Path(f.filename).resolve().is_relative_to(ours)
              or "/solutions/" in f.filename]
    return f" at line {frames[-1].lineno} ({frames[-1].line})" if frames else ""


# ---------------------------------------------------------------------------------------------
# merges_at

MERGE_ARRAYS = (
    ("n = 2: the one pair; only the lower slot creates the node", [1, 0]),
    ("n = 3: slots 0 and 1 are mutual, slot 2 points at 1 but 1 does not point back", [1, 0, 1]),
    ("n = 3: slots 1 and 2 are mutual (the pair at the upper end); slot 0 chose 1, not chosen back", [1, 2, 1]),
    ("a chain 0 -> 1 -> 2 -> 3 <-> 2: only the end of the chain is mutual", [1, 2, 3, 2]),
    ("pairs at offset 2: (0, 2) and (1, 3) are mutual", [2, 3, 0, 1]),
    ("pairs at both ends, a lone slot between", [1, 0, 1, 4, 3]),
    ("a pair at offset 3 around a pair at offset 1", [3, 2, 1, 0, 5, 4]),
)


def _random_nn(n: int, radius: int, rng) -> list[int]:
    nn = []
    for i in range(n):
        window = [j for j in range(max(0, i - radius), min(n, i + radius + 1)) if j != i]
        nn.append(int(rng.choice(window)))
    return nn


def probe_merges_at(learner) -> list[Probe]:
    reference = reference_steps().merges_at
    rng = np.random.default_rng(12)
    arrays = list(MERGE_ARRAYS) + [(f"random nearest neighbours, n = {n}, r = {r}", _random_nn(n, r, rng))
                                   for n, r in ((8, 2), (9, 3), (12, 1))]
    failures = []
    for rule, nn in arrays:
        for i in range(len(nn)):
            want = bool(reference(i, list(nn)))
            got, error = _attempt(lambda: learner(i, list(nn)))
            if error is None and isinstance(got, (bool, np.bool_)) and bool(got) == want:
                continue
            shown = error or (f"{got!r}" if isinstance(got, (bool, np.bool_)) else f"{got!r} (not a bool)")
            failures.append(Probe(
                f"{rule}. Rule: slot i creates a node when nn(nn(i)) == i (a mutual pair) and i is the lower "
                "slot of the pair, i < nn(i)", _call_text("merges_at", i, nn), repr(want), shown,
                {"kind": "strip", "n": len(nn), "i": i, "nn": list(nn),
                 "marks": {"reference": [j for j in range(len(nn)) if reference(j, list(nn))]}}))
            break
        if len(failures) >= MAX_SHOWN:
            break
    return failures


# ---------------------------------------------------------------------------------------------
# nearest_neighbour

def _row(xs, width=1.0) -> list[tuple]:
    return [_box(x, 0.0, x + width, 1.0) for x in xs]


def search_inputs():
    """(rule, boxes, radius, ties, slots) of the direct search cases."""
    same = [_box(0, 0, 1, 1)] * 3
    # Slot 2 is a unit box at 0; slots 0 and 4 are the same box at 1 (equal distance, offset 2);
    # slots 1 and 3 are far away: the tie between offsets -2 and +2 decides.
    offset_two = [_box(1, 0, 2, 1), _box(40, 0, 41, 1), _box(0, 0, 1, 1), _box(50, 0, 51, 1), _box(1, 0, 2, 1)]
    # Window edges, r = 2: slot 0's nearest in its window is slot 2 (offset exactly r); slot 3
    # is nearer still but outside. The same mirrored at the upper end (slot 5).
    edges = _row([0, 30, 3, 2, 35, 6])
    edges[4] = _box(30, 5, 31, 6)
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
    rng = np.random.default_rng(3)
    for n, r, ties in ((7, 3, "robust"), (9, 2, "paper")):
        xs = rng.integers(0, 6, n).astype(float)  # small integers: exact ties happen
        rows.append((f"random boxes on a grid (ties likely), n = {n}, r = {r}, {ties} rule", _row(xs), r, ties,
                     tuple(range(n))))
    return rows


def _search_rule(ties: str) -> str:
    rule = ("the lowest slot wins" if ties == "paper" else
            "the nearer offset wins, then an even i prefers i+1 and an odd i prefers i-1")
    return (f"Rule: the j in max(0, i-r) .. min(n-1, i+r), j != i, with the smallest d(i, j) = "
            f"SA(box_i ∪ box_j); at equal distance {rule} ({ties})")


def probe_nearest_neighbour(learner) -> list[Probe]:
    failures = []
    for rule, boxes, radius, ties, slots in search_inputs():
        for i in slots:
            want_j, want_d = nearest_neighbour(i, list(boxes), radius, ties)
            got, error = _attempt(lambda: learner(i, list(boxes), radius, ties))
            ok = False
            if error is None:
                try:
                    j, d = got
                    ok = int(j) == want_j and np.float32(d).view(np.uint32) == np.float32(want_d).view(np.uint32)
                except (TypeError, ValueError):
                    ok = False
            if ok:
                continue
            shown = error or _pair_text(got)
            candidates = {j: float(distance(boxes[i], boxes[j])) for j in range(len(boxes)) if j != i}
            failures.append(Probe(
                f"{rule}. {_search_rule(ties)}",
                f"nearest_neighbour({i}, boxes=<{len(boxes)} boxes>, radius={radius}, ties={ties!r}); "
                f"d(i, j) for every j: " + ", ".join(f"{j}: {d:.6g}" for j, d in candidates.items()),
                f"(j = {want_j}, d = {f32(want_d)})", shown,
                {"kind": "window", "boxes": [list(map(float, b)) for b in boxes], "i": i, "radius": radius,
                 "reference": want_j, "yours": _j_of(got)}))
            break
        if len(failures) >= MAX_SHOWN:
            break
    return failures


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


# ---------------------------------------------------------------------------------------------
# compaction

COMPACTION_ARRAYS = (
    ("n = 2: one pair, the array becomes the new node alone", [1, 0]),
    ("n = 3: the pair at the lower end, slot 2 kept", [1, 0, 1]),
    ("n = 3: the pair at the upper end, slot 0 kept", [1, 2, 1]),
    ("pairs at offset 2: (0, 2) and (1, 3)", [2, 3, 0, 1]),
    ("pairs at both ends, an untouched slot between", [1, 0, 1, 4, 3]),
    ("a pair at offset 3 around a pair at offset 1, then a pair", [3, 2, 1, 0, 5, 4]),
    ("one pair in the middle of untouched slots", [1, 2, 1, 2, 3]),
)


def merged(clusters: list[int], nn: list[int], first_id: int) -> list[int]:
    """new_node as the mutual merges make it: ids by an exclusive scan over the merge flags."""
    merges_at = reference_steps().merges_at
    flags = [bool(merges_at(i, nn)) for i in range(len(nn))]
    new_node, rank = [-1] * len(nn), 0
    for i, f in enumerate(flags):
        if f:
            new_node[i] = first_id + rank
            rank += 1
    return new_node


def probe_compaction(learner) -> list[Probe]:
    reference = reference_steps().compaction
    failures = []
    for rule, nn in COMPACTION_ARRAYS:
        n = len(nn)
        clusters = [100 + 2 * i for i in range(n)]  # node ids unlike slot numbers, so a mix-up shows
        new_node = merged(clusters, nn, 20)
        want = tuple(list(x) for x in reference(list(clusters), list(nn), list(new_node)))
        got, error = _attempt(lambda: learner(list(clusters), list(nn), list(new_node)))
        if error is None:
            try:
                mine = tuple([int(v) for v in x] for x in got)
                if len(mine) == 2 and mine == want:
                    continue
            except (TypeError, ValueError):
                pass
        shown = error or _compaction_text(got)
        failures.append(Probe(
            f"{rule}. Rule: the upper slot of each mutual pair is emptied (-1); every other slot keeps its "
            "order and takes the next position (an exclusive scan), holding its new node if it made one",
            _call_text("compaction", clusters, nn, new_node), _compaction_text(want), shown,
            {"kind": "strip", "n": n, "i": None, "nn": list(nn), "clusters": clusters, "new_node": new_node,
             "next_position": want[0], "yours": _first_list(got)}))
        if len(failures) >= MAX_SHOWN:
            break
    return failures


def _compaction_text(got) -> str:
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


# ---------------------------------------------------------------------------------------------
# collapse_decision

C_T, C_I = F32(3.0), F32(2.0)


def _order_sensitive(count: int = 3):
    """(area, n, cost_left, cost_right, c_t, c_i) where another grouping rounds differently.

    Found by a seeded search, so each is a real float32 case: c_I·(SA·n) != (c_I·SA)·n (with
    c_I = 1.1: doubling, the default c_I = 2, is exact in any order), or
    (c_T·SA + C(L)) + C(R) != c_T·SA + (C(L) + C(R))."""
    rng = np.random.default_rng(2018)
    c_i = F32(1.1)
    leaf, interior = [], []
    for _ in range(100_000):
        if len(leaf) >= count and len(interior) >= count:
            break
        area = F32(rng.uniform(0.001, 2.0))
        n = F32(int(rng.integers(2, 40)))
        cl, cr = F32(rng.uniform(0.0, 3.0)), F32(rng.uniform(0.0, 3.0))
        if len(leaf) < count and (c_i * area) * n != c_i * (area * n):
            leaf.append((area, n, cl, cr, C_T, c_i))
        if len(interior) < count and ((C_T * area) + cl) + cr != (C_T * area) + (cl + cr):
            interior.append((area, n, cl, cr, C_T, C_I))
    return leaf + interior


def _ulp_apart():
    """Costs one float32 step either side of an exact tie: area 1, n 2, so the leaf cost is 4; the
    left child's cost is stepped until the interior cost is the float32 just above (below) 4."""
    def stepped(direction):
        cl = F32(0.5)
        while ((C_T * F32(1)) + cl) + F32(0.5) == F32(4):
            cl = np.nextafter(cl, F32(direction))
        return (F32(1), F32(2), cl, F32(0.5))

    return [("the interior cost one float32 step above the leaf cost (4): the leaf is cheaper, collapsible",
             stepped(1)),
            ("the interior cost one float32 step below the leaf cost (4): keep the node", stepped(0))]


def collapse_inputs():
    """(rule, (area, n, cost_left, cost_right, c_t, c_i, max_leaf)) of the direct collapse cases."""
    rows = [("an exact cost tie, adaptive: leaf = (2·1)·2 = 4, interior = ((3·1) + 0.5) + 0.5 = 4",
             (F32(1), F32(2), F32(0.5), F32(0.5), C_T, C_I, None)),
            ("an exact cost tie at another size: leaf = (2·0.5)·6 = 6, interior = ((3·0.5) + 2) + 2.5 = 6",
             (F32(0.5), F32(6), F32(2), F32(2.5), C_T, C_I, None))]
    rows += [(rule, (*args, C_T, C_I, None)) for rule, args in _ulp_apart()]
    rows += [("fixed policy, n == max_leaf: collapsible", (F32(0.7), F32(4), F32(1), F32(1), C_T, C_I, 4)),
             ("fixed policy, n == max_leaf + 1: not collapsible", (F32(0.7), F32(5), F32(1), F32(1), C_T, C_I, 4)),
             ("fixed policy, a subtree far cheaper as a leaf but larger than max_leaf",
              (F32(0.001), F32(3), F32(5), F32(5), C_T, C_I, 2))]
    rows += [("float32 rounding: another grouping of the same products and sums rounds differently here",
              (*args, None)) for args in _order_sensitive()]
    rows += [("other constants (c_t = 1, c_i = 1), exact tie: leaf = (1·2)·3 = 6, interior = ((1·2) + 2) + 2 = 6",
              (F32(2), F32(3), F32(2), F32(2), F32(1), F32(1), None))]
    return rows


def probe_collapse_decision(learner) -> list[Probe]:
    reference = reference_steps().collapse_decision
    failures = []
    for rule, args in collapse_inputs():
        want = reference(*args)
        got, error = _attempt(lambda: learner(*args))
        if error is None and _same_decision(got, want):
            continue
        names = ("area", "n", "cost_left", "cost_right", "c_t", "c_i")
        call = "collapse_decision(" + ", ".join(f"{k}={float(v)!r}" for k, v in zip(names, args)) + \
               f", max_leaf={args[6]!r})"
        failures.append(Probe(
            f"{rule}. Rule: cost_leaf = (c_i·area)·n, cost_interior = ((c_t·area) + cost_left) + cost_right, "
            "in float32 in that order; adaptive: collapsible when cost_leaf < cost_interior (strictly: at a tie "
            "the node stays); fixed: when n <= max_leaf",
            call, _decision_text(want), error or _decision_text(got),
            {"kind": "costs", "reference": _floats(want), "yours": _floats(got)}))
        if len(failures) >= MAX_SHOWN:
            break
    return failures


def _same_decision(got, want) -> bool:
    try:
        leaf, interior, decision = got
        bits = lambda x: int(np.float32(x).view(np.uint32))  # noqa: E731
        return (bits(leaf) == bits(want[0]) and bits(interior) == bits(want[1])
                and isinstance(decision, (bool, np.bool_)) and bool(decision) == bool(want[2]))
    except (TypeError, ValueError):
        return False


def _decision_text(v) -> str:
    try:
        leaf, interior, decision = v
        shown = bool(decision) if isinstance(decision, (bool, np.bool_)) else f"{decision!r} (not a bool)"
        return f"cost_leaf = {f32(leaf)}, cost_interior = {f32(interior)}, collapsible = {shown}"
    except (TypeError, ValueError):
        return f"{v!r} (not a triple (cost_leaf, cost_interior, collapsible))"


def _floats(v):
    try:
        return [float(v[0]), float(v[1]), bool(v[2])]
    except (TypeError, ValueError, IndexError):
        return None


# ---------------------------------------------------------------------------------------------
# pack_key

def key_inputs():
    one = F32(1.0)
    distances = [F32(0.0), F32(np.finfo(np.float32).smallest_subnormal), np.nextafter(F32(2.0 ** -126), F32(0)),
                 F32(2.0 ** -126), F32(0.5), one, np.nextafter(one, F32(2)), F32(3.0e38), F32(np.inf)]
    codes = [0, 1, 2, 3, 2 ** 31 - 1, 2 ** 31, 2 ** 32 - 2, 2 ** 32 - 1]
    return distances, codes


def probe_pack_key(learner) -> list[Probe]:
    distances, codes = key_inputs()
    rule = ("Rule: comparing keys as unsigned 64-bit integers must order exactly like (distance, tie code): "
            "the distance decides, the tie code only breaks ties. The distance's 32 bits must sit entirely "
            "above the tie code's 32 bits")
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
        got, error = _attempt(lambda: learner(p[0], p[1]))
        if error is not None or not isinstance(got, (int, np.integer)) or not 0 <= int(got) < 2 ** 64:
            return [Probe(f"one key. {rule}", f"pack_key({f32(p[0])}, {p[1]})", "an int in [0, 2^64)",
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
            f"the order of two candidates: ({float(a[0])!r}, {a[1]}) {sign[want]} ({float(b[0])!r}, {b[1]}). {rule}",
            f"pack_key({f32(a[0])}, {a[1]}) vs pack_key({f32(b[0])}, {b[1]})",
            f"first key {sign[want]} second key",
            f"{key_hex(keys[a])} {sign[got]} {key_hex(keys[b])}",
            {"kind": "keys", "a": [float(a[0]), a[1], keys[a]], "b": [float(b[0]), b[1], keys[b]],
             "distance_bits": [int(np.float32(a[0]).view(np.uint32)), int(np.float32(b[0]).view(np.uint32))]}))
        if len(failures) >= MAX_SHOWN:
            break
    return failures


# ---------------------------------------------------------------------------------------------
# tie_key

def probe_tie_key(learner) -> list[Probe]:
    n, radius = 10, 4
    failures = []
    for ties in ("robust", "paper"):
        for i in range(n):
            window = [j for j in range(max(0, i - radius), min(n, i + radius + 1)) if j != i]
            want = sorted(window, key=lambda j: tie_key(i, j, ties))
            mine, error = {}, None
            for j in window:
                got, error = _attempt(lambda: learner(i, j, ties))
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
            where = "the lower end" if i < radius else ("the upper end" if i > n - 1 - radius else "the middle")
            failures.append(Probe(
                f"cluster {i} ({parity}, at {where} of an array of {n}), r = {radius}, every candidate at the same "
                f"distance, {ties} rule. Rule: " + ("the lowest slot wins" if ties == "paper" else
                "the nearer offset |j - i| wins; at equal offsets (every offset, not only 1) an even i prefers "
                "the side i+1, i+2, ... and an odd i the side i-1, i-2, ..."),
                f"tie_key({i}, j, {ties!r}) for j in {window}",
                "candidates best first: " + ", ".join(str(j) for j in want),
                error or ("candidates best first: " + ", ".join(str(j) for j in sorted(window, key=lambda j: mine[j]))
                          + "; keys: " + ", ".join(f"{j}: {mine[j]!r}" for j in window)
                          + ("" if len({repr(mine[j]) for j in window}) == len(window) else
                             " (two candidates share a key: the rule must decide every tie)")),
                {"kind": "ranking", "n": n, "i": i, "radius": radius, "reference": want,
                 "yours": sorted(window, key=lambda j: mine[j]) if error is None else None}))
            break
        if len(failures) >= MAX_SHOWN:
            break
    return failures


PROBES = {"merges_at": probe_merges_at, "nearest_neighbour": probe_nearest_neighbour,
          "compaction": probe_compaction, "collapse_decision": probe_collapse_decision,
          "pack_key": probe_pack_key, "tie_key": probe_tie_key}
