"""`ploc bench`: one quick run end to end (no timing assertions), plus its small pieces."""

from __future__ import annotations

import json

import pytest

from ploc.reference.tools.bench.engine import pareto_front
from ploc.reference.tools.bench.report import checks
from ploc.reference.cli.main import main
from ploc.reference.tools.scenes import shared_scene_paths

TEAPOT_SHARED = any(p.stem == "teapot" for p in shared_scene_paths())


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = main(["bench", "--quick", "--out", str(out), "--json"])
    return code, json.loads(buffer.getvalue()), out


@pytest.mark.xdist_group("shared:teapot")
def test_quick_bench_runs_and_checks_every_tree(quick_run):
    code, summary, out = quick_run
    # Every row passes: the reference, every registered execution that runs here, the baselines
    # and Embree; none may error out (the bench would exit 1 and list it in "failures").
    failing = [r for r in summary["results"] if ("valid" in r or "error" in r) and checks(r) != "ok"]
    assert not failing and not summary["failures"], summary["failures"]
    assert code == 0
    doc = json.loads((out / "bench.json").read_text())
    assert doc["format"] == "ploc-bench" and doc["machine"]["cores"] >= 1 and doc["settings"]["repeats"] == 1
    rows = [r for r in doc["results"] if "skipped" not in r]
    families = {r["family"] for r in rows}
    assert {"ploc", "ploc-grow", "ploc-extended", "lbvh", "sweep", "exact", "embree"} <= families
    scenes = {r["scene"] for r in rows}
    # The quick run adds the shared teapot where ../shared/scenes has it (a fresh machine has not).
    assert "builtin:city" in scenes and any(s.endswith("teapot.npy") for s in scenes) == TEAPOT_SHARED
    for r in rows:
        assert "error" not in r, r
        assert r["build_seconds"] > 0 and len(r["build_times"]) == 1
        if "valid" not in r:
            assert r["family"] == "embree" and r["quality"] == "high"
            continue
        assert r["valid"] and r["deterministic"] and checks(r) == "ok", r["key"]
        assert r["embree_agreement"]["agree"] and r["embree_agreement"]["rays"] == r["ray_cost"]["rays"]
        assert r["sah_cost"] > 0 and r["ray_cost"]["node_visits"] >= 1
        assert r["time_to_image"]["high"]["rays"] > r["time_to_image"]["low"]["rays"]
        if r["family"].startswith("ploc"):
            assert 0 <= r["window_error"]["overall"] <= 1
        if r["family"] == "execution":
            assert r["same_tree_as_reference"] is True, r["key"]


def test_quick_bench_writes_plots(quick_run):
    _, summary, out = quick_run
    names = {p.rsplit("/", 1)[-1] for p in summary["plots"]}
    assert {"bench-city.png", "bench-sah-vs-radius.png"} | ({"bench-teapot.png"} if TEAPOT_SHARED else set()) <= names
    from tests.oracles.pictures import distinct_colours, ink, load_rgb

    for name in names:
        assert (out / name).stat().st_size < 200_000
        picture = load_rgb(out / name)  # decodes as a PNG
        # Content: axes, labels and coloured series, not an empty canvas or one flat colour.
        assert ink(picture) > 0.02 and distinct_colours(picture) > 30, f"{name} looks empty"
        colourful = (picture.max(axis=2) - picture.min(axis=2)) > 60  # saturated pixels: the series
        assert colourful.sum() > 200, f"{name}: no coloured series drawn"


def test_table_lists_every_measured_method(quick_run):
    from rich.console import Console

    from ploc.reference.tools.bench.report import tables

    _, summary, _ = quick_run
    console = Console(width=200, record=True)
    machine = json.loads(open(summary["json"]).read())["machine"]
    for table in tables(summary["results"], machine):
        console.print(table)
    text = console.export_text()
    assert "PLOC r=14" in text and "LBVH" in text and "Embree medium" in text and machine["cpu"] in text


def test_pareto_front():
    points = [(1, 10), (2, 5), (3, 7), (4, 4), (5, 4), (0.5, 20)]
    assert pareto_front(points) == [5, 0, 1, 3]


@pytest.mark.parametrize("argv,needle", [(["--repeats", "0"], "repeats"), (["--radii", "1,x"], "radii"),
                                          (["--sah", "3"], "SAH constants"), (["builtin:nope"], "nope")])
def test_bad_options_exit_2(capsys, argv, needle):
    assert main(["bench", *argv, "--quick"]) == 2
    assert needle in capsys.readouterr().err


def test_rerender_from_json(quick_run, tmp_path, capsys):
    """--from-json redraws the tables, plots and Markdown of a run without measuring again."""
    _, summary, _ = quick_run
    md = tmp_path / "tables.md"
    assert main(["bench", "--from-json", summary["json"], "--out", str(tmp_path), "--markdown", str(md)]) == 0
    text = md.read_text()
    assert "| PLOC r=14 | adaptive |" in text and "Embree medium" in text and "builtin:city" in text
    assert (tmp_path / "bench-sah-vs-radius.png").exists()
    assert "builtin:city" in capsys.readouterr().out
