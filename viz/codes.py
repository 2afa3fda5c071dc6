"""Morton codes drawn (docs/design.md §1, step 2): one primitive's quantised x, y, z bits interleaving into its
code, and the Z curve that the codes' order draws over the scene.

`draw_codes` shows, for one primitive (default: the one in the middle of the sorted order), the
cells qx, qy, qz as rows of bits in the axes' colours (x red, y green, z blue), the code below
them with every bit in the colour of the axis it came from, and a line from each axis bit down
to its place in the code:

    qx  1 0 1 ...          code bit m·b + (m-1-j) = bit b of the j-th axis (x first, Karras)
    qy  0 1 1 ...
    qz  0 0 0 ...
    code 1 0 0 0 1 0 1 1 0 ...

The cells are read back from the code the trace recorded (`code_layout` maps every code bit to
its axis and bit, for plain, flat-axes-dropped and extended codes; the tests re-encode them with
the spec's own interleaving), so the picture is the trace's, not a second quantisation.
`draw_zorder` draws the centroids over the grid of cells at two levels (2x2 and 4x4 cells in the
two axes shown) and the Z curve through the cells in code order: the order the sort produces.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.morton import SIZE_BITS, bits_per_axis

from ploc.viz import style
from ploc.viz.steps import MORTON_CODES, as_step
from ploc.viz.tracedata import data

AXIS = "xyz"


def code_layout(trace) -> tuple[list, int]:
    """(source, k): source[p] = (axis, bit) of code bit p (axis 3 = a size bit of extended codes),
    for p = 0 .. morton_bits-1, and k the bits of each spatial axis. Mirrors morton.py's layouts:
    interleave (x first), interleave_axes (flat axes dropped) and insert_size_bits."""
    cfg = trace.config
    bits = cfg.morton_bits
    scale = trace.arrays["morton/frame_scale"]
    if cfg.morton_extended:
        axes, k = (0, 1, 2), bits_per_axis(bits, True)
    elif cfg.morton_axes == "nonflat" and (scale > 0).sum() < 3:
        axes = tuple(a for a in range(3) if scale[a] > 0)
        k = bits // len(axes) if axes else 0
    else:
        axes, k = (0, 1, 2), bits_per_axis(bits)
    m = len(axes)
    spatial = {}
    for b in range(k):
        for j, axis in enumerate(axes):
            spatial[m * b + (m - 1 - j)] = (axis, b)
    source: list = [None] * bits
    if cfg.morton_extended:
        groups = SIZE_BITS[bits]
        low_bits = 3 * k - 6 * groups
        for p, src in spatial.items():
            if p < low_bits:
                source[p] = src
            else:
                h = p - low_bits
                source[low_bits + 7 * (h // 6) + 1 + h % 6] = src
        for g in range(groups):
            source[low_bits + 7 * g] = (3, g)
    else:
        for p, src in spatial.items():
            source[p] = src
    return source, k


def cells_of(code: int, source: list) -> dict[int, int]:
    """The per-axis cells (and size cell, axis 3) a code holds, by the layout."""
    cells: dict[int, int] = {}
    for p, src in enumerate(source):
        if src is None:
            continue
        axis, b = src
        cells[axis] = cells.get(axis, 0) | (((code >> p) & 1) << b)
    return cells


def default_primitive(trace) -> int:
    """The primitive in the middle of the sorted order."""
    order = trace.arrays["sort/order"]
    return int(order[len(order) // 2])


def draw_codes(ax, trace, step_or_iteration=MORTON_CODES, primitive: int | None = None) -> dict:
    """The bits of one primitive's code. Returns {"view", "step", "primitive", "code", "cells",
    "bits", "k", "source"}: `cells` maps axis -> cell value (3 = size), `source` the layout."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Rectangle

    step = as_step(step_or_iteration, MORTON_CODES)
    codes = trace.arrays["morton/codes"]
    p = default_primitive(trace) if primitive is None else int(primitive)
    if not 0 <= p < len(codes):
        from ploc.reference.spec.errors import TraceError

        raise TraceError(f"primitive {p} is out of range: the trace has {len(codes)}")
    code = int(codes[p])
    source, k = code_layout(trace)
    bits = len(source)
    cells = cells_of(code, source)
    rows = [a for a in (0, 1, 2, 3) if a in {s[0] for s in source if s is not None}]
    rank = int(np.flatnonzero(trace.arrays["sort/order"] == p)[0])

    # x: code bit positions, most significant on the left, one unit each; axis rows above.
    ax.set_xlim(-6.0, bits + 0.5)
    row_y = {a: 1.15 * (len(rows) - 1 - n) + 2.0 for n, a in enumerate(rows)}
    ax.set_ylim(-1.3, max(row_y.values()) + 1.3)
    ax.set_axis_off()
    fig = ax.get_figure()
    cell_pt = ax.get_position().width * fig.get_figwidth() * 72 / (bits + 6.5)
    font = float(min(9.0, cell_pt * 0.62))
    colour = {0: style.AXIS_COLOURS[0], 1: style.AXIS_COLOURS[1], 2: style.AXIS_COLOURS[2], 3: style.SIZE_BIT}
    names = {0: "qx", 1: "qy", 2: "qz", 3: "size"}

    def box(x, y, value, face, edge, text_colour="black", lw=0.6):
        ax.add_patch(Rectangle((x + 0.06, y), 0.88, 0.9, facecolor=face, edgecolor=edge, linewidth=lw))
        ax.text(x + 0.5, y + 0.45, str(value), ha="center", va="center", fontsize=font, color=text_colour,
                family="monospace")

    lines, line_colours = [], []
    # The code row: bit p drawn at x = bits-1-p (most significant first).
    for p_bit, src in enumerate(source):
        x = bits - 1 - p_bit
        bit = (code >> p_bit) & 1
        if src is None:
            box(x, 0, bit, "#f2f2f2", "#bbbbbb", "#999999")
            continue
        axis, b = src
        c = colour[axis]
        box(x, 0, bit, _tint(c, 0.75 if bit else 0.92), c, lw=1.0)
    # Each axis row: its k bits, most significant first, placed above the code bit they go to,
    # and a line down to it (the interleaving).
    for axis in rows:
        y = row_y[axis]
        c = colour[axis]
        value = cells.get(axis, 0)
        ax.text(-0.4, y + 0.45, f"{names[axis]} = {value}", ha="right", va="center", fontsize=font,
                color=c, fontweight="bold")
        for p_bit, src in enumerate(source):
            if src is None or src[0] != axis:
                continue
            b = src[1]
            x = bits - 1 - p_bit
            bit = (value >> b) & 1
            box(x, y, bit, _tint(c, 0.75 if bit else 0.92), c, lw=1.0)
            lines.append([(x + 0.5, y - 0.02), (x + 0.5, 0.92)])
            line_colours.append(_tint(c, 0.45))
    ax.add_collection(LineCollection(lines, colors=line_colours, linewidths=0.7, zorder=0))
    ax.text(-0.4, 0.45, "code", ha="right", va="center", fontsize=font, fontweight="bold")
    hex_digits = (bits + 3) // 4
    ax.text(bits / 2, -0.3, f"= {code} = 0x{code:0{hex_digits}x}   (bit {bits - 1} on the left, bit 0 on the right;"
            f" each axis gives every {len(rows)}rd bit, its highest bit first)" if len(rows) == 3 else
            f"= {code} = 0x{code:0{hex_digits}x}   (bit {bits - 1} on the left, bit 0 on the right)",
            ha="center", va="top", fontsize=7.5, color="#333333")
    layout = ("extended: a size bit after every 6 spatial bits, from the top" if trace.config.morton_extended
              else f"{len(rows)} axes x {k} bits, x first" + ("" if len(rows) == 3 else " (flat axes dropped)"))
    style.title(ax, f"Morton code of primitive {p} (slot {rank} after the sort): {bits} bits, {layout}")
    return {"view": "codes", "step": str(step), "primitive": p, "code": code, "cells": cells, "bits": bits,
            "k": k, "source": source}


