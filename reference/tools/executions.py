"""The registry of executions: the one place an execution is named, so it joins the shared tests.

Each entry says how to import its build function and how to tell whether it can run here. The
shared test suite parametrizes over `names()`, so a new execution (native, cuda, gl) is tested
for equivalence with the reference the moment it is registered here.

A build function has the signature

    build(boxes: (N, 2, 3) float32, config: Config, record: TraceRecorder | None,
          progress: Callable[[int], None] | None) -> BuildOutput

and must return the reference's tree bit for bit (and record the same trace when asked).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Execution:
    name: str
    summary: str
    target: str                      # "module:function" of the build function
    probe: str | None = None         # "module:function" returning None if usable, else the reason
    needs_gpu: bool = False          # tests of a GPU execution may skip in strict mode
    kind: str = "ploc"               # "ploc": must match the reference bit for bit;
                                     # "baseline": another builder (LBVH, sweep SAH, ...), compared by quality

    def load(self) -> Callable:
        module, _, attr = self.target.partition(":")
        return getattr(importlib.import_module(module), attr)

    def unavailable(self) -> str | None:
        """None when this execution can run on this machine, else why not."""
        if self.probe is None:
            return None
        module, _, attr = self.probe.partition(":")
        try:
            return getattr(importlib.import_module(module), attr)()
        except ImportError as e:
            return f"{self.name}: {e}"


REGISTRY: dict[str, Execution] = {
    e.name: e
    for e in (
        Execution("sequential", "plain Python loops: the executable specification",
                  "ploc.reference.spec.sequential:build_sequential"),
        Execution("vectorized", "numpy, one array operation per step (what each GPU thread does)",
                  "ploc.reference.spec.vectorized:build_vectorized"),
        Execution("native", "C++17 on CCCL, Thrust's OpenMP backend: the CUDA build's source on the CPU",
                  "ploc.gpu.cuda.native:build_native", probe="ploc.gpu.cuda.native:unavailable"),
        Execution("cuda", "C++17 on CCCL for NVIDIA GPUs (nvcc, sm_80/sm_90): the production build",
                  "ploc.gpu.cuda.native:build_cuda", probe="ploc.gpu.cuda.native:cuda_unavailable", needs_gpu=True),
        Execution("gl", "GLSL 4.3 compute shaders (moderngl; EGL headless, llvmpipe without a GPU)",
                  "ploc.gpu.gl.build:build_gl", probe="ploc.gpu.gl.context:unavailable"),
        # Baselines (reference/baselines/): other builders, compared by quality, never bit for bit.
        Execution("lbvh", "baseline: Karras 2012 linear BVH on the same Morton codes",
                  "ploc.reference.tools.baselines.lbvh:build_lbvh", kind="baseline"),
        Execution("sweep", "baseline: top-down full-sweep SAH, the quality reference",
                  "ploc.reference.tools.baselines.sweep:build_sweep", kind="baseline"),
        Execution("exact", "baseline: exact agglomerative clustering (Walter 2008), small scenes",
                  "ploc.reference.tools.baselines.exact:build_exact", kind="baseline"),
    )
}


def names(kind: str | None = "ploc") -> list[str]:
    """Registered executions of `kind` ("ploc" by default; None for every builder)."""
    return [name for name, e in REGISTRY.items() if kind is None or e.kind == kind]


def get(name: str) -> Execution:
    from ploc.reference.spec.errors import ConfigError

    if name not in REGISTRY:
        raise ConfigError(f"unknown execution {name!r}; registered: {', '.join(REGISTRY)}")
    return REGISTRY[name]
