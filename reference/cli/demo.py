"""`ploc demo`: the main job on the embedded default scene (what `make demo` runs).

Builds the default scene with the vectorized reference, once as a binary tree and once with
adaptive collapsing, prints a short table, writes the BVHs and both traces, and saves what the
visualizers make of the adaptive run: a picture of the clusters at a few iterations, an animation
of the steps (viz/animate.py) and a 3D picture (viz/pyvista3d.py, offscreen).
"""

from __future__ import annotations

from pathlib import Path

from rich.console import Console
from rich.table import Table

from ploc.reference.tools.build import build
from ploc.reference.spec.config import Config
from ploc.reference.tools.scenes import DEFAULT_SCENE, load_scene
from ploc.reference.spec.validate import validate
from ploc.reference.io import save_bvh, save_trace


def register(sub) -> None:
    p = sub.add_parser("demo", help="build the default scene, report it, write BVHs, traces, pictures, an animation")
    p.add_argument("--scene", default=DEFAULT_SCENE, help=f"scene to build (default {DEFAULT_SCENE})")
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.set_defaults(run=run_demo)


def run_demo(args) -> int:
    from ploc.viz.snapshots import save_snapshots

    console = Console()
    scene = load_scene(args.scene)
    out = Path(args.out)
    stem = scene.name.replace("builtin:", "").replace("/", "_").split(":")[0]
    table = Table(title=f"PLOC on {scene.name} ({len(scene)} {scene.kind}), vectorized reference")
    for column in ("leaf policy", "iterations", "nodes", "leaves", "SAH cost", "build time", "valid"):
        table.add_column(column, justify="right")
    ok = True
    for leaves in ("1", "adaptive"):
        config = Config(leaves=leaves)
        result = build(scene, config, impl="vectorized", record=True)
        verdict = validate(result.bvh, scene.boxes)
        ok &= verdict.valid
        table.add_row(leaves, str(result.iterations), str(result.bvh.node_count), str(result.bvh.leaf_count),
                      f"{result.sah_cost():.2f}", f"{result.build_seconds * 1e3:.1f} ms", str(verdict))
        save_bvh(out / f"{stem}-{leaves}.bvh", result.bvh,
                 {"config": config.to_json(), "execution": "vectorized", "scene": scene.name})
        if leaves == "1":
            save_trace(result.trace, out / f"{stem}.trace")
            trace = result.trace
        else:
            save_trace(result.trace, out / f"{stem}-adaptive.trace")
            adaptive = result.trace
    console.print(table)
    picture = save_snapshots(trace, out / f"{stem}-clusters.png")
    from ploc.viz.animate import animate
    from ploc.viz.pyvista3d import render_png

    movie = animate(adaptive, out / f"{stem}-steps.gif", fps=2.5, detail=2)
    render = render_png(adaptive, out / f"{stem}-3d.png", size=(440, 380))
    for path, what in ((out / f"{stem}-1.bvh", "BVH, one primitive per leaf"),
                       (out / f"{stem}-adaptive.bvh", "BVH, adaptive SAH leaves"),
                       (out / f"{stem}.trace", "trace of the binary build (ploc compare, the debugger and viz read it)"),
                       (out / f"{stem}-adaptive.trace", "trace of the adaptive build, collapse included"),
                       (picture, "clusters at four iterations"),
                       (movie["path"], f"animation: {movie['frames']} steps of the adaptive build"),
                       (render["path"], "3D: clusters on the mesh, BVH boxes at depth "
                                        f"{render['panels'][1]['depth']}, leaves after collapsing")):
        console.print(f"wrote {path}  ({what})", highlight=False, soft_wrap=True)
    console.print(f"next: ploc build {scene.name} --explain", highlight=False, soft_wrap=True)
    console.print(f"      ploc view {out / f'{stem}-adaptive.trace'}   (step through it: arrow keys, slider)",
                  highlight=False, soft_wrap=True)
    return 0 if ok else 1
