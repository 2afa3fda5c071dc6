"""The C++ baselines (reference/tools/baselines/native) build the numpy baselines' trees exactly.

LBVH, HLBVH and ATRBVH in C++ are what the paper-scale figures measure (5M and 12M triangles,
where the numpy ones take minutes); they are baselines, so their contract is their numpy twin's
tree digest for digest: the binary tree before collapsing, the collapsed tree, the frame and the
counts each builder reports. A mismatch names the first array and node that differ.

Scenes: the oracles' small scenes made for ties (equal Morton codes, equal distances), flat axes
and the frame's corner cases, built-ins, random boxes drawn by hypothesis, and the shared meshes
where present.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ploc.reference import Config, build, load_scene
from ploc.reference.spec.bvh import ARRAYS
from ploc.reference.spec.errors import ConfigError
from ploc.reference.tools import executions
from ploc.reference.tools.baselines import atrbvh, hlbvh, lbvh
from tests.conftest import require_execution, scene
from tests.oracles import scenes as oracle_scenes

PAIRS = {  # registry name of the C++ builder: its numpy twin
    "lbvh-native": lbvh.build_lbvh,
    "hlbvh-native": hlbvh.build_hlbvh,
    "atrbvh-native": atrbvh.build_atrbvh,
}


def native(name):
    require_execution(name)
    return executions.get(name).load()


def first_difference(a, b) -> str | None:
    """'binary/left[17]: 4 != 5' for the first array entry where two trees differ, else None."""
    for tree in ("binary", "bvh"):
        x, y = getattr(a, tree), getattr(b, tree)
        for name, _ in ARRAYS:
            u, v = getattr(x, name), getattr(y, name)
            if u.shape != v.shape:
                return f"{tree}/{name}: shape {u.shape} != {v.shape}"
            bad = np.flatnonzero(np.any((u != v).reshape(len(u), -1), axis=1)) if len(u) else []
            if len(bad):
                i = int(bad[0])
                return f"{tree}/{name}[{i}]: numpy {u[i].tolist()} != native {v[i].tolist()}"
    return None


def assert_same(expected, actual, label: str) -> None:
    where = first_difference(expected, actual)
    assert where is None, f"{label}: the native tree differs from the numpy one at {where}"
    assert expected.bvh.digest() == actual.bvh.digest() and expected.binary.digest() == actual.binary.digest()
    counts = {k: v for k, v in actual.extra.items() if k != "stage_seconds"}  # the C++ stage timers are its own
    assert (expected.frame_exponent, expected.iterations, expected.extra) == (actual.frame_exponent, actual.iterations, counts), label


BOXES = {
    "random-200": oracle_scenes.random_boxes(1, 200),
    "lattice-300": oracle_scenes.lattice_boxes(2, 300),      # many equal codes and distances
    "flat-150": oracle_scenes.flat_boxes(3, 150),            # a flat axis: quantisation scale 0
    "frame-corners": oracle_scenes.frame_corner_boxes(),     # huge and tiny coordinates
    "subnormal": oracle_scenes.subnormal_boxes(),
    "two": oracle_scenes.random_boxes(4, 2),
    "three": oracle_scenes.random_boxes(5, 3),
}
BUILTINS = ["builtin:city", "builtin:room", "builtin:copies", "builtin:teaching", "builtin:random:n=3000"]


@pytest.mark.parametrize("name", PAIRS)
@pytest.mark.parametrize("leaves", ["1", "adaptive", "4"])
@pytest.mark.parametrize("morton_bits", [30, 63])
@pytest.mark.parametrize("case", [*BOXES, *BUILTINS])
def test_native_builds_the_numpy_tree(name, leaves, morton_bits, case):
    boxes = BOXES[case] if case in BOXES else load_scene(case).boxes
    config = Config(leaves=leaves, morton_bits=morton_bits)
    assert_same(PAIRS[name](boxes, config), native(name)(boxes, config), f"{name} {case} leaves={leaves} bits={morton_bits}")


@pytest.mark.parametrize("name", PAIRS)
@pytest.mark.parametrize("shared", ["bunny", "sponza_dabrovic"])
def test_native_builds_the_numpy_tree_on_shared_meshes(name, shared):
    boxes = scene(f"shared:{shared}").boxes
    config = Config(leaves="adaptive")
    assert_same(PAIRS[name](boxes, config), native(name)(boxes, config), f"{name} {shared}")


@pytest.mark.parametrize("top_bits", [0, 1, 9, 15, 30])
def test_hlbvh_at_every_cut(top_bits):
    """0 bits is LBVH itself, 30 makes every distinct code a cluster (all binned SAH)."""
    boxes = oracle_scenes.random_boxes(7, 500)
    config = Config(leaves="adaptive")
    expected = hlbvh.build_hlbvh(boxes, config, top_bits=top_bits)
    assert_same(expected, native("hlbvh-native")(boxes, config, top_bits=top_bits), f"top_bits={top_bits}")
    if top_bits == 0:
        assert expected.extra["clusters"] == 1
        assert native("hlbvh-native")(boxes, config, top_bits=0).bvh.digest() == lbvh.build_lbvh(boxes, config).bvh.digest()


@pytest.mark.parametrize("treelet_size, passes", [(3, 1), (5, 3), (9, 0), (9, 2), (12, 2)])
def test_atrbvh_at_other_presets(treelet_size, passes):
    boxes = oracle_scenes.random_boxes(8, 400)
    config = Config(leaves="adaptive", c_t=1.0, c_i=1.5)
    expected = atrbvh.build_atrbvh(boxes, config, treelet_size=treelet_size, passes=passes)
    actual = native("atrbvh-native")(boxes, config, treelet_size=treelet_size, passes=passes)
    assert_same(expected, actual, f"t={treelet_size} passes={passes}")
    if passes:
        assert actual.extra["treelets_restructured"] > 0, "a scene where restructuring changes nothing proves little"


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 60), seed=st.integers(0, 2**32 - 1), name=st.sampled_from(sorted(PAIRS)),
       leaves=st.sampled_from(["1", "adaptive", "2"]))
def test_native_builds_the_numpy_tree_on_random_boxes(n, seed, name, leaves):
    rng = np.random.default_rng(seed)
    lo = rng.integers(-6, 6, (n, 3)).astype(np.float32) * np.float32(0.5)  # coarse: equal codes are common
    boxes = np.stack([lo, lo + rng.integers(0, 3, (n, 3)).astype(np.float32)], axis=1)
    config = Config(leaves=leaves)
    assert_same(PAIRS[name](boxes, config), native(name)(boxes, config), f"{name} n={n} seed={seed}")


def test_registered_as_baselines_that_refuse_other_morton_layouts():
    for name in PAIRS:
        e = executions.get(name)
        assert e.kind == "baseline" and name not in executions.names()
        assert e.refusal(Config(morton_extended=True)) is not None
        assert e.refusal(Config(morton_axes="nonflat")) is not None
        assert e.refusal(Config(leaves="adaptive", morton_bits=63, c_t=1.0)) is None


def test_through_the_build_entry_point():
    require_execution("lbvh-native")
    s = load_scene("builtin:room")
    result = build(s, Config(leaves="adaptive"), impl="lbvh-native")
    assert result.digest == build(s, Config(leaves="adaptive"), impl="lbvh").digest
    with pytest.raises(ConfigError, match="morton_extended"):
        build(s, Config(morton_extended=True), impl="lbvh-native")


def test_bad_presets_are_refused_by_name():
    boxes = oracle_scenes.random_boxes(9, 10)
    with pytest.raises(ConfigError, match="top_bits"):
        native("hlbvh-native")(boxes, Config(), top_bits=31)
    with pytest.raises(ConfigError, match="treelet_size"):
        native("atrbvh-native")(boxes, Config(), treelet_size=2)
    with pytest.raises(ConfigError, match="morton_axes"):
        native("lbvh-native")(boxes, Config(morton_axes="nonflat"))
