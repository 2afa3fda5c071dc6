"""`ploc verify` on PLOC Lab's own traces, corrupted ones, partial ones and bad input.

The checker itself is judged by tests/test_trace_checker.py (every execution, every Config
option, corrupted decisions) and the planted-bug run; here: the CLI's levels, exit codes, the JSON
report the debugger reads, the declared choices, what a partial trace can and cannot be checked
for, and the Python TraceWriter.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ploc.reference import Config, build, load_scene
from ploc.reference.io import load_trace, save_trace
from ploc.reference.io.archive import write_archive
from ploc.reference.io.trace_writer import TraceWriter
from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec.errors import TraceError
from ploc.reference.spec.steps import STEPS
from ploc.reference.tools.verify import LEVELS, RULES, read_trace_data, verify
from ploc.reference.tools.verify.data import TraceData

ROOT = Path(__file__).resolve().parents[1]
PLOC = ROOT / ".venv" / "bin" / "ploc"


def ploc(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(PLOC), *map(str, args)], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A PLOC Lab trace of builtin:teaching with a collapse, and its path."""
    trace = build(load_scene("builtin:teaching"), Config(radius=3, leaves="adaptive"), impl="vectorized", record=True).trace
    path = tmp_path_factory.mktemp("verify") / "teaching.trace"
    save_trace(trace, path)
    return trace, path


def rewritten(trace, path: Path, drop=(), meta=None, **changes) -> Path:
    """The trace with arrays dropped or replaced and meta entries set, written to `path`."""
    arrays = {k: v for k, v in trace.arrays.items() if k not in drop}
    for name, (index, value) in changes.items():
        name = name.replace("__", "/")
        arrays[name] = arrays[name].copy()
        arrays[name][index] = value
    write_archive(path, {**trace.meta, **(meta or {})}, arrays)
    return path


def test_the_rules_have_stable_unique_ids_levels_and_steps():
    ids = [r.id for r in RULES]
    assert len(ids) == len(set(ids)) and set(LEVELS) == {1, 2, 3, 4}
    assert all(r.step in (*STEPS, "input", "bvh") and r.level in LEVELS and r.sentence.endswith(".") for r in RULES)
    listed = ploc("verify", "--rules").stdout
    assert ploc("verify").returncode == 2
    assert all(f"  {r.id} " in listed for r in RULES)


