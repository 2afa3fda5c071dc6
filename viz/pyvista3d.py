"""3D views with pyvista: the mesh coloured by cluster, the BVH boxes at a depth, the collapsed leaves.

All three read the trace only. The mesh is `scene/triangles` (a trace of a box scene draws its
primitives' boxes instead); each primitive's cluster at iteration k comes from the node table
(tracedata.primitive_labels, vectorized). Neighbouring clusters sit in neighbouring slots, so 3D
colours spread the slots around the hue circle by the golden ratio: adjacent clusters always
differ, where a smooth colour map would make them look alike. Boxes are one PolyData of line
cells (12 edges per box), so thousands of boxes are one actor.

Offscreen: without a display (no $DISPLAY / $WAYLAND_DISPLAY) the render window is VTK's EGL one
(Mesa llvmpipe on a CPU-only machine; Debian packages libegl1, libegl-mesa0, libgl1-mesa-dri),
chosen through VTK_DEFAULT_OPENGL_WINDOW before VTK opens a window, which also spares the
"bad X server connection" warning VTK's X window would print first. With a display `show`
opens an interactive window.
"""

from __future__ import annotations

import colorsys
import os

import numpy as np

from ploc.reference.io.files import atomic_path
from ploc.reference.spec.errors import PlocError

from ploc.viz.steps import iteration_shown
from ploc.viz.tracedata import TreeLayout, data

PANELS = ("clusters", "boxes", "leaves")
GOLDEN = 0.6180339887498949


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _pyvista(offscreen: bool):
    if offscreen and not has_display():
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista

    if offscreen:
        pyvista.OFF_SCREEN = True
    return pyvista


def distinct_colours(labels: np.ndarray) -> np.ndarray:
    """(n, 3) uint8: label j gets hue j·φ mod 1, with two alternating lightness levels."""
    labels = np.asarray(labels, np.int64)
    unique, inverse = np.unique(labels, return_inverse=True)
    hue = (unique * GOLDEN) % 1.0
    light = np.where(unique % 2 == 0, 0.55, 0.68)
    rgb = np.array([colorsys.hls_to_rgb(h, l, 0.62) for h, l in zip(hue, light)]).reshape(-1, 3)
    return (rgb[inverse] * 255).round().astype(np.uint8)


def mesh(trace, pv=None):
    """The scene as a PolyData, one cell per primitive (12 per primitive box), cell data "primitive"."""
    pv = pv or _pyvista(True)
    tris = trace.arrays.get("scene/triangles")
    if tris is not None:
        primitive = np.arange(len(tris))
    else:
        from ploc.reference.spec.scene import box_triangles

        d = data(trace)
        leaves = np.arange(trace.primitives - 1, 2 * trace.primitives - 1)
        prims = d.order  # leaf N-1+i holds primitive order[i]
        tris = box_triangles(d.lo[leaves], d.hi[leaves])
        primitive = np.repeat(prims, 12)
    n = len(tris)
    faces = np.column_stack([np.full(n, 3), np.arange(3 * n).reshape(n, 3)]).ravel()
    poly = pv.PolyData(tris.reshape(-1, 3).astype(np.float32), faces)
    poly.cell_data["primitive"] = primitive
    return poly


def boxes_polydata(lo: np.ndarray, hi: np.ndarray, pv=None):
    """Box outlines as line cells: 8 corners and 12 edges per box."""
    pv = pv or _pyvista(True)
    bits = (np.arange(8)[:, None] >> np.arange(3)[None, :]) & 1
    corners = np.where(bits[None] == 1, hi[:, None, :], lo[:, None, :]).reshape(-1, 3)
    edges = np.array([(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)])
    base = (np.arange(len(lo)) * 8)[:, None, None]
    lines = np.concatenate([np.full((len(lo), 12, 1), 2), edges[None] + base], axis=2).ravel()
    return pv.PolyData(corners.astype(np.float32), lines=lines)


