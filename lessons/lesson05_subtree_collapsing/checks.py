"""The exercise of lesson 5, the collapse decision: the two SAH costs and whether a subtree becomes a leaf.

Boundary cases: exact cost ties (leaf cost == interior cost), one float32 step either side, the
fixed policy at n == max_leaf and max_leaf + 1, inputs where another evaluation order rounds
differently (found by a seeded search, so they are real float32 cases), and the float32 contract:
a cost tie in float32 that exact arithmetic breaks, and an order that float32 rounding inverts, so
a decision taken in float64 (or exactly) is caught and told so.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ploc.lessons.checker.probes import F32, MAX_SHOWN, Probe, attempt, f32
from ploc.lessons.declaration import Exercise, cases, replace_step
from ploc.reference.spec.collapse import collapse_decision

C_T, C_I = F32(3.0), F32(2.0)


def _f(bits: int) -> np.float32:
    return np.uint32(bits).view(np.float32)


def _order_sensitive(count: int = 3):
    """(area, n, cost_left, cost_right, c_t, c_i) where another grouping rounds differently:
    c_I·(SA·n) != (c_I·SA)·n (with c_I = 1.1: doubling, the default c_I = 2, is exact in any
    order), or (c_T·SA + C(L)) + C(R) != c_T·SA + (C(L) + C(R))."""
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


# Found by a seeded search over area in [0.1, 1), n = 2 .. 8 and child costs that sum near the leaf cost.
FLOAT32_TIE = (_f(0x3F53129B), F32(2), _f(0x3ED98AD4), _f(0x3ECC9A65))   # both costs 3.2980106 in float32
FLOAT32_ORDER = (_f(0x3F75B555), F32(2), _f(0x3ED9F095), _f(0x3F08BD0A))  # leaf < interior only in float32


def exact_costs(area, n, cost_left, cost_right, c_t, c_i):
    x = lambda v: Fraction(float(v))  # noqa: E731
    return x(c_i) * x(area) * x(n), x(c_t) * x(area) + x(cost_left) + x(cost_right)


def inputs():
    """(case, (area, n, cost_left, cost_right, c_t, c_i, max_leaf)) of the direct collapse cases."""
    rows = [("an exact cost tie, adaptive: leaf = (2·1)·2 = 4, interior = ((3·1) + 0.5) + 0.5 = 4",
             (F32(1), F32(2), F32(0.5), F32(0.5), C_T, C_I, None)),
            ("an exact cost tie at another size: leaf = (2·0.5)·6 = 6, interior = ((3·0.5) + 2) + 2.5 = 6",
             (F32(0.5), F32(6), F32(2), F32(2.5), C_T, C_I, None))]
    rows += [(rule, (*args, C_T, C_I, None)) for rule, args in _ulp_apart()]
    rows += [("a cost tie in float32 that exact arithmetic breaks: both costs round to the same float32, exactly "
              "(and in float64) the leaf is cheaper", (*FLOAT32_TIE, C_T, C_I, None)),
             ("an order that float32 rounding inverts: in float32 the leaf is cheaper, exactly (and in float64) it "
              "is dearer", (*FLOAT32_ORDER, C_T, C_I, None))]
    rows += [("fixed policy, n == max_leaf: collapsible", (F32(0.7), F32(4), F32(1), F32(1), C_T, C_I, 4)),
             ("fixed policy, n == max_leaf + 1: not collapsible", (F32(0.7), F32(5), F32(1), F32(1), C_T, C_I, 4)),
             ("fixed policy, a subtree far cheaper as a leaf but larger than max_leaf",
              (F32(0.001), F32(3), F32(5), F32(5), C_T, C_I, 2))]
    rows += [("float32 rounding: another grouping of the same products and sums rounds differently here",
              (*args, None)) for args in _order_sensitive()]
    rows += [("other constants (c_t = 1, c_i = 1), exact tie: leaf = (1·2)·3 = 6, interior = ((1·2) + 2) + 2 = 6",
              (F32(2), F32(3), F32(2), F32(2), F32(1), F32(1), None))]
    return rows


RULE = ("Rule: cost_leaf = c_I·SA·n, cost_interior = c_T·SA + C(left) + C(right), every operation in float32, "
        "left to right; adaptive: collapsible when the leaf is strictly cheaper; fixed: when n <= max_leaf")


def probe(learner) -> list[Probe]:
    failures = []
    for rule, args in inputs():
        want = collapse_decision(*args)
        got, error = attempt(lambda: learner(*args))
        if error is None and _same_decision(got, want):
            continue
        names = ("area", "n", "cost_left", "cost_right", "c_t", "c_i")
        call = "collapse_decision(" + ", ".join(f"{k}={float(v)!r}" for k, v in zip(names, args)) + \
               f", max_leaf={args[6]!r})"
        failures.append(Probe(
            f"{rule}. {RULE}", call, _decision_text(want), error or (_decision_text(got) + _precision(args, want, got)),
            {"kind": "costs", "reference": _floats(want), "yours": _floats(got)}))
        if len(failures) >= MAX_SHOWN:
            break
    return failures


def _precision(args, want, got) -> str:
    """Say so when the learner's decision is the one exact (or float64) costs would take."""
    if args[6] is not None:
        return ""
    leaf, interior = exact_costs(*args[:6])
    try:
        mine = bool(got[2])
    except (TypeError, ValueError, IndexError):
        return ""
    if mine == (leaf < interior) != bool(want[2]):
        return (" (that is the decision of exact or float64 costs: the specification compares the float32 costs, "
                "every product and sum rounded to float32 in the order of the rule)")
    return ""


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


def hints(divergence, reference, config) -> list[str]:
    if divergence.field in ("cost_leaf", "cost_interior", "cost", "area"):
        return ["a cost that differs in its last bits: compute in float32, in the order of the rule: "
                "(c_i * area) * n and ((c_t * area) + cost_left) + cost_right"]
    return []


EXERCISE = Exercise(
    function="collapse_decision",
    summary="the collapse decision: the two SAH costs and whether a subtree becomes a leaf",
    solution="lesson05_collapse_decision.py",
    plug=replace_step("collapse_decision"),
    runs=cases(("builtin:city:n=6", dict(leaves="adaptive")), ("builtin:teaching", dict(leaves="4")),
               ("builtin:random:n=200", dict(leaves="adaptive", radius=4))),
    probe=probe,
    quoted_wrong="lesson05_other_evaluation_order.py",
    covers=lambda: (f"{len(inputs())} nodes (exact cost ties, one float32 step either side, a float32 tie and a float32 "
                    "order that exact arithmetic decides otherwise, the fixed policy at max_leaf, float32 rounding)"),
    hints=hints,
    answers=(r"cost_leaf\s*<\s*cost_interior", r"\(c_i \* area\) \* n"),
)
