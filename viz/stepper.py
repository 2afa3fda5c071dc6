"""Stepping through a trace in one matplotlib figure: keys, a slider and a jump box.

The figure shows a few views (views.py) at the current step (steps.py) and a title with the
step's name and numbers. Controls:

    → / ←              next / previous step
    ↑ / ↓              the same step one iteration later / earlier
    page up / down     ten iterations later / earlier
    home / end         first / last step
    slider             any step
    "jump to" box      an iteration number (its search step) or a step such as merge:3 or collapse
    click a cluster    the search view looks around that cluster

The logic is plain Python on a Figure, so it runs headless (Agg) in tests, in a GUI window
(`ploc view`), and in Jupyter with the ipympl backend; notebook.py wraps it for inline notebooks.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.errors import PlocError

from ploc.viz import views as viewlib
from ploc.viz.steps import Step, parse, steps
from ploc.viz.tracedata import data

HELP = ("→ ← step   ↑ ↓ iteration   PgUp PgDn ±10 iterations   Home End   "
        "click a cluster to search around it")
INTERACTIVE_VIEWS = ("scene", "step", "search")


class Stepper:
    def __init__(self, trace, fig=None, views=INTERACTIVE_VIEWS, controls: bool = True, step=0, **options):
        from matplotlib.figure import Figure

        self.trace = trace
        self.steps = steps(trace)
        self.views = viewlib.parse_views(views)
        self.options = dict(options)
        width, height = viewlib.figure_size(len(self.views))
        self.fig = fig if fig is not None else Figure(figsize=(width, height + (0.6 if controls else 0)))
        self.controls = controls
        self.index = -1
        self.status = ""
        self.drawn: list[dict] = []
        self._syncing = False
        bottom = 0.16 if controls else 0.06
        grid = self.fig.add_gridspec(1, len(self.views), left=0.035, right=0.985, bottom=bottom, top=0.86, wspace=0.14)
        self.axes = [self.fig.add_subplot(grid[0, i]) for i in range(len(self.views))]
        self.slider = self.textbox = self.help = None
        if controls:
            self._add_controls()
        self.fig.canvas.mpl_connect("key_press_event", self.on_key)
        self.fig.canvas.mpl_connect("button_press_event", self.on_click)
        manager = getattr(self.fig.canvas, "manager", None)
        if manager is not None and getattr(manager, "key_press_handler_id", None) is not None:
            # matplotlib's own keys (← → home for the toolbar's view history) would fight ours.
            self.fig.canvas.mpl_disconnect(manager.key_press_handler_id)
        self.go(self._index(step))

    def _add_controls(self) -> None:
        from matplotlib.widgets import Slider, TextBox

        slider_ax = self.fig.add_axes([0.08, 0.055, 0.56, 0.03])
        # The slider counts steps from 1, as the title does ("step 7/99").
        self.slider = Slider(slider_ax, "step", 1, max(len(self.steps), 2), valinit=1, valstep=1, valfmt="%d")
        self.slider.on_changed(self._slider_moved)
        box_ax = self.fig.add_axes([0.76, 0.045, 0.08, 0.045])
        self.textbox = TextBox(box_ax, "jump to ", initial="", textalignment="center")
        self.textbox.on_submit(self.jump)
        self.help = self.fig.text(0.5, 0.008, HELP, ha="center", va="bottom", fontsize=7.5, color="#555555")

    # --- moving ----------------------------------------------------------------------------

    @property
    def step(self) -> Step:
        return self.steps[self.index]

    def _index(self, step) -> int:
        if isinstance(step, (int, np.integer)):
            return int(step)
        if isinstance(step, str):
            step = parse(step)
        if step not in self.steps:
            raise PlocError(f"step {step} is not in this trace (steps: morton, sort, search/merge/compaction:0.."
                            f"{self.trace.iterations - 1}{', collapse' if self.steps[-1].name == 'collapse' else ''})")
        return self.steps.index(step)

    def go(self, index: int) -> None:
        index = int(min(max(index, 0), len(self.steps) - 1))
        if index == self.index:
            return
        self.index = index
        if self.slider is not None:
            self._syncing = True
            self.slider.set_val(index + 1)
            self._syncing = False
        self.redraw()

    def move(self, delta: int) -> None:
        self.go(self.index + delta)

    def move_iterations(self, delta: int) -> None:
        """The same step `delta` iterations later (clamped); from morton/sort/collapse, the nearest search."""
        k_last = self.trace.iterations - 1
        if k_last < 0:
            return
        step = self.step
        if step.iteration is None:
            if (step.name == "collapse") == (delta > 0):
                return
            target = Step("search", 0 if delta > 0 else k_last)
        else:
            target = Step(step.name, min(max(step.iteration + delta, 0), k_last))
        self.go(self.steps.index(target))

    def jump(self, text: str) -> None:
        """The jump box: an iteration number or a step name; a bad entry is reported, not raised."""
        text = text.strip()
        if not text:
            return
        try:
            self.status = ""
            self.go(self._index(parse(text)))
        except PlocError as e:
            self.status = str(e)
            self._show_status()

    def _slider_moved(self, value) -> None:
        if not self._syncing:
            self.go(int(round(value)) - 1)

    # --- events ----------------------------------------------------------------------------

    KEYS = {"right": ("move", 1), "left": ("move", -1), "up": ("move_iterations", 1), "down": ("move_iterations", -1),
            "pageup": ("move_iterations", 10), "pagedown": ("move_iterations", -10),
            "home": ("go", 0), "end": ("go", 10**9)}

    def on_key(self, event) -> None:
        if self.textbox is not None and self.textbox.capturekeystrokes:
            return  # typing into the jump box
        action = self.KEYS.get(event.key)
        if action is not None:
            getattr(self, action[0])(action[1])

    def on_click(self, event) -> None:
        """A click on a 2D view picks the nearest cluster centre as the search view's cluster."""
        if event.inaxes not in self.axes or event.xdata is None or "search" not in self.views:
            return
        view = viewlib.resolve(self.views[self.axes.index(event.inaxes)], self.step)
        if view not in ("scene", "neighbours", "merges", "morton", "search"):
            return
        k = self._iteration()
        if k is None:
            return
        d = data(self.trace)
        a, b = self.options.get("axes") or d.axes
        centres = d.centres(d.clusters(k))[:, [a, b]]
        slot = int(np.argmin((centres[:, 0] - event.xdata) ** 2 + (centres[:, 1] - event.ydata) ** 2))
        if slot != self.options.get("cluster"):
            self.options["cluster"] = slot
            self.redraw()

    def _iteration(self) -> int | None:
        from ploc.viz.steps import iteration_shown

        return iteration_shown(self.trace, self.step)

    # --- drawing ---------------------------------------------------------------------------

    def redraw(self) -> None:
        step = self.step
        options = dict(self.options)
        k = self._iteration()
        chosen = options.get("cluster")
        if k is not None and chosen is not None and chosen >= len(data(self.trace).clusters(k)):
            options["cluster"] = None  # the chosen slot no longer exists in this shorter array
        self.drawn = []
        for ax, view in zip(self.axes, self.views):
            ax.clear()
            self.drawn.append(viewlib.draw(ax, self.trace, view, step, **options))
        self.fig.suptitle(viewlib.headline(self.trace, step), fontsize=9.5)
        self._show_status()

    def _show_status(self) -> None:
        if self.help is not None:
            self.help.set_text(self.status or HELP)
            self.help.set_color("#b00020" if self.status else "#555555")
        self.fig.canvas.draw_idle()

    @property
    def title(self) -> str:
        return self.fig.get_suptitle()
