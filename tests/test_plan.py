"""The build plan (reference/tools/plan.py): every skip leaves the tree as the full pipeline builds it,
every `auto` choice is made for the reason it gives, and flat axes leave the codes alone where no
axis is flat. Executions are also called directly (no plan) to compare with what the plan runs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.tools import executions
from ploc.reference.spec import morton
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.cli.main import main
from ploc.reference.spec.errors import ConfigError
from ploc.reference.tools.plan import CROWDED_FRACTION, SEQUENTIAL_BELOW, make_plan
from ploc.reference.tools.stress.cases import get_case
from ploc.reference.tools.stress.plan_bench import _outlier_scene
from tests.conftest import execution_params, require_execution, scene


def direct(impl, boxes, config):
    """The execution itself on `config`, with no plan in between."""
    return executions.get(impl).load()(boxes, config, None, None).bvh.digest()


def random_boxes(n, seed=0):
    rng = np.random.default_rng(seed)
    c = rng.random((n, 3), dtype=np.float32)
    return np.stack([c - np.float32(0.01), c + np.float32(0.01)], axis=1)


# Skips: the tree is the one the full pipeline builds.

@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("n", [1, 2])
def test_collapse_skipped_for_n_up_to_2_is_the_identity(impl, n):
    require_execution(impl)
    boxes = random_boxes(n)
    for leaves in ("adaptive", "4"):
        config = Config(leaves=leaves)
        result = build(boxes, config, impl=impl)
        assert not result.plan.collapse and "collapse skipped" in result.plan.explain()
        assert result.digest == direct(impl, boxes, config)


@pytest.mark.parametrize("impl", execution_params())
def test_adaptive_collapse_skipped_when_every_area_is_zero(impl):
    require_execution(impl)
    boxes = primitive_boxes(get_case("points_on_a_line").primitives())
    config = Config(leaves="adaptive")
    result = build(boxes, config, impl=impl)
    assert not result.plan.collapse and result.plan.measurements["root_area_in_frame"] == 0.0
    assert result.digest == direct(impl, boxes, config)
    # A fixed leaf size still collapses there (n <= k does not look at areas).
    assert build(boxes, Config(leaves="4"), impl=impl).plan.collapse


def test_collapse_runs_when_it_can_change_the_tree():
    result = build(scene("builtin:city"), Config(leaves="adaptive"), impl="vectorized")
    assert result.plan.collapse and result.bvh.leaf_count < len(scene("builtin:city"))


@pytest.mark.parametrize("impl", execution_params())
def test_radius_clamp_is_the_wide_window(impl):
    require_execution(impl)
    boxes = random_boxes(40, 3)
    result = build(boxes, Config(radius=5000), impl=impl)
    assert result.plan.radius == 39 and result.plan.run_config.radius == 39
    assert result.digest == direct(impl, boxes, Config(radius=5000))
    assert result.config.radius == 5000  # the trace and the report keep the user's radius


# The execution chosen by `auto`.

def _native_here() -> bool:
    return "native" in executions.REGISTRY and executions.get("native").unavailable() is None


def test_auto_takes_the_trivial_path_and_small_scenes_to_the_fastest_cpu_execution():
    for n in (1, 2):
        plan = make_plan(random_boxes(n), Config())
        assert plan.impl == ("native" if _native_here() else "sequential") and "trivial path" in plan.explain()
    if not _native_here():
        assert make_plan(random_boxes(SEQUENTIAL_BELOW - 1), Config()).impl == "sequential"
        assert make_plan(random_boxes(SEQUENTIAL_BELOW), Config()).impl == "vectorized"


def test_auto_falls_back_when_the_fastest_refuses_the_config(monkeypatch):
    """An execution that declares it does not implement an option (Execution.supports) is passed over
    by auto for a config that sets it, and says why; at the default it is still chosen."""
    if not _native_here():
        pytest.skip("the native execution is not available here")
    import dataclasses

    from ploc.reference.tools import executions

    native = executions.REGISTRY["native"]
    narrower = dataclasses.replace(native, supports=tuple(f for f in executions.CONFIG_FIELDS if f != "ties"))
    monkeypatch.setitem(executions.REGISTRY, "native", narrower)
    chosen = make_plan(random_boxes(500), Config(ties="paper"))
    assert chosen.impl == "vectorized" and "native refuses this config" in chosen.explain()
    assert "ties='paper'" in chosen.explain()
    assert make_plan(random_boxes(500), Config()).impl == "native"


def test_auto_prefers_native_where_it_runs():
    if not _native_here():
        pytest.skip("the native execution is not available here")
    assert make_plan(random_boxes(5000), Config()).impl == "native"


def test_user_choice_is_kept_and_checked():
    assert make_plan(random_boxes(5), Config(), "vectorized").impl == "vectorized"
    with pytest.raises(ConfigError, match="unknown execution"):
        make_plan(random_boxes(5), Config(), "warp-drive")
    with pytest.raises(ConfigError, match="chosen by the plan"):
        make_plan(random_boxes(5), Config(), "vectorized", auto=("radius",))


# Morton bits by crowding.

def test_auto_bits_pick_63_where_30_bit_cells_are_crowded():
    bunny = scene("shared:bunny").primitives
    result = build(_outlier_scene(bunny), Config(), impl="vectorized", auto=("morton_bits",))
    assert result.config.morton_bits == 63 and result.plan.measurements["crowded_fraction"] > 0.9
    assert "63-bit Morton codes" in result.plan.explain()
    explicit = build(_outlier_scene(bunny), Config(morton_bits=63), impl="vectorized")
    assert result.digest == explicit.digest


def test_auto_bits_keep_30_on_an_ordinary_scene_and_skip_the_probe_when_windows_see_all():
    result = build(scene("builtin:nut"), Config(), impl="vectorized", auto=("morton_bits",))
    assert result.config.morton_bits == 30 and result.plan.measurements["crowded_fraction"] <= CROWDED_FRACTION
    small = make_plan(random_boxes(10), Config(), "vectorized", auto=("morton_bits",))
    assert small.config.morton_bits == 30 and "crowded_fraction" not in small.measurements


def test_crowding_counts_distinct_primitives_only():
    copies = make_plan(primitive_boxes(load_scene("builtin:copies:n=500").primitives), Config(), "vectorized",
                       ("morton_bits",))
    assert copies.measurements["crowded_fraction"] == 0.0, "identical copies cannot be told apart by any code"
    collide = primitive_boxes(get_case("morton_collisions_30").primitives())
    assert make_plan(collide, Config(), "vectorized", ("morton_bits",)).measurements["crowded_fraction"] > 0.9


# Flat axes left out of the codes.

def test_auto_axes_leave_the_flat_axis_out():
    plan = make_plan(primitive_boxes(scene("builtin:teaching").primitives), Config(), "vectorized", ("morton_axes",))
    assert plan.config.morton_axes == "nonflat" and plan.measurements["flat_axes"] == ["z"]
    assert "flat axis z left out of the codes" in plan.explain()
    solid = make_plan(primitive_boxes(scene("builtin:nut").primitives), Config(), "vectorized", ("morton_axes",))
    assert solid.config.morton_axes == "all" and solid.measurements["flat_axes"] == []
    extended = make_plan(primitive_boxes(scene("builtin:teaching").primitives), Config(morton_extended=True),
                         "vectorized", ("morton_axes",))
    assert extended.config.morton_axes == "all"


@pytest.mark.parametrize("spec", ["builtin:nut", "builtin:random", "builtin:room"])
def test_nonflat_is_the_default_code_when_no_axis_is_flat(spec):
    for impl in ("sequential", "vectorized"):
        a = build(scene(spec), Config(morton_axes="all"), impl=impl, record=True)
        b = build(scene(spec), Config(morton_axes="nonflat"), impl=impl, record=True)
        assert np.array_equal(a.trace.arrays["morton/codes"], b.trace.arrays["morton/codes"]) and a.digest == b.digest


def test_nonflat_codes_are_finer_on_a_flat_scene():
    boxes = primitive_boxes(get_case("centroids_in_a_plane").primitives())
    codes = {axes: build(boxes, Config(morton_axes=axes), impl="vectorized", record=True).trace.arrays["morton/codes"]
             for axes in ("all", "nonflat")}
    assert len(np.unique(codes["nonflat"])) >= len(np.unique(codes["all"]))
    assert not np.array_equal(codes["all"], codes["nonflat"])


def test_nonflat_does_not_combine_with_extended_codes():
    with pytest.raises(ConfigError, match="does not combine"):
        Config(morton_axes="nonflat", morton_extended=True)


@pytest.mark.parametrize("bits", [30, 63])
@pytest.mark.parametrize("active", [1, 2, 3])
def test_interleave_axes_sequential_equals_vectorized(bits, active):
    rng = np.random.default_rng(bits + active)
    k = bits // active
    q = rng.integers(0, 2**k, (300, active), dtype=np.uint64) if k < 63 else \
        (rng.integers(0, 2**62, (300, active), dtype=np.uint64) * np.uint64(2) + rng.integers(0, 2, (300, active), dtype=np.uint64))
    q[:3] = np.uint64((1 << k) - 1)  # the largest cell
    expected = [morton.interleave_axes([int(v) for v in row], k) for row in q]
    if active == 3:
        assert expected == [morton.interleave(*map(int, row), k) for row in q]
        return
    if active == 1:
        got = q[:, 0]
    else:
        got = (morton.spread_bits_2(q[:, 0]) << np.uint64(1)) | morton.spread_bits_2(q[:, 1])
    assert [int(v) for v in got] == expected


def test_cells_past_2_to_the_24_are_clamped_on_integers():
    """With one spreading axis a cell has 30 or 63 bits: the clamp to 2^k - 1 must be exact."""
    boxes = primitive_boxes(get_case("centroids_on_an_axis").primitives())
    for bits in (30, 63):
        config = Config(morton_bits=bits, morton_axes="nonflat")
        runs = [build(boxes, config, impl=impl, record=True) for impl in ("sequential", "vectorized")]
        codes = [r.trace.arrays["morton/codes"] for r in runs]
        assert np.array_equal(codes[0], codes[1]) and int(codes[0].max()) <= (1 << bits) - 1
        assert int(codes[0].max()) >= (1 << (bits - 1)), "one axis holds every bit of the code"


# The command line.

def test_explain_and_json_show_the_plan(capsys):
    assert main(["build", "builtin:teaching", "--morton", "auto", "--morton-axes", "auto", "--explain", "--no-metrics"]) == 0
    out = capsys.readouterr().out
    assert "30-bit Morton codes: auto" in out and "flat axis z left out of the codes" in out
    assert main(["build", "builtin:teaching", "--morton-axes", "auto", "--leaves", "adaptive", "--json", "--no-metrics"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["morton_axes"] == "nonflat" and report["plan"]["config"]["morton_axes"] == "nonflat"
    assert report["plan"]["measurements"]["flat_axes"] == ["z"] and report["plan"]["collapse"]