def add_clusters(plotter, trace, iteration: int | None = None, pv=None) -> dict:
    """The mesh, each primitive coloured by its cluster at the start of `iteration` (default: the
    middle one)."""
    from ploc.viz.steps import NEAREST_NEIGHBOURS, Step

    pv = pv or _pyvista(True)
    if iteration is None:
        iteration = trace.iterations // 2
    k = iteration_shown(trace, Step(NEAREST_NEIGHBOURS, iteration)) if trace.iterations else None
    poly = mesh(trace, pv)
    if k is None:  # a single primitive: one cluster
        labels = np.zeros(poly.n_cells, np.int64)
    else:
        labels = data(trace).primitive_labels(k)[poly.cell_data["primitive"]]
    poly.cell_data["cluster"] = labels
    poly.cell_data["rgb"] = distinct_colours(labels)
    plotter.add_mesh(poly, scalars="rgb", rgb=True, smooth_shading=False, show_scalar_bar=False)
    count = len(data(trace).clusters(k)) if k is not None else 1
    plotter.add_text(f"{count:,} clusters at iteration {k}", font_size=11, position="upper_left")
    return {"panel": "clusters", "iteration": k, "clusters": count, "labels": int(len(np.unique(labels))),
            "cells": poly.n_cells}


def add_boxes(plotter, trace, depth: int | None = None, tree: str = "binary", pv=None) -> dict:
    """The mesh in light grey and the boxes of the nodes at `depth` (plus leaves above it), from
    the binary tree (`nodes/*`) or the final BVH (`bvh/*`)."""
    pv = pv or _pyvista(True)
    a = trace.arrays
    prefix = "nodes" if tree == "binary" else "bvh"
    if tree not in ("binary", "bvh"):
        raise PlocError(f"tree must be binary or bvh, got {tree!r}")
    layout = data(trace).tree if tree == "binary" else TreeLayout(a["bvh/left"], a["bvh/right"])
    if depth is None:
        depth = min(6, layout.height)
    if not 0 <= depth <= layout.height:
        raise PlocError(f"depth {depth} is out of range: the {tree} tree has depths 0..{layout.height}")
    nodes = layout.cut(depth)
    lo, hi = a[f"{prefix}/lo"][nodes], a[f"{prefix}/hi"][nodes]
    plotter.add_mesh(mesh(trace, pv), color="#d0d0d0", opacity=0.35)
    lines = boxes_polydata(lo, hi, pv)
    lines.cell_data["rgb"] = np.repeat(distinct_colours(np.arange(len(nodes))), 12, axis=0)
    plotter.add_mesh(lines, scalars="rgb", rgb=True, line_width=2.0 if len(nodes) < 500 else 1.0,
                     show_scalar_bar=False, lighting=False)
    plotter.add_text(f"{len(nodes):,} {tree} BVH boxes at depth {depth}", font_size=11, position="upper_left")
    return {"panel": "boxes", "tree": tree, "depth": depth, "boxes": len(nodes)}


def add_leaves(plotter, trace, pv=None) -> dict:
    """The final BVH's leaves: the mesh coloured by leaf and each leaf's box."""
    pv = pv or _pyvista(True)
    bvh = trace.bvh()
    leaves = np.flatnonzero(bvh.left < 0)
    leaves = leaves[np.argsort(bvh.first[leaves], kind="stable")]  # their ranges tile bvh.prims in this order
    leaf_of = np.empty(trace.primitives, np.int64)
    leaf_of[bvh.prims] = np.repeat(np.arange(len(leaves)), bvh.count[leaves])
    poly = mesh(trace, pv)
    poly.cell_data["rgb"] = distinct_colours(leaf_of[poly.cell_data["primitive"]])
    plotter.add_mesh(poly, scalars="rgb", rgb=True, show_scalar_bar=False)
    if len(leaves) <= 300:  # beyond that the outlines only darken the mesh
        plotter.add_mesh(boxes_polydata(bvh.lo[leaves], bvh.hi[leaves], pv), color="#303030", line_width=1.0,
                         lighting=False)
    collapsed = trace.collapse() is not None
    what = f"{len(leaves):,} leaves after collapsing ({trace.config.leaves})" if collapsed else \
        f"{len(leaves):,} leaves (binary tree: no collapse)"
    plotter.add_text(what, font_size=11, position="upper_left")
    return {"panel": "leaves", "leaves": len(leaves), "collapsed": collapsed,
            "mean_leaf_size": float(bvh.count[leaves].mean())}


