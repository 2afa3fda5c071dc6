"""The tree drawn: the dendrogram PLOC grows iteration by iteration, and the collapse on that tree.

PLOC builds the binary tree bottom-up: every mutual merge of iteration k makes one interior
node (docs/design.md §1, step 4). `draw_tree` draws the final tree as a dendrogram whose leaves are the
primitives in depth-first order (so no two links cross) and whose nodes stand at the height of
the iteration that made them (or, `heights="area"`, at their surface area over the root's, the
quantity the SAH weighs). At a step, the nodes made so far are drawn in black, the ones this
step makes in red, the clusters of the current array (the roots of the forest) as dots, and the
rest of the tree, not yet built, as a faint ghost: the tree grows into it step by step.

`draw_collapse` draws the same tree after subtree collapsing (docs/design.md §1, step 5,
reference/spec/collapse.py): every node that becomes a leaf shades its whole subtree, nodes
inside a leaf are grey, and each interior node carries both of its costs, as a leaf
(c_I·SA·n) and as an interior node (c_T·SA + C(L) + C(R)), divided by SA(root) as the SAH
cost is; the cheaper one decides (adaptive mode collapses where the leaf cost is lower).

Node ids follow the trace: interior nodes 0 .. N-2 (the root is 0), primitives' leaves N-1 ..
2N-2 in sorted order.
"""

from __future__ import annotations

import numpy as np

from ploc.viz import style
from ploc.viz.steps import COLLAPSE, COMPACTION, MORTON_CODES, MUTUAL_MERGES, NEAREST_NEIGHBOURS, SORT, as_step
from ploc.viz.tracedata import data

LABEL_LIMIT = 64    # node ids are written when the tree has at most this many leaves
COSTS_LIMIT = 80    # costs are written at every interior node up to this many leaves
NEW = style.PARTNER
BUILT = "#222222"
GHOST = "#dddddd"


class Dendrogram:
    """x and heights of every node of a trace's binary tree, and the iteration that made it."""

    def __init__(self, trace):
        d = data(trace)
        a = trace.arrays
        self.n = trace.primitives
        self.left, self.right = a["nodes/left"], a["nodes/right"]
        m = len(self.left)
        tree = d.tree
        self.made = np.full(m, -1, np.int64)  # the iteration that made each interior node; -1: a leaf
        for k in range(trace.iterations):
            new = trace.iteration(k)["new_node"]
            self.made[new[new >= 0]] = k
        # x: leaves at their depth-first position, interior nodes midway between their children
        # (children have larger ids than their parents, so a pass from the last id up fills them in).
        self.x = tree.position.astype(np.float64).copy()
        inner = np.flatnonzero(self.left >= 0)
        for v in inner[::-1]:
            self.x[v] = 0.5 * (self.x[self.left[v]] + self.x[self.right[v]])
        area = _areas(d)
        self.area = area / area[0] if area[0] > 0 else np.ones_like(area)

    def heights(self, mode: str) -> np.ndarray:
        if mode == "iteration":
            return (self.made + 1).astype(np.float64)
        if mode == "area":
            return self.area
        raise ValueError(f"heights must be 'iteration' or 'area', got {mode!r}")


def _areas(d) -> np.ndarray:
    from ploc.reference.spec.geometry import F32, surface_area

    lo = (d.lo * d.scale).astype(F32)
    hi = (d.hi * d.scale).astype(F32)
    return surface_area(lo, hi).astype(np.float64)


def dendrogram(trace) -> Dendrogram:
    cached = trace.__dict__.get("_viz_dendrogram")
    if cached is None:
        cached = trace.__dict__["_viz_dendrogram"] = Dendrogram(trace)
    return cached


def built_through(trace, step) -> tuple[int, int | None]:
    """(iterations whose nodes exist after the step, the iteration whose merges are new at it)."""
    if step.name in (MORTON_CODES, SORT):
        return 0, None
    if step.name == COLLAPSE:
        return trace.iterations, None
    k = step.iteration
    if step.name == NEAREST_NEIGHBOURS:
        return k, None
    if step.name == MUTUAL_MERGES:
        return k + 1, k
    return k + 1, None  # compaction


