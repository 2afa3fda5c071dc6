"""What the teaching views draw, read back from the artists: the window strip's bracket and arcs,
the Morton code's bits, the dendrogram as it grows, and the collapse on the tree.

Expected values come from the trace arrays and the spec's own functions (morton.interleave,
interleave_axes, insert_size_bits), never from the views' helpers."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from conftest import cached_build  # noqa: E402
from ploc.reference import Config, build, load_scene  # noqa: E402
from ploc.reference.spec import morton  # noqa: E402
from ploc.viz import style  # noqa: E402
from ploc.viz import views as viewlib  # noqa: E402
from ploc.viz.steps import Step  # noqa: E402
from ploc.reference.io import save_trace


def draw(view, trace, step, **options):
    fig = Figure(figsize=(9, 3), dpi=40)
    ax = fig.add_subplot()
    drawn = viewlib.draw(ax, trace, view, step, **options)
    fig.canvas.draw()
    return ax, drawn


def window_band(ax) -> tuple[float, float]:
    """(first slot, slots spanned) of the pale band the strip draws behind cluster i's window."""
    (band,) = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_facecolor() == to_rgba(style.WINDOW)]
    return band.get_x(), band.get_width()


@pytest.fixture(scope="module")
def teaching():
    return cached_build("builtin:teaching", "vectorized", 3, "robust", "adaptive").trace


