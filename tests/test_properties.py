"""Property tests (hypothesis) over the whole float32 range and every Config option.

The strategies generate valid input directly (nothing is filtered away): coordinates from the
whole finite float32 range, subnormals, signed zeros, the extremes +-3.4e38, one scale per scene
(k * 2^e for any e, so whole scenes live at 1e-40 or at 1e38), small lattices for ties, and
copies of one primitive; boxes are made as the min and max of points, so lo <= hi by
construction. Configs draw every field, valid combinations only (extended codes keep every axis).

Two properties: every execution's run follows the rules (the first-principles trace checker of
tests/oracles, and the validator), and every execution records the sequential specification's
trace, array for array. Executions come from `runnable_executions`, which fails in strict mode
rather than drop one that cannot run. PLOC_HYPOTHESIS_EXAMPLES raises the example count (the
default keeps the suite fast).
"""

from __future__ import annotations

import os

import numpy as np
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from ploc.reference import Config
from ploc.reference.spec.validate import validate
from ploc.reference.spec.trace import TraceRecorder
from ploc.reference.tools import executions
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.tools.scenes import check_primitives
from tests.conftest import runnable_executions
from tests.oracles.trace_checker import check_trace
from tests.oracles.whole_trace import first_divergence

EXAMPLES = int(os.environ.get("PLOC_HYPOTHESIS_EXAMPLES", "25"))
F = np.float32
SPECIAL = [float(F(v)) for v in (0.0, -0.0, 1e-45, -1e-45, 1.1754942e-38, -1.1754942e-38, 1.1754944e-38,
                                  3.4028235e38, -3.4028235e38, 3.4e38, -3.4e38, 1.0, -1.0, 0.5)]

any_float32 = st.floats(width=32, allow_nan=False, allow_infinity=False)  # subnormals and -0.0 included
LARGEST_SUBNORMAL = float(np.nextafter(F(2.0**-126), F(0)))  # (2^23 - 1) * 2^-149
subnormal = st.floats(min_value=-LARGEST_SUBNORMAL, max_value=LARGEST_SUBNORMAL, width=32, allow_subnormal=True)
special = st.sampled_from(SPECIAL)
lattice = st.integers(-3, 3).map(float)


@st.composite
def scaled(draw):
    """k * 2^e, one e per scene: the whole scene at one magnitude, from subnormal to near overflow."""
    e = draw(st.integers(-149, 104))
    return st.integers(-(2**23), 2**23).map(lambda k, e=e: float(np.float32(np.ldexp(float(k), e))))


@st.composite
def coordinates(draw):
    kind = draw(st.sampled_from(["any", "subnormal", "special", "lattice", "scaled", "mixed"]))
    if kind == "scaled":
        return draw(scaled())
    if kind == "mixed":
        return st.one_of(any_float32, subnormal, special, lattice)
    return {"any": any_float32, "subnormal": subnormal, "special": special, "lattice": lattice}[kind]


@st.composite
def scenes(draw):
    """(N, 3, 3) triangles or (N, 2, 3) boxes, N in 1 .. 20, valid by construction."""
    n = draw(st.integers(1, 20))
    elements = draw(coordinates())
    distinct = draw(st.integers(1, n))  # copies: n primitives drawn from `distinct` ones
    points = np.array(draw(st.lists(elements, min_size=distinct * 9, max_size=distinct * 9)), F).reshape(distinct, 3, 3)
    picks = draw(st.lists(st.integers(0, distinct - 1), min_size=n, max_size=n))
    points = points[picks]
    if draw(st.booleans()):
        return points  # triangles, degenerate ones included
    return np.stack([points.min(axis=1), points.max(axis=1)], axis=1)


@st.composite
def configs(draw):
    extended = draw(st.booleans())
    return Config(radius=draw(st.integers(1, 24)), ties=draw(st.sampled_from(["robust", "paper"])),
                  leaves=draw(st.sampled_from(["1", "adaptive", "2", "3", "5"])),
                  morton_bits=draw(st.sampled_from([30, 63])),
                  c_t=draw(st.floats(0.125, 16.0, width=32)), c_i=draw(st.floats(0.125, 16.0, width=32)),
                  radius_schedule=draw(st.sampled_from(["fixed", "grow"])), morton_extended=extended,
                  morton_axes="all" if extended else draw(st.sampled_from(["all", "nonflat"])))


def recorded_run(impl, boxes, config):
    recorder = TraceRecorder()
    output = executions.get(impl).load()(boxes, config, recorder, None)
    return output, recorder.finish("execution", config, output.bvh)


def boundary(primitives):
    primitives = check_primitives(primitives, "drawn scene")  # as every scene passes (-0.0 becomes +0.0)
    return primitive_boxes(primitives)


# A planted-bug run (tests/mutation) needs the kill, not the smallest failing example: no shrinking.
# And it needs the same examples every time, so that its table of kills can be repeated.
MUTATION_RUN = bool(os.environ.get("PLOC_MUTANT"))
PHASES = tuple(p for p in Phase if p != Phase.shrink) if MUTATION_RUN else tuple(Phase)
PROPERTY_SETTINGS = settings(max_examples=EXAMPLES, deadline=None, database=None, phases=PHASES,
                             derandomize=MUTATION_RUN,
                             suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@PROPERTY_SETTINGS
@given(scenes(), configs())
def test_every_run_follows_the_rules(primitives, config):
    boxes = boundary(primitives)
    for impl in runnable_executions():
        output, trace = recorded_run(impl, boxes, config)
        check_trace(trace, boxes, config)
        verdict = validate(output.bvh, boxes)
        assert verdict.valid, f"{impl}: {verdict}"


@PROPERTY_SETTINGS
@given(scenes(), configs())
def test_every_execution_records_the_specifications_trace(primitives, config):
    boxes = boundary(primitives)
    names = runnable_executions()
    assert "sequential" in names and len(names) >= 2, f"nothing to compare the specification with: {names}"
    _, reference = recorded_run("sequential", boxes, config)
    _, again = recorded_run("sequential", boxes, config)
    assert first_divergence(reference, again) is None, "the specification is not deterministic"
    for impl in names:
        if impl == "sequential":
            continue
        divergence = first_divergence(reference, recorded_run(impl, boxes, config)[1])
        assert divergence is None, f"{impl} against sequential with {config}: {divergence}"
