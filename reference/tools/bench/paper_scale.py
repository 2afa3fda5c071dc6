"""The PLOC paper's figures at its scale: SAH cost, build time and time to image against the
search radius r, for two scenes of about 5M and 12M triangles (Meister and Bittner 2018 plot
these for scenes up to Powerplant's 12.7M: PLOC at r from 1 to 100 beside LBVH, HLBVH, ATRBVH).

Scenes. No package registry reachable here ships a mesh of millions of triangles, so the scenes
are tilings of the shared scanned meshes (reference/tools/stress/scale.py `tile`: translated
copies on a near-cubic grid, 25% apart): dragon_res2 x 25 = 5,063,000 triangles (the paper's
Pompeii is 5.6M) and igea x 47 = 12,628,242 (Powerplant is 12.7M). A tiling has the mesh's
local structure but a regular large-scale layout, unlike the paper's architectural scenes.

Methods. PLOC is the native C++ build (executions "native") at each r, adaptive leaves; the
baselines are their C++ versions (lbvh-native, hlbvh-native, atrbvh-native: the numpy
baselines' trees digest for digest, tests/test_baselines_native.py), adaptive leaves as in the
paper. Every build is timed from the primitive boxes, `repeats` times (the median reported), in
one process and one run, so the times compare with one another; absolute times on a shared
2-core machine do not compare across runs.

Time to image. The paper adds the time to render one image at 8 (LQ) and 128 (HQ) samples per
pixel with a GPU path tracer. Here:
- a sample image is traced for real: 32 x 32 pixels of the bench camera at each budget, one
  diffuse bounce per primary hit (bench/image.py), the same rays for every tree (made once from
  the first tree's primary hits), with the native closest-hit traversal; per tree this gives the
  mean ray cost c_T·node visits + c_I·triangle tests (deterministic) and the trace seconds;
- the ray cost model scales that to a frame of FRAME pixels: render seconds = rays of the frame
  x the tree's mean ray cost x seconds per unit of ray cost, the last one constant per scene
  (measured on the sample traces, model_time_to_image), so the trees differ by their ray cost
  alone and the timing noise of one trace does not reorder them;
- time to image = build seconds + render seconds. The measured sample-image times are in the
  JSON beside the model's.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np

from ploc.reference.spec.bvh import sah_cost
from ploc.reference.spec.config import Config
from ploc.reference.spec.validate import validate
from ploc.reference.tools import executions
from ploc.reference.tools.bench import image
from ploc.reference.tools.metrics.traversal import backend, ray_cost

SCENES = (("dragon_res2", 25), ("igea", 47))
RADII = (1, 2, 4, 8, 14, 25, 50, 100)
BASELINES = (("LBVH", "lbvh-native"), ("HLBVH", "hlbvh-native"), ("ATRBVH", "atrbvh-native"))
PLOC = "native"
FRAME = (1024, 768)     # pixels of the modelled frame (our choice of a common frame size)
SAMPLE_WIDTH = 32       # pixels per side of the traced sample image
FORMAT, VERSION = "ploc-paper-scale", 1


@dataclass(frozen=True)
class Method:
    label: str           # "PLOC r=14", "LBVH", ...
    family: str          # "ploc" or the baseline's label
    impl: str            # registry name
    config: Config

    @property
    def radius(self) -> int | None:
        return self.config.radius if self.family == "ploc" else None


def method_list(radii=RADII, baselines=BASELINES, sah=(3.0, 2.0)) -> list[Method]:
    base = Config(leaves="adaptive", c_t=sah[0], c_i=sah[1])
    methods = [Method(label, label, impl, base) for label, impl in baselines]
    methods += [Method(f"PLOC r={r}", "ploc", PLOC, base.replace(radius=r)) for r in radii]
    return methods


def unavailable(methods: list[Method]) -> dict[str, str]:
    out = {}
    for m in methods:
        reason = executions.get(m.impl).unavailable()
        if reason:
            out[m.impl] = reason
    return out


def parse_scene(spec: str) -> tuple[str, int]:
    """"igea:47" -> ("igea", 47): a shared mesh and its number of tiles."""
    from ploc.reference.spec.errors import ConfigError

    name, _, copies = spec.partition(":")
    try:
        count = int(copies)
    except ValueError:
        raise ConfigError(f"a paper-scale scene is SHARED_NAME:TILES (e.g. igea:47), got {spec!r}") from None
    if count < 1:
        raise ConfigError(f"a paper-scale scene needs at least 1 tile, got {spec!r}")
    return name, count


def tiled_scene(name: str, copies: int):
    """The shared mesh `name` tiled `copies` times, as a validated Scene."""
    from ploc.reference.spec.scene import Scene
    from ploc.reference.tools.scenes import shared_scene_path
    from ploc.reference.tools.stress.scale import tile

    base = np.load(shared_scene_path(name))
    return Scene(f"{name} x{copies}", tile(base, copies))


def measure_scene(scene, methods: list[Method], repeats: int, progress=None) -> list[dict]:
    """One row per method: build times, SAH cost, validity, the sample image's ray costs and
    trace seconds. Trees are built one at a time and dropped after measuring (bounded memory)."""
    boxes = np.ascontiguousarray(scene.boxes)
    tris = scene.primitives
    trace_name, trace = backend()
    rays, rows = None, []
    for method in methods:
        if progress is not None:
            progress(scene, method)
        row = {"scene": scene.name, "primitives": len(scene), "method": method.label, "family": method.family,
               "impl": method.impl, "radius": method.radius}
        run = executions.get(method.impl).load()
        times, cpu, digests = [], [], set()
        for _ in range(repeats):
            output = None  # the previous repeat's tree goes before the next is built: one tree alive at a time
            start, cpu_start = time.perf_counter(), _cpu_seconds()
            output = run(boxes, method.config, None, None)
            times.append(time.perf_counter() - start)
            cpu.append(_cpu_seconds() - cpu_start)
            digests.add(output.bvh.digest())
        bvh = output.bvh
        verdict = validate(bvh, boxes)
        row.update(build_seconds=statistics.median(times), build_times=times, build_cpu_seconds=statistics.median(cpu),
                   deterministic=len(digests) == 1,
                   digest=output.bvh.digest(), valid=verdict.valid, nodes=bvh.node_count, leaves=bvh.leaf_count,
                   sah_cost=sah_cost(bvh, method.config.c_t, method.config.c_i))
        if rays is None:  # the same rays for every tree: bounces from this first tree's primary hits
            rays = {budget: image.image_rays(tris, SAMPLE_WIDTH, spp, lambda o, d: trace(bvh, tris, o, d))
                    for budget, spp in image.BUDGETS.items()}
        row["sample_image"] = {"traversal": trace_name, "width": SAMPLE_WIDTH}
        for budget, spp in image.BUDGETS.items():
            seconds, count, cost = 0.0, 0, 0.0
            for origins, directions in rays[budget].values():
                start = time.perf_counter()
                hits = trace(bvh, tris, origins, directions)
                seconds += time.perf_counter() - start
                c = ray_cost(hits)
                cost += len(origins) * (method.config.c_t * c["node_visits"] + method.config.c_i * c["prim_tests"])
                count += len(origins)
            primary = len(rays[budget]["primary"][0])
            row["sample_image"][budget] = {"spp": spp, "rays": count, "rays_per_sample": count / primary,
                                           "trace_seconds": seconds, "ray_cost": cost / count}
        row["peak_rss_bytes"] = _peak_rss_bytes()
        rows.append(row)
        del output, bvh, hits
        _release_freed_memory()
    model_time_to_image(rows)
    return rows


def _peak_rss_bytes() -> int:
    """This process's high-water resident memory so far (Linux reports KiB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _release_freed_memory() -> None:
    """Hand freed heap memory back to the system (glibc's malloc_trim), so a long run on a shared
    machine holds only what it uses; elsewhere a no-op."""
    import ctypes
    import ctypes.util

    try:
        ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def _cpu_seconds() -> float:
    """This process's CPU time, every thread: a build's share of the machine when others load it."""
    import resource

    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def model_time_to_image(rows: list[dict]) -> None:
    """Adds time_to_image per budget to one scene's rows: build + the frame's rays x ray cost x the
    scene's seconds per unit of ray cost (module docstring). That constant is the slope between
    the two budgets' sample traces, summed over the trees: (Σ seconds at 128 spp - Σ at 8 spp) /
    (Σ ray cost at 128 spp - Σ at 8 spp), so the traversal's fixed cost per call (setting up the
    tree, the same at either budget) is not charged per ray."""
    low, high = image.BUDGETS
    work = {b: sum(r["sample_image"][b]["rays"] * r["sample_image"][b]["ray_cost"] for r in rows) for b in (low, high)}
    seconds = {b: sum(r["sample_image"][b]["trace_seconds"] for r in rows) for b in (low, high)}
    per_unit = (seconds[high] - seconds[low]) / (work[high] - work[low]) if work[high] > work[low] else 0.0
    if per_unit <= 0:  # timing noise larger than the difference: fall back to the plain ratio
        per_unit = (seconds[low] + seconds[high]) / (work[low] + work[high]) if work[low] + work[high] else 0.0
    pixels = FRAME[0] * FRAME[1]
    for r in rows:
        r["time_to_image"] = {"frame": list(FRAME), "seconds_per_ray_cost_unit": per_unit}
        for b in (low, high):
            s = r["sample_image"][b]
            frame_rays = pixels * s["spp"] * s["rays_per_sample"]
            render = frame_rays * s["ray_cost"] * per_unit
            measured = s["trace_seconds"] / s["rays"] * frame_rays
            r["time_to_image"][b] = {"spp": s["spp"], "frame_rays": frame_rays, "render_seconds": render,
                                     "total_seconds": r["build_seconds"] + render,
                                     "measured_render_seconds": measured}