def test_a_ploc_lab_trace_is_the_specification_with_the_scene(run):
    _, path = run
    done = ploc("verify", path, "builtin:teaching", "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout)
    assert (report["claimed"], report["reached"], report["violation"]) == (4, 4, None)
    assert all(r["status"] == "pass" and not r["unchecked"] for r in report["levels"])  # the fresh run compared too


def test_a_corrupted_decision_is_named_with_rule_place_and_values(run, tmp_path):
    trace, _ = run
    it0 = trace.iteration(0)
    slot = next(i for i in range(2, len(it0["nn"]) - 2) if it0["nn"][i] == i + 1)
    bad = rewritten(trace, tmp_path / "bad.trace", iterations__nn=(slot, slot + 4))
    done = ploc("verify", bad, "builtin:teaching", "--json")
    assert done.returncode == 1
    v = json.loads(done.stdout)["violation"]
    assert (v["rule"], v["level"], v["step"], v["iteration"], v["slot"]) == ("nn.window", 3, "nearest_neighbours", 0, slot)
    assert v["values"] == {"nn": slot + 4, "radius": 3, "clusters": trace.primitives}
    assert v["array"] == f"iterations/nn[{slot}]"
    text = ploc("verify", bad, "builtin:teaching")
    assert text.returncode == 1 and text.stdout.startswith(f"{bad}: rule nn.window broken (level 3) at iteration 0, step "
                                                           f"nearest_neighbours, slot {slot}")


def test_a_trace_that_differs_only_from_a_fresh_run_fails_level_4_by_the_walk(run, tmp_path):
    trace, _ = run
    other = build(load_scene("builtin:teaching"), Config(radius=2, leaves="adaptive"), impl="vectorized", record=True).trace
    lie = tmp_path / "lie.trace"
    write_archive(lie, {**other.meta, "config": trace.meta["config"]}, other.arrays)  # radius 2's run, claiming radius 3
    v = json.loads(ploc("verify", lie, "builtin:teaching", "--json").stdout)["violation"]
    assert v is not None and v["level"] == 3  # a radius-3 search would have seen farther: the rules catch it first


def test_bad_input_exits_2(tmp_path, run):
    trace, _ = run
    junk = tmp_path / "junk.trace"
    junk.write_bytes(b"not a zip")
    assert ploc("verify", junk).returncode == 2
    odd = rewritten(trace, tmp_path / "odd.trace", meta={"choices": {"ties": "lowest"}})
    done = ploc("verify", odd)
    assert done.returncode == 2 and "choices.ties is 'lowest'" in done.stderr
    short = rewritten(trace, tmp_path / "short.trace", drop=("nodes/right",))
    assert "nodes/left and nodes/right come together" in ploc("verify", short).stderr
    assert "primitives" in ploc("verify", run[1], "builtin:city").stderr


def test_a_partial_trace_is_checked_for_what_it_holds(run, tmp_path):
    """Only nn per iteration and the final nodes (plus the order): the clusters are rebuilt from nn."""
    trace, _ = run
    keep = ("sort/order", "nodes/lo", "nodes/hi", "nodes/left", "nodes/right", "iterations/offsets", "iterations/nn")
    partial = tmp_path / "partial.trace"
    meta = {k: trace.meta[k] for k in ("format", "version", "primitives", "config")}
    write_archive(partial, meta, {k: trace.arrays[k] for k in keep})
    report = verify(read_trace_data(partial), load_scene("builtin:teaching").boxes)
    assert report.violation is None and report.reached == 4
    assert report.levels[1].status == "absent"
    unchecked = [u for r in report.levels.values() for u in r.unchecked]
    assert any("rebuilt from nn" in u for u in unchecked) and any("recorded distances" in u for u in unchecked)
    it0 = trace.iteration(0)
    slot = next(i for i in range(2, len(it0["nn"]) - 2) if it0["nn"][i] == i + 1)
    arrays = {k: trace.arrays[k] for k in keep}
    arrays["iterations/nn"] = arrays["iterations/nn"].copy()
    arrays["iterations/nn"][slot] = slot - 1
    report = verify(TraceData(meta, arrays, "partial"), load_scene("builtin:teaching").boxes)
    assert report.violation is not None and (report.violation.iteration, report.violation.slot) in {(0, slot), (0, slot - 1)}


def test_unspecified_ties_accept_any_equal_choice(tmp_path):
    """Two equal candidates: the paper's rule takes the lower slot, `unspecified` takes either."""
    boxes = np.array([[[0, 0, 0], [1, 1, 1]], [[2, 0, 0], [3, 1, 1]], [[4, 0, 0], [5, 1, 1]]], np.float32)
    trace = build(boxes, Config(radius=1, ties="paper"), impl="vectorized", record=True).trace
    arrays = dict(trace.arrays)
    assert arrays["iterations/nn"][1] == 0  # slot 1 is as near to 0 as to 2: the paper picks 0
    arrays["iterations/nn"] = arrays["iterations/nn"].copy()
    arrays["iterations/nn"][1] = 2
    keep = {k: arrays[k] for k in ("sort/order", "iterations/offsets", "iterations/nn")}  # no tree to contradict
    for ties, broken in (("paper", True), ("unspecified", False)):
        meta = dict(trace.meta, choices={"ties": ties})
        report = verify(TraceData(meta, keep, "t"), boxes)
        v = report.levels[3].violation
        assert (v is not None) == broken, report.lines()
    assert any("unspecified" in n for n in report.notes)


def test_the_python_writer_round_trips_through_the_strict_reader(run, tmp_path):
    trace, _ = run
    path = tmp_path / "written.trace"
    with TraceWriter(path, trace.primitives, execution=trace.meta["execution"], config=trace.meta["config"],
                     created_by=trace.meta["created_by"]) as w:
        w.meta["digest"] = trace.meta["digest"]
        for name, a in trace.arrays.items():
            if not name.startswith("iterations/"):
                w.array(name, a)
        for k in range(trace.iterations):
            w.iteration(**trace.iteration(k))
    copy = load_trace(path)
    assert compare_traces(trace, copy) is None and sorted(copy.arrays) == sorted(trace.arrays)


def test_the_python_writer_refuses_and_leaves_no_file(tmp_path, run):
    trace, _ = run
    path = tmp_path / "refused.trace"
    with pytest.raises(TraceError, match="nodes/left is <i4\\[3\\], the format needs <i4"):
        with TraceWriter(path, trace.primitives) as w:
            w.array("nodes/left", np.zeros(3, np.int32))
    with pytest.raises(TraceError, match="not an array of the trace format"):
        with TraceWriter(path, trace.primitives) as w:
            w.array("nodes/parent", np.zeros(3, np.int32))
    with pytest.raises(TraceError, match="same fields"):
        with TraceWriter(path, 4) as w:
            w.iteration(nn=np.array([1, 0, 3, 2]))
            w.iteration(nn=np.array([1, 0]), clusters=np.array([0, 1]))
    assert not list(tmp_path.iterdir())


def test_level_4_ends_with_a_fresh_reference_run(run, tmp_path):
    """Everything recomputed holds, but the file is not what the reference records: ploc compare's walk says where."""
    trace, _ = run
    odd = rewritten(trace, tmp_path / "digest.trace", meta={"digest": "0" * 64})
    done = ploc("verify", odd, "builtin:teaching", "--json")
    report = json.loads(done.stdout)
    assert done.returncode == 1 and [r["status"] for r in report["levels"]] == ["pass", "pass", "pass", "fail"]
    v = report["violation"]
    assert v["rule"] == "reference.identical" and v["array"] == "meta/digest" and "first divergence" in v["message"]


def test_the_cpp_writers_array_table_is_generated_from_the_schema():
    from ploc.reference.io.writers.generate import CPP_HEADER, cpp_header

    assert CPP_HEADER.read_text() == cpp_header(), "run: python -m ploc.reference.io.writers.generate (or make schemas)"


def test_hostile_counts_and_sizes_are_refused_cheaply(run, tmp_path):
    trace, _ = run
    leaves = np.flatnonzero(trace.arrays["bvh/count"] > 0)
    counts = trace.arrays["bvh/count"].copy()
    counts[leaves] = trace.primitives  # every leaf claims every primitive: N * B entries if expanded
    firsts = trace.arrays["bvh/first"].copy()
    firsts[leaves] = 0
    data = TraceData(trace.meta, {**trace.arrays, "bvh/count": counts, "bvh/first": firsts}, "hostile")
    v = verify(data).violation
    assert v.rule_id == "bvh.primitives" and "primitive entries" in v.message
    huge = rewritten(trace, tmp_path / "huge.trace", drop=tuple(trace.arrays), meta={"primitives": 10**12})
    done = ploc("verify", huge)
    assert done.returncode == 2 and "PLOC_MAX_PRIMITIVES" in done.stderr


def test_the_fresh_run_may_be_another_execution(run):
    from tests.conftest import require_execution

    require_execution("native")
    _, path = run
    done = ploc("verify", path, "builtin:teaching", "--reference", "native", "--json")
    assert done.returncode == 0 and json.loads(done.stdout)["reached"] == 4, done.stdout + done.stderr
