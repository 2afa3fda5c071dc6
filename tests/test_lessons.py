"""The lessons, tested like code: every lesson's code runs, every checker judges right, every claim holds.

- Each lesson's code.py runs headless (`ploc lesson run N`) and its page includes only sections
  that exist.
- The pipeline the exercises run in (lessons/pipeline.py) records the reference's trace bit for
  bit with its default steps, on several scenes and every Config option, so a learner's step is
  judged against the specification itself.
- Every checker passes its worked solution, rejects the untouched template with a message that
  says it is not written yet, and names the first differing cluster (iteration, step, slot) for
  a deliberately wrong solution; bad input gives exit code 2.
- The facts the lesson pages state in prose (which tree is cheaper, which slot merged, how many
  iterations a tie rule needs) are checked here, so the prose cannot drift from the code.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from ploc.lessons import ROOT as LESSONS_ROOT
from ploc.lessons import LESSONS
from ploc.lessons import pipeline
from ploc.lessons.checker import CASES, check
from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.cli.main import main as ploc
from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec.trace import TraceRecorder

EXERCISES = [x for x in LESSONS if x.exercise]
WRONG = LESSONS_ROOT / "solutions" / "wrong"

# What the checker must report first for each deliberately wrong solution: (case scene, text).
FIRST_DIFFERENCE = {
    2: ("builtin:teaching", "first differing cluster: iteration 0, step merge, cluster 3: new_node is 29 in the reference, -1 in yours"),
    3: ("builtin:teaching", "first differing cluster: iteration 0, step search, cluster 21: nn is 24 in the reference, 22 in yours"),
    4: ("builtin:teaching", "iteration 0, cluster 3: next_position sends slot 3 to position 3"),
    5: ("builtin:city:n=6", "first differing node: step collapse, node 0: cost_interior is"),
    6: ("builtin:teaching", "first differing cluster: iteration 0, step search, cluster 1: nn is 3 in the reference, 0 in yours"),
    7: ("builtin:copies:n=33", "first differing cluster: iteration 0, step search, cluster 1: nn is 0 in the reference, 2 in yours"),
}


# ---------------------------------------------------------------------------------------------
# The lessons' code and pages

@pytest.mark.parametrize("number", [x.number for x in LESSONS])
def test_lesson_code_runs(number, capsys):
    assert ploc(["lesson", "run", str(number)]) == 0
    out = capsys.readouterr().out
    assert len(out.splitlines()) >= 3, f"lesson {number} printed almost nothing:\n{out}"


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda x: x.folder.name)
def test_lesson_page_includes_what_exists(lesson):
    text = lesson.page.read_text()
    assert text.startswith("# ") or text.startswith("---"), f"{lesson.page}: no title"
    for path, section in re.findall(r'--8<-- "([^":]+)(?::([\w-]+))?"', text):
        if path.startswith("docs/generated/"):
            continue  # written by the docs build step; tests/test_docs.py builds them
        source = LESSONS_ROOT.parent / path
        assert source.is_file(), f"{lesson.page.name} includes {path}, which does not exist"
        if section:
            assert f"--8<-- [start:{section}]" in source.read_text(), f"{path} has no section {section}"
    if lesson.exercise:
        assert f'--8<-- "lessons/{lesson.folder.name}/exercise.py"' in text, "the page shows its exercise"
        assert f"ploc lesson check {lesson.number}" in text


def test_lesson_list_and_json(capsys):
    assert ploc(["lesson", "list"]) == 0
    out = capsys.readouterr().out
    for x in LESSONS:
        assert x.title[:20] in out
    assert ploc(["lesson", "list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["lessons"]
    assert [r["number"] for r in rows] == list(range(1, len(LESSONS) + 1))
    assert {r["number"] for r in rows if r["exercise"]} == {2, 3, 4, 5, 6, 7}


# ---------------------------------------------------------------------------------------------
# The pipeline the exercises run in

PIPELINE_CASES = [
    ("builtin:teaching", {}), ("builtin:teaching", dict(radius=1, ties="paper")),
    ("builtin:copies:n=33", dict(radius=3)), ("builtin:copies:n=20", dict(ties="paper", leaves="adaptive")),
    ("builtin:random:n=300", dict(leaves="adaptive")), ("builtin:random:n=300", dict(radius=40, leaves="4")),
    ("builtin:city:n=5", dict(radius_schedule="grow")), ("builtin:city:n=5", dict(morton_bits=63, morton_extended=True)),
    ("builtin:teaching", dict(morton_axes="nonflat")), ("builtin:copies:n=2", {}), ("builtin:copies:n=1", {}),
]


@pytest.mark.parametrize("spec,options", PIPELINE_CASES, ids=[f"{s}-{o}" for s, o in PIPELINE_CASES])
def test_pipeline_with_reference_steps_is_the_reference(spec, options):
    scene = load_scene(spec)
    expected = build(scene, Config(**options), impl="sequential", record=True)
    recorder = TraceRecorder()
    output = pipeline.build(primitive_boxes(scene.primitives), expected.plan.run_config, pipeline.Steps(), recorder)
    divergence = compare_traces(expected.trace, recorder.finish("lesson", expected.trace.config, output.bvh))
    assert divergence is None, f"{spec} {options}: lessons/pipeline.py left the reference: {divergence}"
    assert output.bvh.digest() == expected.digest


def test_pipeline_with_packed_keys_is_the_reference():
    """The GPU-style search (lesson 6) with the reference's own packing is the window search."""
    solution = lessons.load_module(lessons.get(6).solution, "packed_solution")
    for spec, ties in (("builtin:copies:n=40", "robust"), ("builtin:random:n=200", "paper")):
        scene = load_scene(spec)
        expected = build(scene, Config(radius=5, ties=ties), impl="sequential", record=True)
        recorder = TraceRecorder()
        output = pipeline.build(primitive_boxes(scene.primitives), expected.plan.run_config,
                                pipeline.Steps(pack_key=solution.pack_key), recorder)
        assert compare_traces(expected.trace, recorder.finish("lesson", expected.trace.config, output.bvh)) is None


