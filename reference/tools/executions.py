"""The registry of executions: the one place an execution is named, so it joins the shared tests.

Each entry says how to import its build function, how to tell whether it can run here, and which
Config fields it implements (`supports`; refusals come from that declaration alone). The
shared test suite parametrizes over `names()`, so a new execution (native, cuda, gl) is tested
for equivalence with the reference the moment it is registered here.

A build function has the signature

    build(boxes: (N, 2, 3) float32, config: Config, record: TraceRecorder | None,
          progress: Callable[[int], None] | None) -> BuildOutput

and must return the reference's tree bit for bit (and record the same trace when asked).
"""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass
from typing import Callable

from ploc.reference.spec.config import Config

CONFIG_FIELDS = tuple(f.name for f in dataclasses.fields(Config))
CONFIG_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Config)}


@dataclass(frozen=True)
class Execution:
    name: str
    summary: str
    target: str                      # "module:function" of the build function
    probe: str | None = None         # "module:function" returning None if usable, else the reason
    needs_gpu: bool = False          # tests of a GPU execution may skip in strict mode
    kind: str = "ploc"               # "ploc": must match the reference bit for bit;
                                     # "baseline": another builder (LBVH, sweep SAH, ...), compared by quality
    rays: str | None = None          # "module:function" of its closest-hit ray traversal, if it has one
    supports: tuple[str, ...] = CONFIG_FIELDS  # the Config fields it implements; any other must keep its
                                     # default, or the build is refused (refusal) before it runs

    def load(self) -> Callable:
        return _resolve(self.target)

    def load_rays(self) -> Callable | None:
        """Its ray traversal (metrics.traversal.trace_rays's signature), or None if it has none."""
        return _resolve(self.rays) if self.rays else None

    def refusal(self, config: Config) -> str | None:
        """Why this execution refuses `config` (a field it does not implement set away from its
        default), or None. The one place "what does this execution support?" is answered."""
        changed = [f"{name}={getattr(config, name)!r}" for name in CONFIG_FIELDS
                   if name not in self.supports and getattr(config, name) != CONFIG_DEFAULTS[name]]
        if not changed:
            return None
        return (f"the {self.name} execution does not implement {', '.join(changed)} (it implements "
                f"{', '.join(self.supports)}); use the sequential or vectorized execution")

    def unavailable(self) -> str | None:
        """None when this execution can run on this machine, else why not."""
        if self.probe is None:
            return None
        module, _, attr = self.probe.partition(":")
        try:
            return getattr(importlib.import_module(module), attr)()
        except ImportError as e:
            return f"{self.name}: {e}"


def _resolve(target: str) -> Callable:
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


REGISTRY: dict[str, Execution] = {
    e.name: e
    for e in (
        Execution("sequential", "plain Python loops: the executable specification",
                  "ploc.reference.spec.sequential:build_sequential"),
        Execution("vectorized", "numpy, one array operation per step (what each GPU thread does)",
                  "ploc.reference.spec.vectorized:build_vectorized"),
        Execution("native", "C++17 on CCCL, Thrust's OpenMP backend: the CUDA build's source on the CPU",
                  "ploc.gpu.cuda.native:build_native", probe="ploc.gpu.cuda.native:unavailable",
                  rays="ploc.gpu.cuda.native:trace_rays"),
        Execution("cuda", "C++17 on CCCL for NVIDIA GPUs (nvcc, sm_80/sm_90): the production build",
                  "ploc.gpu.cuda.native:build_cuda", probe="ploc.gpu.cuda.native:cuda_unavailable", needs_gpu=True),
        Execution("gl", "GLSL 4.3 compute shaders (moderngl; EGL headless, llvmpipe without a GPU)",
                  "ploc.gpu.gl.build:build_gl", probe="ploc.gpu.gl.context:unavailable"),
        # Baselines (reference/tools/baselines/): other builders, compared by quality, never bit for bit.
        Execution("lbvh", "baseline: Karras 2012 linear BVH on the same Morton codes",
                  "ploc.reference.tools.baselines.lbvh:build_lbvh", kind="baseline"),
        Execution("sweep", "baseline: top-down full-sweep SAH, the quality reference",
                  "ploc.reference.tools.baselines.sweep:build_sweep", kind="baseline"),
        Execution("exact", "baseline: exact agglomerative clustering (Walter 2008), small scenes",
                  "ploc.reference.tools.baselines.exact:build_exact", kind="baseline"),
        # The PLOC paper's other competitors and PLOC's successor, each at its paper's preset.
        Execution("hlbvh", "baseline: HLBVH (Garanzha 2011), LBVH below 15 Morton bits, binned SAH above",
                  "ploc.reference.tools.baselines.hlbvh:build_hlbvh", kind="baseline"),
        Execution("atrbvh", "baseline: ATRBVH (Domingues 2015), LBVH + 2 passes of agglomerative treelets of 9",
                  "ploc.reference.tools.baselines.atrbvh:build_atrbvh", kind="baseline"),
        Execution("aac-fast", "baseline: AAC-fast (Gu 2013), approximate agglomerative clustering, delta 4, eps 0.2",
                  "ploc.reference.tools.baselines.aac:build_aac_fast", kind="baseline"),
        Execution("aac-hq", "baseline: AAC-HQ (Gu 2013), approximate agglomerative clustering, delta 20, eps 0.1",
                  "ploc.reference.tools.baselines.aac:build_aac_hq", kind="baseline"),
        Execution("hploc", "baseline: H-PLOC (Benthin 2024), PLOC inside LBVH subtrees, budget 16, numpy",
                  "ploc.reference.tools.baselines.hploc.vectorized:build_hploc", kind="baseline",
                  supports=tuple(f for f in CONFIG_FIELDS if f != "radius_schedule")),  # one fixed radius
        # The same LBVH, HLBVH and ATRBVH trees from C++ (baselines/native/), for the paper's scene sizes.
        *(Execution(f"{name}-native", f"baseline: {label} in C++ (OpenMP), the numpy {name} tree digest for digest",
                    f"ploc.reference.tools.baselines.native:build_{name}_native", kind="baseline",
                    probe="ploc.reference.tools.baselines.native:unavailable",
                    supports=tuple(f for f in CONFIG_FIELDS if f not in ("morton_extended", "morton_axes")))
          for name, label in (("lbvh", "LBVH"), ("hlbvh", "HLBVH"), ("atrbvh", "ATRBVH"))),
        Execution("hploc-sequential", "baseline: H-PLOC's plain-loop specification (bit-equal to hploc), small scenes",
                  "ploc.reference.tools.baselines.hploc.sequential:build_hploc_sequential", kind="baseline",
                  supports=tuple(f for f in CONFIG_FIELDS if f != "radius_schedule")),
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
