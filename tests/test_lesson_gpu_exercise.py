"""Lesson 11's exercise, the nearest-neighbour compute shader: the worked solution matches on every
run, every deliberately wrong shader fails with the message that names its mistake, compile errors
come back at the learner's own lines, an endless loop is stopped, and the GL build's shader seam
(programs.shader_overrides) replaces a shader for the builds inside it only."""

from __future__ import annotations

from pathlib import Path

import pytest

from ploc.lessons.lesson11_gpu_exercise import shader_judge
from ploc.lessons.lesson11_gpu_exercise.checks import RUNS, judge

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = ROOT / "lessons" / "solutions"
WRONG = SOLUTIONS / "wrong"

pytestmark = pytest.mark.xdist_group("gl")


@pytest.fixture(scope="module", autouse=True)
def gl_here():
    from ploc.gpu.gl.context import unavailable

    reason = unavailable()
    if reason:
        pytest.fail(f"the GL execution is unavailable here: {reason}")


def test_the_worked_solution_matches_every_run(tmp_path):
    result = judge(11, SOLUTIONS / "lesson11_nearest_neighbours.comp", {})
    assert result.matches, result.report()
    assert len(result.cases) == len(RUNS) and result.traces == {}
    assert "matches the reference on every run" in result.report()


# Each wrong shader, the run it must fail first, and the words that name its mistake.
WRONG_SHADERS = {
    "lesson11_window_one_short.comp": ("builtin:teaching (r = 3", "is at an end of the window"),
    "lesson11_last_equal_wins.comp": ("builtin:copies:n=33 (r = 4, ties robust)", "a tie in float32"),
    "lesson11_paper_rule_ignored.comp": ("builtin:copies:n=33 (r = 4, ties paper)", "ties = paper, paper: the lowest"),
    "lesson11_distance_in_double.comp": ("builtin:teaching (r = 3", "ulp apart: the distance must be"),
    "lesson11_other_evaluation_order.comp": ("builtin:teaching (r = 3", "summed in its order"),
    "lesson11_decides_in_double.comp": ("float32 tie", "in exact arithmetic the two differ"),
}


@pytest.mark.parametrize("name", sorted(WRONG_SHADERS))
def test_every_wrong_shader_fails_and_says_why(name):
    result = judge(11, WRONG / name, {})
    report = result.report()
    assert not result.matches, report
    first_run, words = WRONG_SHADERS[name]
    failing = [c for c in result.cases if not c.matches]
    assert str(failing[0].run).startswith(first_run), report
    assert words in report, report
    assert "first divergence at iteration" in report and "step nearest_neighbours" in report
    # The reference's run is saved in a folder of this check's own, with the commands that open it.
    saved = Path(result.traces["reference"])
    assert saved.is_file() and saved.parent.name.startswith("ploc-lesson-11-")
    opened = result.traces["open"]
    assert opened[:2] == ["ploc", "view"] and " ".join(opened) in report and "--step" in opened
    if "yours" in result.traces:  # a run that finished: the learner's whole trace, at the first difference
        from ploc.reference.io.traces import load_trace

        assert opened[2] == result.traces["yours"] and load_trace(opened[2]).iterations > 0


def test_the_float32_runs_catch_a_search_that_decides_in_double():
    """Only the two three-box scenes and the real mesh tell a double-precision decision from float32."""
    result = judge(11, WRONG / "lesson11_decides_in_double.comp", {})
    failing = {str(c.run).split(":")[0] for c in result.cases if not c.matches}
    assert {"float32 tie", "float32 order"} <= failing, result.report()


def test_the_unfilled_template_fails_without_hanging():
    result = judge(11, ROOT / "lessons" / "lesson11_gpu_exercise" / "exercise.comp", {})
    assert not result.matches
    assert "your shader accepted no candidate (nn = -1)" in result.report()


def test_compile_errors_name_the_learners_line():
    result = judge(11, WRONG / "lesson11_syntax_error.comp", {})
    assert not result.matches and result.cases == []
    text = (WRONG / "lesson11_syntax_error.comp").read_text().split("\n")
    line = next(k for k, t in enumerate(text, 1) if t.strip().startswith("if (d < best_d"))  # after the missing ';'
    assert f"lesson11_syntax_error.comp:{line}:" in result.problem, result.problem
    assert "unexpected IF" in result.problem and "if (d < best_d" in result.problem


