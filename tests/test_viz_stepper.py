"""Stepping: the `ploc view` window's logic, headless. Key, mouse, slider and text-box events are
fed to an Agg figure's canvas as a GUI would send them; the notebook viewer is driven through its
ipywidgets, and its fallback without them is checked too."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402
from matplotlib.backend_bases import KeyEvent, MouseEvent  # noqa: E402

from conftest import cached_build  # noqa: E402
from ploc.reference.cli.main import main  # noqa: E402
from ploc.viz import notebook
from ploc.viz.stepper import Stepper  # noqa: E402
from ploc.viz.steps import Step, describe  # noqa: E402
from ploc.viz.tracedata import data  # noqa: E402
from ploc.reference.io import save_trace


@pytest.fixture(scope="module")
def trace():
    return cached_build("builtin:teaching", "vectorized", 14, "robust", "adaptive").trace


def press(stepper, key):
    canvas = stepper.fig.canvas
    canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", canvas, key))


def test_keys_step_and_jump_iterations(trace):
    s = Stepper(trace)
    last = len(s.steps) - 1
    assert s.step == Step("morton_codes", None) and describe(trace, s.step) in s.title
    press(s, "right")
    assert s.step == Step("sort", None) and s.slider.val == 2, "the slider counts from 1, as the title"
    press(s, "up")
    assert s.step == Step("nearest_neighbours", 0)
    press(s, "right")
    press(s, "up")
    assert s.step == Step("mutual_merges", 1), "up keeps the step and moves one iteration"
    assert "mutual merges" in s.title and "iteration 1" in s.title
    press(s, "pageup")
    assert s.step == Step("mutual_merges", trace.iterations - 1), "clamped to the last iteration"
    press(s, "down")
    assert s.step == Step("mutual_merges", trace.iterations - 2)
    press(s, "end")
    assert s.index == last and s.step.name == "collapse"
    press(s, "right")
    assert s.index == last
    press(s, "down")
    assert s.step == Step("nearest_neighbours", trace.iterations - 1)
    press(s, "home")
    press(s, "left")
    assert s.index == 0
    press(s, "x")  # an unbound key does nothing
    assert s.index == 0


def test_slider_and_jump_box(trace):
    s = Stepper(trace)
    s.slider.set_val(8)
    assert s.index == 7 and f"step 8/{len(s.steps)}" in s.title
    s.textbox.set_val("3")  # what pressing enter in the box submits
    assert s.step == Step("nearest_neighbours", 3) and s.slider.val == s.index + 1
    s.jump("compaction:2")
    assert s.step == Step("compaction", 2)
    before = s.index
    s.jump("mutual_merges:99")
    assert s.index == before and "not in this trace" in s.status and s.help.get_text() == s.status
    s.jump("collapse")
    assert s.step.name == "collapse" and s.status == ""


def test_typing_in_the_jump_box_does_not_step(trace):
    s = Stepper(trace)
    s.textbox.begin_typing()
    press(s, "right")
    assert s.index == 0
    s.textbox.stop_typing()
    press(s, "right")
    assert s.index == 1


def test_click_picks_the_cluster_to_search_around(trace):
    s = Stepper(trace, step=Step("nearest_neighbours", 1))
    s.fig.canvas.draw()
    d = data(trace)
    a, b = d.axes
    slot = 5
    x, y = d.centres(d.clusters(1))[slot, [a, b]]
    px, py = s.axes[0].transData.transform((x, y))
    canvas = s.fig.canvas
    canvas.callbacks.process("button_press_event", MouseEvent("button_press_event", canvas, px, py, button=1))
    assert s.options["cluster"] == slot
    assert s.drawn[2]["view"] == "window" and s.drawn[2]["cluster"] == slot, "the strip follows the scene"
    assert s.drawn[0]["cluster"] == slot, "the scene marks the same window"
    # A click on a slot of the strip picks that slot.
    ax = s.axes[2]
    px, py = ax.transData.transform((3.5, 0.5))
    canvas.callbacks.process("button_press_event", MouseEvent("button_press_event", canvas, px, py, button=1))
    assert s.options["cluster"] == 3 and s.drawn[2]["cluster"] == 3 and s.drawn[0]["cluster"] == 3


def test_views_drawn_follow_the_step(trace):
    s = Stepper(trace, views=("scene", "step"))
    s.go(s.steps.index(Step("mutual_merges", 0)))
    assert [d["view"] for d in s.drawn] == ["scene", "merges"]
    assert s.drawn[1]["merges"] == int((trace.iteration(0)["new_node"] >= 0).sum())
    s.go(s.steps.index(Step("compaction", 0)))
    assert s.drawn[0]["boxes"] == len(trace.iteration(1)["clusters"])


def test_notebook_viewer_with_ipywidgets(trace, capsys):
    box = notebook.view(trace)
    assert box.stepper.controls is False, "inline figures get the widgets' controls, not matplotlib's"
    box.slider.value = 4
    assert box.stepper.index == 4
    box.jump.value = "mutual_merges:2"
    assert box.stepper.step == Step("mutual_merges", 2) and box.slider.value == box.stepper.index
    box.jump.value = "nonsense"
    assert "unknown step" in box.stepper.status


def test_notebook_viewer_without_ipywidgets(trace, monkeypatch, capsys):
    monkeypatch.setattr(notebook, "_ipywidgets", lambda: None)
    stepper = notebook.view(trace, step="sort")
    assert isinstance(stepper, Stepper) and stepper.step == Step("sort", None)
    assert "ipywidgets is not installed" in capsys.readouterr().out


def test_ploc_view_saves_a_step_and_refuses_without_a_display(trace, tmp_path, capsys, monkeypatch):
    path = save_trace(trace, tmp_path / "t.trace")
    assert main(["view", str(path), "--step", "mutual_merges:1", "--save", str(tmp_path / "v.png")]) == 0
    assert (tmp_path / "v.png").read_bytes()[:4] == b"\x89PNG" and "mutual merges" in capsys.readouterr().out
    assert main(["view", str(path), "--step", "merge:1", "--save", str(tmp_path / "v.png")]) == 0, "an alias"
    assert main(["view", str(path), "--step", "nearest_neighbours:3", "--views", "window",
                 "--save", str(tmp_path / "w.png")]) == 0
    assert "nearest-neighbour search" in capsys.readouterr().out
    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["view", str(path)]) == 2
    assert "needs a display" in capsys.readouterr().err
    assert main(["view", str(path), "--step", "merge:99", "--save", str(tmp_path / "x.png")]) == 2
    assert "not in this trace" in capsys.readouterr().err
