"""An oracle for the reported SAH cost, independent of `spec.bvh.sah_cost`'s code.

Every table and plot reports

    C = (c_T · Σ_interior SA(v) + c_I · Σ_leaves SA(v) · n(v)) / SA(root),  SA = 2(dx·dy + dy·dz + dz·dx),

so a wrong normalisation (SA(root) twice, c_T forgotten, leaves counted once instead of n times)
would move every number on the benchmarks page and no comparison between executions would see
it: they all share this one function. Three judges here share none of its code:

1. values derived by hand for trees small enough to draw (the derivations are in the comments);
2. a second computation from the definition, written below: exact rational arithmetic
   (fractions.Fraction over the float32 coordinates), a walk from the root over the child links,
   and each node's box recomputed from the primitives below it, not read from the node arrays;
3. that computation against sah_cost on trees hypothesis draws (shapes, leaf sizes and boxes
   all random) and on trees the real builders make.

An outside tool's number for the same tree: none exists here. obvhs 0.4 (the peer CPU PLOC the
native build is timed against) has no SAH function for a Bvh2 (only its CWBVH conversion's
internal cost), Embree's API reports no tree cost, and no BVH package on PyPI that installs here
reports one for a tree it is given.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ploc.reference import Config, build, load_scene
from ploc.reference.spec.bvh import Bvh, sah_cost
from ploc.reference.tools.metrics.sah import sah_report

F = np.float32


# ---- the definition, written again -------------------------------------------------------------

def exact_area(lo, hi) -> Fraction:
    dx, dy, dz = (Fraction(float(h)) - Fraction(float(lo_)) for lo_, h in zip(lo, hi))
    return 2 * (dx * dy + dy * dz + dz * dx)


def definition_cost(left, right, first, count, prims, boxes, c_t=3.0, c_i=2.0, normalise=True) -> Fraction:
    """The SAH cost from the definition: walk the tree from node 0, every node's box the union of
    its primitives' boxes (input coordinates), every sum exact."""
    c_t, c_i = Fraction(c_t), Fraction(c_i)

    def walk(v):  # -> (primitives below v, cost contribution of v's subtree)
        if left[v] < 0:
            below = [int(p) for p in prims[first[v]: first[v] + count[v]]]
            return below, c_i * exact_area(*union(below)) * len(below)
        a, ca = walk(int(left[v]))
        b, cb = walk(int(right[v]))
        return a + b, c_t * exact_area(*union(a + b)) + ca + cb

    def union(ids):
        return boxes[ids, 0].min(axis=0), boxes[ids, 1].max(axis=0)

    everything, total = walk(0)
    root = exact_area(*union(everything))
    if not normalise:
        return total
    return total / root if root > 0 else Fraction(0)


def close(value: float, exact: Fraction) -> bool:
    return math.isclose(value, float(exact), rel_tol=1e-12, abs_tol=0.0)


def tree(boxes, left, right, first, count, prims) -> Bvh:
    """A Bvh from hand-written arrays, node boxes the unions of their primitives."""
    left, right = np.asarray(left), np.asarray(right)
    first, count, prims = np.asarray(first), np.asarray(count), np.asarray(prims)
    m = len(left)
    lo, hi = np.empty((m, 3), F), np.empty((m, 3), F)
    for v in reversed(range(m)):  # children after parents
        if left[v] < 0:
            ids = prims[first[v]: first[v] + count[v]]
            lo[v], hi[v] = boxes[ids, 0].min(axis=0), boxes[ids, 1].max(axis=0)
        else:
            lo[v] = np.minimum(lo[left[v]], lo[right[v]])
            hi[v] = np.maximum(hi[left[v]], hi[right[v]])
    return Bvh(lo=lo, hi=hi, left=left, right=right, first=first, count=count, prims=prims)


def unit_cubes_in_a_row(n: int, width: float = 1.0) -> np.ndarray:
    """n cubes of side `width` side by side along x: cube k spans [k·w, (k+1)·w] x [0, w] x [0, w]."""
    k = np.arange(n, dtype=np.float64)[:, None]
    lo = np.concatenate([k * width, np.zeros((n, 2))], axis=1)
    return np.stack([lo, lo + [width, width, width]], axis=1).astype(F)


