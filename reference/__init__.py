"""PLOC Lab's reference: the executable specification of PLOC, its data model, and the tools around it.

    from ploc.reference import build, Config, load_scene
    result = build(load_scene("builtin:city"), Config(radius=14, leaves="adaptive"), impl="vectorized")
    result.bvh.digest(), result.sah_cost(), result.iterations

The folders draw the layers (docs/design.md, "Layers"; `make contracts` checks them):
    spec/    the specification and the data model: float32 formulas, Morton codes, the sequential
             and vectorized builds, the collapse, Config, the BVH, the trace, the validator, the
             comparison and the scene contract. Imports numpy and nothing of ours above it; no I/O.
    io/      the file boundary: declared limits, regular inputs, atomic writes, signals during a
             write, the archive container, trace and BVH files.
    tools/   the tools around the spec: the build entry point with its plan and execution
             registry, scene loaders, baselines, metrics, bench, stress, Embree, refit.
    cli/     `ploc`, the one layer that imports everyone (executions, viz, lessons).
This package's names are resolved lazily, so importing `ploc.reference.spec` loads no tool.
"""

from __future__ import annotations

import importlib

from ploc.reference.spec import __version__

# name -> module that defines it; loaded on first use (PEP 562), so no import circle through here.
_EXPORTS = {
    "Bvh": "ploc.reference.spec.bvh", "sah_cost": "ploc.reference.spec.bvh",
    "Config": "ploc.reference.spec.config",
    "ConfigError": "ploc.reference.spec.errors", "PlocError": "ploc.reference.spec.errors",
    "SceneError": "ploc.reference.spec.errors", "TraceError": "ploc.reference.spec.errors",
    "Scene": "ploc.reference.spec.scene",
    "Trace": "ploc.reference.spec.trace",
    "validate": "ploc.reference.spec.validate",
    "BuildResult": "ploc.reference.tools.build", "build": "ploc.reference.tools.build",
    "primitive_boxes": "ploc.reference.tools.build",
    "load_scene": "ploc.reference.tools.scenes",
    "load_trace": "ploc.reference.io.traces", "save_trace": "ploc.reference.io.traces",
    "load_bvh": "ploc.reference.io.traces", "save_bvh": "ploc.reference.io.traces",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
