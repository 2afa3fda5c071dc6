"""`compare_traces` sees a change to any element of any array of a trace, and to any meta entry it
compares, and names that array (or meta key) and row as the first divergence.

One small recorded build (adaptive leaves, so the collapse arrays exist, and the input triangles
kept) is the base; hypothesis picks an array, an element and a bit to flip, or a meta entry to
change. Only that one element differs, so the first divergence must be at exactly that place.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ploc.reference import Config, build, load_scene
from ploc.reference.spec.compare import META_NOT_COMPARED, compare_traces
from ploc.reference.spec.trace import Trace

SCENE = "builtin:random:n=24,seed=5"


@pytest.fixture(scope="module")
def base() -> Trace:
    trace = build(load_scene(SCENE), Config(leaves="adaptive"), impl="vectorized", record=True).trace
    assert trace.collapse() is not None and "scene/triangles" in trace.arrays
    return trace


def _names(trace: Trace) -> list[str]:
    return sorted(name for name, a in trace.arrays.items() if a.size)


def test_every_array_of_the_format_is_in_the_base(base):
    """The property below draws from these: every array a trace can hold must be among them."""
    from ploc.reference.spec.bvh import ARRAYS
    from ploc.reference.spec.trace import COLLAPSE_FIELDS, ITERATION_FIELDS

    expected = {"frame/exponent", "morton/frame_lo", "morton/frame_hi", "morton/frame_scale", "morton/codes",
                "sort/order", "nodes/lo", "nodes/hi", "nodes/left", "nodes/right", "iterations/offsets",
                "scene/triangles", *(f"iterations/{f}" for f in ITERATION_FIELDS),
                *(f"collapse/{f}" for f in COLLAPSE_FIELDS), *(f"bvh/{name}" for name, _ in ARRAYS)}
    assert expected <= set(_names(base))


@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_a_flipped_bit_anywhere_is_the_first_divergence(base, data):
    name = data.draw(st.sampled_from(_names(base)), label="array")
    array = base.arrays[name]
    flat = data.draw(st.integers(0, array.size - 1), label="element")
    bit = data.draw(st.integers(0, array.dtype.itemsize * 8 - 1), label="bit")
    changed = array.copy()
    raw = changed.reshape(-1).view(np.uint8)
    raw[flat * array.dtype.itemsize + bit // 8] ^= np.uint8(1 << (bit % 8))
    other = Trace(dict(base.meta), {**base.arrays, name: changed})
    d = compare_traces(base, other)
    row = flat // max(int(np.prod(array.shape[1:])), 1)
    assert d is not None, f"a flip of bit {bit} of {name}[{row}] was not reported"
    assert (d.array, d.element) == (name, row), f"flipped {name}[{row}], reported {d.array}[{d.element}]: {d}"
    assert compare_traces(other, base) is not None


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_a_changed_meta_entry_is_reported(base, data):
    keys = sorted(k for k in base.meta if k not in META_NOT_COMPARED)
    key = data.draw(st.sampled_from(keys), label="key")
    meta = copy.deepcopy(base.meta)
    meta[key] = data.draw(st.one_of(st.integers(), st.text(max_size=5), st.none()).filter(lambda v: v != meta[key]))
    d = compare_traces(base, Trace(meta, base.arrays))
    assert d is not None and d.array == f"meta/{key}", d


def test_identical_traces_compare_identical(base):
    again = Trace(copy.deepcopy(base.meta), {k: v.copy() for k, v in base.arrays.items()})
    assert compare_traces(base, again) is None
