"""The matplotlib views by name, and a figure of several views at one step.

Each view is `draw_<view>(ax, trace, step, ...)`: it draws into one Axes and returns what it drew
(counts, slots) so tests can check the picture against the trace. A view is named after what it
shows; a step's name (ploc.reference.spec.steps) is never reused for something else. Names used
by `ploc view`, `ploc animate --views`, the notebook viewer and the docs' steppers:

    scene       cluster boxes at the step, projected to 2D; at the nearest_neighbours and
                mutual_merges steps also the selected cluster's window   (scene2d.draw_scene)
    codes       one primitive's x, y, z cells interleaving into its Morton code (codes.draw_codes)
    zorder      the Z curve at two grid levels over the scene           (codes.draw_zorder)
    curve       the Morton curve through the cluster array, in slot order (scene2d.draw_curve)
    window      the cluster array as slots: the bracket i-r .. i+r, the distances, arcs to
                every nearest neighbour, mutual pairs in red            (window.draw_window)
    candidates  the selected cluster's candidates in the scene, zoomed  (neighbours.draw_candidates)
    arrows      every cluster's arrow to its nearest neighbour          (neighbours.draw_arrows)
    merges      the merged pairs and their new nodes                    (neighbours.draw_merges)
    compaction  the array before and after, with the prefix sums        (compaction.draw_compaction)
    tree        the dendrogram, grown up to the step                    (tree.draw_tree)
    collapse    the tree with collapsed subtrees shaded, both costs per node (tree.draw_collapse)
    costs       each node's leaf and interior cost as a scatter         (collapse.draw_costs)
    step        whichever of these shows the current step best (STEP_VIEWS); the default
                views are scene, step and window, so the strip is under every step

The older names morton, search and neighbours are read as codes, candidates and arrows. The
wide views (strips and trees) take a full-width row under the others (`render`).
"""

from __future__ import annotations

import inspect

from ploc.reference.spec.errors import TraceError

from ploc.viz.codes import draw_codes, draw_zorder
from ploc.viz.collapse import draw_costs
from ploc.viz.compaction import draw_compaction
from ploc.viz.neighbours import draw_arrows, draw_candidates, draw_merges
from ploc.viz.scene2d import draw_curve, draw_scene
from ploc.viz.steps import (COLLAPSE, COMPACTION, MORTON_CODES, MUTUAL_MERGES, NEAREST_NEIGHBOURS, SORT, Step,
                            as_step, describe, steps)
from ploc.viz.tree import draw_collapse, draw_tree
from ploc.viz.window import draw_window

VIEWS = {"scene": draw_scene, "codes": draw_codes, "zorder": draw_zorder, "curve": draw_curve,
         "window": draw_window, "candidates": draw_candidates, "arrows": draw_arrows, "merges": draw_merges,
         "compaction": draw_compaction, "tree": draw_tree, "collapse": draw_collapse, "costs": draw_costs}
STEP_VIEWS = {MORTON_CODES: "codes", SORT: "curve", NEAREST_NEIGHBOURS: "candidates", MUTUAL_MERGES: "merges",
              COMPACTION: "compaction", COLLAPSE: "collapse"}
ALIASES = {"morton": "codes", "search": "candidates", "neighbours": "arrows"}
WIDE = {"codes": 2.0, "window": 2.3, "compaction": 2.6, "tree": 2.9, "collapse": 3.6}  # row height, inches
DEFAULT_VIEWS = ("scene", "step", "window")  # the strip under every step: the array the step works on
NAMES = (*VIEWS, "step")


def parse_views(text: str | list | tuple) -> tuple[str, ...]:
    names = [v.strip() for v in text.split(",")] if isinstance(text, str) else list(text)
    names = [ALIASES.get(v, v) for v in names]
    bad = [v for v in names if v not in NAMES]
    if bad or not names:
        raise TraceError(f"unknown view {', '.join(bad) or '(none)'}: choose from {', '.join(NAMES)}")
    return tuple(names)


def resolve(view: str, step: Step) -> str:
    """The view drawn for `view` at `step` ("step" picks STEP_VIEWS; an old name its new one)."""
    return STEP_VIEWS[as_step(step).name] if view == "step" else ALIASES.get(view, view)


def draw(ax, trace, view: str, step: Step, **options) -> dict:
    """Draw one view at one step; options a view does not take (e.g. cluster for scene) are ignored."""
    step = as_step(step)
    name = resolve(view, step)
    fn = VIEWS[name]
    accepted = inspect.signature(fn).parameters
    ax.set_axis_on()
    return fn(ax, trace, step, **{k: v for k, v in options.items() if k in accepted and v is not None})


