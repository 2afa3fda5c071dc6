"""Termination on adversarial input: ties everywhere, tiny N, flat scenes, huge radii."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.spec.trace import TraceRecorder
from ploc.reference.spec.validate import validate
from ploc.reference.tools import executions
from ploc.reference.tools.plan import make_plan
from tests.conftest import execution_params, require_execution
from tests.oracles.whole_trace import first_divergence



@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("n", [1, 2, 3, 5, 64, 100, 257])
def test_copies_of_one_triangle(impl, n):
    require_execution(impl)
    scene = load_scene(f"builtin:copies:n={n}")
    robust = build(scene, Config(ties="robust"), impl=impl)
    paper = build(scene, Config(ties="paper", radius=2), impl=impl)
    # Derived: every union of copies is the same box, so every distance is equal in every iteration.
    # Robust: at equal offset even i takes i+1 and odd i takes i-1, so slots (0,1), (2,3), ... are
    # all mutual and c clusters become ceil(c / 2): exactly ceil(log2 n) iterations.
    # Paper: the lowest index wins, so slot 0 takes 1, slot 1 takes 0, and every slot i >= 2
    # takes i - r (or 0): only (0, 1) is mutual, one merge per iteration, n - 1 iterations.
    expected_robust = math.ceil(math.log2(n)) if n > 1 else 0
    assert robust.iterations == expected_robust, f"robust: {robust.iterations} iterations for {n} copies"
    assert paper.iterations == n - 1, "paper rule: one merge per iteration when every distance is equal"
    for result in (robust, paper):
        assert validate(result.bvh, scene.boxes).valid


@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("flat_axes", [(2,), (1, 2), (0, 1, 2)])
@pytest.mark.parametrize("leaves", ["1", "adaptive"])
def test_flat_scenes(impl, flat_axes, leaves):
    require_execution(impl)
    rng = np.random.default_rng(len(flat_axes))
    c = rng.random((200, 3), dtype=np.float32)
    c[:, list(flat_axes)] = np.float32(0.5)
    e = np.where(np.isin(np.arange(3), flat_axes), 0, 0.01).astype(np.float32)
    boxes = np.stack([c - e, c + e], axis=1)
    result = build(boxes, Config(leaves=leaves), impl=impl, record=True)
    assert validate(result.bvh, boxes).valid
    codes = result.trace.arrays["morton/codes"]
    if len(flat_axes) == 3:
        assert np.all(codes == 0), "a point scene quantises every axis to cell 0"


@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("n", [1, 2, 3])
def test_tiny_scenes(impl, n):
    require_execution(impl)
    boxes = np.stack([np.arange(n * 3, dtype=np.float32).reshape(n, 3)] * 2, axis=1)
    for leaves in ("1", "adaptive", "2"):
        result = build(boxes, Config(leaves=leaves), impl=impl)
        assert validate(result.bvh, boxes).valid
        if n == 1:
            assert result.bvh.node_count == 1 and result.bvh.leaf_count == 1
        else:  # the root is never a leaf, so at least two leaves hang below it
            assert result.bvh.left[0] >= 0 and result.bvh.leaf_count >= 2
        if leaves == "1":  # a binary tree over n leaves has n - 1 interior nodes
            assert result.bvh.node_count == 2 * n - 1
        # Three clusters or fewer hold at most one disjoint pair, and every iteration merges at
        # least one: exactly one merge per iteration, n - 1 iterations.
        assert result.iterations == n - 1


@pytest.mark.parametrize("impl", execution_params())
def test_radius_larger_than_cluster_count(impl):
    """The execution itself, called without the plan (which would clamp both radii to N - 1 before
    either ran), must treat a window wider than the array as the whole array: the same trace as
    radius N - 1, array for array. The plan's clamp is checked apart."""
    require_execution(impl)
    scene = load_scene("builtin:teaching")
    run = executions.get(impl).load()
    traces = []
    for radius in (10_000, len(scene) - 1):
        recorder = TraceRecorder()
        output = run(scene.boxes, Config(radius=radius, leaves="adaptive"), recorder, None)
        traces.append(recorder.finish(impl, Config(leaves="adaptive"), output.bvh))
        assert validate(output.bvh, scene.boxes).valid
    assert first_divergence(*traces) is None, first_divergence(*traces)
    assert make_plan(scene.boxes, Config(radius=10_000), impl=impl).radius == len(scene) - 1
