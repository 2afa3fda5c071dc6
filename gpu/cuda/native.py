"""Python face of the CCCL build: the `native` and `cuda` executions, and ray traversal.

The C++ pipeline (gpu/cuda/src, include/ploc) is compiled into two nanobind modules by
`make test` (gpu/cuda/build.mk): `_ploc_native` (Thrust on OpenMP, any CPU) and `_ploc_cuda`
(nvcc, needs an NVIDIA GPU at run time). This wrapper
- validates the input once per build: the C++ build's first pass checks every box before any
  other pass runs, and input it refuses goes through the spec's `Scene` for the reference's
  message naming the first bad primitive (or, for -0.0, the canonical copy to build); it hands
  the C++ build one `ploc::Config` converted field by
  field from the Python one (`cxx_config`: a field only one side has fails by name) and one
  `ploc::Policy` of speed-only knobs;
- returns `ploc.reference.spec.result.BuildOutput`, and in debug mode (`record` given) fills the
  `TraceRecorder` exactly as reference/spec/sequential.py does, from the arrays the C++ build kept;
  the fast mode records nothing and pays nothing for recording;
- exposes `trace_rays`, the closest-hit traversal of a canonical BVH in either backend.
"""

from __future__ import annotations

import dataclasses
import importlib.machinery
import importlib.util
import os
from pathlib import Path

import numpy as np

from ploc.reference.spec.bvh import Bvh
from ploc.reference.spec.config import Config
from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.morton import MortonFrame
from ploc.reference.spec.result import BuildOutput, binary_bvh
from ploc.reference.spec.scene import Scene
from ploc.reference.spec.trace import COLLAPSE_FIELDS

REPO_ROOT = Path(__file__).resolve().parents[2]
# Where the modules are looked for, in order: $PLOC_CUDA_MODULES; this package's folder (a wheel or
# `pip install .` puts _ploc_native there, built by scikit-build-core); the folder gpu/cuda/build.mk
# builds both backends into for `make test`.
PACKAGE_DIR = Path(__file__).resolve().parent
MODULE_DIR = Path(os.environ.get("PLOC_CUDA_MODULES", REPO_ROOT / "build" / "ploc-cuda" / "modules"))
MODULE_DIRS = ([Path(os.environ["PLOC_CUDA_MODULES"])] if "PLOC_CUDA_MODULES" in os.environ
               else [PACKAGE_DIR, MODULE_DIR])

_modules: dict[str, object] = {}

# libgomp's idle worker threads spin for a while after each parallel region before they sleep. On
# a machine shared with other work (CI, a renderer's other threads) that spinning takes the CPU
# the build's own threads need: a 2-core machine under load measured native builds 5-10x slower
# with the default spin. A short spin keeps the wake-up cheap; the user's own setting wins.
# (libgomp reads it once, when it is loaded, which is when _ploc_native is first imported.)
if "OMP_WAIT_POLICY" not in os.environ:
    os.environ.setdefault("GOMP_SPINCOUNT", "1000")


class ModuleMissing(ImportError):
    pass


def _load(name: str):
    if name in _modules:
        return _modules[name]
    suffixes = importlib.machinery.EXTENSION_SUFFIXES
    candidates = [folder / f"{name}{suffix}" for folder in MODULE_DIRS for suffix in suffixes]
    path = next((p for p in candidates if p.exists()), None)
    if path is None:
        raise ModuleMissing(f"{name} not found in {' or '.join(map(str, MODULE_DIRS))}")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    _modules[name] = module
    return module


def unavailable() -> str | None:
    """None when the native backend can run here, else why not (the registry's probe)."""
    try:
        _load("_ploc_native")
    except ImportError as error:
        return f"native module not built: run make test ({error})"
    return None


def cuda_unavailable() -> str | None:
    """None when the CUDA backend can run here; "no CUDA device: ..." on a machine without one."""
    try:
        module = _load("_ploc_cuda")
    except ImportError as error:
        return f"CUDA module not built: run make test ({error})"
    reason = module.unavailable_reason()
    return reason or None


def native_module():
    return _load("_ploc_native")


def cuda_module():
    reason = cuda_unavailable()
    if reason:
        raise ConfigError(f"execution cuda is not available here: {reason}")
    return _load("_ploc_cuda")


def cxx_config(module, config: Config):
    """The C++ `ploc::Config` (bound as `module.Config`) of a Python Config, field by field.

    The C++ class has the dataclass's fields under the same names, with Python's spellings of
    every value ("robust", "adaptive", "grow", "nonflat"; config.h parses them), so each field is
    copied as it is. A field only one side has fails here, by name, until both sides have it."""
    names = [f.name for f in dataclasses.fields(config)]
    cxx_names = list(module.Config.FIELDS)
    if sorted(names) != sorted(cxx_names):
        raise TypeError(f"ploc::Config ({module.backend} backend) and ploc.reference.spec.config.Config differ: "
                        f"only in Python: {sorted(set(names) - set(cxx_names))}, "
                        f"only in C++: {sorted(set(cxx_names) - set(names))}")
    out = module.Config()
    for name in names:
        setattr(out, name, getattr(config, name))
    return out


