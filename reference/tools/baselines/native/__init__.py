"""LBVH, HLBVH and ATRBVH in C++ (OpenMP): the numpy baselines' trees, for scenes of millions.

The numpy baselines (lbvh.py, hlbvh.py, atrbvh.py) read like their papers and take minutes at
the PLOC paper's scene sizes (5M to 12M triangles); these build the same trees, digest for
digest (tests/test_baselines_native.py), in seconds. src/ holds one header per step: the frame,
Morton codes, sort and radix tree (hierarchy.h), HLBVH's binned SAH top (hlbvh.h), ATRBVH's
treelet restructuring (atrbvh.h), the canonical numbering and the spec's collapse
(canonical.h). `make test` builds the module into build/baselines-native (build.mk here).

They implement the default Morton layout only (morton_axes="all", plain codes), as the native
PLOC build's registry entry declares its own; other layouts are refused by the registry.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import os
from pathlib import Path

import numpy as np

from ploc.reference.spec.bvh import Bvh
from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.result import BuildOutput
from ploc.reference.tools.baselines import atrbvh as numpy_atrbvh
from ploc.reference.tools.baselines import hlbvh as numpy_hlbvh
from ploc.reference.tools.baselines.tree import no_trace, single_primitive

REPO_ROOT = Path(__file__).resolve().parents[4]
MODULE_DIR = Path(os.environ.get("PLOC_BASELINES_MODULES", REPO_ROOT / "build" / "baselines-native" / "modules"))
UNSUPPORTED = ("morton_extended", "morton_axes")  # the Config fields these builders do not implement

# As gpu/cuda/native.py: libgomp's idle threads spin after each parallel region unless told not
# to, which on a shared machine takes the CPU other threads need (read once, when it loads).
if "OMP_WAIT_POLICY" not in os.environ:
    os.environ.setdefault("GOMP_SPINCOUNT", "1000")

_module = None


def _load():
    global _module
    if _module is None:
        path = next((MODULE_DIR / f"_ploc_baselines{s}" for s in importlib.machinery.EXTENSION_SUFFIXES
                     if (MODULE_DIR / f"_ploc_baselines{s}").exists()), None)
        if path is None:
            raise ImportError(f"_ploc_baselines not found in {MODULE_DIR}")
        spec = importlib.util.spec_from_file_location("_ploc_baselines", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        _module = module
    return _module


def unavailable() -> str | None:
    """None when the module is built, else why not (the registry's probe)."""
    try:
        _load()
    except ImportError as error:
        return f"native baselines not built: run make test ({error})"
    return None


def _leaves(config) -> tuple:
    changed = [f"{name}={getattr(config, name)!r}" for name, default in (("morton_extended", False), ("morton_axes", "all"))
               if getattr(config, name) != default]
    if changed:
        raise ConfigError(f"the native baselines do not implement {', '.join(changed)}; use the numpy baselines")
    return (config.collapses, config.max_leaf_size or 0, float(config.c_t), float(config.c_i))


def _output(raw, config, iterations: int = 0, extra: dict | None = None) -> BuildOutput:
    binary_arrays, final_arrays, exponent, _, stages = raw
    binary = Bvh.from_arrays(binary_arrays)
    bvh = Bvh.from_arrays(final_arrays) if final_arrays is not None else binary
    extra = dict(extra or {}, stage_seconds=dict(stages))  # where the time goes (not part of the tree)
    return BuildOutput(bvh=bvh, binary=binary, iterations=iterations, frame_exponent=exponent, extra=extra)


def _boxes(boxes: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(boxes, dtype=np.float32)


def build_lbvh_native(boxes: np.ndarray, config, record=None, progress=None):
    no_trace(record)
    if len(boxes) == 1:
        return single_primitive(boxes, config)
    return _output(_load().lbvh(_boxes(boxes), config.morton_bits, *_leaves(config)), config)


def build_hlbvh_native(boxes: np.ndarray, config, record=None, progress=None, top_bits: int = numpy_hlbvh.TOP_BITS):
    no_trace(record)
    if not 0 <= top_bits <= config.morton_bits:
        raise ConfigError(f"HLBVH top_bits must be in 0..{config.morton_bits}, got {top_bits}")
    if len(boxes) == 1:
        return single_primitive(boxes, config)
    raw = _load().hlbvh(_boxes(boxes), config.morton_bits, top_bits, *_leaves(config))
    return _output(raw, config, extra={"top_bits": top_bits, "clusters": int(raw[3])})


def build_atrbvh_native(boxes: np.ndarray, config, record=None, progress=None,
                        treelet_size: int = numpy_atrbvh.TREELET_SIZE, passes: int = numpy_atrbvh.PASSES):
    no_trace(record)
    if treelet_size < 3 or passes < 0:
        raise ConfigError(f"ATRBVH needs treelet_size >= 3 and passes >= 0, got {treelet_size}, {passes}")
    if len(boxes) == 1:
        return single_primitive(boxes, config)
    raw = _load().atrbvh(_boxes(boxes), config.morton_bits, treelet_size, passes, *_leaves(config))
    return _output(raw, config, iterations=passes,
                   extra={"treelet_size": treelet_size, "passes": passes, "treelets_restructured": int(raw[3])})
