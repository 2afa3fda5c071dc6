"""The matplotlib views: every view renders headless at steps of real traces, and what it drew
matches the trace (boxes = clusters at the step, red pairs = the mutual pairs, the search view's
nearest neighbour and distance = the trace's, the compaction's prefix sums = next_position ...).

The expected values are computed here from the trace arrays by the rules of docs/trace-format.md
(e.g. a mutual pair's lower slot is the one with new_node >= 0), not by the views' own helpers.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from conftest import cached_build  # noqa: E402
from ploc.reference.spec.errors import TraceError  # noqa: E402
from ploc.viz import views as viewlib
from ploc.reference.spec.steps import TRACE_STEPS  # noqa: E402
from ploc.viz.steps import Step, describe, parse, steps  # noqa: E402
from ploc.viz.tracedata import data  # noqa: E402

SCENES = ["builtin:teaching", "builtin:city", "builtin:copies:n=64", "shared:teapot"]


def trace_of(spec: str, leaves: str = "adaptive"):
    return cached_build(spec, "vectorized", 14, "robust", leaves).trace


def some_steps(trace) -> list[Step]:
    k = trace.iterations
    return [Step("morton_codes", None), Step("sort", None), Step("nearest_neighbours", 0), Step("mutual_merges", k // 2),
            Step("compaction", k // 3), Step("compaction", k - 1), Step("collapse", None)]


def clusters_at(trace, step: Step) -> int:
    counts = trace.cluster_counts()
    if step.name in ("morton_codes", "sort"):
        return trace.primitives
    if step.name == "collapse":
        return int((trace.arrays["bvh/left"] < 0).sum())
    if step.name == "compaction":
        return int(counts[step.iteration + 1]) if step.iteration + 1 < len(counts) else 1
    return int(counts[step.iteration])


def mutual_lower_slots(trace, k: int) -> np.ndarray:
    return np.flatnonzero(trace.iteration(k)["new_node"] >= 0)


def draw(view, trace, step, **options):
    fig = Figure(figsize=(5, 4.5), dpi=50)
    ax = fig.add_subplot()
    drawn = viewlib.draw(ax, trace, view, step, **options)
    fig.canvas.draw()  # rendering, not only building artists, must work
    return ax, drawn


def polys(ax) -> list[int]:
    return [len(c.get_paths()) for c in ax.collections if isinstance(c, PolyCollection)]


# --- the step model ------------------------------------------------------------------------------


@pytest.mark.parametrize("leaves", ["1", "adaptive"])
def test_steps_follow_the_trace(leaves):
    trace = trace_of("builtin:teaching", leaves)
    all_steps = steps(trace)
    k = trace.iterations
    assert len(all_steps) == 2 + 3 * k + (leaves != "1")
    assert all_steps[:5] == [("morton_codes", None), ("sort", None), ("nearest_neighbours", 0), ("mutual_merges", 0), ("compaction", 0)]
    assert all_steps[-1] == (("collapse", None) if leaves != "1" else ("compaction", k - 1))
    assert parse("merge:3") == Step("mutual_merges", 3) and parse("7") == Step("nearest_neighbours", 7)
    assert parse("collapse") == Step("collapse", None)
    assert parse("nearest_neighbours:3") == Step("nearest_neighbours", 3) == parse("search:3")
    assert parse("morton") == parse("morton_codes") == Step("morton_codes", None)
    assert [s.name for s in all_steps[:5]] == list(TRACE_STEPS[:5]), "the vocabulary's names, not respelled"
    for bad in ("merge", "mutual_merges", "sort:2", "bogus:1"):
        with pytest.raises(TraceError):
            parse(bad)
    merge = describe(trace, Step("mutual_merges", 0))
    assert f"{len(mutual_lower_slots(trace, 0))} mutual pairs" in merge


def test_primitive_labels_match_a_walk_down_the_tree():
    """Oracle: for every cluster, the primitives found by walking its subtree carry its slot."""
    trace = trace_of("builtin:city")
    n, order = trace.primitives, trace.arrays["sort/order"]
    left, right = trace.arrays["nodes/left"], trace.arrays["nodes/right"]
    for k in (0, 3, trace.iterations - 1):
        labels = data(trace).primitive_labels(k)
        for slot, node in enumerate(trace.iteration(k)["clusters"][:60]):
            stack, prims = [int(node)], []
            while stack:
                v = stack.pop()
                if left[v] < 0:
                    prims.append(order[v - (n - 1)])
                else:
                    stack += [int(left[v]), int(right[v])]
            assert sorted(np.flatnonzero(labels == slot)) == sorted(prims)


# --- every view at every kind of step ------------------------------------------------------------------


@pytest.mark.parametrize("spec", SCENES)
def test_every_view_renders_and_holds_what_it_should(spec):
    trace = trace_of(spec)
    for step in some_steps(trace):
        ax, scene = draw("scene", trace, step)
        assert scene["boxes"] == clusters_at(trace, step), step
        assert scene["boxes"] in polys(ax), "one polygon per cluster box"

        ax, curve = draw("curve", trace, step)
        if step.name == "sort":
            assert np.array_equal(curve["order"], trace.arrays["sort/order"])
        if curve["points"] > 1:
            segments = [len(c.get_segments()) for c in ax.collections if isinstance(c, LineCollection)]
            assert curve["points"] - 1 in segments

        k = {"morton_codes": 0, "sort": 0, "collapse": trace.iterations - 1}.get(step.name, step.iteration)
        it = trace.iteration(k)
        _, near = draw("arrows", trace, step)
        expected = {(int(i), int(it["nn"][i])) for i in mutual_lower_slots(trace, k)}
        assert near["mutual_total"] == len(expected)
        assert {tuple(p) for p in near["pairs"].tolist()} == expected, "red pairs = the trace's mutual pairs"

        _, search = draw("candidates", trace, step)
        i = search["cluster"]
        assert search["nn"] == it["nn"][i] and search["distance"] == it["distance"][i]
        at_nn = search["distances"][search["slots"] == search["nn"]]
        assert at_nn.tobytes() == it["distance"][i:i + 1].tobytes(), "the drawn distance is the trace's, bit for bit"
        assert search["distances"].min() == it["distance"][i], "no candidate is nearer than the nearest neighbour"
        r = trace.config.radius
        assert search["candidates"] == min(len(it["nn"]), i + r + 1) - max(0, i - r) - 1

        _, merges = draw("merges", trace, step)
        lower = mutual_lower_slots(trace, k)
        new = it["new_node"][lower]
        assert merges["merges"] == len(lower) and np.array_equal(merges["new_nodes"], new)
        children = np.stack([trace.arrays["nodes/left"][new], trace.arrays["nodes/right"][new]], 1)
        assert np.array_equal(children, np.stack([it["clusters"][lower], it["clusters"][it["nn"][lower]]], 1))

        _, comp = draw("compaction", trace, step)
        assert comp["after"] == clusters_at(trace, Step("compaction", k))
        assert np.array_equal(comp["prefix"][comp["keep"]], comp["next_positions"])
        if k + 1 < trace.iterations:
            assert np.array_equal(trace.iteration(k + 1)["clusters"][comp["next_positions"]], comp["next_ids"])
        assert comp["arrows"] == comp["keep"].sum()

        bvh = trace.bvh()
        for view in ("collapse", "costs"):
            _, collapse = draw(view, trace, step)
            assert collapse["leaves"] == bvh.leaf_count and collapse["leaves"] + collapse["interior"] == bvh.node_count


def test_a_trace_without_collapse_says_so():
    trace = trace_of("builtin:teaching", "1")
    for view in ("collapse", "costs"):
        ax, drawn = draw(view, trace, Step("compaction", 0))
        assert drawn["leaves"] == 0 and any("no collapse" in t.get_text() for t in ax.texts)


def test_a_single_primitive_draws_messages_not_errors():
    trace = trace_of("builtin:copies:n=1")
    assert trace.iterations == 0
    for step in steps(trace):
        for view in viewlib.VIEWS:
            draw(view, trace, step)


def test_large_traces_are_thinned():
    trace = trace_of("shared:teapot")
    _, near = draw("arrows", trace, Step("nearest_neighbours", 0), max_arrows=500)
    assert near["subsampled"] and near["arrows"] <= 500 and near["mutual_pairs"] <= 500
    assert near["mutual_total"] == len(mutual_lower_slots(trace, 0))


def test_search_around_a_chosen_cluster_and_bad_slot():
    trace = trace_of("builtin:teaching")
    _, drawn = draw("candidates", trace, Step("nearest_neighbours", 0), cluster=0)
    assert drawn["cluster"] == 0 and list(drawn["slots"]) == list(range(1, 15))
    with pytest.raises(TraceError, match="out of range"):
        draw("window", trace, Step("nearest_neighbours", 0), cluster=999)
    with pytest.raises(TraceError, match="unknown view"):
        viewlib.parse_views("scene,nope")


def test_save_step_writes_a_png(tmp_path):
    trace = trace_of("builtin:city")
    drawn = viewlib.save_step(trace, Step("mutual_merges", 1), tmp_path / "m.png", ("scene", "step"), dpi=40)
    assert (tmp_path / "m.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [d["view"] for d in drawn] == ["scene", "merges"]
    assert viewlib.parse_views("scene,search,neighbours,morton") == ("scene", "candidates", "arrows", "codes"), \
        "the old view names still work"
