"""The one entry point every caller uses: scene or boxes in, a BVH (and optionally a trace) out.

It validates the input once, plans, runs the chosen execution and times only the build itself
(from boxes to the final tree: no loading, no validation, no trace writing).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ploc.reference.tools import executions
from ploc.reference.spec.bvh import Bvh, sah_cost
from ploc.reference.spec.config import Config
from ploc.reference.tools.plan import Plan, make_plan
from ploc.reference.spec.result import BuildOutput
from ploc.reference.spec.trace import Trace, TraceRecorder


@dataclass
class BuildResult:
    bvh: Bvh
    plan: Plan
    config: Config
    output: BuildOutput
    build_seconds: float
    trace: Trace | None = None

    @property
    def iterations(self) -> int:
        return self.output.iterations

    @property
    def digest(self) -> str:
        return self.bvh.digest()

    def sah_cost(self) -> float:
        return sah_cost(self.bvh, self.config.c_t, self.config.c_i)


def primitive_boxes(primitives: np.ndarray) -> np.ndarray:
    """(N, 3, 3) triangles or (N, 2, 3) boxes -> (N, 2, 3) boxes; exact (min/max only)."""
    if primitives.shape[1] == 2:
        return primitives
    return np.stack([primitives.min(axis=1), primitives.max(axis=1)], axis=1)


def build(scene, config: Config | None = None, impl: str = "auto", record: bool = False,
          progress=None, auto=()) -> BuildResult:
    """Build a BVH over `scene` (a Scene, or a validated (N, 3, 3) / (N, 2, 3) float32 array).

    `auto` names Config fields (plan.AUTO_FIELDS) the plan chooses for this scene; the result's
    config holds the chosen values."""
    from ploc.reference.tools.scenes import Scene, check_primitives

    config = config or Config()
    if isinstance(scene, Scene):
        primitives = scene.primitives
    else:
        primitives = check_primitives(scene, "input array")
    boxes = primitive_boxes(primitives)
    plan = make_plan(boxes, config, impl, auto)
    config = plan.config
    execution = executions.get(plan.impl)
    reason = execution.unavailable()
    if reason:
        from ploc.reference.spec.errors import ConfigError

        raise ConfigError(f"execution {plan.impl} is not available here: {reason}")
    run_config = plan.run_config
    refusal = execution.refusal(run_config)
    if refusal:
        from ploc.reference.spec.errors import ConfigError

        raise ConfigError(refusal)
    run = execution.load()
    recorder = TraceRecorder() if record else None
    start = time.perf_counter()
    output = run(boxes, run_config, recorder, progress)
    seconds = time.perf_counter() - start
    trace = None
    if recorder is not None:
        triangles = primitives if primitives.shape[1] == 3 else None
        trace = recorder.finish(plan.impl, config, output.bvh, triangles)
    return BuildResult(bvh=output.bvh, plan=plan, config=config, output=output, build_seconds=seconds, trace=trace)