def test_the_bracket_spans_2r_plus_1_slots_in_the_middle_and_is_clipped_at_both_ends(teaching):
    r = teaching.config.radius
    c = len(teaching.iteration(0)["clusters"])
    for i, first, last in ((c // 2, c // 2 - r, c // 2 + r), (0, 0, r), (1, 0, 1 + r), (c - 1, c - 1 - r, c - 1),
                           (c - 2, c - 2 - r, c - 1)):
        ax, drawn = draw("window", teaching, Step("nearest_neighbours", 0), cluster=i)
        assert drawn["bracket"] == (first, last), i
        assert window_band(ax) == pytest.approx((first, last - first + 1)), f"the band behind slot {i}'s window"
        assert drawn["candidates"] == last - first, "every slot of the bracket but i itself"
        assert bool(drawn["clipped"]) == (i - r < 0 or i + r > c - 1)
    ax, drawn = draw("window", teaching, Step("nearest_neighbours", 0), cluster=c // 2)
    assert window_band(ax)[1] == 2 * r + 1


def test_the_strip_draws_one_slot_per_cluster_and_every_nn_arc(teaching):
    k = 1
    it = teaching.iteration(k)
    nn, ids = it["nn"], it["clusters"]
    ax, drawn = draw("window", teaching, Step("mutual_merges", k))
    slots = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_height() == 1.0]
    assert len(slots) == len(ids) and drawn["shown"] == (0, len(ids))
    labels = sorted((t.get_position()[0], t.get_text()) for t in ax.texts if t.get_position()[1] == 0.5
                    and t.get_text().isdigit())
    assert [text for _, text in labels] == [str(int(v)) for v in ids], "each slot holds its node id, in order"
    pairs = {(int(i), int(nn[i])) for i in np.flatnonzero(it["new_node"] >= 0)}
    assert set(drawn["mutual"]) == {i for i, _ in pairs}
    expected_arcs = {(i, int(nn[i])) for i in range(len(nn)) if not (nn[nn[i]] == i and nn[i] < i)}
    assert set(drawn["arcs"]) == expected_arcs, "one arc per cluster, one per mutual pair"
    assert drawn["distances"].min() == it["distance"][drawn["cluster"]], "the nn is the nearest candidate"


def test_coincident_copies_are_separate_slots():
    """Twelve copies of one triangle: one box in the scene, twelve slots in the strip."""
    trace = cached_build("builtin:copies:n=12", "vectorized", 2, "paper", "1").trace
    ax, drawn = draw("window", trace, Step("nearest_neighbours", 0), cluster=6)
    assert drawn["shown"] == (0, 12) and len(drawn["arcs"]) == 11  # 12 arcs, the pair 0-1 drawn once
    assert set(drawn["distances"].tolist()) == {float(trace.iteration(0)["distance"][0])}, "all distances equal"
    assert drawn["mutual"] == [0], "the paper rule: only the lowest pair is mutual"


def test_a_nearest_neighbour_outside_the_window_is_drawn_and_marked(teaching):
    """A learner's wrong search (a window one slot too wide) records nn(i) = i + r + 1: the strip
    must draw that arc, dashed and labelled, rather than fail (it raised IndexError before)."""
    from dataclasses import replace

    r = teaching.config.radius
    arrays = dict(teaching.arrays)
    nn = arrays["iterations/nn"].copy()
    a = int(arrays["iterations/offsets"][0])
    i = 21
    nn[a + i] = i + r + 1  # iteration 0 begins at offset a; slot i's nn one past its window
    arrays["iterations/nn"] = nn
    wrong = replace(teaching, arrays=arrays)
    ax, drawn = draw("window", wrong, Step("nearest_neighbours", 0), cluster=i)
    assert drawn["nn"] == i + r + 1 and drawn["bracket"] == (i - r, i + r)
    assert drawn["outside"] == [(i, i + r + 1)], "the one arc past the window, and only it"
    assert (i, i + r + 1) in drawn["arcs"]
    assert any(t.get_text() == f"{i} → {i + r + 1}: outside the window" for t in ax.texts)
    assert "OUTSIDE its window" in ax.get_title() or any("OUTSIDE its window" in t.get_text() for t in ax.texts)
    _, right = draw("window", teaching, Step("nearest_neighbours", 0), cluster=i)
    assert right["outside"] == [], "a correct search has every nn inside its window"


def test_a_long_array_shows_a_window_of_slots_around_the_cluster():
    trace = cached_build("builtin:city", "vectorized", 14, "robust", "1").trace
    c = len(trace.iteration(0)["clusters"])
    _, drawn = draw("window", trace, Step("nearest_neighbours", 0), cluster=c - 1)
    assert drawn["shown"] == (c - 48, c) and drawn["bracket"] == (c - 15, c - 1)


@pytest.mark.parametrize("config", [dict(), dict(morton_bits=63), dict(morton_axes="nonflat"),
                                    dict(morton_extended=True), dict(morton_extended=True, morton_bits=63)])
def test_the_codes_view_reads_back_cells_that_re_encode_to_the_code(config):
    trace = build(load_scene("builtin:teaching"), Config(radius=3, **config), impl="vectorized", record=True).trace
    codes = trace.arrays["morton/codes"]
    for p in (0, 17, len(codes) - 1):
        ax, drawn = draw("codes", trace, Step("morton_codes", None), primitive=p)
        cells, k, bits = drawn["cells"], drawn["k"], drawn["bits"]
        if config.get("morton_axes") == "nonflat":  # the teaching scene is flat in z
            assert set(cells) == {0, 1} and k == bits // 2
            again = morton.interleave_axes([cells[0], cells[1]], k)
        else:
            again = morton.interleave(cells[0], cells[1], cells[2], k)
            if config.get("morton_extended"):
                again = morton.insert_size_bits(again, cells[3], bits)
        assert again == int(codes[p]), f"primitive {p}: cells {cells} do not make its code"
        # The code row, most significant bit on the left, is the code's binary digits.
        row = [t for t in ax.texts if t.get_text() in "01" and abs(t.get_position()[1] - 0.45) < 1e-9]
        row.sort(key=lambda t: t.get_position()[0])
        assert "".join(t.get_text() for t in row) == format(int(codes[p]), f"0{bits}b")


def test_the_z_curve_visits_every_cell_at_both_levels(teaching):
    _, drawn = draw("zorder", teaching, Step("morton_codes", None))
    assert drawn["cells"] == {1: 4, 2: 16}


def test_the_dendrogram_grows_with_the_iterations(teaching):
    left = teaching.arrays["nodes/left"]
    made = {}
    for k in range(teaching.iterations):
        new = teaching.iteration(k)["new_node"]
        made.update({int(v): k for v in new[new >= 0]})
    for k in (0, 3, teaching.iterations - 1):
        _, at_search = draw("tree", teaching, Step("nearest_neighbours", k))
        assert sorted(at_search["built"].tolist()) == sorted(v for v, m in made.items() if m < k)
        assert at_search["new"].size == 0
        assert np.array_equal(at_search["roots"], teaching.iteration(k)["clusters"]), "forest roots = the array"
        _, at_merge = draw("tree", teaching, Step("mutual_merges", k))
        new = teaching.iteration(k)["new_node"]
        assert sorted(at_merge["new"].tolist()) == sorted(new[new >= 0].tolist())
    _, whole = draw("tree", teaching, Step("collapse", None))
    assert len(whole["built"]) == int((left >= 0).sum()) == teaching.primitives - 1


def test_dendrogram_layout_never_crosses_and_area_heights_grow_to_the_root(teaching):
    from ploc.viz.tree import dendrogram

    t = dendrogram(teaching)
    n = teaching.primitives
    leaves = np.arange(n - 1, 2 * n - 1)
    assert sorted(t.x[leaves].tolist()) == list(range(n)), "one leaf per column"
    inner = np.flatnonzero(t.left >= 0)
    lo = np.minimum(t.x[t.left[inner]], t.x[t.right[inner]])
    hi = np.maximum(t.x[t.left[inner]], t.x[t.right[inner]])
    assert np.all((lo < t.x[inner]) & (t.x[inner] < hi))
    for mode in ("iteration", "area"):
        y = t.heights(mode)
        assert np.all(y[inner] >= np.maximum(y[t.left[inner]], y[t.right[inner]])), mode
    assert t.heights("area")[0] == 1.0


def test_the_collapse_view_shades_the_collapsed_subtrees_and_writes_both_costs(teaching):
    c = teaching.collapse()
    ax, drawn = draw("collapse", teaching, Step("collapse", None))
    left = teaching.arrays["nodes/left"]
    interior = np.flatnonzero(left >= 0)
    assert sorted(drawn["shaded"].tolist()) == sorted(interior[c["state"][interior] == 2].tolist())
    (band,) = [coll for coll in ax.collections if len(coll.get_paths()) == len(drawn["shaded"])
               and coll.get_facecolor()[0][3] < 0.5]
    assert len(band.get_paths()) == len(drawn["shaded"]), "one shaded box per collapsed subtree"
    texts = {t.get_text() for t in ax.texts}
    root = float(c["area"][0])
    for v in drawn["labelled"][:10]:
        assert f"L {float(c['cost_leaf'][v]) / root:.3g}\nI {float(c['cost_interior'][v]) / root:.3g}" in texts
    assert set(drawn["labelled"].tolist()) == set(interior[c["state"][interior] != 0].tolist())


def test_the_collapse_views_cost_labels_are_legible_and_never_overlap(teaching):
    """At the docs' size (the stepper's figure), every L/I label is at least 7 pt and no two labels'
    boxes overlap once drawn."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "tools"))
    import stepper
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = stepper.figure(("collapse",))
    canvas = FigureCanvasAgg(fig)
    viewlib.render(fig, teaching, Step("collapse", None), ("collapse",))
    canvas.draw()
    renderer = canvas.get_renderer()
    labels = [t for ax in fig.axes for t in ax.texts if t.get_text().startswith("L ")]
    assert len(labels) > 20 and min(t.get_fontsize() for t in labels) >= 7
    boxes = [t.get_bbox_patch().get_window_extent(renderer) for t in labels]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            overlap = max(0, min(a.x1, b.x1) - max(a.x0, b.x0)) * max(0, min(a.y1, b.y1) - max(a.y0, b.y0))
            assert overlap <= 4, (a, b)


def test_ploc_view_draws_the_new_views_from_the_command_line(teaching, tmp_path, capsys):
    from ploc.reference.cli.main import main

    path = save_trace(teaching, tmp_path / "t.trace")
    png = tmp_path / "v.png"
    assert main(["view", str(path), "--step", "nearest_neighbours:2", "--views", "codes,zorder,tree,window",
                 "--primitive", "5", "--heights", "area", "--cluster", "0", "--save", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG" and "nearest-neighbour search" in capsys.readouterr().out
    assert main(["view", str(path), "--views", "codes", "--primitive", "99", "--save", str(png)]) == 2
    assert "primitive 99 is out of range" in capsys.readouterr().err
