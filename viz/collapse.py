"""Subtree collapsing drawn as a decision chart: each binary node's two costs and what became of it
(the `costs` view; tree.draw_collapse draws the same decisions on the tree).

For every interior node v of the binary tree the trace records the cost of v as one leaf,
c_I·SA(v)·n(v), and as an interior node, c_T·SA(v) + C(left) + C(right) (reference/spec/collapse.py).
The chart puts one point per node at (cost as a leaf, cost as interior), log-log, divided by
SA(root) as the SAH cost is: above the diagonal the leaf is cheaper (adaptive mode collapses
there). Colour is the decision after the top-down pass: green nodes become leaves, blue stay
interior, grey ones lie inside a leaf and disappear. Primitives' own leaves (cost_interior = inf)
are counted, not plotted.
"""

from __future__ import annotations

import numpy as np

from ploc.viz import style

STATES = ((2, "becomes a leaf", style.LEAF), (1, "stays interior", style.INTERIOR),
          (0, "inside a leaf: removed", style.INVALID))


def draw_costs(ax, trace, step_or_iteration=None, max_points: int = 20000) -> dict:
    """Returns {"view", "step", "nodes", "plotted", "leaves", "interior", "invalid", "collapsible"}
    with counts over all binary nodes (leaves equals the final BVH's leaf count)."""
    c = trace.collapse()
    if c is None:
        style.message(ax, f"no collapse in this trace (leaves = {trace.config.leaves}):\n"
                          "build with --leaves adaptive to record one")
        return {"view": "costs", "step": "collapse", "nodes": 0, "plotted": 0, "leaves": 0, "interior": 0,
                "invalid": 0, "collapsible": 0}
    state, inner_cost = c["state"], c["cost_interior"]
    root_area = float(c["area"][0]) or 1.0
    inner = np.flatnonzero(np.isfinite(inner_cost))
    if len(inner) > max_points:  # every decided node is kept; the removed ones are thinned
        removed = inner[state[inner] == 0]
        keep = np.linspace(0, len(removed) - 1, max(max_points - (len(inner) - len(removed)), 0)).round()
        inner = np.union1d(inner[state[inner] != 0], removed[keep.astype(np.int64)] if len(removed) else removed)
    x = c["cost_leaf"][inner].astype(np.float64) / root_area
    y = inner_cost[inner].astype(np.float64) / root_area
    positive = (x > 0) & (y > 0)
    inner, x, y = inner[positive], x[positive], y[positive]
    if len(inner):
        lo = min(x.min(), y.min()) / 1.6
        hi = max(x.max(), y.max()) * 1.6
        ax.fill_between([lo, hi], [lo, hi], [hi, hi], color=style.LEAF, alpha=0.07, linewidth=0, zorder=0)
        ax.plot([lo, hi], [lo, hi], color="#555555", linewidth=0.8, linestyle="--", zorder=1)
        mid = np.sqrt(lo * hi)  # on the diagonal, in the middle of the log-log square
        ax.text(mid / 2.2, mid * 2.2, "leaf is cheaper: collapsible", fontsize=6.5, color="#2b6e2b", rotation=45,
                ha="center", va="center", rotation_mode="anchor")
        ax.text(hi / 1.5, lo * 1.5, "interior is cheaper", fontsize=6.5, color="#24527a", ha="right", va="bottom")
        size = 14 if len(inner) <= 200 else 5 if len(inner) <= 3000 else 1.5
        for value, _, colour in reversed(STATES):
            pick = state[inner] == value
            ax.scatter(x[pick], y[pick], s=size, color=colour, linewidths=0, zorder=2 + value,
                       rasterized=len(inner) > 3000)
        ax.scatter(x[inner == 0], y[inner == 0], s=60, marker="*", color="black", zorder=6)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(lo, hi)
        ax.set_ylim(lo, hi)
        ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("cost as one leaf: c_I·SA·n / SA(root)", fontsize=7)
    ax.set_ylabel("cost as interior: (c_T·SA + C(L) + C(R)) / SA(root)", fontsize=7)
    ax.tick_params(labelsize=6)
    counts = {name: int((state == value).sum()) for value, name in ((2, "leaves"), (1, "interior"), (0, "invalid"))}
    style.title(ax, f"collapse ({trace.config.leaves}): {counts['leaves']:,} leaves, {counts['interior']:,} "
                    f"interior, {counts['invalid']:,} removed")
    style.legend(ax, [(f"{label} ({int((state == value).sum()):,})", dict(kind="line", marker="o", linestyle="none",
                                                                           color=colour, markersize=5))
                      for value, label, colour in STATES]
                 + [("root", dict(kind="line", marker="*", linestyle="none", color="black", markersize=7))],
                 outside=True, bbox_to_anchor=(0.5, -0.16))
    return {"view": "costs", "step": "collapse", "nodes": len(state), "plotted": len(inner),
            "collapsible": int(c["collapsible"].sum()), **counts}
