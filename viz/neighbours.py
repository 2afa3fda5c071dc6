"""One PLOC iteration in 2D: one cluster's candidates, every nearest-neighbour arrow, the merges.

`draw_candidates` zooms on one cluster i and the clusters of its window (slots i-r .. i+r of
the array, window.py draws the same window as a strip of slots): each candidate coloured by its
distance d(i, j) = SA(box_i ∪ box_j), and the union box with the nearest neighbour the trace
recorded. `draw_arrows` draws every cluster's arrow to its nearest neighbour and highlights the
mutual pairs (nn(nn(i)) = i), the pairs that merge. `draw_merges` shows those merges: the two
children and the new node's box. All numbers come from the trace; the candidates' distances use
the reference's surface-area formula (tracedata.TraceData.distances), so the nearest neighbour's
distance is exactly the trace's. Legends sit below the axes, never over a candidate.
"""

from __future__ import annotations

import numpy as np

from ploc.viz import style
from ploc.viz.scene2d import draw_boxes
from ploc.viz.steps import MUTUAL_MERGES, NEAREST_NEIGHBOURS, as_step, iteration_shown
from ploc.viz.tracedata import data
from ploc.viz.window import selected, window

MAX_ARROWS = 3000  # beyond this many arrows a view draws an evenly spaced subset and says so
MERGES_OUTLINED = 1500  # beyond this many merges the new nodes are filled, not outlined


