"""Stepping through a trace in one matplotlib figure: keys, a slider and a jump box.

The figure shows a few views (views.py) at the current step (steps.py) and a title with the
step's name and numbers. Controls:

    → / ←              next / previous step
    ↑ / ↓              the same step one iteration later / earlier
    page up / down     ten iterations later / earlier
    home / end         first / last step
    slider             any step
    "jump to" box      an iteration number (its nearest_neighbours step) or a step such as
                       mutual_merges:3 (or merge:3) or collapse
    click a cluster    in the scene, or a slot in the window strip: the window views look around it

The logic is plain Python on a Figure, so it runs headless (Agg) in tests, in a GUI window
(`ploc view`), and in Jupyter with the ipympl backend; notebook.py wraps it for inline notebooks.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.errors import PlocError

from ploc.viz import views as viewlib
from ploc.viz.steps import NEAREST_NEIGHBOURS, Step, as_step, parse, steps
from ploc.viz.tracedata import data

HELP = ("→ ← step   ↑ ↓ iteration   PgUp PgDn ±10 iterations   Home End   "
        "click a cluster or a slot to look at its window")
INTERACTIVE_VIEWS = viewlib.DEFAULT_VIEWS


class Stepper:
    def __init__(self, trace, fig=None, views=INTERACTIVE_VIEWS, controls: bool = True, step=0, **options):
        from matplotlib.figure import Figure

        self.trace = trace
        self.steps = steps(trace)
        self.views = viewlib.parse_views(views)
        self.options = dict(options)
        width, height = viewlib.figure_size(len(self.views), self.views)
        self.fig = fig if fig is not None else Figure(figsize=(width, height + (0.6 if controls else 0)))
        self.controls = controls
        self.index = -1
        self.status = ""
        self.drawn: list[dict] = []
        self._syncing = False
        self.axes: list = []  # laid out again at every step: a wide view takes a row of its own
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

        h = self.fig.get_figheight()
        slider_ax = self.fig.add_axes([0.08, 0.3 / h, 0.56, 0.2 / h])
        # The slider counts steps from 1, as the title does ("step 7/99").
        self.slider = Slider(slider_ax, "step", 1, max(len(self.steps), 2), valinit=1, valstep=1, valfmt="%d")
        self.slider.on_changed(self._slider_moved)
        box_ax = self.fig.add_axes([0.76, 0.27 / h, 0.1, 0.28 / h])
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
        step = parse(step) if isinstance(step, str) else as_step(step)
        if step not in self.steps:
            raise PlocError(f"step {step} is not in this trace (steps: morton_codes, sort, nearest_neighbours/"
                            f"mutual_merges/compaction:0..{self.trace.iterations - 1}"
                            f"{', collapse' if self.steps[-1].name == 'collapse' else ''})")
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
        """The same step `delta` iterations later (clamped); from morton_codes/sort/collapse, the
        nearest nearest_neighbours step."""
        k_last = self.trace.iterations - 1
        if k_last < 0:
            return
        step = self.step
        if step.iteration is None:
            if (step.name == "collapse") == (delta > 0):
                return
            target = Step(NEAREST_NEIGHBOURS, 0 if delta > 0 else k_last)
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
        """A click on a 2D view picks the nearest cluster centre, a click on the window strip the
        slot under it: the window views (window, candidates, scene) then look around it."""
        if event.inaxes not in self.axes or event.xdata is None:
            return
        view = viewlib.resolve(self.views[self.axes.index(event.inaxes)], self.step)
        k = self._iteration()
        if k is None:
            return
        d = data(self.trace)
        count = len(d.clusters(k))
        if view == "window":
            slot = int(np.floor(event.xdata))
            if not 0 <= slot < count:
                return
        elif view in ("scene", "arrows", "merges", "curve", "candidates"):
            a, b = self.options.get("axes") or d.axes
            centres = d.centres(d.clusters(k))[:, [a, b]]
            slot = int(np.argmin((centres[:, 0] - event.xdata) ** 2 + (centres[:, 1] - event.ydata) ** 2))
        else:
            return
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
        for ax in self.axes:
            ax.remove()
        height = self.fig.get_figheight()
        bottom = (0.75 if self.controls else 0.0) / height  # the slider, jump box and help line
        names = [viewlib.resolve(v, step) for v in self.views]
        self.axes = viewlib.layout(self.fig, names, bottom=bottom)
        self.drawn = [viewlib.draw(ax, self.trace, view, step, **options) for ax, view in zip(self.axes, self.views)]
        self.fig.suptitle(viewlib.headline(self.trace, step, self.fig.get_figwidth()), fontsize=10)
        self._show_status()

    def _show_status(self) -> None:
        if self.help is not None:
            self.help.set_text(self.status or HELP)
            self.help.set_color("#b00020" if self.status else "#555555")
        self.fig.canvas.draw_idle()

    @property
    def title(self) -> str:
        return self.fig.get_suptitle()
