"""Cluster snapshots: the scene's cluster boxes at a few iterations of a trace, side by side.

Reads only the trace: the cluster array of iteration k names node ids, and the node table holds
their boxes, so the picture shows exactly what the execution that wrote the trace did.
"""

from __future__ import annotations

import numpy as np


def snapshot_iterations(trace, count: int = 4) -> list[int]:
    """`count` iterations spread from the first to the last (the last one is the root's merge)."""
    k = trace.iterations
    if k == 0:
        return []
    return sorted(set(np.linspace(0, k - 1, min(count, k)).round().astype(int).tolist()))


def cluster_boxes(trace, iteration: int) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of every cluster at the start of `iteration`."""
    ids = trace.iteration(iteration)["clusters"]
    return trace.arrays["nodes/lo"][ids], trace.arrays["nodes/hi"][ids]


def draw_clusters(ax, trace, iteration: int, axes=(0, 1)) -> int:
    """Draw the cluster boxes of one iteration, projected onto `axes`; returns how many were drawn."""
    from matplotlib.collections import PolyCollection

    from ploc.viz.style import box_quads, morton_colours

    lo, hi = cluster_boxes(trace, iteration)
    a, b = axes
    colours = morton_colours(len(lo))  # colour follows the Morton order, as in every 2D view
    ax.add_collection(PolyCollection(box_quads(lo, hi, axes), facecolors=colours,
                                     edgecolors=colours * [0.6, 0.6, 0.6, 1], alpha=0.35, linewidths=0.6))
    scene_lo, scene_hi = trace.arrays["nodes/lo"][0], trace.arrays["nodes/hi"][0]
    pad = 0.02 * max(float(scene_hi[a] - scene_lo[a]), float(scene_hi[b] - scene_lo[b]), 1e-30)
    ax.set_xlim(scene_lo[a] - pad, scene_hi[a] + pad)
    ax.set_ylim(scene_lo[b] - pad, scene_hi[b] + pad)
    ax.set_aspect("equal")
    ax.set_title(f"iteration {iteration}: {len(lo)} clusters", fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    return len(lo)


def save_snapshots(trace, path, count: int = 4, axes=(0, 1)):
    """A PNG of `count` iterations side by side; returns the path written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ploc.reference.io.files import atomic_path
    picks = snapshot_iterations(trace, count)
    fig, axs = plt.subplots(1, max(len(picks), 1), figsize=(3.2 * max(len(picks), 1), 3.4), squeeze=False)
    for ax, k in zip(axs[0], picks):
        draw_clusters(ax, trace, k, axes)
    names = "xyz"
    fig.suptitle(f"PLOC clusters ({trace.execution}, r = {trace.config.radius}, "
                 f"{trace.primitives} primitives, projected onto {names[axes[0]]}{names[axes[1]]})", fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
