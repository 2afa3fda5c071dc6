"""The CUDA backend (gpu/cuda compiled by nvcc). Without a GPU only the first test runs: the module
was compiled and linked by `make test`, and the probe says why it cannot run. The rest are marked
`gpu` (strict mode lets them skip) and run on a GPU machine through gpu/cuda/device_check.sh: the
GPU fast paths (shared-memory window, atomicMin keys, the device-side loop, CUB sort) against the
native backend and the reference, traces included.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference import build
from ploc.reference.spec import steps
from ploc.reference.spec.compare import compare_traces
from tests.conftest import cached_build, require_execution, scene


def test_device_check_parses_and_covers_the_edges():
    """The device check runs only on a GPU machine (or as its CPU dry run): here its scripts must
    parse, and its trace cases must cover the block and tile edges with every option."""
    folder = Path(__file__).resolve().parents[1] / "gpu"
    for script in ("cuda/device_check.sh", "cuda/device_prepare.sh", "gl/device_check.sh", "gl/device_prepare.sh",
                   "gl/device_env.sh"):
        run = subprocess.run(["bash", "-n", str(folder / script)], capture_output=True, text=True)
        assert run.returncode == 0, f"{script}: {run.stderr}"
    from ploc.gpu.cuda import device_traces

    cases = list(device_traces.cases())
    sizes = {len(boxes) for _, boxes, _ in cases}
    assert set(device_traces.EDGE_SIZES) <= sizes
    options = {(c.morton_bits, c.morton_extended, c.morton_axes, c.radius_schedule, c.leaves, c.ties) for *_, c in cases}
    assert {63} <= {o[0] for o in options} and {True, False} == {o[1] for o in options}
    assert {"all", "nonflat"} == {o[2] for o in options} and {"fixed", "grow"} == {o[3] for o in options}
    assert {"1", "adaptive", "4"} <= {o[4] for o in options} and {"robust", "paper"} == {o[5] for o in options}
    assert 800 in {c.radius for *_, c in cases}, "the direct kernel's radius"
    from ploc.reference.spec.schema.config import FIELDS

    untried = [f.name for f in FIELDS if all(getattr(c, f.name) == f.default for *_, c in cases)]
    assert not untried, f"Config fields no device trace case sets off their default: {untried}"


def test_device_check_results_fit_what_the_device_tool_brings_back():
    """The device tool returns at most 8 files from $OUT: every result the script writes must be
    one of at most 8 names, the gl step's included (its report joins bench.json and summary.txt)."""
    script = (Path(__file__).resolve().parents[1] / "gpu" / "cuda" / "device_check.sh").read_text()
    results = set(re.findall(r'\$RESULTS/([A-Za-z0-9_.-]+)', script))
    assert "summary.txt" in results and "bench.json" in results
    assert len(results) <= 8, sorted(results)
    steps = re.search(r'PLOC_DEVICE_STEPS:-([a-z,]+)\}', script).group(1).split(",")
    assert steps[-1] == "gl", "the gl step runs last, in what is left of the budget"


def test_gl_device_check_takes_its_options():
    from ploc.reference.cli.programs import gl_device_check

    with pytest.raises(SystemExit) as exit_:
        gl_device_check.main(["--help"])
    assert exit_.value.code == 0


def test_cuda_module_is_compiled_and_says_why_it_cannot_run():
    from ploc.gpu.cuda import native

    module = native._load("_ploc_cuda")  # ImportError here: the nvcc build did not happen
    assert module.backend == "cuda"
    reason = native.cuda_unavailable()
    has_device = module.unavailable_reason() == ""
    assert (reason is None) == has_device
    if not has_device:
        assert reason.startswith(("no CUDA device", "CUDA device of compute capability")), reason


@pytest.fixture(scope="module")
def cuda():
    require_execution("cuda")
    from ploc.gpu.cuda import native

    return native


@pytest.mark.gpu
@pytest.mark.parametrize("spec,radius,ties,leaves", [
    ("builtin:city", 14, "robust", "adaptive"), ("builtin:copies", 2, "paper", "1"),
    ("builtin:random", 100, "robust", "4"), ("shared:teapot", 25, "paper", "adaptive"),
    ("shared:bunny", 14, "robust", "adaptive"), ("shared:dragon_res2", 14, "robust", "1")])
