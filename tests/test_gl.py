"""The GL execution (gpu/gl) against the reference, beyond the shared matrix.

The shared tests (test_equivalence, test_oracle, test_termination, test_properties) compare `gl`
with the sequential reference on their scenes with 30-bit codes. Here: the full matrix of tie
rules x radii x leaf modes on small scenes against the sequential reference itself; 63-bit codes
on every builtin scene and the teapot; the opt-in options (radius schedule, Morton codes without
flat axes, extended Morton codes); sampled large meshes; the search-window variants; numerically
hard input (subnormal frame coordinates, +-3e38, signed zeros); the fast mode; and empty input
(Config fields GL does not know: tests/test_gl_steps.py). Medium and large scenes are compared
with the vectorized twin, which the shared tests hold bit-identical to the sequential
reference, because the sequential loops would take minutes there.
"""

from __future__ import annotations

import numpy as np
import pytest

from ploc.gpu.gl import iterations
from ploc.reference import Config
from ploc.reference import build
from ploc.reference.spec.validate import validate
from ploc.reference.spec.errors import SceneError
from tests.conftest import cached_build, scene
from tests.helpers import assert_same_run, assert_valid

RADII = [1, 2, 8, 25, 100]
LEAVES = ["1", "adaptive", "4"]
TIES = ["robust", "paper"]


def same_run(primitives, config: Config, against: str = "sequential", label: str = "") -> None:
    expected = build(primitives, config, impl=against, record=True)
    actual = build(primitives, config, impl="gl", record=True)
    assert_same_run(expected, actual, label or str(config))
    boxes = primitives if primitives.shape[1] == 2 else np.stack([primitives.min(1), primitives.max(1)], 1)
    assert validate(actual.bvh, boxes).valid


@pytest.mark.parametrize("leaves", LEAVES)
@pytest.mark.parametrize("radius", RADII)
@pytest.mark.parametrize("ties", TIES)
@pytest.mark.parametrize("spec", ["builtin:teaching", "builtin:copies", "builtin:random:n=100"])
def test_small_scenes_full_matrix_against_sequential(spec, ties, radius, leaves):
    expected = cached_build(spec, "sequential", radius, ties, leaves)
    actual = cached_build(spec, "gl", radius, ties, leaves)
    label = f"{spec} ties={ties} r={radius} leaves={leaves}"
    assert_same_run(expected, actual, label)
    assert_valid(actual, scene(spec), label)


@pytest.mark.parametrize("leaves", ["1", "adaptive", "3"])
@pytest.mark.parametrize("radius", [1, 14, 100])
@pytest.mark.parametrize("ties", TIES)
@pytest.mark.parametrize("spec", ["builtin:teaching", "builtin:city", "builtin:random", "builtin:room",
                                  "builtin:copies", "builtin:airplane", "builtin:ant", "builtin:nut",
                                  "shared:teapot"])
def test_63_bit_codes(spec, ties, radius, leaves):
    config = Config(radius=radius, ties=ties, leaves=leaves, morton_bits=63)
    expected = build(scene(spec), config, impl="vectorized", record=True)
    actual = build(scene(spec), config, impl="gl", record=True)
    assert_same_run(expected, actual, f"{spec} {config}")


@pytest.mark.parametrize("spec, config", [
    ("shared:bunny", Config()),
    ("shared:bunny", Config(ties="paper", radius=2, leaves="4", morton_bits=63)),
    ("shared:sponza_dabrovic", Config(radius=8, leaves="adaptive")),
])
def test_large_meshes_sampled(spec, config):
    """Large enough for the multi-chunk merge scan (more than 256 workgroups of clusters)."""
    expected = build(scene(spec), config, impl="vectorized", record=True)
    actual = build(scene(spec), config, impl="gl", record=True)
    assert_same_run(expected, actual, f"{spec} {config}")
    assert_valid(actual, scene(spec), spec)


def test_largest_mesh_fast_mode():
    """igea (268,686 triangles), digest only: the fast mode on the largest shared mesh."""
    config = Config(leaves="adaptive")
    expected = build(scene("shared:igea"), config, impl="vectorized")
    actual = build(scene("shared:igea"), config, impl="gl")
    assert actual.digest == expected.digest
    assert actual.iterations == expected.iterations


@pytest.mark.parametrize("radius", [16, 17, 300, 512, 513, 700])
def test_every_search_window_variant(radius):
    """Shared-memory windows for r <= 512 (one per size class, both edges), the buffer beyond."""
    same_run(scene("builtin:random:n=1500").primitives, Config(radius=radius), against="vectorized",
             label=f"r={radius}")


def tiny_scene(rng, n=120):
    """Most coordinates land far below the smallest normal float32 once in the normalised frame."""
    c = rng.random((n, 3), dtype=np.float32) * np.float32(1e-38)
    e = rng.random((n, 3), dtype=np.float32) * np.float32(1e-39)
    boxes = np.stack([c - e, c + e], axis=1)
    boxes[0] = [[1.0, 1.0, 1.0], [2.0, 2.0, 2.0]]  # the scene's extent: frame exponent 2
    return boxes


