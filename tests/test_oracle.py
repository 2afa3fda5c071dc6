"""Against an oracle, never against ourselves: brute-force nearest neighbours.

For every iteration of every execution's trace, each cluster's nearest neighbour must equal a
brute-force search: a full matrix of union surface areas, then for each cluster an explicit
minimum over the candidates of its window by the rule's keys. The oracle's surface area is the
tests' own (tests/oracles/trace_checker.py writes the float32 evaluation order out), not the
specification's, so a wrong formula cannot hide in both. Radii below N - 1 make the window's
bounds matter; r >= N - 1 (the whole array, exact agglomerative clustering) is checked too.
"""

from __future__ import annotations

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference import build
from tests.conftest import execution_params, require_execution
from tests.oracles.trace_checker import surface_area


def random_boxes(rng, n, grid=False):
    if grid:  # many exact ties: equal boxes on a lattice
        c = rng.integers(0, 4, (n, 3)).astype(np.float32)
        e = np.full((n, 3), 0.25, np.float32)
    else:
        c = rng.random((n, 3), dtype=np.float32)
        e = rng.random((n, 3), dtype=np.float32) * np.float32(0.1)
    return np.stack([c - e, c + e], axis=1)


def brute_force_nn(lo, hi, ties, radius):
    c = len(lo)
    d = surface_area(np.minimum(lo[:, None], lo[None]), np.maximum(hi[:, None], hi[None]))
    nn = np.empty(c, np.int64)
    for i in range(c):
        candidates = [j for j in range(c) if j != i and abs(j - i) <= radius]
        if ties == "paper":
            key = lambda j: (d[i, j], j)
        else:
            key = lambda j: (d[i, j], abs(j - i), 0 if ((j > i) == (i % 2 == 0)) else 1)
        nn[i] = min(candidates, key=key)
    return nn


@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("ties", ["robust", "paper"])
@pytest.mark.parametrize("case", range(8))
def test_nearest_neighbours_equal_brute_force(impl, ties, case):
    require_execution(impl)
    rng = np.random.default_rng(case)
    n = int(rng.integers(8, 40))
    boxes = random_boxes(rng, n, grid=case % 2 == 1)
    # Cases 0-5 search a window narrower than the array (radius 1 .. 3); 6 and 7 the whole array.
    radius = 1 + case % 3 if case < 6 else n - 1 + case
    result = build(boxes, Config(radius=radius, ties=ties), impl=impl, record=True)
    trace = result.trace
    s = np.float32(2.0 ** -int(trace.arrays["frame/exponent"][0]))
    for k in range(trace.iterations):
        it = trace.iteration(k)
        lo = trace.arrays["nodes/lo"][it["clusters"]] * s
        hi = trace.arrays["nodes/hi"][it["clusters"]] * s
        expected = brute_force_nn(lo, hi, ties, radius)
        mismatch = np.flatnonzero(expected != it["nn"])
        assert mismatch.size == 0, f"iteration {k}, cluster {mismatch[:1]}: nn {it['nn'][mismatch[:1]]}, brute force {expected[mismatch[:1]]}"
