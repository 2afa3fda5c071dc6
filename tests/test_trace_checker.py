"""Every registered PLOC execution's trace, judged by the first-principles checker.

tests/oracles/trace_checker.py restates each rule (its own float32 surface area, both tie rules,
the radius schedule, the id scan, the compaction, the SAH collapse) and recomputes the whole run
from the recorded boxes. Radii stay below N - 1, so the window bounds are seen; the cases draw
every Config option (both tie rules, radius schedules, leaf modes, Morton widths and layouts, and
c_T/c_I other than the defaults, unequal so a swap shows). The executions are called through the
registry exactly as the stress runner does (no plan), on input that passed the boundary check.
The last tests prove the checker can fail: each corrupts one recorded decision.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from ploc.reference import Config, load_scene
from ploc.reference.spec.trace import TraceRecorder
from ploc.reference.tools import executions
from ploc.reference.tools.scenes import check_primitives
from tests.conftest import execution_params, require_execution
from tests.oracles import scenes
from tests.oracles.trace_checker import TraceViolation, check_trace

SCENES = {
    "teaching": lambda: load_scene("builtin:teaching").boxes,
    "copies": lambda: load_scene("builtin:copies:n=17").boxes,
    "lattice": lambda: scenes.lattice_boxes(1, 40),
    "random": lambda: scenes.random_boxes(2, 48),
    "flat": lambda: scenes.flat_boxes(3, 30),
    "frame-corners": scenes.frame_corner_boxes,
    "subnormal": scenes.subnormal_boxes,
}
CASES = [  # (scene, Config): every option drawn at least once, every radius below N - 1
    ("teaching", Config(radius=1, leaves="adaptive")),
    ("teaching", Config(radius=3, ties="paper", leaves="4", c_t=1.0, c_i=5.0)),
    ("copies", Config(radius=2, ties="robust", leaves="adaptive")),
    ("copies", Config(radius=2, ties="paper", leaves="3")),
    ("lattice", Config(radius=2, leaves="adaptive", c_t=2.0, c_i=3.0)),
    ("lattice", Config(radius=4, ties="paper", radius_schedule="grow", leaves="adaptive")),
    ("random", Config(radius=5, radius_schedule="grow", morton_bits=63, leaves="adaptive", c_t=5.0, c_i=1.0)),
    ("random", Config(radius=2, morton_extended=True, leaves="2")),
    ("flat", Config(radius=3, morton_axes="nonflat", leaves="adaptive")),
    ("flat", Config(radius=1, ties="paper", morton_bits=63, morton_axes="nonflat")),
    ("frame-corners", Config(radius=2, leaves="adaptive")),
    ("frame-corners", Config(radius=3, ties="paper", morton_bits=63, leaves="3")),
    ("subnormal", Config(radius=2, leaves="adaptive", c_t=1.5, c_i=2.5)),
]


def boxes_of(name: str) -> np.ndarray:
    # The boundary check every scene passes (-0.0 becomes +0.0 there, as in ploc build).
    return check_primitives(SCENES[name](), name)


def recorded_run(impl: str, boxes: np.ndarray, config: Config):
    recorder = TraceRecorder()
    output = executions.get(impl).load()(boxes, config, recorder, None)
    return recorder.finish(impl, config, output.bvh)


def case_id(case) -> str:
    name, config = case
    default = Config()
    changed = [f"{k}={v}" for k, v in config.to_json().items() if v != getattr(default, k)]
    return f"{name}[{','.join(changed)}]"


@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_every_step_follows_the_rules(case, impl):
    require_execution(impl)
    name, config = case
    boxes = boxes_of(name)
    assert config.radius < len(boxes) - 1, "a radius below N - 1, so the window's bounds matter"
    check_trace(recorded_run(impl, boxes, config), boxes, config)


@pytest.mark.parametrize("impl", execution_params(include_sequential=False))
@pytest.mark.parametrize("spec,config", [("builtin:city", Config(radius=14, leaves="adaptive")),
                                         ("builtin:room", Config(radius=8, ties="paper", leaves="4"))],
                         ids=["city-r14-adaptive", "room-r8-paper-4"])
def test_every_step_follows_the_rules_at_scale(spec, config, impl):
    """Thousands of primitives: the compiled builds' tiles and merge batches of every size (the
    sequential loops would take seconds here; the cases above judge them)."""
    require_execution(impl)
    boxes = load_scene(spec).boxes
    check_trace(recorded_run(impl, boxes, config), boxes, config)


# ---- the checker can fail ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def good_run():
    boxes = boxes_of("teaching")
    config = Config(radius=2, leaves="adaptive")
    trace = recorded_run("vectorized", boxes, config)
    check_trace(trace, boxes, config)
    return trace, boxes, config


def corrupted(trace, name: str, index: int, value):
    bad = copy.deepcopy(trace)
    bad.arrays[name] = bad.arrays[name].copy()
    bad.arrays[name][index] = value
    return bad


def test_a_neighbour_outside_the_window_is_caught(good_run):
    trace, boxes, config = good_run
    with pytest.raises(TraceViolation, match=r"^\[nn\.window\] iteration 0, step nearest_neighbours, slot 0, node \d+: nn 3 is outside the window of radius 2"):
        check_trace(corrupted(trace, "iterations/nn", 0, 3), boxes, config)


def test_a_worse_neighbour_is_caught(good_run):
    trace, boxes, config = good_run
    it = trace.iteration(0)
    i = next(i for i in range(2, len(it["nn"]) - 2) if it["nn"][i] == i + 1)
    bad = corrupted(trace, "iterations/nn", i, i - 1)
    lo, hi = trace.arrays["nodes/lo"], trace.arrays["nodes/hi"]
    c = it["clusters"]
    from tests.oracles.trace_checker import surface_area

    s = np.float32(2.0 ** -int(trace.arrays["frame/exponent"][0]))
    d = surface_area(np.minimum(lo[c[i]], lo[c[i - 1]]) * s, np.maximum(hi[c[i]], hi[c[i - 1]]) * s)
    bad.arrays["iterations/distance"] = bad.arrays["iterations/distance"].copy()
    bad.arrays["iterations/distance"][i] = d  # a consistent distance, so only the minimum is wrong
    with pytest.raises(TraceViolation, match=rf"^\[nn\.(minimum|float32)\] iteration 0, step nearest_neighbours, slot {i}, node \d+: candidate \d+ .* beats nn {i - 1} "):
        check_trace(bad, boxes, config)


def test_a_wrong_distance_is_caught(good_run):
    trace, boxes, config = good_run
    d = trace.arrays["iterations/distance"][5]
    with pytest.raises(TraceViolation, match="distance"):
        check_trace(corrupted(trace, "iterations/distance", 5, np.nextafter(d, np.float32(np.inf))), boxes, config)


def test_wrong_ids_compaction_and_costs_are_caught(good_run):
    trace, boxes, config = good_run
    slot = int(np.flatnonzero(trace.iteration(0)["new_node"] >= 0)[0])
    with pytest.raises(TraceViolation, match=r"^\[merge\.\w+\] iteration 0, step mutual_merges"):
        check_trace(corrupted(trace, "iterations/new_node", slot, 0), boxes, config)
    emptied = int(np.flatnonzero(trace.iteration(0)["next_position"] < 0)[0])
    with pytest.raises(TraceViolation, match=r"^\[compaction\.order\] iteration 0, step compaction"):
        check_trace(corrupted(trace, "iterations/next_position", emptied, 0), boxes, config)
    with pytest.raises(TraceViolation, match=r"^\[collapse\.costs\] step collapse, node 0: cost_interior"):
        check_trace(corrupted(trace, "collapse/cost_interior", 0, np.float32(1.0)), boxes, config)
    with pytest.raises(TraceViolation, match=r"^\[frame\.bounds\] step morton_codes: frame_lo"):
        check_trace(corrupted(trace, "morton/frame_lo", 0, np.float32(-0.0) if trace.arrays["morton/frame_lo"][0] == 0
                              else np.float32(0.0)), boxes, config)
    with pytest.raises(TraceViolation, match=r"^\[morton\.codes\] step morton_codes, primitive 3:"):
        check_trace(corrupted(trace, "morton/codes", 3, trace.arrays["morton/codes"][3] ^ np.uint64(1)), boxes, config)


def test_the_schedule_is_held_to_its_statement():
    """GROW, stated by hand: radius 1 in iterations 0-2, then k - 1, capped at the radius."""
    from tests.oracles.trace_checker import grow_radius

    config = Config(radius=4, radius_schedule="grow")
    assert [grow_radius(4, k) for k in range(8)] == [1, 1, 1, 2, 3, 4, 4, 4]
    assert [config.radius_at(k) for k in range(8)] == [1, 1, 1, 2, 3, 4, 4, 4]