def up_axis(trace) -> int:
    """Meshes are mostly y-up (teapot, bunny); a scene much thinner along one axis (a city, a flat
    layout) stands on that axis instead."""
    d = data(trace)
    extent = d.hi[0].astype(np.float64) - d.lo[0].astype(np.float64)
    thin = ({0, 1, 2} - set(d.axes)).pop()  # the axis the 2D views drop
    return thin if extent[thin] < 0.6 * np.median(extent) else 1


def _camera(plotter, trace) -> None:
    """An oblique view from the front-right, above, whichever axis is up."""
    d = data(trace)
    lo, hi = d.lo[0].astype(np.float64), d.hi[0].astype(np.float64)
    centre, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo)) or 1.0
    up = up_axis(trace)
    direction = {2: (1.0, -1.2, 1.1), 1: (0.8, 0.75, 1.4), 0: (1.1, 1.0, -1.2)}[up]
    view_up = np.eye(3)[up]
    plotter.camera_position = [tuple(centre + np.array(direction) * radius), tuple(centre), tuple(view_up)]
    plotter.reset_camera()
    plotter.camera.zoom(1.05)


def _plotter(pv, panels, size, offscreen):
    plotter = pv.Plotter(shape=(1, len(panels)), off_screen=offscreen, window_size=(size[0] * len(panels), size[1]),
                         border=len(panels) > 1, border_color="#c8c8c8", border_width=1.0)
    plotter.set_background("white")
    return plotter


def draw(plotter, trace, panels=PANELS, iteration=None, depth=None, tree="binary", pv=None) -> list[dict]:
    panels = tuple(panels)
    bad = [p for p in panels if p not in PANELS]
    if bad:
        raise PlocError(f"unknown 3D panel {', '.join(bad)}: choose from {', '.join(PANELS)}")
    drawn = []
    for i, panel in enumerate(panels):
        plotter.subplot(0, i)
        if panel == "clusters":
            drawn.append(add_clusters(plotter, trace, iteration, pv))
        elif panel == "boxes":
            drawn.append(add_boxes(plotter, trace, depth, tree, pv))
        else:
            drawn.append(add_leaves(plotter, trace, pv))
        _camera(plotter, trace)
    if len(panels) > 1:
        plotter.link_views()
    return drawn


def render_png(trace, path, panels=PANELS, iteration=None, depth=None, tree="binary", size=(520, 440)) -> dict:
    """Offscreen PNG of the panels side by side; returns {"path", "size", "panels": [...]}."""
    from PIL import Image

    pv = _pyvista(True)
    plotter = _plotter(pv, panels, size, True)
    try:
        drawn = draw(plotter, trace, panels, iteration, depth, tree, pv)
        image = plotter.screenshot(return_img=True)
    finally:
        plotter.close()
    with atomic_path(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG", optimize=True)
    return {"path": str(path), "size": [int(image.shape[1]), int(image.shape[0])], "panels": drawn}


def show(trace, panels=PANELS, iteration=None, depth=None, tree="binary", size=(640, 540)) -> list[dict]:
    """An interactive window (needs a display)."""
    if not has_display():
        raise PlocError("no display for an interactive 3D window ($DISPLAY is unset): write a PNG with -o FILE.png")
    pv = _pyvista(False)
    plotter = _plotter(pv, panels, size, False)
    drawn = draw(plotter, trace, panels, iteration, depth, tree, pv)
    plotter.show()
    return drawn