def headline(trace, step: Step, width: float | None = None) -> str:
    """The figure title: the step's name and numbers, then where in the run it is; wrapped to a
    figure `width` inches wide (10-point text, about 12 characters an inch)."""
    step = as_step(step)
    if width is not None:
        import textwrap

        return "\n".join(textwrap.fill(line, int(width * 12)) for line in headline(trace, step).splitlines())
    all_steps = steps(trace)
    where = all_steps.index(step) + 1
    cfg = trace.config
    return (f"{describe(trace, step)}\n"
            f"step {where}/{len(all_steps)} · {trace.execution} · {trace.primitives:,} primitives · "
            f"r = {cfg.radius}, ties {cfg.ties}, leaves {cfg.leaves}")


TOP_HEIGHT = 4.4  # inches of the row of scene-like views


def figure_size(count: int, views=None) -> tuple[float, float]:
    """Width and height of a figure of `views` (or of `count` side-by-side views): the regular
    views side by side, each wide view in a full-width row below them."""
    views = tuple(views) if views is not None else ("scene",) * count
    top = [v for v in views if v not in WIDE]
    wide = [v for v in views if v in WIDE]
    width = max(4.6 * max(len(top), 1) + 0.2, 9.0 if wide else 7.0)
    height = (TOP_HEIGHT + 0.6 if top else 0.6) + sum(WIDE[v] for v in wide)
    if "step" in views and top != ["step"]:  # room for the steps whose view is wide (codes, compaction, collapse)
        height += 1.0
    return width, height


def layout(fig, names: list[str], top: float = 1.0, bottom: float = 0.0) -> list:
    """Axes for the resolved view names: the regular ones in one row, each wide one in a row below.
    matplotlib's constrained layout places them in the band [bottom, top] of the figure, making room
    for the titles and for the legends and keys the views put below their axes."""
    fig.set_layout_engine("constrained", rect=(0.0, bottom, 1.0, top - bottom), h_pad=0.06, w_pad=0.06,
                          hspace=0.02, wspace=0.02)
    regular = [i for i, v in enumerate(names) if v not in WIDE]
    wide = [i for i, v in enumerate(names) if v in WIDE]
    ratios = ([TOP_HEIGHT] if regular else []) + [WIDE[names[i]] for i in wide]
    grid = fig.add_gridspec(len(ratios), 1, height_ratios=ratios)
    axes = [None] * len(names)
    row = 0
    if regular:
        cells = grid[0].subgridspec(1, len(regular))
        for n, i in enumerate(regular):
            axes[i] = fig.add_subplot(cells[0, n])
        row = 1
    for i in wide:
        axes[i] = fig.add_subplot(grid[row])
        row += 1
    return axes


def fitted(trace, step: Step, options: dict) -> dict:
    """`options` for a frame of an animation: a chosen cluster slot that the step's (shorter) array no
    longer has falls back to the middle one, as in the stepper, instead of failing the whole film."""
    from ploc.viz.steps import iteration_shown
    from ploc.viz.tracedata import data

    chosen = options.get("cluster")
    k = iteration_shown(trace, step) if chosen is not None else None
    if k is not None and chosen >= len(data(trace).clusters(k)):
        return {**options, "cluster": None}
    return options


def render(fig, trace, step: Step, views=DEFAULT_VIEWS, reuse_layout: bool = False, **options) -> list[dict]:
    """Clear `fig` and draw `views` at `step` (regular views side by side, wide ones below);
    returns each view's counts. `reuse_layout`: the frames of an animation place their axes where
    the first frame with the same views had them, instead of running the constrained layout again
    (a third of a frame's time; the legends hardly change size from step to step)."""
    fig.clear()
    step = as_step(step)
    names = [resolve(v, step) for v in views]
    cache = fig.__dict__.setdefault("_ploc_positions", {}) if reuse_layout else {}
    positions = cache.get(tuple(names))
    if positions is None:
        axs = layout(fig, names)
    else:
        fig.set_layout_engine("none")
        axs = [fig.add_axes(box) for box in positions]
    drawn = [draw(ax, trace, v, step, **fitted(trace, step, options)) for ax, v in zip(axs, views)]
    title = fig.suptitle(headline(trace, step, fig.get_figwidth()), fontsize=10)
    if reuse_layout and positions is None:
        fig.draw_without_rendering()  # runs the constrained layout once
        cache[tuple(names)] = [ax.get_position(original=True) for ax in axs]
        cache[("title", *names)] = title.get_position()
    elif positions is not None:
        title.set_position(cache[("title", *names)])
    return drawn


def save_step(trace, step: Step, path, views=DEFAULT_VIEWS, dpi: int = 110, **options) -> list[dict]:
    """A PNG of `views` at `step` (headless)."""
    from matplotlib.figure import Figure

    from ploc.reference.io.files import atomic_path
    fig = Figure(figsize=figure_size(len(views), views))
    drawn = render(fig, trace, step, views, **options)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return drawn
