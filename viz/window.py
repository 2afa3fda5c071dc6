"""The window drawn: the cluster array as a strip of slots, the search window of one cluster, and
every cluster's arc to its nearest neighbour (the picture of PLOC's central idea).

The clusters of iteration k sit in Morton order, one slot each (docs/design.md §1, step 4). Cluster i looks
only at the slots i-r .. i+r of this array (clipped at both ends), so the strip shows, from the
top down:

    [ i-r ........ i ........ i+r ]      the bracket of the selected cluster i (clipped at 0 and c-1)
      ▮  ▮  ▮  ▯  ▮  ▮  ▮                d(i, j) = SA(box_i ∪ box_j) of each candidate j (red: the nearest)
    | 40 | 41 | 29 | 30 | 47 | ...        the slots: node ids, coloured by Morton order as in the scene view
      ╰──╯    ╰─────→                     arcs i → nn(i); a mutual pair (nn(nn(i)) = i) is one red arc

Coincident copies (lesson 7) are many slots with equal distances, so the strip shows what the
scene cannot: which copy picks which. A nearest neighbour farther than r slots away cannot come
from a correct search, but a learner's wrong run records one (lessons/checker/figure.py draws it): its
arc is drawn anyway, dashed, deeper than any legal arc and marked "outside the window", since
that is the mistake to see. A long array shows `MAX_SLOTS` slots around the selected
cluster, with the rest elided. The nearest neighbours, distances and mutual pairs are the
trace's (tracedata), never recomputed, except the candidates' distances, which use the
reference's own formula (TraceData.distances) so the nearest one is bit-equal to the trace's.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.errors import TraceError

from ploc.viz import style
from ploc.viz.steps import NEAREST_NEIGHBOURS, as_step, iteration_shown
from ploc.viz.tracedata import data

MAX_SLOTS = 48  # a longer array is shown as this many slots around the selected cluster

# Rows of the strip, in data units (x is the slot, one unit per slot).
BRACKET_Y = 3.05
BARS = (1.2, 2.75)   # bottom and top of the distance bars
CELL = (0.0, 1.0)
ARC_TOP = -0.42      # arcs hang below the slot numbers
OUTSIDE = "#e6550d"  # an arc to a nearest neighbour outside the window (only a wrong search draws one)


def default_cluster(trace, k: int) -> int:
    """The slot the window views look at when none is chosen: the middle of the array."""
    return len(data(trace).clusters(k)) // 2


def window(trace, k: int, i: int) -> np.ndarray:
    """The candidate slots j of cluster i at iteration k: i-r .. i+r inside the array, j != i."""
    c = len(data(trace).clusters(k))
    r = trace.config.radius
    js = np.arange(max(0, i - r), min(c, i + r + 1))
    return js[js != i]


def bracket(trace, k: int, i: int) -> tuple[int, int]:
    """First and last slot of cluster i's window (i included), clipped to the array."""
    c = len(data(trace).clusters(k))
    r = trace.config.radius
    return max(0, i - r), min(c - 1, i + r)


