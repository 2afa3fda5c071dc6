"""Whole-trace equivalence: every execution records the sequential specification's run, every
array bit for bit (not only the digest, which leaves out the frame, the codes and the iterations).

The scenes are small and chosen for what a digest cannot see: the normalised frame's corner cases
(a centroid bound that is -0.0 on one side and +0.0 on another, subnormals, +-3.4e38), ties, flat
axes, and every Config option. tests/oracles/whole_trace.py compares all arrays either trace
holds and names the first divergence; the last tests show it does, and that dropping the -0.0
canonicalisation of the frame (ploc.reference.spec.morton.make_frame) is caught by it.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from ploc.reference import Config, load_scene
from ploc.reference.spec import morton
from ploc.reference.spec.trace import TraceRecorder
from ploc.reference.tools import executions
from ploc.reference.tools.scenes import check_primitives
from tests.conftest import execution_params, require_execution
from tests.oracles import scenes
from tests.oracles.whole_trace import first_divergence

SCENES = {
    "frame-corners": scenes.frame_corner_boxes,
    "subnormal": scenes.subnormal_boxes,
    "teaching": lambda: load_scene("builtin:teaching").boxes,
    "copies": lambda: load_scene("builtin:copies:n=33").boxes,
    "lattice": lambda: scenes.lattice_boxes(4, 40),
    "flat": lambda: scenes.flat_boxes(5, 30),
}
CASES = [
    ("frame-corners", Config(radius=2, leaves="adaptive")),
    ("frame-corners", Config(radius=1, ties="paper", morton_bits=63, leaves="3")),
    ("frame-corners", Config(radius=3, morton_extended=True, leaves="adaptive")),
    ("frame-corners", Config(radius=2, morton_axes="nonflat", radius_schedule="grow", leaves="2")),
    ("subnormal", Config(radius=2, leaves="adaptive", c_t=1.5, c_i=2.5)),
    ("subnormal", Config(radius=4, ties="paper", morton_axes="nonflat")),
    ("teaching", Config(radius=3, leaves="adaptive", radius_schedule="grow")),
    ("copies", Config(radius=2, leaves="4")),
    ("copies", Config(radius=2, ties="paper", leaves="adaptive")),
    ("lattice", Config(radius=3, morton_bits=63, morton_extended=True, leaves="adaptive", c_t=4.0, c_i=1.0)),
    ("flat", Config(radius=2, morton_axes="nonflat", leaves="adaptive")),
]


def recorded_run(impl: str, boxes: np.ndarray, config: Config):
    recorder = TraceRecorder()
    output = executions.get(impl).load()(boxes, config, recorder, None)
    return recorder.finish("execution", config, output.bvh)  # the name apart, the traces must agree


def boxes_of(name: str) -> np.ndarray:
    return check_primitives(SCENES[name](), name)


def case_id(case) -> str:
    name, config = case
    default = Config()
    return name + "[" + ",".join(f"{k}={v}" for k, v in config.to_json().items() if v != getattr(default, k)) + "]"


@pytest.mark.parametrize("impl", execution_params(include_sequential=False))
@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_every_array_equals_the_specification(case, impl):
    require_execution(impl)
    name, config = case
    boxes = boxes_of(name)
    expected = recorded_run("sequential", boxes, config)
    divergence = first_divergence(expected, recorded_run(impl, boxes, config))
    assert divergence is None, f"{impl} against sequential on {case_id(case)}: {divergence}"


def test_the_corner_scene_holds_what_it_is_made_for():
    """Derived by hand in scenes.frame_corner_boxes: E = 126; in the frame the y centroids hold
    both -0.0 (the box at y in [-1e-30, -1e-35]) and +0.0 (the point at y = 1e-38), so either zero
    is a minimum; the subnormal z values flush to zero there; x reaches +-3.4e38."""
    boxes = boxes_of("frame-corners")
    largest = float(np.max(np.abs(boxes)))
    assert largest == float(np.float32(3.4e38)) and np.frexp(largest)[1] == 128  # clamped to 126
    s = np.float32(2.0**-126)
    c = (boxes[:, 0] * s) * np.float32(0.5) + (boxes[:, 1] * s) * np.float32(0.5)
    y = c[:, 1]
    assert (y == 0).sum() >= 2 and np.signbit(y[y == 0]).any() and (~np.signbit(y[y == 0])).any()
    assert (y >= 0).all()
    z = boxes[:21, :, 2]
    assert len(np.unique(z)) > 10 and (np.abs(z) < np.float32(1.2e-38)).all()  # subnormals
    assert ((z * s) == 0).all()
    assert (boxes[-1] * s)[0, 0] == np.float32(2.0**-126) and (boxes[-1] * s * np.float32(0.5))[0, 0] < np.float32(1.17549435e-38)
    trace = recorded_run("sequential", boxes, Config(radius=2))
    frame_lo = trace.arrays["morton/frame_lo"]
    assert frame_lo[1] == 0 and not np.signbit(frame_lo[1])


def test_dropping_the_zero_canonicalisation_is_caught(monkeypatch):
    """Without `+ 0.0` in make_frame the Python builds keep whichever zero their minimum met first
    (sequential: the -0.0), while the native build canonicalises in C++: the traces must differ,
    at the frame, and the digests (which leave the frame out) must not be what catches it."""
    require_execution("native")
    original = morton.make_frame

    def keeps_signed_zero(lo, hi, *args, **kwargs):
        frame = original(lo, hi, *args, **kwargs)
        return dataclasses.replace(frame, lo=np.asarray(lo, np.float32), hi=np.asarray(hi, np.float32))

    boxes, config = boxes_of("frame-corners"), Config(radius=2)
    assert first_divergence(recorded_run("sequential", boxes, config), recorded_run("native", boxes, config)) is None
    monkeypatch.setattr(morton, "make_frame", keeps_signed_zero)
    sequential, native = recorded_run("sequential", boxes, config), recorded_run("native", boxes, config)
    assert sequential.meta["digest"] == native.meta["digest"]
    divergence = first_divergence(sequential, native)
    assert divergence is not None and divergence.startswith("morton/frame_lo, index 1: -0.0"), divergence


def test_the_comparison_names_the_first_divergence():
    boxes, config = boxes_of("teaching"), Config(radius=2, leaves="adaptive")
    a = recorded_run("vectorized", boxes, config)
    b = copy.deepcopy(a)
    b.arrays["iterations/nn"] = b.arrays["iterations/nn"].copy()
    offsets = a.arrays["iterations/offsets"]
    b.arrays["iterations/nn"][offsets[3] + 2] += 1
    assert first_divergence(a, b).startswith("iterations/nn, iteration 3, slot 2: ")
    b.arrays["collapse/cost"] = b.arrays["collapse/cost"].copy()
    b.arrays["collapse/cost"][0] = -b.arrays["collapse/cost"][0]
    assert first_divergence(a, b).startswith("iterations/nn"), "the earliest divergence is named"
    del b.arrays["morton/frame_scale"]
    assert first_divergence(a, b) == "morton/frame_scale: present in only one trace"
