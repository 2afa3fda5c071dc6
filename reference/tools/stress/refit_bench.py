"""Refit benchmark: over an animation, the time refitting saves and the quality it loses.

For each scene, deformation and execution, every frame is first rebuilt (the baseline: its build
time and SAH cost per frame); then `build_animation` runs with several thresholds. Reported per
threshold: rebuilds, total time against the baseline's, and the quality lost, the refitted
frames' SAH cost over the rebuilt frame's (mean and worst). The refit itself is numpy for every
execution (reference/tools/refit.py), so the saving shrinks as the build gets faster.
"""

from __future__ import annotations

import sys

import numpy as np

from ploc.reference.tools import executions
from ploc.reference.tools.build import build
from ploc.reference.spec.config import Config
from ploc.reference.tools.refit import DEFORMATIONS, build_animation, deformed
from ploc.reference.tools.scenes import load_scene, shared_scenes_dir

THRESHOLDS = (0.02, 0.05, 0.1, 0.2, 0.5)
FRAMES = 20


def run(impls=None, progress: bool = True, frames: int = FRAMES, scenes=None) -> dict:
    impls = impls or [name for name in ("vectorized", "native") if name in executions.REGISTRY
                      and executions.get(name).unavailable() is None]
    if scenes is None:
        scenes = ["shared:bunny", "shared:dragon_res2"] if shared_scenes_dir() is not None else ["builtin:room"]
    config = Config(leaves="adaptive")
    rows = []
    for spec in scenes:
        primitives = load_scene(spec).primitives
        for kind in DEFORMATIONS:
            animation = deformed(primitives, kind, frames, spec)
            for impl in impls:
                if progress:
                    print(f"refit bench: {spec} {kind} {impl} ...", file=sys.stderr, flush=True)
                rebuilt = [build(animation.frame(k), config, impl=impl) for k in range(frames)]
                base_seconds = sum(r.build_seconds for r in rebuilt)
                base_sah = np.array([r.sah_cost() for r in rebuilt])
                for threshold in THRESHOLDS:
                    results = build_animation(animation, config, impl, threshold)
                    loss = np.array([r.sah_cost for r in results]) / base_sah
                    refitted = [r.action == "refit" for r in results]
                    rows.append({"scene": spec, "deform": kind, "impl": impl, "threshold": threshold, "frames": frames,
                                 "rebuilds": frames - sum(refitted), "seconds": sum(r.seconds for r in results),
                                 "rebuild_every_frame_seconds": base_seconds,
                                 "mean_sah_ratio": float(loss.mean()), "worst_sah_ratio": float(loss.max()),
                                 "mean_sah_ratio_refitted": float(loss[refitted].mean()) if any(refitted) else 1.0})
    return {"rows": rows, "config": config.to_json()}


def table(document: dict):
    from rich.table import Table

    t = Table(title="refit against rebuilding every frame (leaves adaptive); SAH ratio = refitted / rebuilt frame")
    for k in ("scene", "deform", "impl", "T", "rebuilds", "time", "rebuild all", "saved", "mean SAH ratio",
              "worst SAH ratio"):
        t.add_column(k, justify="right")
    for r in document["rows"]:
        saved = 1 - r["seconds"] / r["rebuild_every_frame_seconds"]
        t.add_row(r["scene"], r["deform"], r["impl"], f"{r['threshold']:g}", f"{r['rebuilds']}/{r['frames']}",
                  f"{r['seconds']:.2f} s", f"{r['rebuild_every_frame_seconds']:.2f} s", f"{saved:.0%}",
                  f"{r['mean_sah_ratio']:.3f}", f"{r['worst_sah_ratio']:.3f}")
    return t
