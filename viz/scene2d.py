"""The scene projected to 2D: cluster boxes at a step, and the Morton curve through the centroids.

`draw_scene` shows what the cluster array holds at a step (the primitives before the first
iteration, the clusters at the start of an iteration, the array after its compaction, the leaves
after collapsing), each box coloured by its slot in Morton order. `draw_morton` shows step 2 and
3 of the design: the centroids coloured by their Morton code over the coarsest quantisation cells,
then the curve that visits them in sorted order (and, during the iterations, the cluster array,
which keeps that order). Boxes and lines go into one PolyCollection / LineCollection each, so a
bunny-sized trace draws in about a second.
"""

from __future__ import annotations

import numpy as np

from ploc.viz import style
from ploc.viz.steps import as_step
from ploc.viz.tracedata import data

LABEL_LIMIT = 64  # number the points when there are at most this many


def shown_boxes(trace, step) -> tuple[np.ndarray, np.ndarray, str]:
    """(lo, hi, what) of the boxes the scene view draws at `step`, in Morton order."""
    d = data(trace)
    n, iterations = trace.primitives, trace.iterations
    if step.name == "collapse":
        bvh = trace.bvh()
        leaves = np.flatnonzero(bvh.left < 0)
        leaves = leaves[np.argsort(bvh.first[leaves], kind="stable")]
        # Order the leaves by their first primitive along the Morton curve, so colours match the curve's.
        sorted_position = np.argsort(d.order, kind="stable")[bvh.prims]
        first_on_curve = np.minimum.reduceat(sorted_position, bvh.first[leaves])
        leaves = leaves[np.argsort(first_on_curve, kind="stable")]
        return bvh.lo[leaves], bvh.hi[leaves], "leaves after collapsing"
    if step.name in ("morton", "sort"):
        ids = np.arange(n - 1, 2 * n - 1)
        return d.lo[ids], d.hi[ids], "primitive boxes"
    if step.name == "compaction":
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


def draw_scene(ax, trace, step_or_iteration=0, axes=None) -> dict:
    """Cluster boxes at a step, projected onto `axes` (default: TraceData.axes, usually xy).
    Returns {"view", "step", "boxes", "primitives"}: boxes drawn equals the clusters at that step."""
    step = as_step(step_or_iteration, "search")
    d = data(trace)
    axes = tuple(axes or d.axes)
    lo, hi, what = shown_boxes(trace, step)
    prims = draw_primitives(ax, trace, axes)
    draw_boxes(ax, lo, hi, axes, style.morton_colours(len(lo)))
    style.frame(ax, d.lo[0], d.hi[0], axes)
    style.title(ax, f"{len(lo):,} {what}")
    style.morton_colourbar(ax, len(lo), "slot in Morton order" if step.name != "collapse" else "leaf in Morton order")
    return {"view": "scene", "step": str(step), "boxes": len(lo), "primitives": prims}


def draw_morton(ax, trace, step_or_iteration="sort", axes=None) -> dict:
    """Morton codes (step morton: centroids coloured by code over the coarse cells) or the Morton
    curve (other steps: the polyline through the centroids of the current cluster array, in order).
    Returns {"view", "step", "points", "segments", "order"}; `order` lists the node ids (or, at
    step morton, the primitive indices) in the order drawn."""
    from matplotlib.collections import LineCollection

    step = as_step(step_or_iteration, "search")
    d = data(trace)
    axes = tuple(axes or d.axes)
    a, b = axes
    n = trace.primitives
    style.frame(ax, d.lo[0], d.hi[0], axes)
    if step.name == "morton":
        leaf = (n - 1) + np.argsort(trace.arrays["sort/order"], kind="stable")  # each primitive's leaf
        centres = d.centres(leaf)
        rank = np.argsort(np.argsort(trace.arrays["morton/codes"], kind="stable"), kind="stable")
        _morton_cells(ax, trace, axes)
        ax.scatter(centres[:, a], centres[:, b], c=rank, cmap=style.MORTON_CMAP, s=_dot(n), zorder=3,
                   linewidths=0, vmin=0, vmax=max(n - 1, 1))
        if n <= LABEL_LIMIT:  # the leading bits choose the coarse cells: show those
            bits = trace.config.morton_bits
            for p, code in enumerate(trace.arrays["morton/codes"].tolist()):
                ax.annotate(f"{code >> (bits - 6):06b}…", centres[p, [a, b]], fontsize=5, xytext=(2, 2),
                            textcoords="offset points", color="#333333")
        style.title(ax, f"Morton codes of {n:,} centroids (colour = code)")
        style.morton_colourbar(ax, n, "Morton code: low to high")
        return {"view": "morton", "step": str(step), "points": n, "segments": 0,
                "order": np.arange(n, dtype=np.int64)}
    if step.name in ("morton", "sort") or trace.iterations == 0:
        ids, what = np.arange(n - 1, 2 * n - 1), "sorted primitives"
    elif step.name == "collapse":
        ids, what = d.clusters(trace.iterations - 1), f"clusters of iteration {trace.iterations - 1}"
    elif step.name == "compaction":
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
                 loc="upper left")
    style.morton_colourbar(ax, count, "slot in Morton order")
    if step.name == "sort" or trace.iterations == 0:
        order = trace.arrays["sort/order"].astype(np.int64)
    else:
        order = ids.astype(np.int64)
    return {"view": "morton", "step": str(step), "points": count, "segments": max(count - 1, 0), "order": order}


def _dot(count: int) -> float:
    return 28 if count <= 64 else 12 if count <= 1000 else 5 if count <= 5000 else 1.5 if count <= 20000 else 0.5


def _morton_cells(ax, trace, axes, level: int = 3) -> None:
    """The 2^level coarsest quantisation cells per axis, in input coordinates (the frame bounds
    are stored in the normalised frame: multiply back by 2^E, exact for a power of two)."""
    from matplotlib.collections import LineCollection

    e = int(trace.arrays["frame/exponent"][0])
    lo = np.ldexp(trace.arrays["morton/frame_lo"].astype(np.float64), e)
    hi = np.ldexp(trace.arrays["morton/frame_hi"].astype(np.float64), e)
    a, b = axes
    cells = 2 ** level
    lines = []
    for axis, other in ((a, b), (b, a)):
        if hi[axis] <= lo[axis]:
            continue
        for t in np.linspace(lo[axis], hi[axis], cells + 1):
            p0, p1 = np.zeros(2), np.zeros(2)
            i, j = (0, 1) if axis == a else (1, 0)
            p0[i] = p1[i] = t
            p0[j], p1[j] = lo[other], hi[other]
            lines.append([p0, p1])
    if lines:
        ax.add_collection(LineCollection(lines, colors="#9e9e9e", linewidths=0.5, linestyles=":", zorder=1))