def test_same_run_as_native(cuda, spec, radius, ties, leaves):
    expected = cached_build(spec, "native", radius, ties, leaves)
    actual = cached_build(spec, "cuda", radius, ties, leaves)
    assert compare_traces(expected.trace, actual.trace) is None
    assert actual.digest == expected.digest


@pytest.mark.gpu
def test_radius_schedule_grow(cuda):
    config = Config(leaves="adaptive", radius_schedule="grow")
    expected = build(scene("shared:bunny"), config, impl="native", record=True)
    actual = build(scene("shared:bunny"), config, impl="cuda", record=True)
    assert compare_traces(expected.trace, actual.trace) is None


@pytest.mark.gpu
def test_wide_radius_uses_the_direct_kernel(cuda):
    """r = 800: the window (B + 2r boxes) exceeds 48 KiB of shared memory, so the direct kernel runs."""
    expected = cached_build("shared:teapot", "native", 800, "robust", "1")
    actual = cached_build("shared:teapot", "cuda", 800, "robust", "1")
    assert compare_traces(expected.trace, actual.trace) is None


@pytest.mark.gpu
def test_fast_mode_matches_debug_mode_on_a_million(cuda):
    """The fast mode syncs with the host only every few iterations: same tree as native."""
    base = scene("shared:dragon_res2").primitives
    tiles = [base + np.float32(k * 2.0) * np.array([1, 0, 0], np.float32) for k in range(5)]
    triangles = np.concatenate(tiles)
    boxes = np.stack([triangles.min(1), triangles.max(1)], 1)
    for leaves in ("1", "adaptive"):
        config = Config(leaves=leaves)
        assert cuda.build_cuda(boxes, config).bvh.digest() == cuda.build_native(boxes, config).bvh.digest()


@pytest.mark.gpu
def test_tiny_scenes(cuda):
    for n in (1, 2, 3):
        boxes = np.stack([np.arange(n * 3, dtype=np.float32).reshape(n, 3)] * 2, axis=1)
        for leaves in ("1", "adaptive"):
            assert build(boxes, Config(leaves=leaves), impl="cuda").digest == \
                build(boxes, Config(leaves=leaves), impl="native").digest


@pytest.mark.gpu
def test_rays_same_as_native(cuda):
    from ploc.reference.tools.metrics.rays import ray_set

    triangles = scene("shared:bunny").primitives
    bvh = cached_build("shared:bunny", "native", 14, "robust", "adaptive", record=False).bvh
    origins, directions = ray_set(triangles, "quick")
    a = cuda.trace_rays(bvh, triangles, origins, directions, backend="native")
    b = cuda.trace_rays(bvh, triangles, origins, directions, backend="cuda")
    for key in a:
        assert np.array_equal(a[key], b[key]), key


@pytest.mark.gpu
@pytest.mark.parametrize("fraction", [0.0, 0.3, 0.7, 0.99])
def test_out_of_memory_is_a_memory_error(cuda, fraction):
    """An allocation the device cannot satisfy fails with MemoryError naming it, at any stage; all
    memory is returned and the next build works (tests/test_native.py drives the same path)."""
    boxes = scene("shared:teapot").boxes
    peak = cuda.build_cuda(boxes, Config(leaves="adaptive")).extra["peak_device_bytes"]
    limit = max(1, int(peak * fraction))
    with pytest.raises(MemoryError, match="out of device memory allocating"):
        cuda.build_cuda(boxes, Config(leaves="adaptive"), memory_limit=limit)
    assert cuda.cuda_module().working_memory_bytes() == 0
    again = cuda.build_cuda(boxes, Config(leaves="adaptive"))
    assert again.bvh.digest() == cached_build("shared:teapot", "native", 14, "robust", "adaptive").digest


@pytest.mark.gpu
def test_sync_check_and_step_timers(cuda):
    """The debug switch (a check and a wait after every launch, config.h) changes no bit, and the
    CUDA timers are keyed by the step vocabulary, device events inside the loop included."""
    boxes = scene("shared:bunny").boxes
    expected = cached_build("shared:bunny", "native", 14, "robust", "adaptive", record=False).digest
    for sync_check in (False, True):
        output = cuda.build_cuda(boxes, Config(leaves="adaptive"), sync_check=sync_check)
        assert output.bvh.digest() == expected
        timings = output.extra["timings_ms"]
        for key in timings:
            steps.check_pass_name(key)
        assert timings["nearest_neighbours"] > 0 and timings["mutual_merges+compaction"] > 0
