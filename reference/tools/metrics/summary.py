"""All quality metrics of one build, as `ploc build --json` reports them under "metrics".

- sah_cost: with the paper's constants (c_T = 3, c_I = 2), whatever the build's Config says;
- ray_cost and embree_agreement: the "quick" ray set (8,192 rays; metrics/rays.py), triangle
  scenes only, the agreement when Embree is usable here;
- window_error: PLOC executions only, from the build's trace, or, when it recorded none, from a
  recorded replay by the vectorized reference (every PLOC execution records the same trace).
Each absent metric says why instead of a value.
"""

from __future__ import annotations

from ploc.reference.tools import embree, executions
from ploc.reference.tools.metrics.agreement import agreement
from ploc.reference.tools.metrics.rays import ray_set, unsuitable
from ploc.reference.tools.metrics.sah import PAPER, sah_report
from ploc.reference.tools.metrics.traversal import ray_cost, trace_rays
from ploc.reference.tools.metrics.window import window_error


def tree_metrics(scene, result, rays: str = "quick", window_samples: int = 128) -> dict:
    out = {"sah_cost": sah_report(result.bvh, PAPER)}
    overflow = unsuitable(scene.primitives) if scene.kind == "triangles" else None
    if overflow:
        out["ray_cost"] = out["embree_agreement"] = {"skipped": overflow}
    elif scene.kind == "triangles":
        origins, directions = ray_set(scene.primitives, rays)
        hits = trace_rays(result.bvh, scene.primitives, origins, directions)
        out["ray_cost"] = dict(ray_cost(hits), ray_set=rays)
        reason = embree.unavailable()
        if reason is None:
            theirs = embree.closest_hits(scene.primitives, origins, directions)
            out["embree_agreement"] = agreement(hits, theirs, scene.primitives, origins, directions)
        else:
            out["embree_agreement"] = {"skipped": reason}
    else:
        out["ray_cost"] = {"skipped": "a scene of boxes has no triangles to trace"}
    if executions.get(result.plan.impl).kind != "ploc":
        out["window_error"] = {"skipped": f"{result.plan.impl} is not a PLOC execution (no Morton window)"}
    else:
        trace = result.trace
        if trace is None:
            from ploc.reference.tools.build import build

            trace = build(scene, result.config, impl="vectorized", record=True).trace
        w = window_error(trace, samples=window_samples)
        out["window_error"] = {"overall": w["overall"], "samples_per_iteration": w["samples_per_iteration"],
                               "per_iteration": [round(it["rate"], 4) for it in w["iterations"]]}
    return out