def cxx_policy(module, **knobs):
    """The C++ `ploc::Policy` (speed only) with the given knobs (config.h documents each)."""
    policy = module.Policy()
    for name, value in knobs.items():
        setattr(policy, name, value)
    return policy


def _unchecked_boxes(primitives) -> np.ndarray | None:
    """(N, 2, 3) boxes for the C++ build straight from float32 C-contiguous boxes or triangles, left
    unchecked here: the build's own input pass checks every box (finite, lo <= hi, no -0.0) before
    anything else runs, so a valid scene is validated once per build. None for anything else
    (another dtype or layout), which goes through the spec's Scene."""
    a = primitives
    if not (isinstance(a, np.ndarray) and a.dtype == np.float32 and a.dtype.isnative and a.ndim == 3
            and a.shape[0] > 0 and a.shape[2] == 3 and a.flags.c_contiguous):
        return None
    if a.shape[1] == 2:
        return a
    if a.shape[1] == 3:  # triangles: min and max are exact, and NaN stays NaN for the check to find
        return np.stack([a.min(axis=1), a.max(axis=1)], axis=1)
    return None


def _scene_boxes(primitives) -> np.ndarray:
    """(N, 2, 3) float32 boxes of primitives the spec's Scene accepts (canonical: -0.0 is +0.0);
    SceneError, with the spec's message naming the first bad primitive, for the others."""
    return np.ascontiguousarray(Scene("input array", primitives).boxes)


_leaf_ranges_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _binary_bvh(out: dict) -> Bvh:
    """result.binary_bvh of the C++ arrays, with first/count of the binary layout (a function of N
    alone: -1/0 for the N-1 interior nodes, i/1 for leaf N-1+i) made once per N and shared
    read-only, instead of two fresh (2N-1)-arrays per build. The native build writes them for a
    new N (Policy.binary_ranges) into memory it has already mapped; otherwise they are made here."""
    n = len(out["order"])
    cached = _leaf_ranges_cache.get(n)  # read once: another thread may replace the entry meanwhile
    if cached is None:
        if "binary_ranges" in out:
            first, count = out["binary_ranges"]
        else:
            reference = binary_bvh(out["binary_lo"][:0], out["binary_hi"][:0], out["binary_left"][:0],
                                   out["binary_right"][:0], out["order"])
            first, count = reference.first, reference.count
        for a in (first, count):
            a.flags.writeable = False
        cached = (first, count)
        _leaf_ranges_cache.clear()  # one N at a time: a renderer rebuilds one scene
        _leaf_ranges_cache[n] = cached
    first, count = cached
    return Bvh(lo=out["binary_lo"], hi=out["binary_hi"], left=out["binary_left"], right=out["binary_right"],
               first=first, count=count, prims=out["order"])


def _run(module, primitives, config: Config, record, progress, **knobs) -> BuildOutput:
    if not isinstance(config, Config):
        raise ConfigError(f"config must be a ploc.reference.spec.config.Config, got {type(config).__name__}")
    cxx = cxx_config(module, config)
    policy = cxx_policy(module, **knobs)
    boxes = _unchecked_boxes(primitives)
    if hasattr(policy, "binary_ranges"):  # a module of an earlier commit (native_ab's BEFORE) has none
        policy.binary_ranges = boxes is not None and len(boxes) not in _leaf_ranges_cache
    try:
        if boxes is None:
            raise ValueError("not float32 C-contiguous (N, 2, 3) boxes or (N, 3, 3) triangles")
        out = module.build(boxes, cxx, policy, record=record is not None, progress=progress)
    except ValueError:
        # The C++ check (or the layout) refused the input: the spec's Scene names the first bad
        # primitive with the reference's message, or canonicalises what it accepts (-0.0) for
        # the build to run on. Boxes it returns unchanged were not the reason (e.g. a progress
        # callback raised): that error stands.
        canonical = _scene_boxes(primitives)
        if boxes is not None and np.array_equal(canonical.view(np.uint32), boxes.view(np.uint32)):
            raise
        out = module.build(canonical, cxx, policy, record=record is not None, progress=progress)
    binary = _binary_bvh(out)
    if config.collapses:
        bvh = Bvh(lo=out["lo"], hi=out["hi"], left=out["left"], right=out["right"], first=out["first"],
                  count=out["count"], prims=out["prims"])
    else:
        bvh = binary
    if record is not None:
        _fill_trace(record, out, binary, config)
    extra = {"timings_ms": out["timings_ms"], "peak_device_bytes": out["peak_device_bytes"]}
    return BuildOutput(bvh=bvh, binary=binary, iterations=out["iterations"], frame_exponent=out["frame_exponent"],
                       extra=extra)


