"""The measurement loop of `ploc bench`: for each scene, for each method, build `repeats` times
(timing only the build), then cost the tree once (builds are deterministic; the repeats' digests
are checked to be equal).

Per scene, shared by all its methods: the bench ray set (metrics.rays, "bench" or "quick" size),
Embree's robust closest hits on it (every method's hits are checked against them on every ray),
and the time-to-image rays (image.py). Embree's device is created once per scene and warmed up
by one untimed build, so its thread start-up is not counted as build time (our numpy builders
have no start-up either). The Morton-window error needs a PLOC trace: it is computed once per
(radius, variant) from a separate recorded build of the vectorized reference (every PLOC
execution records the same trace), never from a timed one.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field

import numpy as np

from ploc.reference.tools import embree as embree_api
from ploc.reference.tools.build import build
from ploc.reference.spec.bvh import sah_cost
from ploc.reference.tools.metrics.agreement import agreement
from ploc.reference.tools.metrics.rays import ray_set, unsuitable
from ploc.reference.tools.metrics.traversal import backend, ray_cost, trace_rays
from ploc.reference.tools.metrics.window import window_error
from ploc.reference.spec.validate import validate
from ploc.reference.tools.bench import image
from ploc.reference.tools.bench.methods import Method


@dataclass
class Settings:
    repeats: int = 3
    rays: str = "bench"           # metrics.rays.SIZES key
    image_width: int = image.WIDTH["numpy"]
    window_samples: int = 128
    embree_threads: int = 0       # 0: every core
    sah: tuple[float, float] = (3.0, 2.0)
    seed: int = 2018

    def to_json(self) -> dict:
        return {"repeats": self.repeats, "rays": self.rays, "image_width": self.image_width,
                "image_spp": dict(image.BUDGETS), "window_samples": self.window_samples,
                "embree_threads": self.embree_threads, "sah_constants": list(self.sah), "seed": self.seed}


@dataclass
class SceneContext:
    scene: object
    rays: tuple | None = None
    embree_hits: dict | None = None
    image_rays: dict = field(default_factory=dict)
    windows: dict = field(default_factory=dict)
    reference_digests: dict = field(default_factory=dict)
    device: object = None


def prepare(scene, settings: Settings) -> SceneContext:
    ctx = SceneContext(scene)
    if scene.kind != "triangles" or unsuitable(scene.primitives):  # no rays to trace (metrics/rays.py)
        return ctx
    tris = scene.primitives
    ctx.rays = ray_set(tris, settings.rays, settings.seed)
    if embree_api.unavailable() is None:
        ctx.device = embree_api.Device(settings.embree_threads)
        embree_api.EmbreeScene(ctx.device, tris, "medium", robust=False).close()  # warm-up, untimed
        with embree_api.EmbreeScene(ctx.device, tris, "medium", robust=True) as hits:
            ctx.embree_hits = hits.intersect(*ctx.rays)
            for budget, spp in image.BUDGETS.items():
                ctx.image_rays[budget] = image.image_rays(tris, settings.image_width, spp,
                                                          lambda o, d: hits.intersect(o, d))
    return ctx


def finish(ctx: SceneContext) -> None:
    if ctx.device is not None:
        ctx.device.close()


def run_method(ctx: SceneContext, method: Method, settings: Settings) -> dict:
    scene = ctx.scene
    row = {"scene": scene.name, "primitives": len(scene), "method": method.name, "key": method.key,
           "family": method.family, "leaves": method.leaves, "radius": method.radius, "impl": method.impl,
           "quality": method.quality}
    if method.config is not None:
        row["radius_schedule"] = method.config.radius_schedule
        row["morton_extended"] = method.config.morton_extended
    reason = method.skip_reason(scene)
    if reason:
        row["skipped"] = reason
        return row
    try:
        bvh, times, digests = _build(ctx, method, settings)
    except Exception as e:  # a broken execution is a reported failure, not the end of the run
        row["error"] = f"{type(e).__name__}: {e}"
        return row
    row["build_seconds"] = statistics.median(times)
    row["build_times"] = times
    if bvh is None:  # Embree high: a build time, no canonical tree (embree.py)
        row["tree"] = "not exported: Embree's high quality splits primitive references"
        return row
    verdict = validate(bvh, scene.boxes)
    row.update(valid=verdict.valid, validation=str(verdict), digest=bvh.digest(), deterministic=len(set(digests)) <= 1,
               nodes=bvh.node_count, leaf_count=bvh.leaf_count, depth=bvh.depth(),
               sah_cost=sah_cost(bvh, *settings.sah), sah_constants=list(settings.sah))
    if method.family == "execution":
        reference = ctx.reference_digests.get((method.config.radius, method.leaves))
        row["same_tree_as_reference"] = reference == row["digest"] if reference else None
    if method.family == "ploc":
        ctx.reference_digests[(method.config.radius, method.leaves)] = row["digest"]
    if method.family.startswith("ploc"):
        row["window_error"] = _window(ctx, method, settings)
    if ctx.rays is not None:
        hits = trace_rays(bvh, scene.primitives, *ctx.rays)
        row["ray_cost"] = ray_cost(hits)
        if ctx.embree_hits is not None:
            row["embree_agreement"] = agreement(hits, ctx.embree_hits, scene.primitives, *ctx.rays)
        if ctx.image_rays:
            name, trace = backend()
            row["time_to_image"] = {"traversal": name}
            for budget, rays in ctx.image_rays.items():
                seconds, count = image.trace_seconds(trace, bvh, scene.primitives, rays)
                row["time_to_image"][budget] = {"spp": image.BUDGETS[budget], "rays": count, "trace_seconds": seconds,
                                                "total_seconds": row["build_seconds"] + seconds}
    return row


def _build(ctx: SceneContext, method: Method, settings: Settings):
    scene, times, digests, bvh = ctx.scene, [], [], None
    if method.family == "embree":
        for _ in range(settings.repeats):
            with embree_api.EmbreeScene(ctx.device, scene.primitives, method.quality, robust=False) as es:
                times.append(es.commit_seconds)
        if method.quality in ("low", "medium"):
            bvh = embree_api.embree_bvh(scene.boxes, method.quality, c_t=settings.sah[0], c_i=settings.sah[1])
        return bvh, times, digests
    for _ in range(settings.repeats):
        result = build(scene, method.config, impl=method.impl)
        times.append(result.build_seconds)
        digests.append(result.digest)
        bvh = result.bvh
    return bvh, times, digests


def _window(ctx: SceneContext, method: Method, settings: Settings) -> dict:
    cfg = method.config
    key = (cfg.radius, cfg.radius_schedule, cfg.morton_extended, cfg.morton_bits, cfg.ties)
    if key not in ctx.windows:
        trace = build(ctx.scene, cfg.replace(leaves="1"), impl="vectorized", record=True).trace
        w = window_error(trace, samples=settings.window_samples, seed=settings.seed)
        ctx.windows[key] = {"overall": w["overall"], "samples_per_iteration": w["samples_per_iteration"],
                            "per_iteration": [round(it["rate"], 4) for it in w["iterations"]]}
    return ctx.windows[key]


def run(scenes, methods: list[Method], settings: Settings, progress=None) -> list[dict]:
    """All rows; `progress(scene, method)` is called before each (scene, method) task."""
    rows = []
    for scene in scenes:
        ctx = prepare(scene, settings)
        try:
            for method in methods:
                if progress is not None:
                    progress(scene, method)
                rows.append(run_method(ctx, method, settings))
        finally:
            finish(ctx)
    return rows


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both axes (lower is better), by x."""
    order = sorted(range(len(points)), key=lambda k: (points[k][0], points[k][1]))
    front, best = [], np.inf
    for k in order:
        if points[k][1] < best:
            front.append(k)
            best = points[k][1]
    return front
