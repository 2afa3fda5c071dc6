"""The native backend (gpu/cuda compiled with Thrust's OpenMP system): what the shared equivalence
tests do not cover. Its tuning policy changes no bit; bad input is rejected with the reference's
messages; the debug mode records and the fast mode does not; progress and errors reach Python;
the C++ API works without Python (the example program) and gives the reference's tree.

The reference here is the vectorized execution, itself proven bit-identical to the sequential
specification by tests/test_equivalence.py (and much faster on the larger scenes).
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference import build
from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec.errors import ConfigError, SceneError
from ploc.reference.tools.scenes import check_primitives
from ploc.reference.spec.trace import TraceRecorder
from tests.conftest import cached_build, require_execution, scene
from tests.helpers import assert_same_run

pytestmark = pytest.mark.xdist_group("native")


@pytest.fixture(scope="module")
def native():
    require_execution("native")
    from ploc.gpu.cuda import native as module

    return module


def native_trace(native, spec, config, **policy):
    recorder = TraceRecorder()
    output = native.build_native(scene(spec).boxes, config, recorder, **policy)
    return output, recorder.finish("native", config, output.bvh)


POLICIES = [dict(window_search=False), dict(search_tile=1), dict(search_tile=7), dict(search_tile=64),
            dict(search_tile=4096)]
CASES = [("builtin:city", 14, "robust", "adaptive"), ("builtin:copies", 3, "paper", "4"),
         ("builtin:random", 100, "robust", "1"), ("shared:teapot", 25, "paper", "adaptive")]


@pytest.mark.parametrize("policy", POLICIES, ids=lambda p: ",".join(f"{k}={v}" for k, v in p.items()))
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-r{c[1]}-{c[2]}-{c[3]}")
def test_policy_changes_no_bit(native, case, policy):
    """Tile size and search schedule (window or direct, the CUDA fallback) are speed only."""
    spec, radius, ties, leaves = case
    expected = cached_build(spec, "vectorized", radius, ties, leaves)
    output, trace = native_trace(native, spec, Config(radius=radius, ties=ties, leaves=leaves), **policy)
    divergence = compare_traces(expected.trace, trace)
    assert divergence is None, f"{case} {policy}: {divergence}"
    assert output.bvh.digest() == expected.digest


@pytest.mark.parametrize("spec,leaves", [("shared:bunny", "adaptive"), ("shared:bunny", "1")])
def test_large_scene_same_run(native, spec, leaves):
    """69k triangles: 42 iterations, tiles and merge tiles of every size, the whole trace."""
    expected = cached_build(spec, "vectorized", 14, "robust", leaves)
    output, trace = native_trace(native, spec, Config(leaves=leaves))
    assert compare_traces(expected.trace, trace) is None
    assert output.bvh.digest() == expected.digest
    assert output.iterations == expected.iterations


def test_fast_mode_records_nothing(native):
    boxes = scene("builtin:room").boxes
    module = native.native_module()
    fast = module.build(boxes, 14, "robust", 0, 30, 3.0, 2.0)
    debug = module.build(boxes, 14, "robust", 0, 30, 3.0, 2.0, record=True)
    assert "trace" not in fast and "trace" in debug
    assert np.array_equal(fast["prims"], debug["prims"]) and np.array_equal(fast["lo"], debug["lo"])


def test_progress_reports_each_iteration(native):
    counts = {}
    for impl in ("sequential", "native"):
        seen = []
        build(scene("builtin:city"), Config(), impl=impl, progress=seen.append)
        counts[impl] = seen
    assert counts["native"] == counts["sequential"] and counts["native"][-1] == 1


def test_exception_from_progress_aborts_cleanly(native):
    def stop(clusters):
        raise KeyboardInterrupt(f"stop at {clusters}")

    with pytest.raises(KeyboardInterrupt, match="stop at"):
        native.build_native(scene("builtin:city").boxes, Config(), None, stop)
    again = native.build_native(scene("builtin:city").boxes, Config())
    assert again.bvh.digest() == cached_build("builtin:city", "vectorized", 14, "robust", "1").digest


@pytest.mark.parametrize("fraction", [0.0, 0.3, 0.7, 0.99])
def test_out_of_memory_fails_cleanly(native, fraction):
    """An exhausted allocator (the policy's cap, which fails as the device would) raises MemoryError
    naming the allocation, whatever stage it hits; every buffer is freed and the next build works."""
    boxes = scene("shared:teapot").boxes
    peak = native.build_native(boxes, Config(leaves="adaptive")).extra["peak_device_bytes"]
    limit = max(1, int(peak * fraction))
    with pytest.raises(MemoryError, match="out of device memory allocating .* for "):
        native.build_native(boxes, Config(leaves="adaptive"), memory_limit=limit)
    assert native.native_module().working_memory_bytes() == 0
    again = native.build_native(boxes, Config(leaves="adaptive"))
    assert again.bvh.digest() == cached_build("shared:teapot", "vectorized", 14, "robust", "adaptive").digest


BAD_INPUTS = {
    "nan": lambda b: b.__setitem__((3, 1, 2), np.nan),
    "inf": lambda b: b.__setitem__((5, 0, 0), np.inf),
    "lo above hi": lambda b: b.__setitem__((2, 0, 1), b[2, 1, 1] + 1),
}


@pytest.mark.parametrize("what", BAD_INPUTS)
def test_bad_input_has_the_reference_message(native, what):
    boxes = np.array(scene("builtin:room").boxes)
    BAD_INPUTS[what](boxes)
    with pytest.raises(SceneError) as expected:
        check_primitives(boxes, "input array")
    with pytest.raises(SceneError) as actual:
        native.build_native(boxes, Config())
    assert str(actual.value) == str(expected.value)


@pytest.mark.parametrize("array", [np.zeros((0, 2, 3), np.float32), np.zeros((4, 3), np.float32),
                                   np.zeros((4, 2, 3), np.float64)], ids=["empty", "2d", "float64"])
def test_bad_layout_has_the_reference_message(native, array):
    with pytest.raises(SceneError) as expected:
        check_primitives(array, "input array")
    with pytest.raises(SceneError) as actual:
        native.build_native(array, Config())
    assert str(actual.value) == str(expected.value)


def test_cxx_checks_its_own_input(native):
    """The C++ API rejects bad boxes itself (for callers without the Python wrapper)."""
    boxes = np.array(scene("builtin:room").boxes)
    boxes[7, 1, 0] = np.nan
    with pytest.raises(ValueError, match="primitive 7, hi, x is nan"):
        native.native_module().build(boxes, 14, "robust", 1, 30, 3.0, 2.0)
    with pytest.raises(ValueError, match="radius must be an integer >= 1"):
        native.native_module().build(np.array(scene("builtin:room").boxes), 0, "robust", 1, 30, 3.0, 2.0)


def test_negative_zero_is_canonical(native):
    boxes = np.array(scene("builtin:room").boxes)
    boxes[boxes == 0] = np.float32(-0.0)
    assert np.signbit(boxes[boxes == 0]).all() and (boxes == 0).any()
    assert native.build_native(boxes, Config()).bvh.digest() == build(boxes, Config(), impl="vectorized").digest


def test_triangles_are_accepted(native):
    tris = scene("shared:teapot").primitives
    assert native.build_native(tris, Config()).bvh.digest() == cached_build("shared:teapot", "vectorized", 14,
                                                                            "robust", "1").digest


def flat_scene(flat_axes: tuple, n: int = 300) -> np.ndarray:
    """Random small boxes whose centroids do not spread along `flat_axes`.

    Along a flat axis the boxes still have sizes (0.75 -+ m/1024, exact in float32, so every
    centroid is exactly 0.75): extended codes see the sizes even where no centroid spreads."""
    rng = np.random.default_rng(len(flat_axes) * 7 + sum(flat_axes) + 1)
    lo = rng.uniform(-1.0, 3.0, (n, 3)).astype(np.float32)
    hi = lo + rng.uniform(0.0, 0.2, (n, 3)).astype(np.float32)
    for a in flat_axes:
        half = rng.integers(0, 64, n).astype(np.float32) / np.float32(1024)
        lo[:, a], hi[:, a] = np.float32(0.75) - half, np.float32(0.75) + half
    return np.stack([lo, hi], axis=1)


MORTON_OPTIONS = [dict(morton_extended=True), dict(morton_extended=True, morton_bits=63),
                  dict(morton_axes="nonflat"), dict(morton_axes="nonflat", morton_bits=63)]
FLAT_AXES = [(), (1,), (0, 2), (0, 1, 2)]


@pytest.mark.parametrize("flat_axes", FLAT_AXES, ids=lambda axes: f"flat{''.join('xyz'[a] for a in axes) or '-none'}")
@pytest.mark.parametrize("options", MORTON_OPTIONS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()))
def test_morton_options_same_run(native, options, flat_axes):
    """Extended codes and flat axes left out: native gives the sequential reference's whole run."""
    boxes = flat_scene(flat_axes)
    config = Config(radius=6, leaves="adaptive", **options)
    expected = build(boxes, config, impl="sequential", record=True)
    actual = build(boxes, config, impl="native", record=True)
    assert_same_run(expected, actual, f"{options} flat {flat_axes}")
    centroids = expected.trace.arrays["morton/frame_hi"] - expected.trace.arrays["morton/frame_lo"]
    assert [a for a in range(3) if centroids[a] == 0] == list(flat_axes), "the scene's flat axes are not flat"
    plain = build(boxes, Config(radius=6, leaves="adaptive", morton_bits=config.morton_bits), impl="native",
                  record=True)
    codes, plain_codes = actual.trace.arrays["morton/codes"], plain.trace.arrays["morton/codes"]
    if config.morton_extended or len(flat_axes) in (1, 2):  # otherwise the option changes no code
        assert not np.array_equal(codes, plain_codes), f"{options} changed no code"
    else:
        assert np.array_equal(codes, plain_codes)
    if config.morton_axes == "nonflat" and len(flat_axes) in (1, 2) and config.morton_bits == 63:
        # k = 31 or 63 bits per axis: cells past 2^24, and the top cell clamped on integers
        k = 63 // (3 - len(flat_axes))
        assert int(codes.max()) >> (k - 1) != 0 and int(codes.max()) < 1 << (k * (3 - len(flat_axes)))


@pytest.mark.parametrize("spec,ties,leaves", [("builtin:city", "robust", "adaptive"), ("builtin:nut", "paper", "1"),
                                             ("shared:teapot", "robust", "4"), ("builtin:room", "paper", "adaptive")])
@pytest.mark.parametrize("options", MORTON_OPTIONS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()))
def test_morton_options_on_scenes(native, options, spec, ties, leaves):
    """The same on the builtin and shared scenes, against the vectorized twin (faster there)."""
    config = Config(radius=10, ties=ties, leaves=leaves, **options)
    assert_same_run(build(scene(spec), config, impl="vectorized", record=True),
                    build(scene(spec), config, impl="native", record=True), f"{spec} {options}")


