"""`ploc animate`: valid GIF and MP4 files with one frame per chosen step."""

from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from conftest import cached_build  # noqa: E402
from ploc.reference.cli.main import main  # noqa: E402
from ploc.viz.animate import count_frames, frame_steps  # noqa: E402
from ploc.viz.steps import Step, steps  # noqa: E402
from ploc.reference.io import save_trace


@pytest.fixture(scope="module")
def trace_file(tmp_path_factory):
    trace = cached_build("builtin:copies:n=16", "vectorized", 14, "robust", "adaptive").trace
    return trace, save_trace(trace, tmp_path_factory.mktemp("anim") / "copies.trace")


def animate(capsys, *argv):
    code = main(["animate", *argv, "--json", "--dpi", "40"])
    return code, json.loads(capsys.readouterr().out)


def test_gif_has_a_frame_per_step(trace_file, tmp_path, capsys):
    trace, path = trace_file
    code, report = animate(capsys, str(path), "-o", str(tmp_path / "a.gif"), "--fps", "4")
    assert code == 0
    assert report["frames"] == len(steps(trace)) == count_frames(tmp_path / "a.gif")
    with Image.open(tmp_path / "a.gif") as im:
        assert im.format == "GIF" and im.info["duration"] == 250 and im.size == tuple(report["size"])
    assert report["steps"][0] == "morton_codes" and report["steps"][-1] == "collapse"


def test_mp4_with_chosen_views_and_a_frame_limit(trace_file, tmp_path, capsys):
    trace, path = trace_file
    code, report = animate(capsys, str(path), "-o", str(tmp_path / "a.mp4"), "--views", "arrows,compaction",
                           "--max-frames", "6")
    assert code == 0 and report["frames"] == 6
    assert (tmp_path / "a.mp4").read_bytes()[4:8] == b"ftyp", "an MP4 container"
    assert count_frames(tmp_path / "a.mp4") == 6
    assert report["steps"][0] == "morton_codes" and report["steps"][-1] == "collapse", "first and last steps kept"
    assert not list(tmp_path.glob(".*.tmp")), "the temporary file was renamed into place"


def test_detail_shows_every_step_of_the_first_iterations_then_one_per_iteration():
    trace = cached_build("builtin:city", "vectorized", 14, "robust", "adaptive").trace
    picked = frame_steps(trace, detail=2)
    assert picked[:8] == steps(trace)[:8]
    assert picked[8:-1] == [Step("nearest_neighbours", k) for k in range(2, trace.iterations)]
    assert picked[-1] == Step("collapse", None)
    assert len(frame_steps(trace, max_frames=10)) == 10


def test_bad_requests_exit_2(trace_file, tmp_path, capsys):
    _, path = trace_file
    assert main(["animate", str(path), "-o", str(tmp_path / "a.avi")]) == 2
    assert ".gif or .mp4" in capsys.readouterr().err
    assert main(["animate", str(path), "-o", str(tmp_path / "a.gif"), "--views", "scene,bogus"]) == 2
    assert "unknown view bogus" in capsys.readouterr().err
    assert main(["animate", str(tmp_path / "missing.trace"), "-o", str(tmp_path / "a.gif")]) == 2
    assert "not found" in capsys.readouterr().err
    assert not (tmp_path / "a.gif").exists()


def test_a_chosen_cluster_beyond_a_later_array_falls_back_to_the_middle(trace_file, tmp_path, capsys):
    trace, path = trace_file
    code, report = animate(capsys, str(path), "-o", str(tmp_path / "c.gif"), "--views", "window", "--cluster", "15",
                           "--max-frames", "5")
    assert code == 0 and report["frames"] == 5, "slot 15 exists only in the first array of 16 copies"


def test_frames_have_legends_large_enough_to_read(monkeypatch):
    """At the default resolution a legend's text is at least 9 pixels tall (it was about 6)."""
    from matplotlib.figure import Figure

    from ploc.reference import Config, build, load_scene
    from ploc.viz import animate as animation
    from ploc.viz.steps import Step

    trace = build(load_scene("builtin:teaching"), Config(radius=3), impl="vectorized", record=True).trace
    made = []
    real = Figure.__init__
    monkeypatch.setattr(Figure, "__init__", lambda self, *a, **k: (real(self, *a, **k), made.append(self))[0])
    next(animation.frames(trace, [Step("nearest_neighbours", 0)]))
    (fig,) = made
    sizes = [t.get_fontsize() * fig.dpi / 72 for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert sizes and min(sizes) >= 9, sizes
