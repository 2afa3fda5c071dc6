"""Equivalence first: every registered execution gives the sequential reference's run, bit for bit.

Each case compares the whole trace (and so the digest of the canonical arrays) and, on mismatch,
names the first step, iteration and cluster where the two runs diverge. Every BVH is validated.
"""

from __future__ import annotations

import pytest

from tests.conftest import cached_build, execution_params, require_execution, scene
from tests.helpers import assert_same_run, assert_valid

SCENES = ["builtin:teaching", "builtin:city", "builtin:random", "builtin:room", "builtin:copies",
          "builtin:airplane", "builtin:ant", "builtin:nut", "shared:teapot"]
# One xdist worker per scene (make test runs --dist loadgroup), so each sequential build is made
# once and shared through the cache by every execution compared with it.
SCENE_PARAMS = [pytest.param(spec, marks=pytest.mark.xdist_group(spec)) for spec in SCENES]
RADII = [1, 2, 8, 25, 100]
LEAVES = ["1", "adaptive", "4"]


@pytest.mark.parametrize("impl", execution_params(include_sequential=False))
@pytest.mark.parametrize("leaves", LEAVES)
@pytest.mark.parametrize("radius", RADII)
@pytest.mark.parametrize("ties", ["robust", "paper"])
@pytest.mark.parametrize("spec", SCENE_PARAMS)
def test_same_run_as_sequential(spec, ties, radius, leaves, impl):
    require_execution(impl)
    expected = cached_build(spec, "sequential", radius, ties, leaves)
    actual = cached_build(spec, impl, radius, ties, leaves)
    label = f"{spec} ties={ties} r={radius} leaves={leaves}"
    assert_same_run(expected, actual, label)
    assert_valid(actual, scene(spec), label)
    assert_valid(expected, scene(spec), label)


@pytest.mark.parametrize("impl", execution_params())
def test_same_digest_every_run(impl):
    require_execution(impl)
    first = cached_build("builtin:room", impl, 14, "robust", "adaptive", record=False)
    again = cached_build.__wrapped__("builtin:room", impl, 14, "robust", "adaptive", record=False)
    assert first.digest == again.digest


def test_binary_tree_is_collapse_with_leaf_size_one():
    """Skipping the collapse for leaves=1 must equal running it with a cap of one primitive."""
    from ploc.reference.spec.collapse import collapse_sequential, collapse_vectorized, height_batches
    from ploc.reference.spec.config import Config
    from ploc.reference.spec.geometry import frame_scale

    result = cached_build("builtin:city", "vectorized", 14, "robust", "1")
    binary = result.output.binary
    s = frame_scale(result.output.frame_exponent)
    cfg = Config(leaves="1")
    assert collapse_sequential(binary, s, cfg).digest() == binary.digest()
    assert collapse_vectorized(binary, s, cfg, height_batches(binary)).digest() == binary.digest()


def test_height_batches_collapse_equals_build_batches():
    """The generic batching (by height) gives the same collapse as the build's own iteration batches."""
    from ploc.reference.spec.collapse import collapse_vectorized, height_batches
    from ploc.reference.spec.geometry import frame_scale

    result = cached_build("builtin:room", "vectorized", 14, "robust", "adaptive")
    binary = result.output.binary
    s = frame_scale(result.output.frame_exponent)
    assert collapse_vectorized(binary, s, result.config, height_batches(binary)).digest() == result.digest