def test_pipeline_stops_a_step_that_would_loop_forever():
    never = lambda i, nn: False  # noqa: E731
    progress = pipeline.Progress()
    with pytest.raises(pipeline.StepError, match="iteration 0: no cluster merged"):
        pipeline.build(load_scene("builtin:teaching").boxes, Config(), pipeline.Steps(merges_at=never), None, progress)
    assert progress.iterations and "new_node" not in progress.iterations[0]


# ---------------------------------------------------------------------------------------------
# The checkers

@pytest.mark.parametrize("lesson", EXERCISES, ids=lambda x: x.exercise.function)
def test_checker_passes_the_worked_solution(lesson, capsys):
    code = ploc(["lesson", "check", str(lesson.number), str(lesson.solution)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert out.count("ok  ") == len(CASES[lesson.exercise.step]) and "FAIL" not in out
    assert "matches the reference on every case, bit for bit" in out


@pytest.mark.parametrize("lesson", EXERCISES, ids=lambda x: x.exercise.function)
def test_checker_rejects_the_template_helpfully(lesson, capsys):
    code = ploc(["lesson", "check", str(lesson.number), str(lesson.template), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 1 and not report["matches"]
    problem = report["problem"]
    assert f"{lesson.exercise.function}() in" in problem and "is not written yet" in problem, problem
    assert "NotImplementedError" in problem and f"ploc lesson check {lesson.number}" in problem, problem


@pytest.mark.parametrize("lesson", EXERCISES, ids=lambda x: x.exercise.function)
def test_checker_names_the_first_differing_cluster_of_a_wrong_solution(lesson, capsys):
    (wrong,) = WRONG.glob(f"{lesson.number:02d}_*.py")
    code = ploc(["lesson", "check", str(lesson.number), str(wrong)])
    out = capsys.readouterr().out
    assert code == 1, out
    scene, expected = FIRST_DIFFERENCE[lesson.number]
    assert CASES[lesson.exercise.step][0].scene == scene
    first_case = re.split(r"\n  (?:ok  |FAIL) ", out.split("\n  ", 1)[1])[0]
    assert first_case.startswith(f"FAIL {scene} "), f"the first case, on {scene}, should fail:\n{out}"
    assert expected in first_case, f"expected {expected!r} in the first case:\n{first_case}"
    assert "not yet" in out.splitlines()[-1]


def test_checker_shows_the_learners_line_when_it_raises(tmp_path, capsys):
    mine = tmp_path / "ties.py"
    mine.write_text("def tie_key(i, j, ties):\n    return (abs(j - i), undefined_name)\n")
    assert ploc(["lesson", "check", "7", str(mine)]) == 1
    out = capsys.readouterr().out
    assert "your function raised NameError: name 'undefined_name' is not defined at line 2" in out
    assert "stopped in iteration 0" in out


def test_checker_reports_files_it_cannot_use(tmp_path, capsys):
    broken = tmp_path / "broken.py"
    broken.write_text("def merges_at(i, nn)\n    return True\n")
    assert ploc(["lesson", "check", "2", str(broken)]) == 1
    assert "could not be imported: SyntaxError at line 1" in capsys.readouterr().out
    other = tmp_path / "other.py"
    other.write_text("def something_else():\n    pass\n")
    assert ploc(["lesson", "check", "2", str(other)]) == 1
    assert "defines no function merges_at()" in capsys.readouterr().out
    assert ploc(["lesson", "check", "2", str(tmp_path / "missing.py")]) == 2
    assert ploc(["lesson", "check", "1", str(other)]) == 2
    assert ploc(["lesson", "run", "99"]) == 2
    err = capsys.readouterr().err
    assert "file not found" in err and "lesson 1 has no exercise" in err and "there is no lesson 99" in err


def test_checker_catches_a_float64_cost_with_a_hint(tmp_path):
    mine = tmp_path / "collapse.py"
    mine.write_text("def collapse_decision(area, n, cl, cr, c_t, c_i, max_leaf):\n"
                    "    leaf = float(c_i) * float(area) * float(n)\n"
                    "    inner = float(c_t) * float(area) + float(cl) + float(cr)\n"
                    "    return leaf, inner, (n <= max_leaf) if max_leaf is not None else leaf < inner\n")
    result = check(5, mine)
    assert not result.matches
    text = result.report()
    assert "first differing node" in text and "agree to about 7 digits but not bit for bit" in text


# ---------------------------------------------------------------------------------------------
# The claims the lesson pages make in prose

def test_claims_of_lesson_1():
    code = lessons.load_code(1)
    for spec in ("builtin:teaching", "builtin:city"):
        trees = code.three_trees(spec)
        shuffled, morton, ploc_tree = (code.sah_by_hand(t) for t in trees.values())
        assert ploc_tree < morton < shuffled, spec
        assert list(trees.values())[2].depth() > list(trees.values())[1].depth(), "PLOC's tree is deeper"


def test_claims_of_lesson_3():
    code = lessons.load_code(3)
    radii = (1, 2, 4, 8, 14, 25, 50)
    airplane = [row["sah"] for row in code.measure("builtin:airplane", radii, repeats=1)]
    assert all(a >= b for a, b in zip(airplane, airplane[1:])), f"airplane SAH not monotone: {airplane}"
    assert airplane[0] / airplane[3] > 1.2 and (airplane[3] - airplane[-1]) / airplane[-1] < 0.05
    room = code.measure("builtin:room", radii, repeats=1)
    sah = [row["sah"] for row in room]
    assert any(a < b for a, b in zip(sah, sah[1:])), f"room SAH monotone after all: {sah}"
    work = [row["evaluations"] for row in room]
    assert all(b > a for a, b in zip(work, work[1:]))


def test_claims_of_lesson_4():
    trace = build(load_scene("builtin:teaching"), Config(radius=3), impl="sequential", record=True).trace
    it = trace.iteration(0)
    assert (it["nn"][1], it["nn"][3], it["nn"][4]) == (3, 4, 3)
    assert it["new_node"][3] == 29 and it["next_position"][4] == -1
    assert int(np.count_nonzero(it["new_node"] >= 0)) == 10


def test_claims_of_lesson_5():
    code = lessons.load_code(5)
    rows = {row["leaves"]: row for row in code.policies()}
    sah = {k: r["sah"] for k, r in rows.items()}
    assert min(sah, key=sah.get) == "adaptive"
    assert 1.05 < sah["1"] / sah["adaptive"] < 1.2, "collapsing lowers the SAH cost by about a tenth"
    assert sah["2"] < sah["adaptive"] * 1.01 and sah["4"] > sah["2"] and sah["8"] > sah["2"]
    assert rows["adaptive"]["largest_leaf"] == 8 and rows["adaptive"]["mean_leaf"] < 3
    trace = build(load_scene(code.SCENE), Config(leaves="adaptive"), impl="vectorized", record=True).trace
    c = trace.collapse()
    leaf, kept = code.interesting_nodes(trace)
    assert c["primitives"][leaf] == c["primitives"][kept] == 8
    assert c["collapsible"][leaf] and not c["collapsible"][kept]
    for v in (leaf, kept):
        assert abs(c["cost_leaf"][v] / c["cost_interior"][v] - 1) < 0.02


def test_claims_of_lesson_7():
    code = lessons.load_code(7)
    for n, paper, robust in code.iterations_per_rule():
        assert paper == n - 1 and robust == int(np.log2(n)), (n, paper, robust)
    assert code.first_iteration(8, "paper").tolist() == [1, 0, 0, 0, 0, 1, 2, 3]
    assert code.first_iteration(8, "robust").tolist() == [1, 0, 3, 2, 5, 4, 7, 6]
    assert all(topology and boxes for _, topology, boxes in code.same_tree_when_scaled("builtin:teaching"))
    raw = code.raw_areas()
    assert raw["huge, extent 3e38"][0] == np.inf and raw["tiny, extent 1e-30"][0] == 0.0
    assert all(np.isfinite(v[2]) and v[2] > 0 for v in raw.values())


def test_claims_of_lesson_8():
    code = lessons.load_code(8)
    config = Config(radius=4)
    good = build(load_scene("builtin:random:n=300"), config, impl="sequential", record=True).trace
    d = compare_traces(good, code.buggy_trace("builtin:random:n=300", config))
    assert (d.iteration, d.step) == (0, "search")
    assert int(good.iteration(0)["nn"][d.index]) - d.index == config.radius  # "at offset +4"
    path = code.lineage(good, 0)
    assert len(path) == good.iterations and path[-1][2] in (1, 2)
