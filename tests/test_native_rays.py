"""Ray traversal in the native backend (gpu/cuda/include/ploc/device/traverse.h).

Two oracles: the numpy traversal of reference/tools/metrics (same algorithm, written independently in
array form: hits and counts must be identical, ray for ray) and Embree's robust closest hits
(same hit or miss, t within 1e-5 relative, the same primitive unless two are hit at that t).
"""

from __future__ import annotations

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference.tools.metrics.agreement import agreement
from ploc.reference.tools.metrics.rays import ray_set, scene_box, random_rays
from ploc.reference.tools.metrics.traversal import trace_rays as numpy_trace_rays
from tests.conftest import cached_build, require_execution, scene

pytestmark = pytest.mark.xdist_group("native")


@pytest.fixture(scope="module")
def native():
    require_execution("native")
    from ploc.gpu.cuda import native as module

    return module


@pytest.mark.parametrize("spec,leaves", [("builtin:room", "1"), ("builtin:airplane", "adaptive"),
                                         ("shared:teapot", "4"), ("shared:teapot", "adaptive")])
def test_same_hits_and_counts_as_numpy_traversal(native, spec, leaves):
    triangles = scene(spec).primitives
    bvh = cached_build(spec, "vectorized", 14, "robust", leaves).bvh
    origins, directions = ray_set(triangles, "test")
    ours = native.trace_rays(bvh, triangles, origins, directions)
    theirs = numpy_trace_rays(bvh, triangles, origins, directions)
    for key in ("t", "prim", "node_visits", "prim_tests"):
        bad = np.flatnonzero(ours[key] != theirs[key])
        assert bad.size == 0, f"{key} differs at ray {bad[:3]}: {ours[key][bad[:3]]} vs {theirs[key][bad[:3]]}"
    assert (ours["prim"] >= 0).any() and (ours["prim"] < 0).any(), "the ray set should both hit and miss"


@pytest.mark.parametrize("spec", ["shared:teapot", "shared:bunny"])
def test_agrees_with_embree(native, spec):
    from ploc.reference.tools import embree

    assert embree.unavailable() is None, embree.unavailable()
    triangles = scene(spec).primitives
    bvh = cached_build(spec, "native", 14, "robust", "adaptive", record=False).bvh
    origins, directions = ray_set(triangles, "quick", seed=7)
    ours = native.trace_rays(bvh, triangles, origins, directions)
    verdict = agreement(ours, embree.closest_hits(triangles, origins, directions), triangles, origins, directions)
    assert verdict["agree"], verdict
    assert verdict["rays"] > 4000 and np.count_nonzero(ours["prim"] >= 0) > 1000


def test_t_max_cuts_hits(native):
    triangles = scene("shared:teapot").primitives
    bvh = cached_build("shared:teapot", "vectorized", 14, "robust", "adaptive").bvh
    lo, hi = scene_box(triangles)
    origins, directions = random_rays(lo, hi, 512, seed=3)
    full = native.trace_rays(bvh, triangles, origins, directions)
    t_max = float(np.median(full["t"][full["prim"] >= 0]))
    cut = native.trace_rays(bvh, triangles, origins, directions, t_max=t_max)
    keep = full["t"] < np.float32(t_max)
    assert np.array_equal(cut["prim"][keep], full["prim"][keep]) and np.array_equal(cut["t"][keep], full["t"][keep])
    assert (cut["prim"][~keep] == -1).all() and np.isinf(cut["t"][~keep]).all()


def test_bad_rays_are_rejected(native):
    triangles = scene("builtin:room").primitives
    bvh = cached_build("builtin:room", "vectorized", 14, "robust", "1").bvh
    o = np.zeros((4, 3), np.float32)
    d = np.ones((4, 3), np.float32)
    with pytest.raises(ValueError, match="expected \\(N, 3\\)"):
        native.trace_rays(bvh, triangles, o[:, :2], d)
    d[2] = 0
    with pytest.raises(ValueError, match="ray 2 has a zero direction"):
        native.trace_rays(bvh, triangles, o, d)
    with pytest.raises(ValueError, match="primitives"):
        native.trace_rays(bvh, triangles[:-1], o, np.ones((4, 3), np.float32))


def test_deeper_than_the_stack_is_an_error(native):
    """The paper rule on copies of one triangle makes a chain as deep as the scene."""
    from ploc.reference import load_scene
    from ploc.reference import build

    s = load_scene("builtin:copies:n=400")
    bvh = build(s, Config(ties="paper", radius=1), impl="native").bvh
    with pytest.raises(ValueError, match="deeper than the traversal stack"):
        native.trace_rays(bvh, s.primitives, np.full((1, 3), -5, np.float32), np.ones((1, 3), np.float32))
