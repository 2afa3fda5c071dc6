"""Two PLOC options beyond the paper (a growing radius; extended Morton codes, Vinkler et al. 2017), in both reference executions.

- radius_schedule="grow": radius 1 for the first GROW_WARMUP iterations, then one more per
  iteration up to `radius` (Config.radius_at);
- morton_extended=True: extended Morton codes (Vinkler et al. 2017; morton.py).
The sequential specification and the vectorized twin must give the same run bit for bit (whole
trace compared), the defaults must leave every tree as it was, and the trace must record them.
"""

from __future__ import annotations

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference import build
from ploc.reference.spec import morton
from ploc.reference.spec.config import GROW_WARMUP
from tests.conftest import scene
from tests.helpers import assert_same_run, assert_valid

SCENES = ["builtin:teaching", "builtin:city", "builtin:copies", "builtin:ant", "builtin:nut", "builtin:random"]
VARIANTS = [dict(radius_schedule="grow"), dict(morton_extended=True),
            dict(morton_extended=True, morton_bits=63), dict(radius_schedule="grow", morton_extended=True)]


@pytest.mark.parametrize("radius,leaves", [(1, "1"), (4, "adaptive"), (25, "4")])
@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: ",".join(f"{k}={x}" for k, x in v.items()))
@pytest.mark.parametrize("ties", ["robust", "paper"])
@pytest.mark.parametrize("spec", SCENES)
def test_sequential_equals_vectorized(spec, ties, variant, radius, leaves):
    config = Config(radius=radius, ties=ties, leaves=leaves, **variant)
    expected = build(scene(spec), config, impl="sequential", record=True)
    actual = build(scene(spec), config, impl="vectorized", record=True)
    label = f"{spec} {variant} r={radius} ties={ties} leaves={leaves}"
    assert_same_run(expected, actual, label)
    assert_valid(actual, scene(spec), label)
    for key, value in variant.items():
        assert actual.trace.meta["config"][key] == value, "the trace records the option"


@pytest.mark.xdist_group("shared:teapot")
def test_sequential_equals_vectorized_on_a_real_mesh():
    config = Config(radius=8, radius_schedule="grow", morton_extended=True, leaves="adaptive")
    mesh = scene("shared:teapot")
    assert_same_run(build(mesh, config, impl="sequential", record=True),
                    build(mesh, config, impl="vectorized", record=True), "teapot grow+extended")


def test_defaults_leave_the_tree_unchanged():
    plain = build(scene("builtin:city"), Config(), impl="vectorized")
    explicit = build(scene("builtin:city"), Config(radius_schedule="fixed", morton_extended=False), impl="vectorized")
    assert plain.digest == explicit.digest
    # and each option does change something on a scene where it can
    assert build(scene("builtin:city"), Config(radius_schedule="grow"), impl="vectorized").digest != plain.digest
    assert build(scene("builtin:city"), Config(morton_extended=True), impl="vectorized").digest != plain.digest


def test_radius_schedule():
    grow = Config(radius=5, radius_schedule="grow")
    assert [grow.radius_at(k) for k in range(10)] == [1] * GROW_WARMUP + [2, 3, 4, 5, 5, 5, 5][: 10 - GROW_WARMUP]
    assert [Config(radius=5).radius_at(k) for k in range(4)] == [5, 5, 5, 5]


def test_grow_schedule_searches_narrow_windows_first():
    """Under "grow", no cluster of the first iterations chooses a neighbour beyond radius 1."""
    trace = build(scene("builtin:room"), Config(radius=14, radius_schedule="grow"), impl="vectorized", record=True).trace
    for k in range(trace.iterations):
        it = trace.iteration(k)
        reach = np.abs(it["nn"].astype(np.int64) - np.arange(len(it["nn"]))).max()
        assert reach <= Config(radius=14, radius_schedule="grow").radius_at(k)


def test_bad_values_are_refused():
    from ploc.reference import ConfigError

    with pytest.raises(ConfigError, match="radius_schedule"):
        Config(radius_schedule="shrink")
    with pytest.raises(ConfigError, match="morton_extended"):
        Config(morton_extended="yes")


def test_extended_code_layout():
    """One size bit after every 6 spatial bits from the top; the width stays morton_bits."""
    k = morton.bits_per_axis(30, True)
    assert k == 9 and morton.bits_per_axis(63, True) == 19
    spatial = (1 << (3 * k)) - 1                     # all 27 spatial bits set
    code = morton.insert_size_bits(spatial, 0, 30)
    assert code < 1 << 30 and bin(code).count("1") == 27
    size_only = morton.insert_size_bits(0, 0b111, 30)
    assert size_only == (1 << 9) | (1 << 16) | (1 << 23)  # bits 9, 16, 23: below each 6-bit group
    top = morton.insert_size_bits(0, 0b100, 30)
    assert top == 1 << 23, "the size's highest bit sits right below the top two octree levels"
    codes = np.array([spatial, 0, 12345678], np.uint64)
    cells = np.array([0, 7, 5], np.uint64)
    assert morton.insert_size_bits_array(codes, cells, 30).tolist() == \
        [morton.insert_size_bits(int(c), int(s), 30) for c, s in zip(codes, cells)]


def test_extended_codes_sort_large_boxes_apart():
    """Two boxes with the same centroid but very different sizes get different codes."""
    boxes = np.array([[[-1, -1, -1], [1, 1, 1]], [[-0.01, -0.01, -0.01], [0.01, 0.01, 0.01]],
                      [[0.5, 0.5, 0.5], [0.6, 0.6, 0.6]]], np.float32)
    plain = build(boxes, Config(radius=1), impl="vectorized", record=True).trace.arrays["morton/codes"]
    extended = build(boxes, Config(radius=1, morton_extended=True), impl="vectorized", record=True).trace.arrays["morton/codes"]
    assert plain[0] == plain[1] and extended[0] != extended[1]