def draw_candidates(ax, trace, step_or_iteration=0, cluster: int | None = None, axes=None) -> dict:
    """The candidates of `cluster` (a slot; default the middle one) in the scene, zoomed.
    Returns {"view", "step", "cluster", "candidates", "slots", "distances", "nn", "distance"}."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Rectangle

    step = as_step(step_or_iteration, NEAREST_NEIGHBOURS)
    k = iteration_shown(trace, step)
    if k is None:
        style.message(ax, "one primitive: no search")
        return {"view": "candidates", "step": str(step), "cluster": None, "candidates": 0}
    d = data(trace)
    axes = tuple(axes or d.axes)
    a, b = axes
    ids = d.clusters(k)
    it = trace.iteration(k)
    i = selected(trace, k, cluster)
    js = window(trace, k, i)
    dist = d.distances(k, i, js)
    nn, nn_distance = int(it["nn"][i]), it["distance"][i]

    # Zoom on the window's clusters; the legend goes below the axes.
    shown = np.concatenate([[ids[i]], ids[js]])
    lo, hi = d.lo[shown].min(axis=0).astype(np.float64), d.hi[shown].max(axis=0).astype(np.float64)
    lo_b, hi_b = lo.copy(), hi.copy()
    # Widen the narrower side so the zoom is about square.
    width, height = hi_b[a] - lo_b[a], hi_b[b] - lo_b[b]
    for axis, have, want in ((a, width, 0.9 * height), (b, height, 0.9 * width)):
        if have < want:
            lo_b[axis] -= (want - have) / 2
            hi_b[axis] += (want - have) / 2
    style.frame(ax, lo_b, hi_b, axes, pad=0.06)

    draw_boxes(ax, d.lo[ids], d.hi[ids], axes, style.CONTEXT_FACE, alpha=0.5, zorder=0.8)
    norm_d = (dist - dist.min()) / max(float(dist.max() - dist.min()), 1e-30)
    colours = style.cmap(style.DISTANCE_CMAP)(norm_d)
    draw_boxes(ax, d.lo[ids[js]], d.hi[ids[js]], axes, colours, alpha=0.3, zorder=1, edge_darken=0.8)
    draw_boxes(ax, d.lo[ids[[i]]], d.hi[ids[[i]]], axes, [style.cmap("Blues")(0.8)], alpha=0.5, zorder=2)
    centre = d.centres(ids[[i]])[0, [a, b]]
    targets = d.centres(ids[js])[:, [a, b]]
    ax.add_collection(LineCollection(np.stack([np.broadcast_to(centre, targets.shape), targets], 1),
                                     colors=colours, linewidths=0.8, zorder=3))
    u_lo = np.minimum(d.lo[ids[i]], d.lo[ids[nn]])
    u_hi = np.maximum(d.hi[ids[i]], d.hi[ids[nn]])
    ax.add_patch(Rectangle((u_lo[a], u_lo[b]), u_hi[a] - u_lo[a], u_hi[b] - u_lo[b], fill=False,
                           edgecolor=style.PARTNER, linestyle="--", linewidth=1.4, zorder=4))
    nn_centre = d.centres(ids[[nn]])[0, [a, b]]
    ax.plot(*np.stack([centre, nn_centre]).T, color=style.PARTNER, linewidth=2.2, zorder=5)
    ax.plot(*centre, "o", color=style.CHOSEN, markersize=5, zorder=6)
    ax.plot(*centre, "o", markerfacecolor="none", markeredgecolor=style.CHOSEN, markersize=13, markeredgewidth=1.5,
            zorder=6)
    ax.plot(*nn_centre, "o", color=style.PARTNER, markersize=5, zorder=6)
    mutual = int(it["nn"][nn]) == i

    style.title(ax, f"slot {i}'s candidates: nearest neighbour {nn}"
                    f"{' (mutual)' if mutual else ''}")
    style.legend(ax, [(f"cluster {i}", dict(kind="line", marker="o", markersize=8, markerfacecolor="none",
                                            markeredgecolor=style.CHOSEN, linestyle="none")),
                      ("candidates: near → far", dict(facecolor=style.cmap(style.DISTANCE_CMAP)(0.35), alpha=0.5)),
                      (f"nearest neighbour {nn}", dict(kind="line", color=style.PARTNER, linewidth=2.2)),
                      (f"box {i} ∪ box {nn}: d = {float(nn_distance):.4g}",
                       dict(kind="line", color=style.PARTNER, linestyle="--"))], outside=True)
    return {"view": "candidates", "step": str(step), "cluster": i, "candidates": len(js), "slots": js,
            "distances": dist, "nn": nn, "distance": nn_distance}


def draw_arrows(ax, trace, step_or_iteration=0, axes=None, max_arrows: int = MAX_ARROWS) -> dict:
    """Every cluster's arrow to its nearest neighbour; mutual pairs as red bars.
    Returns {"view", "step", "arrows", "mutual_pairs", "mutual_total", "pairs", "subsampled"}:
    `pairs` are the (i, nn(i)) slot pairs drawn in red."""
    from matplotlib.collections import LineCollection

    step = as_step(step_or_iteration, NEAREST_NEIGHBOURS)
    k = iteration_shown(trace, step)
    if k is None:
        style.message(ax, "one primitive: no nearest neighbours")
        return {"view": "arrows", "step": str(step), "arrows": 0, "mutual_pairs": 0, "mutual_total": 0,
                "pairs": np.zeros((0, 2), np.int64), "subsampled": False}
    d = data(trace)
    axes = tuple(axes or d.axes)
    a, b = axes
    ids = d.clusters(k)
    nn = trace.iteration(k)["nn"].astype(np.int64)
    c = len(ids)
    centres = d.centres(ids)[:, [a, b]]
    draw_boxes(ax, d.lo[ids], d.hi[ids], axes, style.morton_colours(c), alpha=0.18, zorder=0.8)

    lower = d.mutual(k)
    in_pair = np.zeros(c, bool)
    in_pair[lower] = in_pair[nn[lower]] = True
    single = np.flatnonzero(~in_pair)
    single_drawn, pairs_drawn = _subsample(single, max_arrows), _subsample(lower, max_arrows)
    subsampled = len(single_drawn) < len(single) or len(pairs_drawn) < len(lower)
    if len(single_drawn):
        start, delta = centres[single_drawn], centres[nn[single_drawn]] - centres[single_drawn]
        big = c <= 300
        ax.quiver(start[:, 0], start[:, 1], delta[:, 0], delta[:, 1], angles="xy", scale_units="xy", scale=1,
                  color=style.ARROW, units="dots", width=1.1 if big else 0.6, headwidth=5 if big else 4,
                  headlength=6 if big else 4, headaxislength=5 if big else 3.5, zorder=3)
    if len(pairs_drawn):
        seg = np.stack([centres[pairs_drawn], centres[nn[pairs_drawn]]], 1)
        ax.add_collection(LineCollection(seg, colors=style.PARTNER, linewidths=2.4 if c <= 300 else 1.0, zorder=4))
        ends = seg.reshape(-1, 2)
        ax.scatter(ends[:, 0], ends[:, 1], s=14 if c <= 300 else 2, color=style.PARTNER, zorder=5, linewidths=0)
    style.frame(ax, d.lo[0], d.hi[0], axes)
    note = f", 1 in {max(1, round(max(len(single), len(lower)) / max_arrows))} shown" if subsampled else ""
    style.title(ax, f"nearest neighbours of {c:,} clusters: {len(lower):,} mutual pairs{note}")
    style.legend(ax, [("nn(i): i → its nearest neighbour", dict(kind="line", color=style.ARROW, marker=">",
                                                               markersize=4, linewidth=1)),
                      ("mutual pair: nn(nn(i)) = i, merges", dict(kind="line", color=style.PARTNER, linewidth=2.4,
                                                                  marker="o", markersize=3))], outside=True)
    return {"view": "arrows", "step": str(step), "arrows": len(single_drawn), "mutual_pairs": len(pairs_drawn),
            "mutual_total": len(lower), "pairs": np.stack([pairs_drawn, nn[pairs_drawn]], 1), "subsampled": subsampled}


def _subsample(slots: np.ndarray, limit: int) -> np.ndarray:
    """At most `limit` of the slots, evenly spaced (deterministic)."""
    if len(slots) <= limit:
        return slots
    return slots[np.linspace(0, len(slots) - 1, limit).round().astype(np.int64)]


def draw_merges(ax, trace, step_or_iteration=0, axes=None) -> dict:
    """The merges of iteration k: each mutual pair's two boxes and the new node's box around them.
    Returns {"view", "step", "merges", "new_nodes", "unmerged"}."""
    from matplotlib.collections import LineCollection, PolyCollection

    step = as_step(step_or_iteration, MUTUAL_MERGES)
    k = iteration_shown(trace, step)
    if k is None:
        style.message(ax, "one primitive: no merges")
        return {"view": "merges", "step": str(step), "merges": 0, "new_nodes": np.zeros(0, np.int32), "unmerged": 1}
    d = data(trace)
    axes = tuple(axes or d.axes)
    a, b = axes
    ids = d.clusters(k)
    it = trace.iteration(k)
    nn = it["nn"].astype(np.int64)
    lower = d.mutual(k)
    new = it["new_node"][lower]
    in_pair = np.zeros(len(ids), bool)
    in_pair[lower] = in_pair[nn[lower]] = True
    stay = np.flatnonzero(~in_pair)
    children = np.concatenate([ids[lower], ids[nn[lower]]])
    count = len(new)
    crowded = count > MERGES_OUTLINED  # outlines would merge into one red blot: fill the new boxes instead
    draw_boxes(ax, d.lo[ids[stay]], d.hi[ids[stay]], axes, style.CONTEXT_FACE, alpha=0.6, zorder=1)
    if not crowded:
        draw_boxes(ax, d.lo[children], d.hi[children], axes, style.PARTNER_LIGHT, alpha=0.55, zorder=2,
                   edge_darken=0.8)
    ax.add_collection(PolyCollection(style.box_quads(d.lo[new], d.hi[new], axes),
                                     facecolors=style.PARTNER if crowded else "none",
                                     alpha=0.3 if crowded else None, edgecolors="none" if crowded else style.PARTNER,
                                     linewidths=0 if crowded else max(style.edge_width(count) * 1.6, 0.3), zorder=3,
                                     rasterized=crowded))
    if count and count <= 2000:
        ca, cb = d.centres(ids[lower])[:, [a, b]], d.centres(ids[nn[lower]])[:, [a, b]]
        ax.add_collection(LineCollection(np.stack([ca, cb], 1), colors=style.PARTNER, linewidths=0.6, zorder=4))
    if count <= 40:
        for node in new:
            ax.annotate(str(int(node)), (float(d.lo[node, a]), float(d.hi[node, b])), fontsize=5.5,
                        color=style.PARTNER, xytext=(1, -6), textcoords="offset points", zorder=5)
    style.frame(ax, d.lo[0], d.hi[0], axes)
    ids_text = f" (new nodes {int(new.min())}..{int(new.max())})" if count else ""
    style.title(ax, f"{count:,} merges{ids_text}, {len(stay):,} clusters wait")
    new_style = dict(facecolor=style.PARTNER, alpha=0.3) if crowded else \
        dict(facecolor="none", edgecolor=style.PARTNER, linewidth=1.4)
    style.legend(ax, [("new node: box of the merged pair", new_style)]
                 + ([] if crowded else [("its two children", dict(facecolor=style.PARTNER_LIGHT))])
                 + [("no mutual partner: waits", dict(facecolor=style.CONTEXT_FACE, edgecolor=style.CONTEXT_EDGE))],
                 outside=True)
    return {"view": "merges", "step": str(step), "merges": count, "new_nodes": new, "unmerged": len(stay)}