def _tint(colour, amount: float):
    """`colour` mixed with white: amount 0 is the colour, 1 is white."""
    from matplotlib.colors import to_rgb

    rgb = np.array(to_rgb(colour))
    return tuple(rgb + (1 - rgb) * amount)


def draw_zorder(ax, trace, step_or_iteration=MORTON_CODES, axes=None, primitive: int | None = None,
                levels: tuple[int, int] = (1, 2)) -> dict:
    """The Z curve over the scene at two grid levels, with the centroids coloured by code rank.
    Returns {"view", "step", "levels", "cells", "primitive"}: cells[l] = (2^l)^2 cells visited."""
    from matplotlib.collections import LineCollection

    step = as_step(step_or_iteration, MORTON_CODES)
    d = data(trace)
    axes = tuple(axes or d.axes)
    a, b = axes
    n = trace.primitives
    e = int(trace.arrays["frame/exponent"][0])
    lo = np.ldexp(trace.arrays["morton/frame_lo"].astype(np.float64), e)
    hi = np.ldexp(trace.arrays["morton/frame_hi"].astype(np.float64), e)
    span = np.where(hi > lo, hi - lo, 1.0)
    style.frame(ax, d.lo[0], d.hi[0], axes)
    from ploc.viz.scene2d import draw_primitives

    draw_primitives(ax, trace, axes)
    leaf = (n - 1) + np.argsort(trace.arrays["sort/order"], kind="stable")  # each primitive's leaf node
    centres = d.centres(leaf)
    rank = np.argsort(np.argsort(trace.arrays["morton/codes"], kind="stable"), kind="stable")
    drawn = {}
    styles = {levels[0]: dict(colors="#404040", linewidths=2.0, alpha=0.55),
              levels[1]: dict(colors="#e377c2", linewidths=1.2, alpha=0.9)}
    for level in levels:
        cells = 2 ** level
        grid = []
        for t in range(cells + 1):
            x = lo[a] + span[a] * t / cells
            y = lo[b] + span[b] * t / cells
            grid.append([(x, lo[b]), (x, lo[b] + span[b])])
            grid.append([(lo[a], y), (lo[a] + span[a], y)])
        ax.add_collection(LineCollection(grid, colors="#b0b0b0", linewidths=0.6 if level == levels[1] else 1.1,
                                         linestyles=":" if level == levels[1] else "-", zorder=1))
        # Cells in Z order: the first of the two axes shown takes the higher bit of each pair.
        z = np.arange(cells * cells)
        ca = np.zeros_like(z)
        cb = np.zeros_like(z)
        for bit in range(level):
            ca |= ((z >> (2 * bit + 1)) & 1) << bit
            cb |= ((z >> (2 * bit)) & 1) << bit
        path = np.stack([lo[a] + span[a] * (ca + 0.5) / cells, lo[b] + span[b] * (cb + 0.5) / cells], 1)
        ax.add_collection(LineCollection(np.stack([path[:-1], path[1:]], 1), zorder=2, **styles[level]))
        ax.plot(*path[0], "o", color=styles[level]["colors"], markersize=4, zorder=2)
        drawn[level] = len(path)
    ax.scatter(centres[:, a], centres[:, b], c=rank, cmap=style.MORTON_CMAP, s=_dot(n), zorder=3,
               linewidths=0.3 if n <= 500 else 0, edgecolors="black", vmin=0, vmax=max(n - 1, 1))
    p = default_primitive(trace) if primitive is None else int(primitive)
    ax.plot(centres[p, a], centres[p, b], "o", markersize=13, markerfacecolor="none", markeredgecolor=style.CHOSEN,
            markeredgewidth=1.8, zorder=4)
    source, k = code_layout(trace)
    cells = cells_of(int(trace.arrays["morton/codes"][p]), source)
    if a in cells and b in cells and k >= levels[1]:  # its cell at the finer level: the top bits of qx, qy
        top = levels[1]
        ax.annotate(f"{AXIS[a]} {cells[a] >> (k - top):0{top}b}, {AXIS[b]} {cells[b] >> (k - top):0{top}b}",
                    (centres[p, a], centres[p, b]), xytext=(9, -12), textcoords="offset points", fontsize=7.5,
                    color=style.CHOSEN, fontweight="bold", zorder=5,
                    bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none", alpha=0.85))
    style.title(ax, f"Z curve over the {AXIS[a]}{AXIS[b]} cells, levels {levels[0]} and {levels[1]} "
                    f"({drawn[levels[0]]} and {drawn[levels[1]]} cells)")
    style.legend(ax, [(f"Z curve, {2 ** levels[0]}x{2 ** levels[0]} cells",
                       dict(kind="line", color="#404040", linewidth=2, alpha=0.6)),
                      (f"Z curve, {2 ** levels[1]}x{2 ** levels[1]} cells",
                       dict(kind="line", color="#e377c2", linewidth=1.2)),
                      (f"primitive {p}: its cell's top bits (codes panel)", dict(kind="line", marker="o", markersize=8,
                                                            markerfacecolor="none", markeredgecolor=style.CHOSEN,
                                                            linestyle="none"))], outside=True)
    style.morton_colourbar(ax, n, "code")
    return {"view": "zorder", "step": str(step), "levels": levels, "cells": drawn, "primitive": p}


def _dot(count: int) -> float:
    return 30 if count <= 64 else 12 if count <= 1000 else 5 if count <= 5000 else 1.5 if count <= 20000 else 0.5