def shown_slots(count: int, i: int, limit: int = MAX_SLOTS) -> tuple[int, int]:
    """[start, end) of the slots drawn: all of them, or `limit` centred on slot i."""
    if count <= limit:
        return 0, count
    start = min(max(i - limit // 2, 0), count - limit)
    return start, start + limit


def selected(trace, k: int, cluster) -> int:
    ids = data(trace).clusters(k)
    i = default_cluster(trace, k) if cluster is None else int(cluster)
    if not 0 <= i < len(ids):
        raise TraceError(f"cluster slot {i} is out of range: iteration {k} has {len(ids)} clusters")
    return i


def draw_window(ax, trace, step_or_iteration=0, cluster: int | None = None, max_slots: int = MAX_SLOTS) -> dict:
    """The array strip at the step's iteration, around `cluster` (a slot; default the middle one).
    Returns {"view", "step", "cluster", "shown", "bracket", "candidates", "distances", "nn",
    "arcs", "mutual", "outside", "clipped"}: `bracket` = (first, last) slot of the window, `arcs`
    the (i, nn(i)) drawn, `mutual` the lower slots of the mutual pairs drawn, `outside` the arcs
    drawn whose nn(i) lies more than r slots from i (a wrong run's; a correct one has none)."""
    from matplotlib.patches import Arc, Rectangle

    step = as_step(step_or_iteration, NEAREST_NEIGHBOURS)
    k = iteration_shown(trace, step)
    if k is None:
        style.message(ax, "one primitive: no cluster array to search")
        return {"view": "window", "step": str(step), "cluster": None, "shown": (0, 1), "bracket": (0, 0),
                "candidates": 0, "arcs": [], "mutual": [], "outside": []}
    d = data(trace)
    ids = d.clusters(k)
    it = trace.iteration(k)
    nn = it["nn"].astype(np.int64)
    c, r = len(ids), trace.config.radius
    i = selected(trace, k, cluster)
    s, e = shown_slots(c, i, max_slots)
    lo_w, hi_w = bracket(trace, k, i)
    js = window(trace, k, i)
    dist = d.distances(k, i, js)
    mutual = d.mutual(k)
    in_pair = np.zeros(c, bool)
    in_pair[mutual] = in_pair[nn[mutual]] = True
    width = e - s
    far = np.abs(nn - np.arange(c)) > r  # nn(j) outside j's window: only a wrong search does this
    i_outside = bool(far[i])

    ax.set_xlim(s - 0.3, e + 0.3)
    wrong = bool(far[s:e].any())
    depth = 0.55 + 0.32 * min(r + wrong, width) + 0.3 * wrong  # the deepest arc (|offset| = r, or past it)
    ax.set_ylim(ARC_TOP - depth - 0.25, BRACKET_Y + 0.75)
    ax.set_axis_off()
    fig = ax.get_figure()
    cell_pt = ax.get_position().width * fig.get_figwidth() * 72 / (width + 0.6)  # one slot, in points

    def fitting(longest: int, cap: float = 8.0) -> float:
        return float(min(cap, cell_pt / (0.62 * longest + 0.35)))

    # The window: a band behind the slots and the bars, and the bracket above them.
    ax.add_patch(Rectangle((lo_w, CELL[0] - 0.08), hi_w - lo_w + 1, BARS[1] - CELL[0] + 0.16,
                           facecolor=style.WINDOW, edgecolor="none", zorder=0))
    bl, bh = max(lo_w, s), min(hi_w, e - 1)
    ax.plot([bl + 0.08, bl + 0.08, bh + 0.92, bh + 0.92], [BRACKET_Y - 0.22, BRACKET_Y, BRACKET_Y, BRACKET_Y - 0.22],
            color=style.CHOSEN, linewidth=1.6, zorder=3, solid_capstyle="butt")
    clipped = [side for side, hit in (("0", i - r < 0), (f"{c - 1}", i + r > c - 1)) if hit]
    note = f" (clipped at slot {' and '.join(clipped)})" if clipped else ""
    label = f"window of slot {i}: slots {lo_w}..{hi_w} = i−r .. i+r, r = {r}{note}"
    middle, room = (bl + bh + 1) / 2, 0.3 * len(label) * 7.5 / max(cell_pt, 1e-9)  # half the label, in slots
    x, ha = (middle, "center") if s + room < middle < e - room else (bl, "left") if middle - s < e - middle \
        else (bh + 1, "right")
    ax.text(x, BRACKET_Y + 0.12, label, ha=ha, va="bottom", fontsize=7.5, color=style.CHOSEN, zorder=3)

    # The distance bars: log scale over the window (nearest candidates are often 100x nearer).
    if len(js):
        positive = dist[dist > 0]
        floor = float(positive.min()) / 2 if len(positive) else 1.0
        logs = np.log(np.maximum(dist.astype(np.float64), floor) / floor)
        top = max(float(logs.max()), 1e-9)
        heights = 0.15 + (BARS[1] - BARS[0] - 0.15) * logs / top if logs.max() > logs.min() else \
            np.full(len(js), 0.6 * (BARS[1] - BARS[0]))
        nearest = js == nn[i]
        colours = np.where(nearest, style.PARTNER, style.BAR)
        for j, h, colour in zip(js, heights, colours):
            if s <= j < e:
                ax.add_patch(Rectangle((j + 0.2, BARS[0]), 0.6, h, facecolor=colour, edgecolor="none", zorder=2))
        if s <= nn[i] < e and nearest.any():
            h = float(heights[nearest][0])
            ax.text(nn[i] + 0.5, BARS[0] + h + 0.05, "nn", ha="center", va="bottom", fontsize=6.5,
                    color=style.PARTNER, zorder=3)
    if i_outside and s <= nn[i] < e:  # no bar to mark: say where the nn is and that it is outside
        ax.text(nn[i] + 0.5, BARS[0] + 0.05, "nn\noutside\nthe\nwindow", ha="center", va="bottom", fontsize=6,
                color=OUTSIDE, zorder=3)
        ax.text(bl - 0.15 if bl > s else bh + 1.15, (BARS[0] + BARS[1]) / 2, "d(i, j)\nlog",
                ha="right" if bl > s else "left", va="center", fontsize=6.5, color="#555555")

    # The slots: node ids in cells coloured by Morton order (the scene view's colours).
    colours = style.morton_colours(c)
    light = colours.copy()
    light[:, :3] = 1 - 0.45 * (1 - light[:, :3])
    id_font = fitting(len(str(int(ids[s:e].max()))))
    slot_font = fitting(len(str(e - 1)), 6.5)
    for j in range(s, e):
        edge, lw = ("#777777", 0.6)
        if in_pair[j]:
            edge, lw = style.PARTNER, 1.6
        if j == i:
            edge, lw = style.CHOSEN, 2.6
        ax.add_patch(Rectangle((j + 0.05, CELL[0]), 0.9, CELL[1] - CELL[0], facecolor=light[j], edgecolor=edge,
                               linewidth=lw, zorder=4 if j == i else 3))
        if id_font >= 3.5:
            ax.text(j + 0.5, 0.5, str(int(ids[j])), ha="center", va="center", fontsize=id_font, zorder=5)
        if slot_font >= 3.5 and (width <= 60 or j % 5 == 0):
            ax.text(j + 0.5, -0.08, str(j), ha="center", va="top", fontsize=slot_font, color="#777777")
    if s > 0:
        ax.text(s - 0.15, 0.5, f"… {s} more", ha="right", va="center", fontsize=6.5, color="#555555")
    if e < c:
        ax.text(e + 0.15, 0.5, f"{c - e} more …", ha="left", va="center", fontsize=6.5, color="#555555")

    # Arcs i → nn(i) below the strip: one red arc per mutual pair, grey arcs with an arrowhead else.
    # An arc to a nn outside the window is dashed, one level deeper than any legal arc, and marked.
    arcs, mutual_drawn, outside = [], [], []
    for j in range(s, e):
        target = int(nn[j])
        if target < 0 or not s <= target < e:
            continue
        is_pair = in_pair[j] and nn[target] == j
        if is_pair and target < j:
            continue  # drawn once, from its lower slot
        arcs.append((j, target))
        span = abs(target - j)
        h = 2 * (0.25 + 0.32 * min(span, r + far[j]))
        chosen = j == i or target == i and is_pair
        colour = OUTSIDE if far[j] else style.PARTNER if is_pair else (style.CHOSEN if j == i else style.ARROW)
        ax.add_patch(Arc(((j + target) / 2 + 0.5, ARC_TOP), span, h, theta1=180, theta2=360, color=colour,
                         linewidth=2.4 if chosen else (1.8 if is_pair or far[j] else 1.0), zorder=2,
                         linestyle=(0, (3, 2)) if far[j] else "-"))
        if far[j]:
            outside.append((j, target))
            ax.text((j + target) / 2 + 0.5, ARC_TOP - h / 2 - 0.05, f"{j} → {target}: outside the window",
                    ha="center", va="top", fontsize=6, color=OUTSIDE, zorder=3)
        if is_pair:
            mutual_drawn.append(j)
        else:  # the arrowhead: a tick pointing up into the target slot
            ax.plot([target + 0.5], [ARC_TOP + 0.02], marker="^", markersize=4.5 if j != i else 6, color=colour,
                    zorder=3, linestyle="none")
    title = (f"the cluster array of iteration {k} ({c:,} slots): slot {i} → nearest neighbour {int(nn[i])}, "
             f"d = {float(it['distance'][i]):.4g}{', mutual' if nn[nn[i]] == i else ''}"
             f"{f', OUTSIDE its window (|{int(nn[i])} − {i}| > r = {r})' if i_outside else ''}")
    style.title(ax, title)
    style.legend(ax, [(f"slot {i} and its window", dict(facecolor=style.WINDOW, edgecolor=style.CHOSEN,
                                                        linewidth=2)),
                      ("d(i, j) of a candidate", dict(facecolor=style.BAR)),
                      ("i → nn(i)", dict(kind="line", color=style.ARROW, linewidth=1.2, marker="^",
                                         markersize=4)),
                      ("mutual pair: merges", dict(kind="line", color=style.PARTNER, linewidth=2.2))]
                 + ([("nn(i) outside the window: wrong", dict(kind="line", color=OUTSIDE, linewidth=1.8,
                                                              linestyle="--"))] if outside else []),
                 bbox_to_anchor=(0.5, 0.0), ncols=5 if outside else 4, outside=True)
    return {"view": "window", "step": str(step), "cluster": i, "shown": (s, e), "bracket": (lo_w, hi_w),
            "candidates": len(js), "slots": js, "distances": dist, "nn": int(nn[i]),
            "distance": it["distance"][i], "arcs": arcs, "mutual": mutual_drawn, "outside": outside,
            "clipped": clipped}