# ---- values derived by hand ----------------------------------------------------------------------
#
# Unit cubes A = [0,1]^3, B = [1,2]x[0,1]^2, C = [2,3]x[0,1]^2. A cube's SA is 6; the box of two
# neighbours is 2x1x1, SA = 2(2·1 + 1·1 + 1·2) = 10; of all three 3x1x1, SA = 2(3 + 1 + 3) = 14.
# c_T = 3, c_I = 2 unless said.
#
# (a) two cubes, root interior over leaves {A}, {B}:
#     total = c_T·10 + c_I·(6·1 + 6·1) = 30 + 24 = 54;  C = 54 / 10 = 5.4.
#     With c_T = c_I = 1: total = 10 + 12 = 22, C = 2.2.
# (b) two cubes in one leaf of 2 (the root is the leaf): total = c_I·10·2 = 40, C = 40/10 = 4.0.
# (c) three cubes ((A, B), C): total = c_T·(14 + 10) + c_I·(6 + 6 + 6) = 72 + 36 = 108, C = 108/14.
# (d) three cubes ((A, C), B): (A, C)'s box is the whole row, SA 14:
#     total = c_T·(14 + 14) + 36 = 120, C = 120/14: the worse split costs more, as it must.
# (e) three cubes, root over leaf {A, B} (n = 2, SA 10) and leaf {C}:
#     total = c_T·14 + c_I·(10·2 + 6·1) = 42 + 52 = 94, C = 94/14.
# Normalisation: C is a ratio of areas, so scaling the scene by s leaves it unchanged and scales
# the un-normalised total by s^2 (checked for s = 2^-10 and s = 3, exact in float32 here).

HAND = [
    # (name, cubes, left, right, first, count, prims, total, root SA)
    ("two-leaves", 2, [1, -1, -1], [2, -1, -1], [-1, 0, 1], [0, 1, 1], [0, 1], 54, 10),
    ("one-leaf-of-2", 2, [-1], [-1], [0], [2], [0, 1], 40, 10),
    ("ab-then-c", 3, [1, 3, -1, -1, -1], [2, 4, -1, -1, -1], [-1, -1, 2, 0, 1], [0, 0, 1, 1, 1], [0, 1, 2], 108, 14),
    ("ac-then-b", 3, [1, 3, -1, -1, -1], [2, 4, -1, -1, -1], [-1, -1, 2, 0, 1], [0, 0, 1, 1, 1], [0, 2, 1], 120, 14),
    ("leaf-ab-and-c", 3, [1, -1, -1], [2, -1, -1], [-1, 0, 2], [0, 2, 1], [0, 1, 2], 94, 14),
]


@pytest.mark.parametrize("case", HAND, ids=lambda c: c[0])
def test_hand_derived_costs(case):
    name, n, left, right, first, count, prims, total, root = case
    boxes = unit_cubes_in_a_row(n)
    bvh = tree(boxes, left, right, first, count, prims)
    assert sah_cost(bvh, 3.0, 2.0) == pytest.approx(total / root, rel=1e-15), name
    assert sah_report(bvh)["cost"] == pytest.approx(total / root, rel=1e-15)
    # The hand numbers are the definition's too (so the second computation is checked as well).
    assert definition_cost(left, right, first, count, np.array(prims), boxes) == Fraction(total, root)
    assert definition_cost(left, right, first, count, np.array(prims), boxes, normalise=False) == total


def test_hand_derived_other_constants():
    boxes = unit_cubes_in_a_row(2)
    bvh = tree(boxes, [1, -1, -1], [2, -1, -1], [-1, 0, 1], [0, 1, 1], [0, 1])
    assert sah_cost(bvh, 1.0, 1.0) == pytest.approx(2.2, rel=1e-15)          # (10 + 12) / 10
    assert sah_cost(bvh, 3.0, 1.0) == pytest.approx(4.2, rel=1e-15)          # (30 + 12) / 10
    assert sah_cost(bvh, 1.0, 2.0) == pytest.approx(3.4, rel=1e-15)          # (10 + 24) / 10