def test_an_error_in_an_included_file_names_that_file():
    origins = [("nearest_neighbours.comp", 1), ("<defines>", 1), ("common.glsl", 7), ("nearest_neighbours.comp", 2)]
    log = "GLSL Compiler failed\n\ncompute_shader\n==============\n0:3(5): error: x undeclared\n0:4(1): error: y\n"
    mapped = shader_judge.map_compile_errors(log, origins, "mine.comp", "#version 430\nint y;\n")
    assert mapped == ["common.glsl line 7 (included): error: x undeclared", "mine.comp:2:1: error: y  [  2 | int y;]"]


def test_an_endless_loop_in_the_shader_ends_with_a_message(tmp_path):
    """llvmpipe itself ends a loop after 65535 rounds (the search then returns garbage, which the
    watch names); a GPU driver may hang instead, and then the check's time limit stops the child."""
    text = (SOLUTIONS / "lesson11_nearest_neighbours.comp").read_text()
    endless = text.replace("    best_j = -1;\n", "    best_j = -1;\n    while (state[S_COUNT + parity] > 0u) { best_j++; }\n", 1)
    assert endless != text
    path = tmp_path / "endless.comp"
    path.write_text(endless)
    problems, outcomes = shader_judge.judge_shader(path, RUNS[:2], seconds=60)
    assert problems == [] and not outcomes[0].matches
    assert "is no candidate" in " ".join(outcomes[0].details) or "not a candidate" in " ".join(outcomes[0].details)
    # The time limit, however it is reached. A child fast enough to finish both builds inside it
    # (llvmpipe cutting the loop short) ends with the divergence above instead: either way the
    # check ends, with a message, well inside the limit a hung driver would meet.
    problems, outcomes = shader_judge.judge_shader(path, RUNS[:1], seconds=0.05)
    assert problems == [] and len(outcomes) == 1 and not outcomes[0].matches
    if outcomes[0].summary == "not run":
        assert "did not finish within 0.05 s" in outcomes[0].details[0]
    else:
        assert "is no candidate" in " ".join(outcomes[0].details) or "not a candidate" in " ".join(outcomes[0].details)


def test_shader_overrides_replace_a_shader_only_inside_the_block():
    from ploc.gpu.gl import programs
    from ploc.reference import Config, build

    shipped = programs.source("nearest_neighbours.comp")
    scene, config = "builtin:teaching", Config(radius=3)
    from ploc.reference import load_scene
    from ploc.reference.spec.compare import compare_traces

    primitives = load_scene(scene).primitives
    reference = build(primitives, config, impl="vectorized", record=True).trace
    wrong = (WRONG / "lesson11_other_evaluation_order.comp").read_text()
    with programs.shader_overrides({"nearest_neighbours.comp": wrong}):
        assert "size.x * size.y + (size.y * size.z" in programs.source("nearest_neighbours.comp")
        inside = build(primitives, config, impl="gl", record=True).trace
    assert programs.source("nearest_neighbours.comp") == shipped
    assert compare_traces(reference, build(primitives, config, impl="gl", record=True).trace) is None
    assert compare_traces(reference, inside).field == "distance"


def test_source_lines_name_every_line_of_the_compiled_text():
    from ploc.gpu.gl import programs

    for path in sorted(programs.SHADERS.glob("*.comp")):
        text, origins = programs.source_lines(path.name, (("WINDOW_CAPACITY", 288),))
        lines = text.split("\n")
        assert len(lines) == len(origins)
        for line, (file, number) in zip(lines, origins):
            if file != "<defines>" and not line.startswith("// ----"):
                assert (programs.SHADERS / file).read_text().split("\n")[number - 1] == line, (path.name, file, number)


def test_ploc_lesson_check_11_through_the_cli(capsys):
    """The CLI runs the shader's judge in the checker's child process: exit 1 and the compile error
    at the learner's line in the JSON, exit 0 for the worked solution."""
    import json

    from ploc.reference.cli.main import main

    assert main(["lesson", "check", "11", str(WRONG / "lesson11_syntax_error.comp"), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert not report["matches"] and report["compile_errors"][0].startswith("lesson11_syntax_error.comp:63:")
    assert main(["lesson", "check", "11", str(SOLUTIONS / "lesson11_nearest_neighbours.comp")]) == 0
    assert "your shader matches the reference on every run" in capsys.readouterr().out