def test_subnormal_frame_coordinates():
    """Centroids, distances and costs computed on subnormal floats: a driver that flushes
    denormals to zero diverges here (llvmpipe keeps them)."""
    rng = np.random.default_rng(5)
    boxes = tiny_scene(rng)
    for leaves in ("1", "adaptive"):
        for ties in TIES:
            same_run(boxes, Config(leaves=leaves, ties=ties), label=f"tiny {leaves} {ties}")


def test_a_scene_made_of_subnormal_inputs():
    rng = np.random.default_rng(6)
    boxes = np.sort(rng.random((80, 2, 3), dtype=np.float32), axis=1) * np.float32(1e-42)
    same_run(boxes, Config(leaves="adaptive"), label="subnormal input")


def test_huge_coordinates_and_signed_zeros():
    rng = np.random.default_rng(7)
    huge = np.sort(rng.uniform(-3e38, 3e38, (90, 2, 3)).astype(np.float32), axis=1)
    same_run(huge, Config(leaves="adaptive", morton_bits=63), label="+-3e38")
    zeros = rng.integers(-1, 2, (90, 2, 3)).astype(np.float32) * np.float32(0.0)  # -0.0 and +0.0
    zeros[:, 1] += rng.integers(0, 2, (90, 3)).astype(np.float32)
    same_run(zeros, Config(leaves="adaptive"), label="signed zeros")


def test_fast_mode_records_nothing_and_reports_progress(monkeypatch):
    seen = []
    fast = build(scene("builtin:room"), Config(leaves="adaptive"), impl="gl", progress=seen.append)
    debug = cached_build("builtin:room", "gl", 14, "robust", "adaptive")
    assert fast.trace is None and debug.trace is not None
    assert fast.digest == debug.digest and fast.iterations == debug.iterations
    assert seen == sorted(seen, reverse=True) and seen[-1] == 1
    assert len(seen) == -(-fast.iterations // iterations.READBACK_EVERY), "one count read per round"


@pytest.mark.parametrize("every", [1, 3, 100])
def test_readback_rounds_do_not_change_the_tree(monkeypatch, every):
    monkeypatch.setattr(iterations, "READBACK_EVERY", every)
    result = build(scene("builtin:city"), Config(leaves="adaptive"), impl="gl")
    assert result.digest == cached_build("builtin:city", "sequential", 14, "robust", "adaptive", False).digest


def spread_along(axes, n=150, seed=11):
    """Boxes whose centroids spread only along `axes` (the other axes are flat)."""
    rng = np.random.default_rng(seed)
    c = np.full((n, 3), 0.25, np.float32)
    c[:, list(axes)] = rng.random((n, len(axes)), dtype=np.float32)
    e = rng.random((n, 3), dtype=np.float32) * np.float32(0.01)
    return np.stack([c - e, c + e], axis=1)


@pytest.mark.parametrize("bits", [30, 63])
@pytest.mark.parametrize("axes", [(0, 1, 2), (0, 2), (1,), ()])
def test_morton_codes_without_flat_axes(axes, bits):
    """morton_axes="nonflat": k = bits / m for m spreading axes, so one axis and 63-bit codes
    quantise to 63-bit cells."""
    same_run(spread_along(axes), Config(morton_axes="nonflat", morton_bits=bits, leaves="adaptive"),
             label=f"nonflat axes={axes} bits={bits}")


@pytest.mark.parametrize("bits", [30, 63])
@pytest.mark.parametrize("spec", ["builtin:teaching", "builtin:room", "shared:teapot"])
def test_extended_morton_codes(spec, bits):
    config = Config(morton_extended=True, morton_bits=bits, leaves="adaptive")
    against = "sequential" if spec == "builtin:teaching" else "vectorized"
    same_run(scene(spec).primitives, config, against=against, label=f"{spec} extended {bits}")


@pytest.mark.parametrize("spec", ["builtin:city", "shared:teapot"])
def test_every_option_together(spec):
    config = Config(radius=20, radius_schedule="grow", morton_axes="nonflat", morton_bits=63, leaves="4")
    same_run(scene(spec).primitives, config, against="vectorized", label=f"{spec} {config}")
    config = Config(radius=20, radius_schedule="grow", morton_extended=True, ties="paper", leaves="adaptive")
    same_run(scene(spec).primitives, config, against="vectorized", label=f"{spec} {config}")


@pytest.mark.parametrize("schedule_radius, ties, leaves", [(14, "robust", "adaptive"), (25, "paper", "4")])
def test_growing_radius_schedule(schedule_radius, ties, leaves):
    config = Config(radius=schedule_radius, ties=ties, leaves=leaves, radius_schedule="grow")
    same_run(scene("builtin:room").primitives, config, against="vectorized", label=str(config))
    same_run(scene("builtin:teaching").primitives, config, label=str(config))


def test_empty_input_is_refused():
    from ploc.gpu.gl.build import build_gl

    with pytest.raises(SceneError, match="at least one primitive"):
        build_gl(np.zeros((0, 2, 3), np.float32), Config())
