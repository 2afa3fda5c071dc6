"""The matplotlib views by name, and a figure of several views at one step.

Each view is `draw_<view>(ax, trace, step_or_iteration, ...)`: it draws into one Axes and returns
what it drew (counts, slots) so tests can check the picture against the trace. Names used by
`ploc view`, `ploc animate --views` and the notebook viewer:

    scene       cluster boxes at the step, projected to 2D          (scene2d.draw_scene)
    morton      Morton codes, then the Morton curve in slot order   (scene2d.draw_morton)
    search      the window of radius r around one cluster           (neighbours.draw_search)
    neighbours  nearest-neighbour arrows, mutual pairs in red       (neighbours.draw_neighbours)
    merges      the merged pairs and their new nodes                (neighbours.draw_merges)
    compaction  the array before and after, with the prefix sums    (compaction.draw_compaction)
    collapse    each node's leaf and interior cost, and the decision (collapse.draw_collapse)
    step        whichever of these shows the current step best (STEP_VIEWS)
"""

from __future__ import annotations

import inspect

from ploc.reference.spec.errors import TraceError

from ploc.viz.collapse import draw_collapse
from ploc.viz.compaction import draw_compaction
from ploc.viz.neighbours import draw_merges, draw_neighbours, draw_search
from ploc.viz.scene2d import draw_morton, draw_scene
from ploc.viz.steps import Step, describe, steps

VIEWS = {"scene": draw_scene, "morton": draw_morton, "search": draw_search, "neighbours": draw_neighbours,
         "merges": draw_merges, "compaction": draw_compaction, "collapse": draw_collapse}
STEP_VIEWS = {"morton": "morton", "sort": "morton", "search": "neighbours", "merge": "merges",
              "compaction": "compaction", "collapse": "collapse"}
DEFAULT_VIEWS = ("scene", "step")
NAMES = (*VIEWS, "step")


def parse_views(text: str | list | tuple) -> tuple[str, ...]:
    names = [v.strip() for v in text.split(",")] if isinstance(text, str) else list(text)
    bad = [v for v in names if v not in NAMES]
    if bad or not names:
        raise TraceError(f"unknown view {', '.join(bad) or '(none)'}: choose from {', '.join(NAMES)}")
    return tuple(names)


def resolve(view: str, step: Step) -> str:
    return STEP_VIEWS[step.name] if view == "step" else view


def draw(ax, trace, view: str, step: Step, **options) -> dict:
    """Draw one view at one step; options a view does not take (e.g. cluster for scene) are ignored."""
    name = resolve(view, step)
    fn = VIEWS[name]
    accepted = inspect.signature(fn).parameters
    ax.set_axis_on()
    return fn(ax, trace, step, **{k: v for k, v in options.items() if k in accepted and v is not None})


def headline(trace, step: Step) -> str:
    """The figure title: the step's name and numbers, then where in the run it is."""
    all_steps = steps(trace)
    where = all_steps.index(step) + 1
    cfg = trace.config
    return (f"{describe(trace, step)}\n"
            f"step {where}/{len(all_steps)} · {trace.execution} · {trace.primitives:,} primitives · "
            f"r = {cfg.radius}, ties {cfg.ties}, leaves {cfg.leaves}")


def figure_size(count: int) -> tuple[float, float]:
    return max(4.6 * count + 0.2, 7.0), 5.0


def render(fig, trace, step: Step, views=DEFAULT_VIEWS, **options) -> list[dict]:
    """Clear `fig` and draw `views` side by side at `step`; returns each view's counts."""
    fig.clear()
    axs = fig.subplots(1, len(views), squeeze=False)[0]
    drawn = [draw(ax, trace, v, step, **options) for ax, v in zip(axs, views)]
    fig.suptitle(headline(trace, step), fontsize=9.5)
    fig.subplots_adjust(left=0.03, right=0.985, bottom=0.08, top=0.86, wspace=0.12)
    return drawn


def save_step(trace, step: Step, path, views=DEFAULT_VIEWS, dpi: int = 110, **options) -> list[dict]:
    """A PNG of `views` at `step` (headless)."""
    from matplotlib.figure import Figure

    from ploc.reference.spec.archive import atomic_path

    fig = Figure(figsize=figure_size(len(views)))
    drawn = render(fig, trace, step, views, **options)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return drawn
