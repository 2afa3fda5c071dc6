"""A million triangles (dragon_res2 tiled x 5) with the vectorized execution: a valid tree, and
the build's traced peak memory per triangle under a bound (258 bytes were measured; the bound
catches a regression such as keeping all r distance arrays of every iteration alive). The 10M
figures for every execution come from the benchmark, `ploc stress --bench scale`."""

from __future__ import annotations

import tracemalloc

import numpy as np

from ploc.reference.tools import executions
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.spec.config import Config
from ploc.reference.tools.stress.scale import tile
from ploc.reference.spec.validate import validate
from tests.conftest import scene

BYTES_PER_TRIANGLE_BOUND = 400


def test_a_million_triangles_vectorized():
    base = scene("shared:dragon_res2").primitives
    primitives = tile(base, 5)
    assert len(primitives) == 5 * len(base) > 1_000_000
    boxes = np.ascontiguousarray(primitive_boxes(primitives))
    build = executions.get("vectorized").load()
    tracemalloc.start()
    try:
        output = build(boxes, Config(leaves="adaptive"), None, None)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert validate(output.bvh, boxes).valid
    per_triangle = peak / len(boxes)
    assert per_triangle < BYTES_PER_TRIANGLE_BOUND, f"{per_triangle:.0f} bytes per triangle"


def test_tiles_are_disjoint_translated_copies():
    base = scene("shared:teapot").primitives
    copies = np.split(tile(base, 5), 5)
    for copy in copies:  # one translation each (up to the float32 rounding of the add)
        offset = (copy - base).reshape(-1, 3)
        assert np.ptp(offset, axis=0).max() <= 1e-5 * max(1.0, np.abs(offset).max())
    bounds = [(c.reshape(-1, 3).min(0), c.reshape(-1, 3).max(0)) for c in copies]
    for i, (lo_a, hi_a) in enumerate(bounds):
        for lo_b, hi_b in bounds[i + 1:]:
            assert np.any((hi_a < lo_b) | (hi_b < lo_a)), "two copies overlap"