def test_cxx_checks_morton_options(native):
    """The C++ Config rejects what the reference's rejects, on its own."""
    module, boxes = native.native_module(), np.array(scene("builtin:room").boxes)
    with pytest.raises(ValueError, match="does not combine with morton_extended"):
        module.build(boxes, 14, "robust", 1, 30, 3.0, 2.0, morton_extended=True, morton_axes="nonflat")
    with pytest.raises(ValueError, match="morton_axes must be one of all, nonflat"):
        module.build(boxes, 14, "robust", 1, 30, 3.0, 2.0, morton_axes="some")


@pytest.mark.parametrize("spec,ties,leaves", [("builtin:city", "robust", "adaptive"), ("shared:teapot", "paper", "1"),
                                             ("shared:bunny", "robust", "4")])
def test_radius_schedule_grow(native, spec, ties, leaves):
    """radius_schedule="grow": radius 1 for the warm-up iterations, then growing to r."""
    config = Config(radius=14, ties=ties, leaves=leaves, radius_schedule="grow")
    expected = build(scene(spec), config, impl="vectorized", record=True)
    actual = build(scene(spec), config, impl="native", record=True)
    assert compare_traces(expected.trace, actual.trace) is None
    assert actual.digest == expected.digest
    assert actual.digest != cached_build(spec, "vectorized", 14, ties, leaves).digest, "the schedule changed nothing"