def _fill_trace(record, out: dict, binary: Bvh, config: Config) -> None:
    """The recorder calls of sequential.build_sequential, in its order, from the C++ arrays."""
    t = out["trace"]
    frame = MortonFrame(lo=t["frame_lo"], hi=t["frame_hi"], scale=t["frame_scale"])
    record.morton(int(t["frame_exponent"]), frame, t["codes"], out["order"])
    offsets = t["offsets"]
    for k in range(len(offsets) - 1):
        a, b = int(offsets[k]), int(offsets[k + 1])
        record.iteration(t["clusters"][a:b], t["nn"][a:b], t["distance"][a:b], t["new_node"][a:b],
                         t["next_position"][a:b])
    record.nodes(binary.lo, binary.hi, binary.left, binary.right)
    if config.collapses:
        record.collapse(**{name: t[name] for name in COLLAPSE_FIELDS})


def build_native(boxes, config: Config, record=None, progress=None, *, search_tile: int = 1024,
                 window_search: bool = True, memory_limit: int = 0, sync_check: bool = False) -> BuildOutput:
    """The registered `native` execution: (N, 2, 3) boxes (or (N, 3, 3) triangles) -> BuildOutput.

    `search_tile` and `window_search` are the C++ Policy (speed only: no value changes a bit of
    the result, which the tests check); `memory_limit` (bytes, 0 = none) makes allocations past it
    fail as an exhausted device would (MemoryError), for testing that path; `sync_check` waits
    for and checks every device pass (CUDA's debug mode, also PLOC_CUDA_SYNC_CHECK=1; config.h).
    extra["timings_ms"] holds each step's milliseconds, keyed by ploc.reference.spec.steps."""
    return _run(native_module(), boxes, config, record, progress, search_tile=search_tile,
                window_search=window_search, memory_limit_bytes=memory_limit, sync_check=sync_check)


def build_cuda(boxes, config: Config, record=None, progress=None, *, search_tile: int = 1024,
               window_search: bool = True, memory_limit: int = 0, sync_check: bool = False) -> BuildOutput:
    """The registered `cuda` execution (needs an NVIDIA GPU); same contract as build_native."""
    return _run(cuda_module(), boxes, config, record, progress, search_tile=search_tile,
                window_search=window_search, memory_limit_bytes=memory_limit, sync_check=sync_check)


def trace_rays(bvh: Bvh, triangles, origins, directions, t_max: float = float("inf"), backend: str = "native") -> dict:
    """Closest hits of rays against a canonical BVH over `triangles` (the primitives it was built on).

    triangles (N, 3, 3), origins and directions (R, 3), float32. Returns t (R,) float32 (inf on a
    miss), prim (R,) int32 (-1 on a miss), node_visits (R,) int32 (nodes entered, the root
    included) and prim_tests (R,) int32 (triangles tested). The ray/triangle test is watertight
    (Woop, Benthin and Wald 2013); hits count for 0 <= t < t_max."""
    module = native_module() if backend == "native" else cuda_module() if backend == "cuda" else None
    if module is None:
        raise ConfigError(f"backend must be native or cuda, got {backend!r}")
    triangles = _float_rows(triangles, "triangles", (3, 3))
    origins = _float_rows(origins, "origins", (3,))
    directions = _float_rows(directions, "directions", (3,))
    if origins.shape != directions.shape:
        raise ValueError(f"origins {origins.shape} and directions {directions.shape} differ in shape")
    if bvh.primitive_count != len(triangles):
        raise ValueError(f"the BVH holds {bvh.primitive_count} primitives but {len(triangles)} triangles were given")
    zero = np.flatnonzero(~np.any(directions != 0, axis=1))
    if zero.size:
        raise ValueError(f"directions: ray {int(zero[0])} has a zero direction")
    return module.trace_rays(bvh.lo, bvh.hi, bvh.left, bvh.right, bvh.first, bvh.count, bvh.prims, triangles,
                             origins, directions, float(t_max))


def _float_rows(a, name: str, tail: tuple) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float32)
    if a.ndim != 1 + len(tail) or a.shape[1:] != tail:
        raise ValueError(f"{name}: shape {a.shape}, expected (N, {', '.join(map(str, tail))})")
    bad = np.flatnonzero(~np.isfinite(a.reshape(len(a), -1)).all(axis=1))
    if bad.size:
        raise ValueError(f"{name}: row {int(bad[0])} is not finite")
    return a
