"""The native backend (gpu/cuda compiled with Thrust's OpenMP system): what the shared equivalence
tests do not cover. Its tuning policy changes no bit; bad input is rejected with the reference's
messages; the debug mode records and the fast mode does not; progress and errors reach Python;
the C++ API works without Python (the example program) and gives the reference's tree.

The reference here is the vectorized execution, itself proven bit-identical to the sequential
specification by tests/test_equivalence.py (and much faster on the larger scenes).
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference import build
from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec import config as spec_config
from ploc.reference.spec import steps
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


def cxx(native, **fields):
    """The C++ Config of Config(**fields), for calls straight into the module."""
    return native.cxx_config(native.native_module(), Config(**fields))


def test_fast_mode_records_nothing(native):
    boxes = scene("builtin:room").boxes
    module = native.native_module()
    fast = module.build(boxes, cxx(native, leaves="adaptive"))
    debug = module.build(boxes, cxx(native, leaves="adaptive"), record=True)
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
        native.native_module().build(boxes, cxx(native))
    config = cxx(native)
    config.radius = 0
    with pytest.raises(ValueError, match="radius must be an integer >= 1"):
        native.native_module().build(np.array(scene("builtin:room").boxes), config)


def test_negative_zero_is_canonical(native):
    boxes = np.array(scene("builtin:room").boxes)
    boxes[boxes == 0] = np.float32(-0.0)
    assert np.signbit(boxes[boxes == 0]).all() and (boxes == 0).any()
    assert native.build_native(boxes, Config()).bvh.digest() == build(boxes, Config(), impl="vectorized").digest


def test_triangles_are_accepted(native):
    tris = scene("shared:teapot").primitives
    assert native.build_native(tris, Config()).bvh.digest() == cached_build("shared:teapot", "vectorized", 14,
                                                                            "robust", "1").digest


@pytest.mark.parametrize("crowded", [False, True], ids=["buckets", "one-crowded-bucket"])
def test_sort_of_many_codes_is_the_stable_order(native, crowded):
    """From 640k codes the native sort splits the pairs by their top digit and sorts each bucket in
    cache (device/radix_sort.h msd_sort_30), or runs three LSD passes over the whole array when one
    bucket would hold too many (here all but one box in a corner of the frame): either way the
    leaf order is the reference's stable sort of the reference's codes."""
    from ploc.reference.spec import vectorized
    from ploc.reference.spec.geometry import frame_exponent, frame_scale

    rng = np.random.default_rng(25)
    lo = rng.random((350_001, 3), dtype=np.float32)
    lo = np.concatenate([lo, lo[::-1]])  # every code twice, far apart: the order of equal codes is the index order
    if crowded:
        lo[1:] *= np.float32(1e-3)
    boxes = np.stack([lo, lo + np.float32(1e-4)], axis=1)
    s = frame_scale(frame_exponent(boxes))
    _, codes = vectorized.morton_codes(boxes[:, 0] * s, boxes[:, 1] * s, Config())
    output = native.build_native(boxes, Config())
    np.testing.assert_array_equal(output.bvh.prims, vectorized.sort(codes))


@pytest.mark.parametrize("n", [1, 2, 3, 1000, 70_001])
def test_binary_ranges_from_the_build_are_the_binary_layout(native, n):
    """Policy.binary_ranges: the build writes first/count of the binary layout into a spent
    cluster array (build.inl binary_ranges), and the wrapper takes them for a new N; both are the
    reference's binary_bvh, and without the flag the build returns none."""
    from ploc.reference.spec.result import binary_bvh

    module = native.native_module()
    lo = np.random.default_rng(n).random((n, 3), dtype=np.float32)
    boxes = np.stack([lo, lo + np.float32(0.01)], axis=1)
    outputs = {}
    for asked in (True, False):
        policy = native.cxx_policy(module, binary_ranges=asked)
        outputs[asked] = module.build(boxes, native.cxx_config(module, Config()), policy, record=False, progress=None)
    out = outputs[True]
    reference = binary_bvh(out["binary_lo"], out["binary_hi"], out["binary_left"], out["binary_right"], out["order"])
    assert out["binary_ranges"].shape == (2, 2 * n - 1)
    np.testing.assert_array_equal(out["binary_ranges"][0], reference.first)
    np.testing.assert_array_equal(out["binary_ranges"][1], reference.count)
    assert "binary_ranges" not in outputs[False]
    native._leaf_ranges_cache.clear()
    bvh = native.build_native(boxes, Config()).bvh
    np.testing.assert_array_equal(bvh.first, reference.first)
    np.testing.assert_array_equal(bvh.count, reference.count)
    assert not bvh.first.flags.writeable and not bvh.count.flags.writeable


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
    config = cxx(native, morton_extended=True)
    config.morton_axes = "nonflat"
    with pytest.raises(ValueError, match="does not combine with morton_extended"):
        module.build(boxes, config)
    with pytest.raises(ValueError, match="morton_axes must be one of all, nonflat, got 'some'"):
        config.morton_axes = "some"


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