def remodel(rows: list[dict]) -> list[dict]:
    """The time-to-image model applied again, scene by scene (a JSON file re-rendered)."""
    for scene in dict.fromkeys(r["scene"] for r in rows):
        model_time_to_image([r for r in rows if r["scene"] == scene])
    return rows


def read_json(path) -> dict:
    """A paper_scale.json through the reading boundary, checked for what the tables and plots use."""
    from ploc.reference.io.files import read_json as read
    from ploc.reference.spec.errors import TraceError

    doc = read(path, TraceError)
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise TraceError(f"{path}: not a {FORMAT} version {VERSION} file")
    needed = ("scene", "method", "family", "primitives", "sah_cost", "build_seconds", "build_cpu_seconds",
              "sample_image", "valid", "deterministic")
    for i, row in enumerate(doc.get("results") if isinstance(doc.get("results"), list) else [None]):
        if not isinstance(row, dict) or any(k not in row for k in needed):
            raise TraceError(f"{path}: results[{i}] lacks one of {', '.join(needed)}")
    return doc


def failures(rows: list[dict]) -> list[str]:
    return [f"{r['scene']} {r['method']}: " + ("invalid tree" if not r["valid"] else "builds differ between repeats")
            for r in rows if not r["valid"] or not r["deterministic"]]