def fnv1a(bvh) -> str:
    h = 1469598103934665603
    for a in (bvh.lo, bvh.hi, bvh.left, bvh.right, bvh.first, bvh.count, bvh.prims):
        for byte in np.ascontiguousarray(a).tobytes():
            h = ((h ^ byte) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def test_cxx_example_program(native, tmp_path):
    """The C++ API without Python: the example builds the reference's tree from a .npy file."""
    program = native.MODULE_DIR / "ploc_example"
    assert program.exists(), f"{program} missing: gpu/cuda/build.mk builds it"
    grid = subprocess.run([str(program)], capture_output=True, text=True, timeout=60)
    assert grid.returncode == 0, grid.stderr
    path = tmp_path / "room.npy"
    np.save(path, scene("builtin:room").primitives)
    for radius, leaves, ties in ((14, "adaptive", "robust"), (3, "4", "paper"), (8, "1", "robust")):
        run = subprocess.run([str(program), str(path), str(radius), leaves, ties], capture_output=True, text=True,
                             timeout=60)
        assert run.returncode == 0, run.stderr
        report = dict(line.split(" ", 1) for line in run.stdout.strip().splitlines())
        expected = cached_build("builtin:room", "vectorized", radius, ties, leaves).bvh
        assert report["nodes"] == str(expected.node_count)
        assert report["fnv1a"] == fnv1a(expected), f"r={radius} leaves={leaves} ties={ties}"
