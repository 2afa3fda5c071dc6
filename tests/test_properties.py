"""Property tests (hypothesis): any small valid scene gives a valid tree, the same on every run
and in every execution."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ploc.reference import Config
from ploc.reference import build
from ploc.reference.tools import executions
from ploc.reference.spec import validate
from ploc.reference.spec.compare import compare_traces

coordinate = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, width=32)
# Small integers produce duplicates, shared faces and ties; floats produce everything else.
lattice = st.integers(-3, 3).map(np.float32)


@st.composite
def scenes(draw):
    n = draw(st.integers(1, 24))
    elements = draw(st.sampled_from([coordinate, lattice]))
    points = draw(arrays(np.float32, (n, 3, 3), elements=elements))
    if draw(st.booleans()):
        return points  # triangles, degenerate ones included
    return np.stack([points.min(axis=1), points.max(axis=1)], axis=1)


configs = st.builds(Config, radius=st.integers(1, 30), ties=st.sampled_from(["robust", "paper"]),
                    leaves=st.sampled_from(["1", "adaptive", "2", "5"]), morton_bits=st.sampled_from([30, 63]))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes(), configs)
def test_valid_deterministic_and_equivalent(primitives, config):
    # Executions that cannot run here are covered (and reported) by the parametrized suites.
    runs = {impl: build(primitives, config, impl=impl, record=True) for impl in executions.names()
            if executions.get(impl).unavailable() is None}
    reference = runs["sequential"]
    boxes = primitives if primitives.shape[1] == 2 else np.stack([primitives.min(1), primitives.max(1)], 1)
    assert validate(ploc.reference.spec.bvh, boxes).valid
    assert build(primitives, config, impl="sequential").digest == ploc.reference.digest
    for impl, result in runs.items():
        divergence = compare_traces(ploc.reference.spec.trace, result.trace)
        assert divergence is None, f"{impl}: {divergence}"