def markdown(rows: list[dict]) -> str:
    """One table per scene: the baselines, then PLOC by r; the best PLOC SAH in bold."""
    lines = []
    for scene in dict.fromkeys(r["scene"] for r in rows):
        table = [r for r in rows if r["scene"] == scene]
        best = min((r["sah_cost"] for r in table if r["family"] == "ploc"), default=None)
        lines += [f"**{scene}** ({table[0]['primitives']:,} triangles)", "",
                  "| method | SAH cost | build s | build CPU s | ray cost 8 spp | ray cost 128 spp | time to image LQ s | time to image HQ s |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|"]
        for r in table:
            sah = f"{r['sah_cost']:.2f}"
            if r["sah_cost"] == best:
                sah = f"**{sah}**"
            s, t = r["sample_image"], r["time_to_image"]
            lines.append(f"| {r['method']} | {sah} | {r['build_seconds']:.2f} | {r['build_cpu_seconds']:.2f} | {s['low']['ray_cost']:.1f} | "
                         f"{s['high']['ray_cost']:.1f} | {t['low']['total_seconds']:.2f} | {t['high']['total_seconds']:.2f} |")
        lines.append("")
    return "\n".join(lines)


def write_json(path, machine: dict, settings: dict, rows: list[dict], missing: dict):
    import json

    from ploc.reference.io.files import atomic_path

    doc = {"format": FORMAT, "version": VERSION, "machine": machine, "settings": settings,
           "unavailable": missing, "results": rows}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(doc, indent=1) + "\n")
    return path


def write_plots(rows: list[dict], machine: dict, out) -> list:
    """Per scene, one figure of four panels against r: SAH cost, build time, time to image at 8
    and at 128 spp. PLOC a line over r, each baseline a horizontal line (it has no r)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ploc.reference.io.files import atomic_path
    from ploc.reference.tools.bench.machine import caption
    from ploc.reference.tools.bench.plots import slug

    colours = {"LBVH": "tab:orange", "HLBVH": "tab:olive", "ATRBVH": "tab:pink"}
    panels = (("SAH cost", lambda r: r["sah_cost"]), ("build time (s)", lambda r: r["build_seconds"]),
              ("time to image, 8 spp (s)", lambda r: r["time_to_image"]["low"]["total_seconds"]),
              ("time to image, 128 spp (s)", lambda r: r["time_to_image"]["high"]["total_seconds"]))
    written = []
    for scene in dict.fromkeys(r["scene"] for r in rows):
        table = [r for r in rows if r["scene"] == scene]
        ploc = sorted((r for r in table if r["family"] == "ploc"), key=lambda r: r["radius"])
        fig, axes = plt.subplots(2, 2, figsize=(10, 7), dpi=80)
        for ax, (title, value) in zip(axes.flat, panels):
            radii = [r["radius"] for r in ploc]
            ax.plot(radii, [value(r) for r in ploc], "o-", color="tab:blue", label="PLOC (native)")
            for r in table:
                if r["family"] != "ploc":
                    ax.axhline(value(r), color=colours.get(r["family"], "gray"), ls="--", label=r["method"])
            ax.set_xscale("log", base=2)
            ax.set_xticks(radii, [str(x) for x in radii])
            ax.set_xlabel("search radius r")
            ax.set_title(title, fontsize=10)
            ax.grid(alpha=0.3)
        axes.flat[0].legend(fontsize=8)
        fig.suptitle(f"{scene} ({table[0]['primitives']:,} triangles), adaptive leaves", fontsize=11)
        fig.text(0.5, 0.005, caption(machine), ha="center", fontsize=7)
        fig.tight_layout(rect=(0, 0.03, 1, 0.97))
        path = out / f"paper-scale-{slug(scene)}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png")
        plt.close(fig)
        written.append(path)
    return written
