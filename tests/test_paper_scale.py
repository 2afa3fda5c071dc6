"""`ploc bench --paper-scale` (reference/tools/bench/paper_scale.py) on a small scene: every method
builds a valid, deterministic tree, every tree traces the same rays, and the time-to-image model
is what its docstring says. No timing is judged (times are only reported)."""

from __future__ import annotations

import json

import pytest

from ploc.reference import load_scene
from ploc.reference.spec.errors import ConfigError, TraceError
from ploc.reference.tools.bench import paper_scale
from tests.conftest import require_execution


@pytest.fixture(scope="module")
def rows():
    for impl in (paper_scale.PLOC, *(impl for _, impl in paper_scale.BASELINES)):
        require_execution(impl)
    scene = load_scene("builtin:room")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(paper_scale, "SAMPLE_WIDTH", 8)  # a smaller sample image: the same code, a second
        return paper_scale.measure_scene(scene, paper_scale.method_list(radii=(1, 14)), repeats=2)


def test_every_tree_is_valid_deterministic_and_traces_the_same_rays(rows):
    assert [r["method"] for r in rows] == ["LBVH", "HLBVH", "ATRBVH", "PLOC r=1", "PLOC r=14"]
    assert all(r["valid"] and r["deterministic"] and len(r["build_times"]) == 2 for r in rows)
    for budget in ("low", "high"):
        counts = {r["sample_image"][budget]["rays"] for r in rows}
        assert len(counts) == 1, f"{budget}: every tree must trace the same rays, got counts {counts}"
    assert rows[0]["sample_image"]["high"]["rays"] > rows[0]["sample_image"]["low"]["rays"]


def test_the_time_to_image_model(rows):
    per_unit = rows[0]["time_to_image"]["seconds_per_ray_cost_unit"]
    work = {b: sum(r["sample_image"][b]["rays"] * r["sample_image"][b]["ray_cost"] for r in rows) for b in ("low", "high")}
    seconds = {b: sum(r["sample_image"][b]["trace_seconds"] for r in rows) for b in ("low", "high")}
    slope = (seconds["high"] - seconds["low"]) / (work["high"] - work["low"])
    fallback = (seconds["low"] + seconds["high"]) / (work["low"] + work["high"])
    assert per_unit > 0 and per_unit == pytest.approx(slope if slope > 0 else fallback)
    pixels = paper_scale.FRAME[0] * paper_scale.FRAME[1]
    for r in rows:
        for budget, spp in (("low", 8), ("high", 128)):
            s, t = r["sample_image"][budget], r["time_to_image"][budget]
            assert t["frame_rays"] == pytest.approx(pixels * spp * s["rays_per_sample"])
            assert t["total_seconds"] == pytest.approx(r["build_seconds"] + t["frame_rays"] * s["ray_cost"] * per_unit)
    # Equal build times would leave the trees ordered by ray cost alone.
    cheapest = min(rows, key=lambda r: r["sample_image"]["high"]["ray_cost"])
    assert cheapest["time_to_image"]["high"]["render_seconds"] == min(r["time_to_image"]["high"]["render_seconds"] for r in rows)


def test_a_written_file_is_read_back_and_remodelled(rows, tmp_path):
    path = paper_scale.write_json(tmp_path / "paper_scale.json", {}, {}, rows, {})
    doc = paper_scale.read_json(path)
    again = paper_scale.remodel(doc["results"])
    assert [r["time_to_image"]["high"]["total_seconds"] for r in again] == pytest.approx(
        [r["time_to_image"]["high"]["total_seconds"] for r in rows])
    (tmp_path / "bad.json").write_text('{"format": "ploc-bench", "version": 1}')
    with pytest.raises(TraceError, match="not a ploc-paper-scale"):
        paper_scale.read_json(tmp_path / "bad.json")


def test_table_json_and_plots(rows, tmp_path):
    table = paper_scale.markdown(rows)
    assert "| LBVH |" in table and "| PLOC r=14 |" in table and table.count("**") == 4  # the best PLOC SAH, once
    path = paper_scale.write_json(tmp_path / "paper_scale.json", {"cpu": "test"}, {"repeats": 2}, rows, {})
    doc = json.loads(path.read_text())
    assert doc["format"] == paper_scale.FORMAT and len(doc["results"]) == len(rows)
    from ploc.reference.tools.bench import machine as machine_info

    machine = machine_info.describe()
    pictures = paper_scale.write_plots(rows, machine, tmp_path)
    assert len(pictures) == 1 and pictures[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert pictures[0].stat().st_size < 300_000


@pytest.mark.parametrize("spec", ["igea", "igea:x", "igea:0"])
def test_bad_scene_specs_are_refused_by_name(spec):
    with pytest.raises(ConfigError, match="SHARED_NAME:TILES|at least 1 tile"):
        paper_scale.parse_scene(spec)