@pytest.mark.parametrize("scale", [2.0 ** -10, 3.0])
def test_both_normalisations(scale):
    """Normalised: scale-free. Un-normalised (times SA(root)): scales with the area, s^2."""
    base = unit_cubes_in_a_row(3)
    arrays = ([1, 3, -1, -1, -1], [2, 4, -1, -1, -1], [-1, -1, 2, 0, 1], [0, 0, 1, 1, 1], [0, 1, 2])
    for boxes in (base, (base * F(scale)).astype(F)):
        bvh = tree(boxes, *arrays)
        assert sah_cost(bvh) == pytest.approx(108 / 14, rel=1e-14)
    scaled = (base * F(scale)).astype(F)
    root_area = float(exact_area(scaled[:, 0].min(axis=0), scaled[:, 1].max(axis=0)))
    assert root_area == pytest.approx(14 * scale ** 2, rel=1e-14)
    assert sah_cost(tree(scaled, *arrays)) * root_area == pytest.approx(108 * scale ** 2, rel=1e-14)
    assert definition_cost(*arrays[:4], np.array(arrays[4]), scaled, normalise=False) == Fraction(108) * Fraction(scale) ** 2


def test_a_root_without_area_costs_zero():
    """Every primitive one point: SA(root) = 0, reported as 0.0 (the docstring's rule), not NaN."""
    boxes = np.zeros((2, 2, 3), F)
    bvh = tree(boxes, [1, -1, -1], [2, -1, -1], [-1, 0, 1], [0, 1, 1], [0, 1])
    assert sah_cost(bvh) == 0.0


# ---- random trees against the definition -----------------------------------------------------------

@st.composite
def random_trees(draw):
    """Random boxes (small integers and halves, so float32 holds them exactly) and a random tree
    over them: a preorder numbering (children after parents), random splits, leaves of 1 to 4."""
    n = draw(st.integers(1, 24))
    coords = st.integers(-8, 8).map(lambda k: k / 2)
    lo = np.array(draw(st.lists(st.tuples(coords, coords, coords), min_size=n, max_size=n)), F)
    size = np.array(draw(st.lists(st.tuples(*[st.integers(0, 4).map(lambda k: k / 2)] * 3), min_size=n, max_size=n)), F)
    boxes = np.stack([lo, lo + size], axis=1).astype(F)
    order = draw(st.permutations(range(n)))
    left, right, first, count, prims = [], [], [], [], []

    def grow(ids):
        v = len(left)
        for a in (left, right, first, count):
            a.append(-1 if a is not count else 0)
        if len(ids) == 1 or (len(ids) <= 4 and draw(st.booleans())):
            first[v], count[v] = len(prims), len(ids)
            prims.extend(ids)
            return v
        cut = draw(st.integers(1, len(ids) - 1))
        left[v] = grow(ids[:cut])
        right[v] = grow(ids[cut:])
        return v

    grow(list(order))
    return boxes, left, right, first, count, prims


@settings(max_examples=150, deadline=None)
@given(random_trees(), st.sampled_from([(3.0, 2.0), (1.0, 1.0), (1.0, 4.0)]))
def test_random_trees_match_the_definition(drawn, constants):
    boxes, left, right, first, count, prims = drawn
    bvh = tree(boxes, left, right, first, count, prims)
    exact = definition_cost(left, right, first, count, np.array(prims), boxes, *constants)
    assert close(sah_cost(bvh, *constants), exact), (sah_cost(bvh, *constants), float(exact))


@pytest.mark.parametrize("spec", ["builtin:city", "builtin:room", "builtin:random:n=500"])
@pytest.mark.parametrize("impl, leaves", [("vectorized", "adaptive"), ("vectorized", "1"), ("lbvh", "adaptive")])
def test_built_trees_match_the_definition(spec, impl, leaves):
    scene = load_scene(spec)
    bvh = build(scene, Config(radius=14, leaves=leaves), impl=impl).bvh
    exact = definition_cost(bvh.left, bvh.right, bvh.first, bvh.count, bvh.prims, scene.boxes)
    assert close(sah_cost(bvh), exact), (spec, impl, leaves, sah_cost(bvh), float(exact))