def test_cxx_example_refuses_too_many_primitives(native):
    """The primitive-count guard is the real limit (2^30 - 1: node ids are int32, box rows are
    indexed in 64 bits) and refuses before reading a box: the example hands it one box of storage
    for 2^30 and 2^31 primitives, and a crash or an acceptance fails here."""
    assert native.native_module().MAX_PRIMITIVES == 2**30 - 1
    run = subprocess.run([str(native.MODULE_DIR / "ploc_example"), "--limits"], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr
    assert f"{2**30} refused: too many primitives: {2**30} > {2**30 - 1}" in run.stdout
    assert "0 refused: no primitives" in run.stdout


def test_cxx_example_digests_mode(native, tmp_path):
    """--digests (the device check's smoke run) prints the same tree as the single-build mode."""
    path = tmp_path / "room.npy"
    np.save(path, scene("builtin:room").primitives)
    program = str(native.MODULE_DIR / "ploc_example")
    run = subprocess.run([program, "--digests", "--radii=1,8", str(path)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.split("\n")[:-1]
    assert [line.split()[:4] for line in lines] == [["room", r, t, leaves] for r in ("1", "8")
                                                   for t in ("robust", "paper") for leaves in ("1", "adaptive")]
    expected = cached_build("builtin:room", "vectorized", 8, "paper", "adaptive").bvh
    assert lines[-1].split()[4:] == [str(expected.node_count), fnv1a(expected)]


def test_config_is_one_schema(native):
    """ploc::Config has exactly the dataclass's fields, spelled as Python spells them, and every
    value converts both ways; the warm-up of "grow" is Python's GROW_WARMUP."""
    module = native.native_module()
    names = [f.name for f in dataclasses.fields(Config)]
    assert list(module.Config.FIELDS) == names
    assert module.GROW_WARMUP == spec_config.GROW_WARMUP
    for config in (Config(), Config(radius=3, ties="paper", leaves="adaptive", morton_bits=63, c_t=1.5, c_i=0.25,
                                    radius_schedule="grow", morton_extended=True),
                   Config(leaves="7", morton_axes="nonflat")):
        converted = native.cxx_config(module, config)
        assert {name: getattr(converted, name) for name in names} == config.to_json()
    for field, values in (("ties", spec_config.TIE_RULES), ("radius_schedule", spec_config.RADIUS_SCHEDULES),
                          ("morton_axes", spec_config.MORTON_AXES)):
        for value in values:
            converted = module.Config()
            setattr(converted, field, value)
            assert getattr(converted, field) == value
        with pytest.raises(ValueError, match=f"{field} must be one of {', '.join(values)}, got 'other'"):
            setattr(module.Config(), field, "other")
    with pytest.raises(ValueError, match="leaves must be 1, 'adaptive' or a maximum leaf size >= 1"):
        module.Config().leaves = "0"


def test_config_field_missing_in_cxx_fails_by_name(native):
    """A field added to the Python Config alone stops every native build, naming the field."""
    extended = dataclasses.make_dataclass("Extended", [("new_option", int, 0)], bases=(Config,), frozen=True)
    with pytest.raises(TypeError, match=r"only in Python: \['new_option'\], only in C\+\+: \[\]"):
        native.cxx_config(native.native_module(), extended())


def test_timers_are_keyed_by_the_step_vocabulary(native):
    """Per-step times come keyed by ploc.reference.spec.steps: each step of the C++ pipeline, the
    fused merge pass as "mutual_merges+compaction", and no key folding three steps."""
    for leaves in ("1", "adaptive"):
        timings = native.build_native(scene("shared:teapot").boxes, Config(leaves=leaves)).extra["timings_ms"]
        for key in timings:
            steps.check_pass_name(key)
        assert list(timings) == ["boxes", "morton_codes", "sort", "nearest_neighbours",
                                 steps.fused("mutual_merges", "compaction"), "collapse", steps.TOTAL]
        assert timings["nearest_neighbours"] > 0 and timings["mutual_merges+compaction"] > 0
        assert (timings["collapse"] > 0) == (leaves != "1")
        assert sum(v for k, v in timings.items() if k != steps.TOTAL) <= timings[steps.TOTAL]


def test_sync_check_switch(native, monkeypatch):
    """The debug switch (Policy::sync_check, or PLOC_CUDA_SYNC_CHECK=1) changes no bit; a value
    other than 0 or 1 is refused, so a typo cannot silently build without the checks."""
    boxes, expected = scene("builtin:city").boxes, cached_build("builtin:city", "vectorized", 14, "robust", "1").digest
    assert native.build_native(boxes, Config(), sync_check=True).bvh.digest() == expected
    monkeypatch.setenv("PLOC_CUDA_SYNC_CHECK", "1")
    assert native.build_native(boxes, Config()).bvh.digest() == expected
    monkeypatch.setenv("PLOC_CUDA_SYNC_CHECK", "yes")
    with pytest.raises(ValueError, match="PLOC_CUDA_SYNC_CHECK must be 0 or 1, got 'yes'"):
        native.build_native(boxes, Config())


def exported_symbols(path: Path) -> set[str]:
    run = subprocess.run(["nm", "-D", "--defined-only", "-C", str(path)], capture_output=True, text=True, check=True)
    return {line.split(" ", 2)[2] for line in run.stdout.splitlines() if line.count(" ") >= 2}


def test_backends_export_no_cxx_symbol_of_their_own(native):
    """_ploc_native and _ploc_cuda export PyInit_ and none of ploc's symbols (whose layouts differ
    between the backends), and each backend's code lives in its own inline namespace, so even a
    program linking both static libraries has no symbol twice."""
    assert shutil.which("nm"), "binutils' nm is needed to read the modules' symbol tables"
    modules = {name: next(native.MODULE_DIR.glob(f"{name}.*.so"), None) for name in ("_ploc_native", "_ploc_cuda")}
    assert all(modules.values()), f"modules missing in {native.MODULE_DIR}: {modules}"
    exported = {name: exported_symbols(path) for name, path in modules.items()}
    for name, symbols in exported.items():
        assert f"PyInit_{name}" in symbols
        assert not [s for s in symbols if "ploc::" in s], f"{name} exports ploc symbols"
    common = exported["_ploc_native"] & exported["_ploc_cuda"]
    assert not [s for s in common if "ploc" in s or "thrust" in s or "cub::" in s], common
    for library, namespace in (("libploc_native.a", "ploc::native::"), ("libploc_cuda.a", "ploc::cuda::")):
        run = subprocess.run(["nm", "-C", "--defined-only", str(native.MODULE_DIR.parent / library)],
                             capture_output=True, text=True, check=True)
        assert f"{namespace}build_full(" in run.stdout, f"{library}: build_full is not in {namespace}"


def test_cmake_builds_the_cxx_library_without_python(native, tmp_path):
    """No Python headers and no nanobind: CMake still configures the libraries and the examples
    (and says so), only the modules are left out; the CUDA architectures come from PLOC_CUDA_ARCHS
    (90: sm_90 machine code alone). Configure only: the compile is `make test`'s."""
    cache = native.MODULE_DIR.parent / "CMakeCache.txt"
    values = dict(line.split("=", 1) for line in cache.read_text().splitlines()
                  if "=" in line and not line.startswith(("#", "//")))
    value = {key.split(":")[0]: v for key, v in values.items()}
    args = ["cmake", "-S", str(Path(native.__file__).parent), "-B", str(tmp_path), "-G", "Ninja",
            "-DCMAKE_DISABLE_FIND_PACKAGE_Python=ON", f"-DPLOC_CCCL_INCLUDE={value['PLOC_CCCL_INCLUDE']}"]
    if value.get("PLOC_CUDA") == "ON":
        args += ["-DPLOC_CUDA=ON", f"-DCMAKE_CUDA_COMPILER={value['CMAKE_CUDA_COMPILER']}",
                 f"-DCMAKE_CUDA_FLAGS={value['CMAKE_CUDA_FLAGS']}", "-DPLOC_CUDA_ARCHS=90"]
    run = subprocess.run(args, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "no Python headers or no nanobind: building the C++ libraries and examples only" in run.stdout
    targets = subprocess.run(["ninja", "-C", str(tmp_path), "-t", "targets", "all"], capture_output=True, text=True,
                             check=True).stdout
    assert "modules/ploc_example:" in targets and "modules/_ploc_" not in targets
    if value.get("PLOC_CUDA") == "ON":
        assert "ploc: CUDA architectures 90-real" in run.stdout
        assert "modules/ploc_example_cuda:" in targets
        flags = (tmp_path / "build.ninja").read_text()
        assert "code=[sm_90]" in flags and "code=[compute_90]" not in flags and "sm_80" not in flags
        default = (native.MODULE_DIR.parent / "build.ninja").read_text()
        assert all(f"code=[{code}]" in default for code in ("sm_80", "sm_90", "compute_90")), \
            "the default keeps sm_80, sm_90 and compute_90 PTX"


def test_the_block_cache_can_be_turned_off():
    """$PLOC_NATIVE_CACHE_BYTES=0 (read once per process) frees every block at once: the trees are
    the same, only rebuilds fault their memory in again (context.h, BlockCache)."""
    import os
    import subprocess
    import sys

    code = ("from ploc.reference import build, load_scene, Config; s = load_scene('builtin:city');"
            "print(*(build(s, Config(leaves='adaptive'), impl='native').digest for _ in range(3)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PLOC_NATIVE_CACHE_BYTES": "0"})
    assert out.returncode == 0, out.stderr
    from ploc.reference import Config, build, load_scene

    expected = build(load_scene("builtin:city"), Config(leaves="adaptive"), impl="vectorized").digest
    assert out.stdout.split() == [expected] * 3
