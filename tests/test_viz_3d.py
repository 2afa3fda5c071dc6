"""pyvista offscreen renders (EGL, no display) and the rerun export."""

from __future__ import annotations

import json
import sys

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
