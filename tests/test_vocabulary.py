"""One vocabulary: the step names of ploc/reference/spec/steps.py are the only ones anyone uses.

The list is held equal across the trace schema (which step records each array), the Python
visualizers' step model, the GLSL shader file names, the native build's per-stage timers, the egui
debugger (Rust) and the trace-format page of the docs.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ploc.reference.spec import steps
from ploc.reference.spec.trace import COLLAPSE_FIELDS, ITERATION_FIELDS, STEP_OF

ROOT = Path(__file__).resolve().parents[1]


def test_the_steps_are_the_papers_in_order():
    assert steps.STEPS == ("boxes", "morton_codes", "sort", "nearest_neighbours", "mutual_merges", "compaction",
                           "collapse")
    assert steps.TRACE_STEPS == steps.STEPS[1:]
    assert set(steps.LABELS) == set(steps.STEPS)


@pytest.mark.parametrize("name, ok", [("sort", True), ("total", True), ("mutual_merges+compaction", True),
                                      ("nearest_neighbours+mutual_merges+compaction", True),
                                      ("compaction+mutual_merges", False), ("sort+compaction", False),
                                      ("merge", False), ("clustering", False), ("search", False)])
def test_pass_names(name, ok):
    if ok:
        steps.check_pass_name(name)
    else:
        with pytest.raises(ValueError):
            steps.check_pass_name(name)


def test_every_trace_array_belongs_to_a_step():
    arrays = {"frame/exponent", "morton/frame_lo", "morton/frame_hi", "morton/frame_scale", "morton/codes",
              "sort/order", "iterations/offsets", "nodes/lo", "nodes/hi", "nodes/left", "nodes/right"}
    arrays |= {f"iterations/{f}" for f in ITERATION_FIELDS} | {f"collapse/{f}" for f in COLLAPSE_FIELDS}
    assert set(STEP_OF) == arrays
    assert set(STEP_OF.values()) <= set(steps.STEPS)
    assert set(steps.TRACE_STEPS) <= set(STEP_OF.values())


def test_the_python_visualizers_walk_the_trace_steps():
    from ploc.viz import steps as viz_steps

    assert tuple(viz_steps.NAMES) == steps.TRACE_STEPS
    assert tuple(viz_steps.ITERATION_STEPS) == steps.ITERATION_STEPS


def test_the_debugger_spells_the_same_list_in_rust():
    """The debugger's names are generated from steps.py (schema.rs), and its phases follow them."""
    schema = (ROOT / "viz" / "egui" / "src" / "schema.rs").read_text()
    for name, expected in (("TRACE_STEPS", steps.TRACE_STEPS), ("ITERATION_STEPS", steps.ITERATION_STEPS)):
        match = re.search(rf"pub const {name}: \[&str; \d+\] = \[(.*?)\];", schema)
        assert match, f"viz/egui/src/schema.rs lacks {name}: run `make schemas`"
        assert tuple(re.findall(r'"([a-z_+]+)"', match.group(1))) == expected
    source = (ROOT / "viz" / "egui" / "src" / "steps.rs").read_text()
    assert "pub const STEP_NAMES: [&str; 6] = crate::schema::TRACE_STEPS;" in source
    phases = re.search(r"pub enum Phase \{(.*?)\}", source, re.S).group(1)
    assert [p.lower() for p in re.findall(r"(\w+),", phases)] == [s.replace("_", "") for s in steps.TRACE_STEPS]


def test_each_gpu_step_has_a_shader_named_after_it():
    shaders = [p.name for p in (ROOT / "gpu" / "gl" / "shaders").glob("*.comp")]
    for step in ("morton_codes", "nearest_neighbours", "mutual_merges", "compaction", "collapse"):
        assert any(name.startswith(step) for name in shaders), f"no GLSL shader named after step {step}: {shaders}"


def test_native_timers_are_keyed_by_step_names():
    from ploc.reference import Config, build, load_scene
    from ploc.reference.tools import executions

    reason = executions.get("native").unavailable()
    if reason:
        pytest.skip(f"native unavailable: {reason}")
    result = build(load_scene("builtin:teaching"), Config(leaves="adaptive"), impl="native")
    timings = result.output.extra["timings_ms"]
    assert timings, "the native build reports per-stage times"
    for key in timings:
        steps.check_pass_name(key)


def test_the_trace_format_page_names_every_step():
    page = (ROOT / "docs" / "trace-format.md").read_text()
    for step in steps.TRACE_STEPS:
        assert f"`{step}`" in page, f"docs/trace-format.md does not name the step `{step}`"