def _links(t: Dendrogram, nodes: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Elbow links of `nodes` to their children: (2·len, 3, 2) polylines."""
    out = []
    for child in (t.left, t.right):
        cx, cy = t.x[child[nodes]], y[child[nodes]]
        px, py = t.x[nodes], y[nodes]
        out.append(np.stack([np.stack([cx, cy], 1), np.stack([cx, py], 1), np.stack([px, py], 1)], 1))
    return np.concatenate(out) if out else np.zeros((0, 3, 2))


def _frame(ax, t: Dendrogram, y: np.ndarray, mode: str, top: float) -> None:
    ax.set_xlim(-0.8, t.n - 0.2)
    if mode == "area":
        floor = max(float(y[y > 0].min()) if (y > 0).any() else 1e-6, 1e-12)
        ax.set_yscale("log")
        ax.set_ylim(floor / 2.5, 2.5)
        ax.set_ylabel("SA(node) / SA(root), log", fontsize=7.5)
    else:
        ax.set_ylim(-0.9 if t.n <= LABEL_LIMIT else -0.3, top + 0.8)
        ax.set_ylabel("iteration that made the node", fontsize=7.5)
        ax.set_yticks(range(0, int(top) + 1), ["leaves"] + [str(k) for k in range(int(top))])
    ax.set_xticks([])
    ax.tick_params(labelsize=6.5)
    for side in ("top", "right", "bottom"):
        ax.spines[side].set_visible(False)


def draw_tree(ax, trace, step_or_iteration=0, heights: str = "iteration") -> dict:
    """The dendrogram at a step. Returns {"view", "step", "built", "new", "roots", "heights"}:
    the node ids built so far, the ones made at this step, and the current clusters (forest roots)."""
    from matplotlib.collections import LineCollection

    step = as_step(step_or_iteration, NEAREST_NEIGHBOURS)
    if trace.primitives < 2:
        style.message(ax, "one primitive: the tree is one leaf")
        return {"view": "tree", "step": str(step), "built": np.zeros(0, np.int64), "new": np.zeros(0, np.int64),
                "roots": np.zeros(1, np.int64), "heights": heights}
    t = dendrogram(trace)
    y = t.heights(heights)
    done, fresh = built_through(trace, step)
    inner = np.flatnonzero(t.left >= 0)
    built = inner[t.made[inner] < done]
    new = inner[t.made[inner] == fresh] if fresh is not None else np.zeros(0, np.int64)
    old = np.setdiff1d(built, new)
    ghost = inner[t.made[inner] >= done]
    d = data(trace)
    roots = d.clusters(done).astype(np.int64) if done < trace.iterations else np.zeros(1, np.int64)
    small = t.n <= LABEL_LIMIT
    for nodes, colour, width, z in ((ghost, GHOST, 1.0, 1), (old, BUILT, 1.3 if small else 0.6, 2),
                                    (new, NEW, 2.4 if small else 1.0, 3)):
        if len(nodes):
            ax.add_collection(LineCollection(_links(t, nodes, y), colors=colour, linewidths=width, zorder=z,
                                             rasterized=t.n > 3000))
    leaves = np.arange(t.n - 1, 2 * t.n - 1)
    ax.scatter(t.x[leaves], y[leaves], s=10 if small else 1, color="#888888", zorder=3, linewidths=0)
    colours = style.morton_colours(len(roots))
    ax.scatter(t.x[roots], y[roots], s=34 if small else 6, c=colours, edgecolors="black",
               linewidths=0.5 if small else 0, zorder=4)
    if small:
        for v in np.concatenate([built, leaves]):
            leaf = t.left[v] < 0
            ax.annotate(str(int(v)), (t.x[v], y[v]), xytext=(0, -3 if leaf else 3), textcoords="offset points",
                        fontsize=5.5 if leaf else 6, ha="center", va="top" if leaf else "bottom",
                        rotation=90 if leaf else 0, color=NEW if v in set(new.tolist()) else "#333333", zorder=5)
    _frame(ax, t, y, heights, float(t.made.max() + 1))
    where = {MORTON_CODES: "before the first iteration", SORT: "before the first iteration",
             COLLAPSE: "the whole binary tree"}.get(step.name)
    if where is None:
        where = (f"after the merges of iteration {step.iteration} ({len(new)} new, red)" if step.name == MUTUAL_MERGES
                 else f"after iteration {step.iteration}" if step.name == COMPACTION
                 else f"at the start of iteration {step.iteration}")
    style.title(ax, f"the tree {where}: {len(built):,} of {len(inner):,} interior nodes built, "
                    f"{len(roots):,} clusters {'remain' if fresh is not None else 'in the array'}")
    style.legend(ax, [("built", dict(kind="line", color=BUILT, linewidth=1.4)),
                      ("made at this step", dict(kind="line", color=NEW, linewidth=2.4)),
                      ("not built yet", dict(kind="line", color="#c8c8c8", linewidth=1.4)),
                      ("a cluster of the array (forest root)", dict(kind="line", marker="o", markersize=6,
                                                                   markerfacecolor=style.morton_colours(3)[1],
                                                                   markeredgecolor="black", linestyle="none"))],
                 outside=True, ncols=4, bbox_to_anchor=(0.5, -0.04))
    return {"view": "tree", "step": str(step), "built": built, "new": new, "roots": roots, "heights": heights}


COST_FONT = 7.0  # points: the L/I labels of the collapse view
# Where a node's label may go, in points from the node, best first: above, below, then a little aside.
LABEL_SPOTS = ((0, 4), (0, -5), (13, 4), (-13, 4), (13, -5), (-13, -5), (24, 4), (-24, 4))


def _cost_label_spots(ax, t, y, labelled) -> dict[int, tuple[float, float]]:
    """An offset for each node's two-line label: the first spot of LABEL_SPOTS that overlaps no
    label placed before it, covers no node and stays inside the axes (else the spot that overlaps
    least), judged in points on the axes' size; the highest nodes choose first."""
    bbox = ax.get_position().transformed(ax.figure.transFigure)  # pixels at the figure's dpi
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    per_point = ax.figure.dpi / 72.0
    width, height = bbox.width / per_point, bbox.height / per_point
    sx, sy = width / (x1 - x0), height / (y1 - y0)  # points per data unit
    w, h = COST_FONT * 0.6 * 7 + 2, COST_FONT * 2.0 + 2  # "L 0.0523" over "I 0.0648", with the box's pad
    dots = [((float(t.x[v]) - x0) * sx, (float(y[v]) - y0) * sy) for v in range(len(t.x))]
    placed: list[tuple[float, float, float, float]] = []
    spots = {}

    def clash(box) -> float:
        a0, b0, a1, b1 = box
        area = sum(max(0.0, min(a1, c1) - max(a0, c0)) * max(0.0, min(b1, d1) - max(b0, d0))
                   for c0, d0, c1, d1 in placed)
        area += sum(25.0 for px, py in dots if a0 < px < a1 and b0 < py < b1)
        outside = max(0.0, -a0) + max(0.0, a1 - width) + max(0.0, -b0) + max(0.0, b1 - height)
        return area + 50.0 * outside

    for v in sorted((int(v) for v in labelled), key=lambda v: (-float(y[v]), float(t.x[v]))):
        px, py = (float(t.x[v]) - x0) * sx, (float(y[v]) - y0) * sy
        boxes = [((px + dx - w / 2, py + dy, px + dx + w / 2, py + dy + h) if dy > 0 else
                  (px + dx - w / 2, py + dy - h, px + dx + w / 2, py + dy), (dx, dy)) for dx, dy in LABEL_SPOTS]
        box, spot = next(((b, s) for b, s in boxes if clash(b) == 0.0), min(boxes, key=lambda bs: clash(bs[0])))
        placed.append(box)
        spots[v] = spot
    return spots


def draw_collapse(ax, trace, step_or_iteration=COLLAPSE, costs: bool | None = None) -> dict:
    """The binary tree with its collapse: shaded subtrees become leaves, both costs at each node.
    Returns {"view", "step", "leaves", "shaded", "interior", "invalid", "labelled"}: `shaded` the
    nodes that become leaves (their subtrees are shaded), `labelled` the nodes whose costs are written."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.colors import to_rgb

    c = trace.collapse()
    if c is None or trace.primitives < 2:
        style.message(ax, f"no collapse in this trace (leaves = {trace.config.leaves}):\n"
                          "build with --leaves adaptive to record one")
        return {"view": "collapse", "step": COLLAPSE, "leaves": 0, "shaded": np.zeros(0, np.int64), "interior": 0,
                "invalid": 0, "labelled": np.zeros(0, np.int64)}
    t = dendrogram(trace)
    y = t.heights("iteration")
    n = t.n
    state = c["state"]
    inner = np.flatnonzero(t.left >= 0)
    tree = data(trace).tree
    becomes_leaf = np.flatnonzero(state == 2)
    shaded = becomes_leaf[t.left[becomes_leaf] >= 0]  # interior nodes that collapse into one leaf
    lo_x = tree.position[shaded] - 0.42
    hi_x = tree.position[shaded] + tree.size[shaded] - 0.58
    top = y[shaded] + 0.2
    quads = np.stack([np.stack([lo_x, np.full(len(shaded), -0.25)], 1), np.stack([hi_x, np.full(len(shaded), -0.25)], 1),
                      np.stack([hi_x, top], 1), np.stack([lo_x, top], 1)], 1)
    ax.add_collection(PolyCollection(quads, facecolors=(*to_rgb(style.LEAF), 0.14), edgecolors=style.LEAF,
                                     linewidths=0.9 if n <= COSTS_LIMIT else 0.3, zorder=0, rasterized=len(shaded) > 2000))
    kind = {2: style.LEAF, 1: style.INTERIOR, 0: style.INVALID}
    for value, colour in kind.items():
        nodes = inner[state[inner] == value]
        if len(nodes):
            ax.add_collection(LineCollection(_links(t, nodes, y), colors=colour,
                                             linewidths=1.6 if n <= COSTS_LIMIT else 0.6, zorder=2))
    for value, colour in kind.items():
        nodes = inner[state[inner] == value]
        ax.scatter(t.x[nodes], y[nodes], s=22 if n <= COSTS_LIMIT else 3, color=colour, zorder=3, linewidths=0)
    leaves = np.arange(n - 1, 2 * n - 1)
    ax.scatter(t.x[leaves], y[leaves], s=8 if n <= COSTS_LIMIT else 1, color="#888888", zorder=3, linewidths=0)
    root_area = float(c["area"][0]) or 1.0
    write = n <= COSTS_LIMIT if costs is None else costs
    labelled = inner[state[inner] != 0] if write else np.zeros(0, np.int64)
    _frame(ax, t, y, "iteration", float(t.made.max() + 1))
    spots = _cost_label_spots(ax, t, y, labelled)
    for v in labelled:
        leaf_cost = float(c["cost_leaf"][v]) / root_area
        inner_cost = float(c["cost_interior"][v]) / root_area
        leaf_wins = state[v] == 2
        dx, dy = spots[int(v)]
        ax.annotate(f"L {leaf_cost:.3g}\nI {inner_cost:.3g}", (t.x[v], y[v]), xytext=(dx, dy),
                    textcoords="offset points", ha="center", va="bottom" if dy > 0 else "top",
                    fontsize=COST_FONT, linespacing=1.0, zorder=5,
                    color=style.LEAF if leaf_wins else style.INTERIOR,
                    bbox=dict(boxstyle="round,pad=0.12", facecolor="white", edgecolor="none", alpha=0.85))
    counts = {name: int((state[inner] == value).sum()) for value, name in ((2, "leaves"), (1, "interior"),
                                                                         (0, "invalid"))}
    bvh_leaves = int((trace.bvh().left < 0).sum())
    style.title(ax, f"collapse ({trace.config.leaves}): {len(shaded):,} subtrees become leaves "
                    f"(the BVH has {bvh_leaves:,} leaves), {counts['interior']:,} nodes stay interior")
    style.legend(ax, [("subtree collapsed into one leaf", dict(facecolor=style.LEAF, alpha=0.25, edgecolor=style.LEAF)),
                      ("stays interior", dict(kind="line", color=style.INTERIOR, linewidth=1.6)),
                      ("inside a leaf: removed", dict(kind="line", color=style.INVALID, linewidth=1.6)),
                      ("L: cost as a leaf, I: as interior (/ SA root)", dict(facecolor="white", edgecolor="#999999"))],
                 outside=True, ncols=4, bbox_to_anchor=(0.5, -0.04))
    return {"view": "collapse", "step": COLLAPSE, "shaded": shaded, "labelled": labelled, "interior": counts["interior"],
            "invalid": counts["invalid"], "leaves": bvh_leaves}

