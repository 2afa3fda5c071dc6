"""pyvista offscreen renders (EGL, no display) and the rerun export."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from conftest import cached_build
from ploc.reference.cli.main import main
from ploc.viz import pyvista3d
from ploc.viz.steps import steps
from ploc.reference.io import save_trace


def trace_of(spec):
    return cached_build(spec, "vectorized", 14, "robust", "adaptive").trace


def panels_of(path, count):
    with Image.open(path) as im:
        image = np.asarray(im.convert("RGB")).astype(np.int16)
    return np.array_split(image, count, axis=1)


@pytest.mark.parametrize("spec", ["shared:teapot", "builtin:teaching"])
def test_offscreen_png_of_clusters_boxes_and_leaves(spec, tmp_path, capfd):
    trace = trace_of(spec)
    report = pyvista3d.render_png(trace, tmp_path / "r.png", iteration=3, depth=4, size=(240, 200))
    clusters, boxes, leaves = report["panels"]
    assert clusters["clusters"] == len(trace.iteration(3)["clusters"])
    assert clusters["labels"] == clusters["clusters"], "every cluster colours some primitive, none is left out"
    assert boxes["boxes"] == len(pyvista3d.data(trace).tree.cut(4))
    assert leaves["leaves"] == trace.bvh().leaf_count and leaves["collapsed"]
    for panel in panels_of(tmp_path / "r.png", 3):
        drawn = (np.abs(panel - 255).sum(axis=2) > 30).mean()  # background is white
        assert 0.02 < drawn < 0.95, "each panel shows something, and not only a flat fill"
        assert len(np.unique(panel.reshape(-1, 3), axis=0)) > 20
    assert "bad X server" not in capfd.readouterr().err


def test_primitive_colours_follow_the_clusters():
    """Primitives of one cluster share a colour; two clusters in neighbouring slots never do."""
    trace = trace_of("builtin:city")
    labels = pyvista3d.data(trace).primitive_labels(5)
    colours = pyvista3d.distinct_colours(labels)
    by_label = {}
    for label, colour in zip(labels.tolist(), map(tuple, colours)):
        assert by_label.setdefault(label, colour) == colour
    assert all(by_label[j] != by_label[j + 1] for j in range(len(by_label) - 1))


def test_ploc_render_cli(tmp_path, capsys, monkeypatch):
    path = save_trace(trace_of("builtin:city"), tmp_path / "c.trace")
    code = main(["render", str(path), "-o", str(tmp_path / "c.png"), "--panels", "boxes", "--tree", "bvh",
                 "--depth", "3", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["panels"][0]["tree"] == "bvh" and report["panels"][0]["depth"] == 3
    with Image.open(tmp_path / "c.png") as im:
        assert im.size == tuple(report["size"])
    assert main(["render", str(path), "-o", str(tmp_path / "x.png"), "--depth", "999"]) == 2
    assert "out of range" in capsys.readouterr().err
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["render", str(path)]) == 2
    assert "no display" in capsys.readouterr().err


def test_rerun_recording_holds_every_step(tmp_path, capsys):
    from rerun.chunk import RrdReader

    trace = trace_of("builtin:teaching")
    path = save_trace(trace, tmp_path / "t.trace")
    assert main(["rerun", str(path), "-o", str(tmp_path / "t.rrd"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    rows = {}
    for chunk in RrdReader(tmp_path / "t.rrd").stream().to_chunks():
        rows[str(chunk.entity_path)] = rows.get(str(chunk.entity_path), 0) + chunk.num_rows
    assert rows["/ploc/step"] == rows["/ploc/clusters"] == len(steps(trace)) == report["steps"]
    for entity in ("/ploc/clusters_3d", "/ploc/neighbours", "/ploc/mutual_pairs", "/ploc/new_nodes"):
        assert rows[entity] == trace.iterations, entity
    assert not list(tmp_path.glob(".*.tmp"))


def test_rerun_missing_is_a_clear_error(tmp_path, capsys, monkeypatch):
    path = save_trace(trace_of("builtin:teaching"), tmp_path / "t.trace")
    monkeypatch.setitem(sys.modules, "rerun", None)  # import rerun now raises ImportError
    assert main(["rerun", str(path), "-o", str(tmp_path / "t.rrd")]) == 2
    err = capsys.readouterr().err
    assert "pip install 'ploc-lab[rerun]'" in err and err.count("\n") == 1
    assert not (tmp_path / "t.rrd").exists()


# --- PLOC in 3D, step by step (viz/stepper3d.py, `ploc view --3d`, the docs' 3D stepper) -------

def test_a_cluster_keeps_its_colour_as_it_grows():
    """A cluster's colour is its first primitive's in Morton order: every iteration's colours are a
    subset of the previous one's, and each merge keeps exactly one of its two clusters' colours."""
    from ploc.viz import stepper3d

    trace = trace_of("builtin:airplane")
    previous = stepper3d.stable_labels(trace, 0)
    assert len(np.unique(previous)) == trace.primitives
    for k in range(1, trace.iterations):
        labels = stepper3d.stable_labels(trace, k)
        assert set(np.unique(labels)) <= set(np.unique(previous)), k
        assert len(np.unique(labels)) == len(trace.iteration(k)["clusters"]), k
        # primitives that shared a colour still share one
        pairs = np.unique(np.stack([previous, labels], axis=1), axis=0)
        assert len(np.unique(pairs[:, 0])) == len(pairs), k
        previous = labels


def test_3d_frames_render_offscreen_and_read(tmp_path):
    """The curve, a clusters frame and a boxes frame of a real mesh: each draws the mesh in the
    middle of a white window, the clusters frame with at least as many colours as clusters."""
    from ploc.viz import stepper3d

    trace = trace_of("builtin:ant")
    shown = [stepper3d.Frame3D("curve"), stepper3d.Frame3D("clusters", 3), stepper3d.Frame3D("boxes", 2)]
    assert {shown[0], shown[2]} <= set(stepper3d.frames(trace)) and stepper3d.frames(trace)[0] == shown[0]
    images = stepper3d.render_pngs(trace, shown, size=(360, 280))
    for frame, text, image in images:
        rgb = image.astype(np.int16)
        drawn = (np.abs(rgb - 255).sum(axis=2) > 30)
        assert 0.03 < drawn.mean() < 0.8, (frame, drawn.mean())
        rows, cols = np.flatnonzero(drawn.any(axis=1)), np.flatnonzero(drawn.any(axis=0))
        assert cols.min() < 0.35 * image.shape[1] < 0.65 * image.shape[1] < cols.max(), frame  # spread across
        assert text
    clusters = len(trace.iteration(3)["clusters"])
    assert "iteration 3 of" in images[1][1] and f"{clusters:,} clusters" in images[1][1]
    assert len(np.unique(images[1][2].reshape(-1, 3), axis=0)) > 60


def test_ploc_view_3d_saves_a_frame_and_refuses_bad_steps(tmp_path, capsys):
    path = tmp_path / "ant.trace"
    save_trace(trace_of("builtin:ant"), path)
    out = tmp_path / "boxes.png"
    assert main(["view", str(path), "--3d", "--step", "boxes:2", "--save", str(out)]) == 0
    assert "the tree at depth 2" in capsys.readouterr().out
    with Image.open(out) as im:
        assert im.size[0] > 600
    for bad, words in (("boxes:99", "out of range: boxes goes from 0 to"), ("clusters:x", "give curve, clusters:K"),
                       ("mutual_merges:999", "out of range: clusters goes from 0 to")):
        assert main(["view", str(path), "--3d", "--step", bad, "--save", str(tmp_path / "x.png")]) == 2
        assert words in capsys.readouterr().err
    assert main(["view", str(path), "--3d", "--views", "scene", "--save", str(tmp_path / "x.png")]) == 2
    assert "--views does not apply to --3d" in capsys.readouterr().err


def test_the_docs_3d_stepper_writes_its_frames_and_snippets(tmp_path):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "tools"))
    import stepper

    from ploc.viz import stepper3d

    trace = trace_of("builtin:ant")
    shown = stepper3d.frames(trace, iterations=[0, 5], depths=(2,))
    images = [(text, image) for _, text, image in stepper3d.render_pngs(trace, shown, size=(300, 240))]
    written = stepper.write_images(tmp_path, "ant-3d", images, caption="the ant")
    pngs = sorted((tmp_path / "steppers" / "ant-3d").glob("*.png"))
    assert [p.name for p in pngs] == ["000.png", "001.png", "002.png", "003.png"]
    snippet = (tmp_path / "steppers" / "ant-3d.txt").read_text()
    assert snippet.count("](../generated/steppers/ant-3d/") == 4 and "iteration 5 of" in snippet
    assert (tmp_path / "steppers" / "ant-3d.html").is_file() and len(written) == 7
