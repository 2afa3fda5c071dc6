"""The compaction of one iteration drawn as arrays: before, keep flags, prefix sums, after.

After the merges, slot nn(i) of each mutual pair is empty and slot i holds the new node. An
exclusive prefix scan over the keep flags gives every surviving cluster its place in the next,
shorter array (order preserved). The view draws a window of consecutive slots, four rows:

    after the merges              40  41  42  29   –   30  –   47     (node ids; 29 = 43 + 44 merged)
    keep flag                     1   1   1   1   0   1   0   1
    exclusive prefix sum          0   1   2   3   4   4   5   5
    array of iteration k+1        40  41  42  29  30  47 ...          (arrows: slot -> position)

The keep flags and the positions are the trace's (`next_position` = -1 for an emptied slot); the
scan row is their running count, which equals `next_position` on every kept slot.
"""

from __future__ import annotations

import numpy as np

from ploc.viz import style
from ploc.viz.steps import as_step, iteration_shown

WINDOW = 16


def default_start(trace, k: int, width: int = WINDOW) -> int:
    """Slot 0 when a merge is in view from there (as the lessons' tables start), else a window that
    opens just before the first emptied slot."""
    emptied = np.flatnonzero(trace.iteration(k)["next_position"] < 0)
    c = len(trace.iteration(k)["clusters"])
    first = int(emptied[0]) if len(emptied) else 0
    if first < width - 4:  # the first merge is in view from slot 0: start there, as a table would
        return 0
    return int(max(0, min(first - 3, c - width)))


def draw_compaction(ax, trace, step_or_iteration=0, start: int | None = None, width: int | None = None) -> dict:
    """Slots start .. start+width-1 of iteration k before and after compaction (default width:
    16 slots, fewer when node ids have 4 digits or more, so the numbers stay legible).
    Returns {"view", "step", "before", "after", "start", "shown", "prefix", "next_ids", "arrows"}."""
    from matplotlib.patches import FancyArrowPatch, Rectangle

    step = as_step(step_or_iteration, "compaction")
    k = iteration_shown(trace, step)
    if k is None:
        style.message(ax, "one primitive: nothing to compact")
        return {"view": "compaction", "step": str(step), "before": 1, "after": 1, "shown": 0, "arrows": 0}
    it = trace.iteration(k)
    ids, new_node, position = it["clusters"], it["new_node"], it["next_position"]
    c = len(ids)
    if width is None:  # as many slots as keep the node ids near the default window legible
        near = slice(default_start(trace, k), default_start(trace, k) + WINDOW)
        digits = len(str(int(max(ids[near].max(), new_node[near].max()))))
        width = WINDOW if digits <= 3 else 10 if digits == 4 else 8
    keep = position >= 0
    after_count = int(keep.sum())
    s = default_start(trace, k, width) if start is None else int(start)
    s = max(0, min(s, max(c - 1, 0)))
    e = min(c, s + width)
    slots = np.arange(s, e)
    scan = np.concatenate([[0], np.cumsum(keep)])[:-1]  # exclusive prefix sum over the keep flags
    next_ids = np.where(new_node >= 0, new_node, ids)

    ax.set_xlim(s - 5.2, s + width + 0.2)
    ax.set_ylim(-0.9, 4.6)
    ax.set_axis_off()
    # Each row's numbers fit its cells: a cell's width in points over ~0.6 em per digit.
    fig = ax.get_figure()
    cell_pt = ax.get_position().width * fig.get_figwidth() * 72 / (width + 5.4)

    def fitting(values) -> float:
        longest = max((len(str(int(v))) for v in values), default=1)
        return float(min(7.5, cell_pt / (0.62 * longest + 0.5)))

    fonts = {3: fitting(np.concatenate([ids[slots], new_node[slots]])), 2: fitting([1]), 1: fitting(scan[slots]),
             0: fitting(next_ids[slots])}
    rows = {3: "iteration %d\nafter the merges" % k, 2: "keep flag", 1: "exclusive\nprefix sum",
            0: "array of\niteration %d" % (k + 1) if k + 1 < trace.iterations else "the root"}
    for y, label in rows.items():
        ax.text(s - 0.7, y + 0.4, label, ha="right", va="center", fontsize=6.5, color="#333333")

    def cell(x, y, text, face, colour="black", hatch=None, note=None):
        ax.add_patch(Rectangle((x + 0.04, y), 0.92, 0.8, facecolor=face, edgecolor="#666666", linewidth=0.6,
                               hatch=hatch))
        font = fonts[y]
        ax.text(x + 0.5, y + (0.48 if note else 0.4), text, ha="center", va="center", fontsize=font, color=colour)
        note_font = min(font - 1.5, cell_pt / (0.62 * len(note) + 0.3)) if note else 0
        if note and note_font >= 3.5:
            ax.text(x + 0.5, y + 0.16, note, ha="center", va="center", fontsize=note_font, color="#555555")

    nn = it["nn"]
    for i in slots:
        if new_node[i] >= 0:  # the lower slot of a mutual pair holds the new node
            cell(i, 3, f"{new_node[i]}", style.PARTNER_LIGHT, note=f"{ids[i]}+{ids[nn[i]]}")
        elif not keep[i]:
            cell(i, 3, "–", style.EMPTIED, colour="#999999", hatch="////", note=f"{ids[i]}")
        else:
            cell(i, 3, f"{ids[i]}", style.KEPT)
        cell(i, 2, "1" if keep[i] else "0", "white" if keep[i] else style.EMPTIED,
             colour="black" if keep[i] else "#888888")
        cell(i, 1, f"{scan[i]}", "white", colour="black" if keep[i] else "#aaaaaa")
        ax.text(i + 0.5, 4.05, f"{i}", ha="center", va="bottom", fontsize=5, color="#777777")
    kept = slots[keep[slots]]
    first_pos = int(position[kept[0]]) if len(kept) else 0
    shift = s - first_pos  # the next array's cells are drawn under their first source slot
    arrows = 0
    for i in kept:
        p = int(position[i])
        merged = new_node[i] >= 0
        cell(p + shift, 0, f"{next_ids[i]}", style.PARTNER_LIGHT if merged else style.KEPT)
        ax.add_patch(FancyArrowPatch((i + 0.5, 1.0), (p + shift + 0.5, 0.8), arrowstyle="-|>", mutation_scale=6,
                                     linewidth=0.7, color=style.PARTNER if merged else "#345"))
        arrows += 1
    ax.text(s - 0.7, 4.1, "slot", ha="right", va="bottom", fontsize=5, color="#777777")
    if e < c:
        ax.text(s + width + 0.1, 3.4, "…", fontsize=8, va="center")
    style.title(ax, f"compaction of iteration {k}: {c:,} slots → {after_count:,} clusters (slots {s}..{e - 1} shown)")
    style.legend(ax, [("new node (merged pair)", dict(facecolor=style.PARTNER_LIGHT, edgecolor="#666666")),
                      ("cluster kept as it is", dict(facecolor=style.KEPT, edgecolor="#666666")),
                      ("emptied (partner merged)", dict(facecolor=style.EMPTIED, edgecolor="#666666", hatch="////"))],
                 loc="upper left", ncols=3, bbox_to_anchor=(0.0, 0.02))
    return {"view": "compaction", "step": str(step), "before": c, "after": after_count, "start": s,
            "shown": len(slots), "prefix": scan[slots], "keep": keep[slots], "next_ids": next_ids[kept],
            "next_positions": position[kept], "arrows": arrows}
