"""Lesson 9: trace rays through the trees, and see the SAH predict what the rays pay.

Builds four binary trees over a real mesh (pyvista's airplane, `builtin:airplane`): the LBVH
baseline (Karras 2012), PLOC at r = 1 and r = 14, and the full-sweep SAH builder; traces one
camera's primary rays through each with the closest-hit traversal of
ploc.reference.tools.metrics.traversal (the native C++ one when it is built, same counts), and
reports per tree its SAH cost beside the measured cost per ray, c_T·(node visits) + c_I·(triangle
tests). `figures(folder)` draws the shaded image and one per-pixel heatmap of node visits per
tree, side by side on one colour scale. Runs headless; `ploc lesson run 9`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ploc.reference import Config, build, load_scene, sah_cost
from ploc.reference.tools.metrics.rays import camera_rays, scene_box
from ploc.reference.tools.metrics.traversal import backend

SCENE = "builtin:airplane"
WIDTH = 64          # pixels per side: 4,096 primary rays, a second or two per tree in numpy
C_T, C_I = 3.0, 2.0  # the SAH's constants (lesson 1), also the weights of the measured cost

# --8<-- [start:trees]
TREES = (("LBVH", "lbvh", Config()),
         ("PLOC r = 1", "vectorized", Config(radius=1)),
         ("PLOC r = 14", "vectorized", Config(radius=14)),
         ("full sweep SAH", "sweep", Config()))
# --8<-- [end:trees]


# --8<-- [start:trace]
def trace_trees(spec: str = SCENE, width: int = WIDTH) -> list[dict]:
    """Each tree's SAH and what its rays cost: one pinhole camera, one ray per pixel."""
    scene = load_scene(spec)
    triangles = scene.primitives
    origins, directions = camera_rays(*scene_box(triangles), width, cameras=1)
    name, trace_rays = backend()
    rows = []
    for label, impl, config in TREES:
        tree = build(scene, config, impl=impl).bvh
        hits = trace_rays(tree, triangles, origins, directions)
        visits, tests = hits["node_visits"], hits["prim_tests"]
        rows.append({"tree": label, "sah": sah_cost(tree, C_T, C_I),
                     "visits": float(visits.mean()), "tests": float(tests.mean()),
                     "measured": float(C_T * visits.mean() + C_I * tests.mean()),
                     "visit_image": visits.reshape(width, width), "prim": hits["prim"].reshape(width, width),
                     "backend": name})
    return rows
# --8<-- [end:trace]


def shading(spec: str, prim: np.ndarray, width: int) -> np.ndarray:
    """A grey image: |cos| between each hit triangle's normal and the camera ray, black on a miss."""
    triangles = load_scene(spec).primitives.astype(np.float64)
    _, directions = camera_rays(*scene_box(triangles), width, cameras=1)
    n = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    flat = prim.reshape(-1)
    shade = np.zeros(len(flat))
    hit = flat >= 0
    shade[hit] = 0.15 + 0.85 * np.abs(np.sum(n[flat[hit]] * directions[hit], axis=1))
    return shade.reshape(width, width)


def rank_agreement(rows: list[dict]) -> bool:
    """Do the trees rank the same by their SAH and by their measured ray cost?"""
    return [r["tree"] for r in sorted(rows, key=lambda r: r["sah"])] == \
           [r["tree"] for r in sorted(rows, key=lambda r: r["measured"])]


def figures(folder: Path, rows: list[dict] | None = None) -> list[Path]:
    """The render and the four heatmaps, side by side (docs: generated/lessons/09-rays.png)."""
    from matplotlib.colors import PowerNorm
    from matplotlib.figure import Figure

    rows = rows or trace_trees()
    fig = Figure(figsize=(11, 7.6), layout="constrained")
    grid = fig.subplots(2, 3)
    axs = [grid[0, 0], grid[0, 1], grid[0, 2], grid[1, 0], grid[1, 1]][:len(rows) + 1]
    width = rows[0]["prim"].shape[0]
    axs[0].imshow(shading(SCENE, rows[0]["prim"], width), cmap="gray", origin="lower", vmin=0, vmax=1)
    axs[0].set_title(f"{SCENE}, {width} x {width} rays", fontsize=12)
    top = max(float(r["visit_image"].max()) for r in rows)
    for ax, r in zip(axs[1:], rows):
        # One scale for all four, square-root spaced so the few costly pixels do not hide the rest.
        image = ax.imshow(r["visit_image"], cmap="inferno", origin="lower", norm=PowerNorm(0.5, vmin=0, vmax=top))
        ax.set_title(f"{r['tree']}: SAH {r['sah']:.1f}\n{r['visits']:.2f} nodes + {r['tests']:.2f} tris / ray",
                     fontsize=12)
    for ax in grid.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    grid[1, 2].axis("off")
    fig.colorbar(image, ax=grid[1, 2], fraction=0.5, label="nodes visited by the pixel's ray")
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "09-rays.png"
    fig.savefig(path, dpi=80)
    return [path]


def main(spec: str = SCENE) -> None:
    rows = trace_trees(spec)
    print(f"{spec} ({len(load_scene(spec).primitives):,} triangles): {WIDTH} x {WIDTH} primary rays from one camera, "
          f"traversal: {rows[0]['backend']}")
    print(f"  {'tree':16s} {'SAH':>7s} {'nodes/ray':>10s} {'tris/ray':>9s} {'3·nodes + 2·tris':>17s}")
    for r in rows:
        print(f"  {r['tree']:16s} {r['sah']:7.2f} {r['visits']:10.2f} {r['tests']:9.2f} {r['measured']:17.2f}")
    print(f"the trees rank the same by SAH and by measured ray cost: {rank_agreement(rows)}")


if __name__ == "__main__":
    import sys

    main(*sys.argv[1:2])  # `ploc lesson run 9 SCENE`: another scene
