"""The scene projected to 2D: cluster boxes at a step, and the Morton curve through the clusters.

`draw_scene` shows what the cluster array holds at a step (the primitives before the first
iteration, the clusters at the start of an iteration, the array after its compaction, the leaves
after collapsing), each box coloured by its slot in Morton order, the colours the window strip
(window.py) uses for the same slots. At the nearest-neighbour and mutual-merge steps it also marks
the selected cluster, its window's candidates and the arrow to its nearest neighbour, so the
strip and the scene show one window twice. `draw_curve` draws the Morton curve through the
centroids of the current cluster array in slot order (the sort's order, which the array keeps);
codes.py draws the codes themselves. Boxes and lines go into one PolyCollection /
LineCollection each, so a bunny-sized trace draws in about a second.
"""

from __future__ import annotations

import numpy as np

from ploc.viz import style
from ploc.viz.steps import COLLAPSE, COMPACTION, MORTON_CODES, MUTUAL_MERGES, NEAREST_NEIGHBOURS, SORT, as_step
from ploc.viz.tracedata import data

LABEL_LIMIT = 64  # number the points when there are at most this many


def shown_boxes(trace, step) -> tuple[np.ndarray, np.ndarray, str]:
    """(lo, hi, what) of the boxes the scene view draws at `step`, in Morton order."""
    d = data(trace)
    n, iterations = trace.primitives, trace.iterations
    if step.name == COLLAPSE:
        bvh = trace.bvh()
        leaves = np.flatnonzero(bvh.left < 0)
        leaves = leaves[np.argsort(bvh.first[leaves], kind="stable")]
        # Order the leaves by their first primitive along the Morton curve, so colours match the curve's.
        sorted_position = np.argsort(d.order, kind="stable")[bvh.prims]
        first_on_curve = np.minimum.reduceat(sorted_position, bvh.first[leaves])
        leaves = leaves[np.argsort(first_on_curve, kind="stable")]
        return bvh.lo[leaves], bvh.hi[leaves], "leaves after collapsing"
    if step.name in (MORTON_CODES, SORT):
        ids = np.arange(n - 1, 2 * n - 1)
        return d.lo[ids], d.hi[ids], "primitive boxes"
    if step.name == COMPACTION:
        ids = d.clusters(step.iteration + 1)
        what = "clusters after compaction" if step.iteration + 1 < iterations else "cluster after compaction: the root"
        return d.lo[ids], d.hi[ids], what
    ids = d.clusters(step.iteration)
    return d.lo[ids], d.hi[ids], f"clusters at the start of iteration {step.iteration}"


def draw_primitives(ax, trace, axes) -> int:
    """The input triangles, projected, as a faint grey underlay (when the trace stores them)."""
    from matplotlib.collections import PolyCollection

    tris = trace.arrays.get("scene/triangles")
    if tris is None:
        return 0
    a, b = axes
    ax.add_collection(PolyCollection(tris[:, :, [a, b]], facecolors=style.PRIMITIVE, edgecolors="none",
                                     alpha=0.45, rasterized=len(tris) > 2000, zorder=0.5))
    return len(tris)


def draw_boxes(ax, lo, hi, axes, colours, alpha=0.35, zorder=1.0, edge_darken=0.6):
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import to_rgba_array

    count = len(lo)
    colours = to_rgba_array(colours)
    edges = colours * [edge_darken, edge_darken, edge_darken, 1]
    coll = PolyCollection(style.box_quads(lo, hi, axes), facecolors=colours, edgecolors=edges, alpha=alpha,
                          linewidths=style.edge_width(count), rasterized=count > 2000, zorder=zorder)
    ax.add_collection(coll)
    return coll


def draw_scene(ax, trace, step_or_iteration=0, axes=None, cluster: int | None = None, mark: bool = True) -> dict:
    """Cluster boxes at a step, projected onto `axes` (default: TraceData.axes, usually xy).
    Returns {"view", "step", "boxes", "primitives", "cluster"}: boxes drawn equals the clusters at
    that step; `cluster` the slot whose window is marked (None when none is; `mark=False`: never)."""
    step = as_step(step_or_iteration, NEAREST_NEIGHBOURS)
    d = data(trace)
    axes = tuple(axes or d.axes)
    lo, hi, what = shown_boxes(trace, step)
    prims = draw_primitives(ax, trace, axes)
    draw_boxes(ax, lo, hi, axes, style.morton_colours(len(lo)))
    style.frame(ax, d.lo[0], d.hi[0], axes)
    marked = None
    if mark and step.name in (NEAREST_NEIGHBOURS, MUTUAL_MERGES) and trace.iterations:
        marked = _mark_window(ax, trace, step.iteration, cluster, axes)
    style.title(ax, f"{len(lo):,} {what}")
    style.morton_colourbar(ax, len(lo), "slot" if step.name != COLLAPSE else "leaf")
    return {"view": "scene", "step": str(step), "boxes": len(lo), "primitives": prims, "cluster": marked}


