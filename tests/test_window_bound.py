"""The window search's bound (reference/cli/programs/window_bound.py): the native tile it times is
the build's own, on the build's own first iteration, so its neighbours are the reference's; its
arithmetic (the fit, the pairs, the budget, the verdict) is checked against hand computations."""

from __future__ import annotations

import platform

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference.cli.programs import window_bound
from tests.conftest import cached_build, require_execution, scene

pytestmark = pytest.mark.xdist_group("native")


@pytest.fixture(scope="module")
def native():
    require_execution("native")
    from ploc.gpu.cuda import native as module

    return module


CASES = [("builtin:city", 14, "robust"), ("builtin:random", 5, "paper"), ("shared:teapot", 25, "robust"),
         ("builtin:copies", 3, "paper")]


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-r{c[1]}-{c[2]}")
def test_timed_tile_finds_the_first_iterations_neighbours(native, case):
    """Over all clusters the timed tile's nn is the reference's first iteration; over a prefix of
    k clusters, every cluster whose r neighbours on both sides lie in the prefix keeps its nn."""
    spec, radius, ties = case
    expected = cached_build(spec, "vectorized", radius, ties, "1").trace.iteration(0)["nn"]
    module = native.native_module()
    boxes = scene(spec).boxes
    config = native.cxx_config(module, Config(radius=radius, ties=ties))
    n = len(boxes)
    out = module.window_bench(boxes, config, n, 1)
    assert out["radius"] == min(radius, n - 1)
    np.testing.assert_array_equal(out["nn"], expected)
    k = n // 2
    prefix = module.window_bench(boxes, config, k, 2, native.cxx_policy(module, search_tile=7))
    r = min(radius, k - 1)
    np.testing.assert_array_equal(prefix["nn"][: k - r], expected[: k - r])
    assert len(prefix["milliseconds"]) == 2 and min(prefix["milliseconds"]) >= 0


def test_timed_tile_refuses_what_it_cannot_time(native):
    module = native.native_module()
    boxes = scene("builtin:random").boxes
    config = native.cxx_config(module, Config())
    for clusters in (1, len(boxes) + 1):
        with pytest.raises(ValueError, match=rf"clusters must be in \[2, {len(boxes)}\], got {clusters}"):
            module.window_bench(boxes, config, clusters, 1)
    with pytest.raises(ValueError, match="repeats must be at least 1"):
        module.window_bench(boxes, config, 10, 0)


@pytest.mark.skipif(platform.machine() != "x86_64", reason="the clock chain is x86-64 assembly")
def test_vector_pipes_measure_a_clock_and_rates(native):
    """Rates are instructions a cycle of that clock: between a quarter (a core shared with other
    work slows the chains and the clock alike) and 16 where the build has AVX2 (its tile is avx2
    or avx512), exactly 0 where it has not (the portable -DPLOC_MARCH= build)."""
    module = native.native_module()
    pipes = module.vector_pipes()
    assert 0.3 < pipes["clock_ghz"] < 8
    rates = [pipes[k] for k in ("max_per_cycle", "add_per_cycle", "mul_per_cycle", "max_add_per_cycle",
                                "max_mul_per_cycle")]
    tile = module.window_bench(scene("builtin:random").boxes, native.cxx_config(module, Config()), 100, 1)["tile"]
    if tile == "portable":
        assert rates == [0.0] * 5, pipes
    else:
        assert all(0.25 < rate < 16 for rate in rates), pipes


def test_fit_recovers_a_line():
    a, b = window_bound.fit_line([4, 8, 14, 28], [60 + 5.5 * r for r in (4, 8, 14, 28)])
    assert a == pytest.approx(60) and b == pytest.approx(5.5)


def test_pairs_per_cluster_counts_the_window_and_the_tiles_overlap():
    # 1000 clusters at r = 14: 14 pairs each, and 14/1024 more for the tiles' overlap; 10 clusters:
    # min(14, 9) = 9 pairs each, 9/1024 more.
    pairs = window_bound.pairs_per_cluster([1000, 10], 14, 1024)
    by_hand = (1000 * 14 * (1 + 14 / 1024) + 10 * 9 * (1 + 9 / 1024)) / 1010
    assert pairs == pytest.approx(by_hand)


def test_budget_is_the_floor_in_cycles():
    # 36 bytes a cluster at 36 GB/s is 1 ns; 1.5x of it at 2 GHz on 2 cores is 1.5 · 2 · 2 = 6 cycles.
    assert window_bound.budget_cycles([1000, 500], 36.0, 2.0, 2) == pytest.approx(6.0)


@pytest.mark.parametrize("budget,arithmetic,measured,says", [
    (13.0, 9.8, 12.0, "fits the budget"),
    (9.0, 9.8, 30.0, "arithmetic alone exceeds the budget"),
    (13.0, 9.8, 34.5, "would have to fit in the remaining 3.2"),
    (13.0, None, 20.0, "exceeds the budget by 7.0 cycles"),
])
def test_verdict_names_what_limits(budget, arithmetic, measured, says):
    assert says in window_bound.verdict(budget, arithmetic, measured)


def test_program_writes_its_report(native, tmp_path, monkeypatch, capsys):
    """The whole program on a builtin scene: the table printed, the JSON and its markdown written
    (by rename, no temporary left), every cycle count positive."""
    import json
    import sys

    out = tmp_path / "bound.json"
    monkeypatch.setattr(sys, "argv", ["window_bound", "--scene", "builtin:random:n=30000", "--radii", "2", "6",
                                      "--window", "4096", "--repeats", "3", "--json", str(out)])
    window_bound.main()
    printed = capsys.readouterr().out
    assert "budget: the search at 1.5x its bandwidth floor" in printed
    report = json.loads(out.read_text())
    assert report["primitives"] == 30000 and report["window"] == 4096
    assert set(report["radii"]) == {"2", "6"}
    cycles = report["cycles_per_cluster"]
    assert cycles["budget_at_1.5x"] > 0 and cycles["tile_measured"] > 0
    assert (cycles["arithmetic_alone"] is not None) == (report["tile"] == "avx2")
    assert cycles["arithmetic_alone"] is None or cycles["arithmetic_alone"] > 0
    assert out.with_suffix(".md").read_text().startswith("**builtin:random:n=30000**")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bound.json", "bound.md"]


def test_program_refuses_a_single_radius(tmp_path, monkeypatch):
    import sys

    monkeypatch.setattr(sys, "argv", ["window_bound", "--radii", "14", "--json", str(tmp_path / "x.json")])
    with pytest.raises(SystemExit) as exit_:
        window_bound.main()
    assert exit_.value.code == 2
