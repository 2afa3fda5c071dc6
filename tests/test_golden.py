"""Golden values, each derived in the test by hand or by an independent computation.

No number here was read off the implementation: each comes with the arithmetic that gives it,
on scenes small enough to follow on paper. They anchor the oracles to the paper's definitions
(the SAH costs of docs/design.md section 1, the tie rules of section 2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference.spec.trace import TraceRecorder
from ploc.reference.tools import executions
from tests.conftest import execution_params, require_execution

F = np.float32


def run(impl, boxes, config):
    recorder = TraceRecorder()
    output = executions.get(impl).load()(np.asarray(boxes, F), config, recorder, None)
    return output, recorder.finish(impl, config, output.bvh)


def unit_cubes_on_a_line(n: int, gap: float) -> np.ndarray:
    """Unit cubes at x = 0, 1 + gap, 2 (1 + gap), ...; y, z in [0, 1]."""
    x = np.arange(n, dtype=np.float64) * (1 + gap)
    lo = np.stack([x, np.zeros(n), np.zeros(n)], axis=1)
    return np.stack([lo, lo + 1], axis=1).astype(F)


@pytest.mark.parametrize("impl", execution_params())
def test_four_cubes_on_a_line(impl):
    """Cubes A B C D at x = 0, 2, 4, 6 (gap 1). Max |x| = 7 = 0.875 * 2^3, so E = 3, s = 1/8:
    in the frame a cube is 1/8 wide and the pitch is 1/4.
      d(A, B) = SA of [0, 3/8] x [0, 1/8]^2 = 2 * (3/64 + 1/64 + 3/64) = 14/64 = 0.21875,
      the same for B-C and C-D; d(A, C) = SA of width 5/8 = 2 * (5 + 1 + 5)/64 = 22/64.
    Iteration 0 (robust, radius 1): A (slot 0, even) takes B; B (odd) ties A and C at 14/64 and
    prefers i-1 = A; C (even) ties B and D and prefers i+1 = D; D takes C. Two mutual pairs: (A, B)
    gets node 1 and (C, D) node 2 (the scan counts down from N-2 = 2), next clusters [1, 2].
    Iteration 1: the root 0 = (1, 2). Two iterations."""
    require_execution(impl)
    _, trace = run(impl, unit_cubes_on_a_line(4, 1.0), Config(radius=1))
    assert int(trace.arrays["frame/exponent"][0]) == 3
    it0 = trace.iteration(0)
    assert it0["nn"].tolist() == [1, 0, 3, 2]
    assert it0["distance"].tolist() == [14 / 64] * 4
    assert it0["new_node"].tolist() == [1, -1, 2, -1]
    assert it0["next_position"].tolist() == [0, -1, 1, -1]
    assert trace.iteration(1)["clusters"].tolist() == [1, 2] and trace.iterations == 2
    assert trace.iteration(1)["distance"].tolist() == [2 * (7 * 1 + 1 * 1 + 1 * 7) / 64] * 2  # width 7/8: 30/64


@pytest.mark.parametrize("impl", execution_params())
def test_paper_rule_on_the_same_cubes(impl):
    """The paper rule takes the lowest index among equal distances: B ties A and C and takes A; C
    ties B and D and takes B (slot 1 < 3); D takes C. Mutual: only (A, B) -> node 2 (one merge:
    next_free 3 - 1 + 0 = 2). Iteration 1: [2, C, D] with d(AB, C) = SA of width 5/8 = 22/64 and
    d(C, D) = 14/64, so C and D merge -> node 1; iteration 2: the root. Three iterations."""
    require_execution(impl)
    _, trace = run(impl, unit_cubes_on_a_line(4, 1.0), Config(radius=1, ties="paper"))
    it0 = trace.iteration(0)
    assert it0["nn"].tolist() == [1, 0, 1, 2] and it0["new_node"].tolist() == [2, -1, -1, -1]
    it1 = trace.iteration(1)
    assert it1["clusters"].tolist() == [2, 5, 6] and it1["nn"].tolist() == [1, 2, 1]
    assert it1["distance"].tolist() == [22 / 64, 14 / 64, 14 / 64]
    assert trace.iterations == 3


@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("c_t,c_i,pairs_collapse", [(3.0, 2.0, True), (3.0, 0.5, True), (1.0, 2.0, False),
                                                     (2.0, 3.0, False)])
def test_adaptive_collapse_of_four_cubes(impl, c_t, c_i, pairs_collapse):
    """The tree of the first test: root over (A B) and (C D). In the frame a cube has SA 6/64; the
    pair node (width 3/8) 14/64; the root (width 7/8) 30/64. Bottom-up (c_T, c_I):
      C(cube) = c_I * 6/64;  pair: leaf cost c_I * 14/64 * 2 = c_I * 28/64,
                             interior cost c_T * 14/64 + 2 * c_I * 6/64 = (14 c_T + 12 c_I)/64.
    A pair collapses when 28 c_I < 14 c_T + 12 c_I, i.e. c_I < 0.875 c_T. The root is never a leaf,
    so the leaves are the two pairs (2 leaves of 2) when c_I < 0.875 c_T, else the four cubes."""
    require_execution(impl)
    output, trace = run(impl, unit_cubes_on_a_line(4, 1.0), Config(radius=1, leaves="adaptive", c_t=c_t, c_i=c_i))
    collapses = c_i < 0.875 * c_t
    assert collapses == pairs_collapse  # the table names which side of the bound each case lies on
    assert output.bvh.leaf_count == (2 if collapses else 4)
    col = trace.collapse()
    assert col["cost_leaf"][1] == F(F(c_i) * F(14 / 64)) * F(2)
    assert col["cost_interior"][1] == F(F(F(c_t) * F(14 / 64)) + F(F(c_i) * F(6 / 64))) + F(F(c_i) * F(6 / 64))


@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("n", [2, 5, 16, 17])
def test_fixed_leaf_size_on_copies(impl, n):
    """n copies of one cube, robust ties: every iteration pairs slots (0,1), (2,3), ..., so the
    binary tree is as balanced as halving makes it, ceil(log2 n) iterations. With leaves = k the
    highest subtrees of at most k primitives become leaves; the root (n > k) never does. For
    k = 4 and n = 16: four levels of pairs give subtrees of 1, 2, 4, 8, 16: the leaves are the 4
    subtrees of 4. For every n the expected count is also found by walking the recorded binary
    tree from the root (independent of the collapse code): a node of at most 4 primitives below
    the root is a leaf, else its children are looked at."""
    require_execution(impl)
    boxes = np.repeat(unit_cubes_on_a_line(1, 0.0), n, axis=0)
    output, trace = run(impl, boxes, Config(radius=2, leaves="4"))
    assert trace.iterations == math.ceil(math.log2(n))
    left, right = trace.arrays["nodes/left"], trace.arrays["nodes/right"]

    def size(v):
        return 1 if left[v] < 0 else size(left[v]) + size(right[v])

    def leaves_below(v, is_root=False):
        if size(v) <= 4 and not is_root:
            return 1
        return leaves_below(left[v]) + leaves_below(right[v])

    expected = leaves_below(0, is_root=True)
    if n == 16:
        assert expected == 4
    if n == 2:
        assert expected == 2  # the root is never a leaf: two leaves of one
    assert output.bvh.leaf_count == expected