def _mark_window(ax, trace, k: int, cluster, axes) -> int:
    """The selected cluster (blue), its candidates (blue dashed outlines) and its nn arrow (red)."""
    from matplotlib.collections import PolyCollection

    from ploc.viz.window import selected, window

    d = data(trace)
    a, b = axes
    ids = d.clusters(k)
    i = selected(trace, k, cluster)
    js = window(trace, k, i)
    nn = int(trace.iteration(k)["nn"][i])
    count = len(ids)
    ax.add_collection(PolyCollection(style.box_quads(d.lo[ids[js]], d.hi[ids[js]], axes), facecolors="none",
                                     edgecolors=style.CHOSEN, linestyles="--", linewidths=0.9 if count <= 500 else 0.5,
                                     zorder=3))
    ax.add_collection(PolyCollection(style.box_quads(d.lo[ids[[i]]], d.hi[ids[[i]]], axes), facecolors="none",
                                     edgecolors=style.CHOSEN, linewidths=2.2, zorder=4))
    p, q = d.centres(ids[[i, nn]])[:, [a, b]]
    ax.annotate("", xy=q, xytext=p, zorder=5,
                arrowprops=dict(arrowstyle="-|>", color=style.PARTNER, linewidth=1.8, mutation_scale=10))
    ax.plot(*p, "o", color=style.CHOSEN, markersize=4, zorder=5)
    r = trace.config.radius
    style.legend(ax, [(f"slot {i}", dict(facecolor="none", edgecolor=style.CHOSEN, linewidth=2)),
                      (f"its window: slots {max(0, i - r)}..{min(count - 1, i + r)}",
                       dict(facecolor="none", edgecolor=style.CHOSEN, linestyle="--")),
                      (f"its nearest neighbour: slot {nn}", dict(kind="line", color=style.PARTNER, linewidth=1.8))],
                 outside=True)
    return i


def draw_curve(ax, trace, step_or_iteration=SORT, axes=None) -> dict:
    """The Morton curve: the polyline through the centroids of the cluster array at the step, in
    slot order (the sorted primitives at morton_codes and sort). Returns {"view", "step",
    "points", "segments", "order"}; `order` lists the node ids (at sort: the primitive indices)
    in the order drawn."""
    from matplotlib.collections import LineCollection

    step = as_step(step_or_iteration, SORT)
    d = data(trace)
    axes = tuple(axes or d.axes)
    a, b = axes
    n = trace.primitives
    style.frame(ax, d.lo[0], d.hi[0], axes)
    if step.name in (MORTON_CODES, SORT) or trace.iterations == 0:
        ids, what = np.arange(n - 1, 2 * n - 1), "sorted primitives"
    elif step.name == COLLAPSE:
        ids, what = d.clusters(trace.iterations - 1), f"clusters of iteration {trace.iterations - 1}"
    elif step.name == COMPACTION:
        ids, what = d.clusters(step.iteration + 1), "clusters after compaction"
    else:
        ids, what = d.clusters(step.iteration), f"clusters of iteration {step.iteration}"
    centres = d.centres(ids)[:, [a, b]]
    count = len(ids)
    if count > 1:
        segments = np.stack([centres[:-1], centres[1:]], axis=1)
        colours = style.morton_colours(count - 1)
        ax.add_collection(LineCollection(segments, colors=colours, linewidths=1.4 if count <= 500 else 0.6,
                                         zorder=2, rasterized=count > 5000))
    ax.scatter(centres[:, 0], centres[:, 1], c=style.morton_colours(count), s=_dot(count), zorder=3,
               linewidths=0.3 if count <= 500 else 0, edgecolors="black")
    ax.scatter(centres[:1, 0], centres[:1, 1], marker="o", s=60, facecolors="none", edgecolors="black",
               zorder=4, linewidths=1.2)
    if count <= LABEL_LIMIT:
        for slot in range(count):
            ax.annotate(str(slot), centres[slot], fontsize=5.5, xytext=(2.5, 2.5), textcoords="offset points",
                        color="#222222", zorder=5)
    style.title(ax, f"Morton curve through {count:,} {what}")
    style.legend(ax, [("first slot", dict(kind="line", marker="o", markersize=6, markerfacecolor="none",
                                          color="black", linestyle="none")),
                      ("curve in slot order", dict(kind="line", color=style.morton_colours(3)[1], linewidth=1.6))],
                 outside=True)
    style.morton_colourbar(ax, count, "slot")
    if step.name in (MORTON_CODES, SORT) or trace.iterations == 0:
        order = trace.arrays["sort/order"].astype(np.int64)
    else:
        order = ids.astype(np.int64)
    return {"view": "curve", "step": str(step), "points": count, "segments": max(count - 1, 0), "order": order}


def _dot(count: int) -> float:
    return 28 if count <= 64 else 12 if count <= 1000 else 5 if count <= 5000 else 1.5 if count <= 20000 else 0.5
