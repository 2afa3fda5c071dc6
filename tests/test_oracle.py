"""Against an oracle, never against ourselves.

With r >= n - 1 the window holds every cluster, so each execution's chosen nearest neighbours must
equal a brute-force search over all pairs under the same tie rule. The oracle here is written
independently of the executions: a full distance matrix and an explicit sort by the rule's keys.
"""

from __future__ import annotations

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference import build
from tests.conftest import execution_params, require_execution
from ploc.reference.spec.geometry import frame_scale, surface_area


def random_boxes(rng, n, grid=False):
    if grid:  # many exact ties: equal boxes on a lattice
        c = rng.integers(0, 4, (n, 3)).astype(np.float32)
        e = np.full((n, 3), 0.25, np.float32)
    else:
        c = rng.random((n, 3), dtype=np.float32)
        e = rng.random((n, 3), dtype=np.float32) * np.float32(0.1)
    return np.stack([c - e, c + e], axis=1)


def brute_force_nn(lo, hi, ties):
    c = len(lo)
    d = surface_area(np.minimum(lo[:, None], lo[None]), np.maximum(hi[:, None], hi[None]))
    nn = np.empty(c, np.int64)
    for i in range(c):
        candidates = [j for j in range(c) if j != i]
        if ties == "paper":
            key = lambda j: (d[i, j], j)
        else:
            key = lambda j: (d[i, j], abs(j - i), 0 if ((j > i) == (i % 2 == 0)) else 1)
        nn[i] = min(candidates, key=key)
    return nn


@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("ties", ["robust", "paper"])
@pytest.mark.parametrize("case", range(6))
def test_full_window_equals_brute_force(impl, ties, case):
    require_execution(impl)
    rng = np.random.default_rng(case)
    n = int(rng.integers(2, 40))
    boxes = random_boxes(rng, n, grid=case % 2 == 1)
    result = build(boxes, Config(radius=n - 1 + case, ties=ties), impl=impl, record=True)
    trace = result.trace
    s = frame_scale(int(trace.arrays["frame/exponent"][0]))
    for k in range(trace.iterations):
        it = trace.iteration(k)
        lo = trace.arrays["nodes/lo"][it["clusters"]] * s
        hi = trace.arrays["nodes/hi"][it["clusters"]] * s
        expected = brute_force_nn(lo, hi, ties)
        mismatch = np.flatnonzero(expected != it["nn"])
        assert mismatch.size == 0, f"iteration {k}, cluster {mismatch[:1]}: nn {it['nn'][mismatch[:1]]}, brute force {expected[mismatch[:1]]}"
