"""`viz.view(trace)` in Jupyter: step through a trace in a notebook.

With the ipympl backend (`%matplotlib widget`) the figure is live and the Stepper's own keys,
slider and jump box work as in a window. With the default inline backend, an ipywidgets slider
and a jump box (when ipywidgets is installed, as the `viz` extra does) redraw the figure into an
Output widget. Without ipywidgets it shows the first step and says how to move on
(`stepper.go(i)`). None of these packages is needed to import PLOC Lab.
"""

from __future__ import annotations

from pathlib import Path

from ploc.viz.stepper import INTERACTIVE_VIEWS, Stepper
from ploc.reference.io import load_trace

LIVE_BACKENDS = ("ipympl", "widget", "nbagg", "qt", "tk", "gtk", "wx", "macosx")


def _ipywidgets():
    try:
        import ipywidgets
    except ImportError:
        return None
    return ipywidgets


def _display(obj) -> None:
    try:
        from IPython.display import display
    except ImportError:
        return
    display(obj)


def live_backend() -> bool:
    import matplotlib

    backend = matplotlib.get_backend().lower()
    return any(name in backend for name in LIVE_BACKENDS)


def view(trace, views=INTERACTIVE_VIEWS, step=0, **options):
    """Step through `trace` (a Trace or a path) in a notebook; returns what it displays.

    Live backend: the Stepper (its figure is the widget). Inline: an ipywidgets box with a
    `.stepper` attribute. Neither: the Stepper, showing `step`."""
    from ploc.reference.spec.trace import Trace

    if isinstance(trace, (str, Path)):
        trace = load_trace(trace)
    if live_backend():
        import matplotlib.pyplot as plt

        from ploc.viz.views import figure_size

        width, height = figure_size(len(views), views)
        stepper = Stepper(trace, fig=plt.figure(figsize=(width, height + 0.6)), views=views, step=step,
                          **options)
        return stepper
    widgets = _ipywidgets()
    stepper = Stepper(trace, views=views, controls=False, step=step, **options)
    if widgets is None:
        _display(stepper.fig)
        print(f"ipywidgets is not installed: call .go(i) on the returned Stepper to show step i "
              f"(0..{len(stepper.steps) - 1}), or use %matplotlib widget")
        return stepper
    return _inline_widget(widgets, stepper)


def _inline_widget(widgets, stepper: Stepper):
    slider = widgets.IntSlider(value=stepper.index, min=0, max=len(stepper.steps) - 1, description="step",
                               continuous_update=False, layout=widgets.Layout(width="60%"))
    jump = widgets.Text(value="", placeholder="iteration or mutual_merges:3", description="jump to",
                        continuous_update=False, layout=widgets.Layout(width="25%"))
    status = widgets.HTML(value="")
    out = widgets.Output()

    def show() -> None:
        with out:
            out.clear_output(wait=True)
            _display(stepper.fig)
        status.value = f"<span style='color:#b00020'>{stepper.status}</span>" if stepper.status else ""

    def on_slider(change) -> None:
        stepper.go(change["new"])
        show()

    def on_jump(change) -> None:
        stepper.jump(change["new"])
        slider.value = stepper.index
        show()

    slider.observe(on_slider, names="value")
    jump.observe(on_jump, names="value")
    box = widgets.VBox([widgets.HBox([slider, jump]), status, out])
    box.stepper, box.slider, box.jump = stepper, slider, jump
    show()
    return box
