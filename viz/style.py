"""Colours, legends and axes set-up shared by the matplotlib views, so one colour means one thing.

    Morton order     viridis, from the first slot (dark purple) to the last (yellow): cluster boxes
                     and the curve; the same slot has the same colour in every 2D view (3D views
                     give neighbouring clusters distinct hues instead, see pyvista3d.py)
    chosen cluster   blue            nearest neighbour, mutual pair, new node   red
    context          light grey      other nearest-neighbour arrows             dark grey
    distance         plasma, near (dark purple) to far (yellow), in the search window
    collapse         green: becomes a leaf, blue: stays interior, grey: inside a leaf (removed)
    window           pale blue band behind the slots i-r .. i+r of the selected cluster
    Morton bits      x red, y green, z blue (the axes' usual colours), size bits (extended) grey

Legends and colour keys sit outside a view's axes (legends below, keys to the right), so they never cover what the
view draws; `legend(..., outside=True)` places one there.
"""

from __future__ import annotations

import numpy as np

MORTON_CMAP = "viridis"
DISTANCE_CMAP = "plasma"
CHOSEN = "#1565c0"
PARTNER = "#d62728"
PARTNER_LIGHT = "#f6b3b3"
CONTEXT_FACE = "#d9d9d9"
CONTEXT_EDGE = "#a8a8a8"
ARROW = "#505050"
KEPT = "#7fb3e6"
EMPTIED = "#eeeeee"
LEAF = "#2ca02c"
INTERIOR = "#1f77b4"
INVALID = "#c7c7c7"
PRIMITIVE = "#b0b0b0"
WINDOW = "#dbe9f8"
BAR = "#7a7a7a"
AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f5fbf")  # x, y, z
SIZE_BIT = "#8c8c8c"
AXIS_NAMES = "xyz"


def cmap(name: str):
    import matplotlib

    return matplotlib.colormaps[name]


def morton_colours(count: int) -> np.ndarray:
    """RGBA per slot of an array of `count` clusters, in Morton order."""
    return cmap(MORTON_CMAP)(np.arange(count) / max(count - 1, 1))


def box_quads(lo: np.ndarray, hi: np.ndarray, axes: tuple[int, int]) -> np.ndarray:
    """(n, 4, 2) corners of boxes projected onto `axes`."""
    a, b = axes
    return np.stack([np.stack([lo[:, a], lo[:, b]], 1), np.stack([hi[:, a], lo[:, b]], 1),
                     np.stack([hi[:, a], hi[:, b]], 1), np.stack([lo[:, a], hi[:, b]], 1)], axis=1)


def edge_width(count: int) -> float:
    """Outlines thin out as boxes multiply, and vanish where they would only be noise."""
    return 1.2 if count <= 50 else 0.8 if count <= 500 else 0.4 if count <= 5000 else 0.0


def frame(ax, lo, hi, axes: tuple[int, int], pad: float = 0.03) -> None:
    """Limits around the box (lo, hi) projected onto `axes`, equal aspect, named axes, no ticks."""
    a, b = axes
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    extent = max(hi[a] - lo[a], hi[b] - lo[b])
    p = pad * extent if extent > 0 else max(abs(lo[a]), abs(lo[b]), 1e-30) * 0.05 or 1.0
    ax.set_xlim(lo[a] - p, hi[a] + p)
    ax.set_ylim(lo[b] - p, hi[b] + p)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_xlabel(AXIS_NAMES[a], fontsize=8, labelpad=2)
    ax.set_ylabel(AXIS_NAMES[b], fontsize=8, labelpad=2, rotation=0)


def title(ax, text: str, fontsize: float = 9) -> None:
    """The view's title, wrapped to the width of its axes (about half an em a character)."""
    import textwrap

    fig = ax.get_figure()
    width_pt = ax.get_position(original=True).width * fig.get_figwidth() * 72 if fig is not None else 1e9
    ax.set_title(textwrap.fill(text, max(int(width_pt / (0.5 * fontsize)), 30)), fontsize=fontsize)


def morton_colourbar(ax, count: int, label: str = "slot") -> None:
    """A small vertical bar right of the axes: first slot (or leaf, code) to last in Morton order,
    the key to the box colours."""
    import matplotlib as mpl

    if count < 2:
        return
    cax = ax.inset_axes([1.015, 0.0, 0.022, 0.4])  # right of the axes, at the bottom: never over a box
    bar = mpl.colorbar.ColorbarBase(cax, cmap=cmap(MORTON_CMAP), orientation="vertical",
                                    norm=mpl.colors.Normalize(0, count - 1))
    bar.set_ticks([0, count - 1])
    bar.set_ticklabels(["first", "last"])
    cax.tick_params(labelsize=6.5, length=2, pad=1)
    cax.set_ylabel(f"{label} in Morton order", fontsize=6.5, labelpad=1)


def legend(ax, items, loc: str = "upper left", outside: bool = False, **kw) -> None:
    """items: (label, matplotlib handle-kwargs) pairs, drawn as patches or lines. `outside`: below
    the axes, centred, in columns (the default for views that draw a scene)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = []
    for label, style in items:
        style = dict(style)
        kind = style.pop("kind", "patch")
        handles.append(Line2D([], [], label=label, **style) if kind == "line" else Patch(label=label, **style))
    if outside:
        kw.setdefault("bbox_to_anchor", (0.0, -0.045))
        kw.setdefault("ncols", 1)
        loc = "upper center" if kw["bbox_to_anchor"][0] > 0.2 else "upper left"
    ax.legend(handles=handles, loc=loc, fontsize=6.5, framealpha=0.85, borderaxespad=0.3, handlelength=1.6,
              columnspacing=1.0, **kw)


def message(ax, text: str) -> None:
    """A view with nothing to draw at this step says why instead of staying blank."""
    ax.text(0.5, 0.5, text, ha="center", va="center", fontsize=9, color="#555555", transform=ax.transAxes, wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])
