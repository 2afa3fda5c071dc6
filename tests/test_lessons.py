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

import functools
import importlib
import json
import re
import time
from pathlib import Path

import numpy as np
import pytest

from ploc import lessons
from ploc.lessons import ROOT as LESSONS_ROOT
from ploc.lessons import LESSONS
from ploc.lessons import pipeline
from ploc.lessons.checker.judge import check
from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.cli.main import main as ploc
from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec.trace import TraceRecorder
from ploc.reference.io import load_trace

# The exercises whose learner writes a Python step (a shader or a whole loop has its own judge and tests).
EXERCISES = [x for x in LESSONS if x.exercise and x.exercise.judge is None]
WRONG = LESSONS_ROOT / "solutions" / "wrong"

# Every deliberately wrong solution, and what the checker must say about it first: the boundary
# case that catches it (its rule) and the learner's value beside the reference's. The values are
# worked out here from the rules and the probes' inputs (each lesson's checks.py), not copied from a
# run: float32 bits by struct, keys by the packing the lesson states, rankings by the rule.


def f32_bits(x: float) -> int:
    import struct

    return struct.unpack("<I", struct.pack("<f", x))[0]


def key_hex(k: int) -> str:
    """A 64-bit key as the checker prints it: high and low 32 bits."""
    return f"0x{k >> 32:08x}_{k & 0xFFFFFFFF:08x}"


def robust_ranking(i: int, n: int, r: int, parity_at_every_offset: bool = True) -> list[int]:
    """The robust rule by hand (lesson 7): the smaller offset first; at an equal offset an even i
    prefers j = i + o, an odd i j = i - o (or, the wrong variant, that only at offset 1 and the
    lower slot above it)."""
    window = [j for j in range(max(0, i - r), min(n, i + r + 1)) if j != i]
    ahead = lambda j: (j > i) == (i % 2 == 0) if parity_at_every_offset or abs(j - i) == 1 else j < i  # noqa: E731
    return sorted(window, key=lambda j: (abs(j - i), not ahead(j)))


ONE = np.float32(1.0)
NEXT = np.nextafter(ONE, np.float32(2))                 # 1 + 2^-23, the float32 just above 1.0
BELOW_FOUR = np.nextafter(np.float32(4), np.float32(0))  # 4 - 2^-22, one float32 step below 4.0
assert float(NEXT) == 1 + 2 ** -23 and float(BELOW_FOUR) == 4 - 2 ** -22
TIE_MAX = 2 ** 32 - 1
# The search probe "n = 2": unit boxes at x = 0 and x = 5, y in [0, 1], z = 0 (a flat row); their
# union is 6 x 1 x 0, so d = 2 (6·1 + 1·0 + 0·6) = 12.
D_ROW = 2 * (6 * 1 + 1 * 0 + 0 * 6)
# The compaction probe "n = 2": clusters [100, 102], nn [1, 0], the first new id 20: the lower slot
# creates node 20, the upper slot empties, so the next array is [20]; forgetting new_node keeps 100.
# The pack_key boundary (1.0, 2^32 - 1) < (nextafter(1.0), 0), as a tie code in the high half
# (key = tie << 32 | bits(d)) and as a distance shifted by 31 (bits(d) << 31 | tie) would pack it:
TIE_HIGH = (TIE_MAX << 32 | f32_bits(ONE), 0 << 32 | f32_bits(NEXT))
OVERLAP = (f32_bits(ONE) << 31 | TIE_MAX, f32_bits(NEXT) << 31 | 0)
WRONG_VARIANTS = {
    "lesson02_upper_slot_merges.py": ("n = 2: the one pair; only the lower slot creates the node", "reference: True", "yours:     False"),
    # The float32 contract: slot 1 between two candidates whose float32 distances tie (2 + 2^-10) while
    # exactly slot 2 is nearer; the tie rule (odd 1 prefers the lower slot) gives 0, float64 gives 2.
    "lesson03_float64_distance.py": ("float32 tie that exact arithmetic breaks", "reference: (j = 0, d = 2.0009765625",
                                     "yours:     (j = 2, d = 2.0009765625"),
    # Both costs round to the same float32 (kept, a tie) where exactly the leaf is cheaper.
    "lesson05_float64_costs.py": ("a cost tie in float32 that exact arithmetic breaks", "collapsible = False",
                                  "collapsible = True (that is the decision of exact or float64 costs"),
    "lesson03_window_one_short.py": ("n = 2: the only other slot",
                               f"reference: (j = 1, d = {float(D_ROW)} (bits 0x{f32_bits(D_ROW):08x}))",
                               "at line 14 (return best_j, best_key[0])"),
    "lesson04_forgets_new_node.py": ("n = 2: one pair", "next_clusters = [20]", "yours:     next_position = [0, -1], next_clusters = [100]"),
    "lesson05_other_evaluation_order.py": ("one float32 step below the leaf cost",
                                     f"cost_interior = {float(BELOW_FOUR)!r} (bits 0x{f32_bits(BELOW_FOUR):08x})",
                                     f"cost_interior = 4.0 (bits 0x{f32_bits(4.0):08x})"),
    "lesson05_tie_collapses.py": ("an exact cost tie, adaptive", "collapsible = False", "collapsible = True"),  # strict <
    "lesson06_tie_code_high.py": (f"(1.0, {TIE_MAX}) < ({float(NEXT)!r}, 0)", "first key < second key",
                            f"{key_hex(TIE_HIGH[0])} > {key_hex(TIE_HIGH[1])}"),
    "lesson06_tie_code_overlaps_distance.py": (f"(1.0, {TIE_MAX}) < ({float(NEXT)!r}, 0)", "first key < second key",
                                         f"{key_hex(OVERLAP[0])} > {key_hex(OVERLAP[1])}"),
    # The tie_key probe: an array of 10 slots, r = 4. Swapped parity: odd cluster 1 prefers 2 over 0,
    # so its keys are (offset 1, not preferred = 1) for 0 and (1, 0) for 2.
    "lesson07_parity_swapped.py": ("cluster 1 (odd, at the lower end",
                             "candidates best first: " + ", ".join(map(str, robust_ranking(1, 10, 4))),
                             "keys: 0: (1, 1), 2: (1, 0)"),
    "lesson07_parity_too_narrow.py": ("cluster 2 (even",
                                "candidates best first: " + ", ".join(map(str, robust_ranking(2, 10, 4))),
                                "candidates best first: " + ", ".join(map(str, robust_ranking(2, 10, 4, False)))),
}
assert robust_ranking(1, 10, 4) == [0, 2, 3, 4, 5] and robust_ranking(2, 10, 4, False) == [3, 1, 0, 4, 5, 6]
assert key_hex(OVERLAP[0]) == "0x1fc00000_ffffffff", "bits(1.0) = 0x3f800000; << 31 is 0x1fc00000_00000000"


# ---------------------------------------------------------------------------------------------
# The lessons' code and pages

@functools.lru_cache(maxsize=None)
def lesson_output(number: int, *args: str) -> str:
    """What `ploc lesson run N [ARG]` prints, run once per test process (in a folder of its own:
    lesson 8 leaves its traces where it runs)."""
    import contextlib
    import io
    import os
    import tempfile

    buffer, here = io.StringIO(), os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        try:
            os.chdir(tmp)
            with contextlib.redirect_stdout(buffer):
                assert ploc(["lesson", "run", str(number), *args]) == 0
        finally:
            os.chdir(here)
    return buffer.getvalue()


@pytest.mark.parametrize("number", [x.number for x in LESSONS])
def test_lesson_code_runs(number):
    out = lesson_output(number)
    assert len(out.splitlines()) >= 3, f"lesson {number} printed almost nothing:\n{out}"


NUMBER = re.compile(r"(?<![\w.^/-])\d[\d,]*(?:\.\d+)?(?:e[+-]?\d+)?(?![\w^])")


def prose_numbers(text: str) -> list[str]:
    """The numbers a page states in its prose: not in code, comments, links, headings or citations."""
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    text = re.sub(r"`[^`]*`|\]\([^)]*\)|!\[[^\]]*\]|^#.*$", "", text, flags=re.M)
    text = re.sub(r"\b(?:lessons?|Lessons?|HPG|IRT|TVCG|EGSR|HPG|SIGGRAPH|§)\s+\d+(?:\s*(?:and|,|to)\s*\d+)*", "", text)
    numbers = [n.replace(",", "").rstrip(".") for n in NUMBER.findall(text)]
    # Counting words and years are not measurements: small integers, and 19xx / 20xx.
    return [n for n in numbers if ("." in n or "e" in n or int(n) > 10) and not re.fullmatch(r"(19|20)\d\d", n)]


# Numbers the prose states as facts of a format or of float32, not as measurements of the code.
CONSTANTS = {"63": "63-bit Morton codes", "64": "64-bit keys and words", "4.3": "GLSL 4.3", "3.4e38": "float32's largest",
             "126": "the frame exponent's clamp", "8.5e37": "2^126", "5e77": "the area of a box of side 3e38",
             "1e-60": "the area of a box of side 1e-30"}


def tokens(text: str) -> set[str]:
    return {n.replace(",", "").rstrip(".") for n in NUMBER.findall(text)}


@pytest.mark.parametrize("lesson", LESSONS[:10], ids=lambda x: x.name)
def test_every_number_in_a_lessons_prose_is_what_its_code_prints(lesson):
    """A number the prose states is one the lesson's code prints (`ploc lesson run N`, and the
    `ploc lesson run N ARG` commands the page names), or a parameter written in its code."""
    page = lesson.page.read_text()
    printed = tokens(lesson_output(lesson.number))
    for args in re.findall(rf"ploc lesson run {lesson.number} ([\w:=.,-]+)", page):
        printed |= tokens(lesson_output(lesson.number, args))
    written = tokens(lesson.code.read_text() + included_text(page))
    if lesson.exercise and (lesson.folder / "checks.py").is_file():
        written |= tokens((lesson.folder / "checks.py").read_text() + lesson.template.read_text())
    missing = [n for n in prose_numbers(page) if n not in printed and n not in written and n not in CONSTANTS]
    assert not missing, (f"{lesson.page.relative_to(LESSONS_ROOT)} states {missing}, which its code does not print "
                         f"(`ploc lesson run {lesson.number}`) nor set")


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda x: x.name)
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
        assert f'--8<-- "lessons/{lesson.folder.name}/{lesson.exercise.template}"' in text, "the page shows its exercise"
        assert f"ploc lesson check {lesson.number}" in text


# The code each exercise asks for, as the pages could include it: a ploc:source symbol or a snippet.
ANSWERS = {"merges_at": ("merges_at",), "nearest_neighbour": ("nearest_neighbour", "nearest_neighbours"),
           "compaction": ("compaction", "code.py:one_iteration", "build_sequential", "build_vectorized"),
           "collapse_decision": ("collapse_decision", "_decide"), "pack_key": ("pack_key", "code.py:keys"),
           "tie_key": ("tie_key", "forward_code", "neighbour_of")}


def shown_code(text: str):
    """(position, what, folded) of every piece of code a page includes; folded: inside a ??? block."""
    for m in re.finditer(r'^(?P<indent> *)(?:<!-- ploc:source \S+ (?P<symbol>\S+) -->|--8<-- "(?P<snippet>[^"]+)")',
                         text, re.MULTILINE):
        yield m.start(), m["symbol"] or m["snippet"], len(m["indent"]) >= 4


@pytest.mark.parametrize("lesson", EXERCISES, ids=lambda x: x.exercise.function)
def test_no_page_shows_an_exercises_answer_before_the_exercise(lesson):
    """The answer appears only folded after the exercise: never above it, nor on an earlier page."""
    answers = ANSWERS[lesson.exercise.function]
    text = lesson.page.read_text()
    exercise = text.index("## Exercise")
    for where, what, folded in shown_code(text):
        if any(what == a or what.endswith(a) or what.endswith(":" + a) for a in answers):
            assert where > exercise and folded, f"{lesson.page.name} shows {what} " + (
                "before its exercise" if where < exercise else "after the exercise but not folded")
    for earlier in LESSONS[:lesson.number - 1]:
        for _, what, folded in shown_code(earlier.page.read_text()):
            assert folded or what not in answers, f"{earlier.page.name} shows {what}, lesson {lesson.number}'s exercise"
    template = lesson.template.read_text()
    assert '"""' in template and "ploc lesson check" in template


IMPORT = re.compile(r"^\s*(?:from\s+(ploc\.[\w.]+)\s+import\s+([\w, ()]+)|import\s+(ploc\.[\w.]+))", re.MULTILINE)


def imported_sources(path) -> dict[str, str]:
    """{module: source} of every PLOC Lab module a file imports by name (what a learner would open next)."""
    import importlib.util

    found = {}
    for m in IMPORT.finditer(path.read_text()):
        names = [m[3]] if m[3] else [m[1]] + [f"{m[1]}.{x.strip()}" for x in m[2].strip("()").split(",")]
        for name in names:
            try:
                spec = importlib.util.find_spec(name)
            except (ImportError, ValueError):
                continue
            if spec is not None and spec.origin and spec.origin.endswith(".py"):
                found[name] = Path(spec.origin).read_text()
    return found


@functools.lru_cache(maxsize=None)
def docs_hooks():
    """docs/tools/hooks.py, whose `ploc:source` directive cuts a symbol's source for a page."""
    return lessons.load_module(LESSONS_ROOT.parent / "docs" / "tools" / "hooks.py", "docs_hooks_for_lessons")


def included_text(text: str) -> str:
    """The code a page includes (`--8<-- "lessons/...:section"` and `ploc:source PATH SYMBOL`, folded
    or not), as the site shows it."""
    shown = [docs_hooks().source_directive(path, symbol)
             for path, symbol in re.findall(r"<!-- ploc:source (\S+) (\S+) -->", text)]
    for path, section in re.findall(r'--8<-- "(lessons/[^":]+)(?::([\w-]+))?"', text):
        source = (LESSONS_ROOT.parent / path).read_text()
        if section:
            source = source.split(f"--8<-- [start:{section}]", 1)[-1].split(f"--8<-- [end:{section}]", 1)[0]
        shown.append(source)
    return "\n".join(shown)


@functools.lru_cache(maxsize=None)
def checker_output(number: int) -> str:
    """Everything `ploc lesson check N` prints for lesson N's quoted wrong variant and its template."""
    lesson = lessons.get(number)
    texts = [check(number, lesson.template, figure=False).report()]
    if lesson.exercise.quoted_wrong:
        texts.append(check(number, WRONG / lesson.exercise.quoted_wrong, figure=False).report())
    return "\n".join(texts)


@pytest.mark.parametrize("lesson", [x for x in LESSONS if x.exercise and x.exercise.answers],
                         ids=lambda x: x.exercise.function)
def test_no_answer_is_reachable_before_its_exercise(lesson):
    """An exercise's answer (its code, an equivalent rule, a module defining it) appears nowhere a
    learner meets before the exercise: earlier pages and the code they include, this page above its
    exercise, the checker's output on earlier exercises, and the modules the earlier lessons' code
    and templates (and this lesson's template) import."""
    ex = lesson.exercise
    answers = [re.compile(a) for a in ex.answers]
    page = lesson.page.read_text()
    places = {f"{lesson.page.relative_to(LESSONS_ROOT)} above its exercise": page[:page.index("## Exercise")]}
    files = [lesson.template] if lesson.template.suffix == ".py" else []
    for earlier in LESSONS[:lesson.number - 1]:
        text = earlier.page.read_text()
        places[str(earlier.page.relative_to(LESSONS_ROOT))] = text
        places[f"code included by {earlier.page.relative_to(LESSONS_ROOT)}"] = included_text(text)
        files.append(earlier.code)
        if earlier.exercise and earlier.exercise.judge is None:
            files.append(earlier.template)
            places[str(earlier.template.relative_to(LESSONS_ROOT))] = earlier.template.read_text()
            places[f"the checker's output for lesson {earlier.number}"] = checker_output(earlier.number)
    places[f"code included by {lesson.page.name} above its exercise"] = included_text(page[:page.index("## Exercise")])
    defines = re.compile(rf"^(?:def|class)\s+{re.escape(ex.function)}\b|^{re.escape(ex.function)}\s*=", re.MULTILINE)
    for file in files:
        for module, source in imported_sources(file).items():
            where = f"{module} (imported by {file.relative_to(LESSONS_ROOT.parent)})"
            assert not defines.search(source), f"{where} defines {ex.function}, lesson {lesson.number}'s answer"
            places[where] = source
    for where, text in places.items():
        for answer in answers:
            hit = answer.search(text)
            assert hit is None, (f"lesson {lesson.number}'s answer ({answer.pattern!r}) is reachable before its "
                                 f"exercise, in {where}: ...{text[max(0, hit.start() - 80):hit.end() + 80]}...")


def test_the_tie_rules_are_taught_where_the_search_first_needs_them():
    """Lesson 3's search meets ties first: its page, above the exercise, says what a tie rule is and
    names both rules (lesson 7's exercise, writing the robust one, stays unanswered)."""
    page = lessons.get(3).page.read_text()
    above = page[:page.index("## Exercise")]
    assert "**tie rule**" in above and "`paper`" in above and "`robust`" in above
    assert "equal in float32 are a tie" in above


def test_lesson_2_states_the_rule_its_exercise_needs():
    for text in (lessons.get(2).page.read_text(), lessons.get(2).template.read_text()):
        assert re.search(r"the lower (?:slot|one)\*{0,2} creates the\s+node", text), text[:200]


def test_lesson_pages_say_how_to_read_them_on_their_own():
    for lesson in LESSONS:
        text = lesson.page.read_text()
        head = text[:text.index("<!-- /standalone -->")]
        assert "<!-- standalone -->" in head and f"site/lessons/{lesson.name}.html" in head, lesson.page


def test_lesson_list_and_json(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "60")  # a narrow terminal: the table wraps, the paths must stay whole
    assert ploc(["lesson", "list"]) == 0
    out = capsys.readouterr().out
    for x in LESSONS:
        assert x.title.split()[0] in out
        assert f"{x.folder.relative_to(LESSONS_ROOT.parent)}/" in out
        if x.exercise:
            assert str(x.template.relative_to(LESSONS_ROOT.parent)) in out
    assert ploc(["lesson", "list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["lessons"]
    assert [r["number"] for r in rows] == list(range(1, len(LESSONS) + 1)) and len(rows) >= 10
    assert {r["number"] for r in rows if r["exercise"]} >= {2, 3, 4, 5, 6, 7}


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
                                lessons.get(6).exercise.plug(solution.pack_key), recorder)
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
def test_checker_passes_the_worked_solution(lesson):
    result = check(lesson.number, lesson.solution, figure=False)
    text = result.report()
    assert result.matches, text
    assert not result.boundary and "boundary cases (your function called directly): all agree" in text
    assert text.count("\n  ok   ") == len(lesson.exercise.runs) + 1 and "FAIL" not in text
    assert "matches the reference on every case, bit for bit" in text


def test_the_cli_passes_a_worked_solution_in_a_child_process(capsys):
    assert ploc(["lesson", "check", "7", str(lessons.get(7).solution)]) == 0
    assert "matches the reference on every case, bit for bit" in capsys.readouterr().out


@pytest.mark.parametrize("lesson", EXERCISES, ids=lambda x: x.exercise.function)
def test_checker_rejects_the_template_helpfully(lesson):
    report = check(lesson.number, lesson.template, figure=False).to_json()
    assert not report["matches"]
    problem = report["problem"]
    assert f"{lesson.exercise.function}() in" in problem and "is not written yet" in problem, problem
    assert "NotImplementedError" in problem and f"ploc lesson check {lesson.number}" in problem, problem


def test_every_wrong_variant_is_listed_and_every_exercise_has_one():
    steps = {x.number for x in EXERCISES}  # a lesson with its own judge (a shader, the capstone) tests its own
    files = {p.name for p in WRONG.glob("lesson*.py") if int(p.name[6:8]) in steps}
    assert files == set(WRONG_VARIANTS), files ^ set(WRONG_VARIANTS)
    assert {int(name[6:8]) for name in files} == {x.number for x in EXERCISES}


@pytest.mark.parametrize("name", sorted(WRONG_VARIANTS))
def test_checker_fails_each_wrong_variant_and_shows_both_values(name, tmp_path):
    number = int(name[6:8])
    picture = tmp_path / "first.png"
    result = check(number, WRONG / name, figure=picture)
    text = result.report()
    assert not result.matches and "FAIL" in text and "not yet" in text.splitlines()[-1], text
    rule, reference, yours = WRONG_VARIANTS[name]
    first = result.boundary[0]
    assert rule in first.rule, f"{name}: the first boundary case should be {rule!r}:\n{text}"
    shown = "\n".join(first.lines())
    assert reference in shown and yours in shown, f"{name}:\n{text}"
    assert f"picture of the first difference: {picture}" in text
    from PIL import Image

    with Image.open(picture) as im:
        assert im.size[0] >= 600 and len(im.convert("RGB").getcolors(1 << 20) or ()) > 10


def teaching_iteration_0(radius: int = 3):
    """Iteration 0 of builtin:teaching worked out here, not read from a trace: each slot's nearest
    neighbour by brute force over its window (numpy float32, the union's surface area in input
    coordinates: the normalised frame is a power-of-two scale, exact in float32, so the argmin is
    the same), ties by the robust rule; then the mutual pairs and, by the prefix scan of lesson 4,
    their new ids. Only the Morton order is taken from the reference (lesson 3's sort)."""
    scene = load_scene("builtin:teaching")
    order = build(scene, Config(radius=radius), impl="vectorized", record=True).trace.arrays["sort/order"]
    boxes = scene.boxes[order].astype(np.float32)
    n = len(boxes)

    def union_area(i: int, j: int) -> np.float32:
        e = np.maximum(boxes[i, 1], boxes[j, 1]) - np.minimum(boxes[i, 0], boxes[j, 0])  # x, y, z extents
        return np.float32(2) * ((e[0] * e[1] + e[1] * e[2]) + e[2] * e[0])

    def nn(i: int, r: int) -> int:
        js = [j for j in range(max(0, i - r), min(n, i + r + 1)) if j != i]
        return min(js, key=lambda j: (union_area(i, j), abs(j - i), (j > i) != (i % 2 == 0)))

    nns = [nn(i, radius) for i in range(n)]
    lower = [i for i in range(n) if nns[nns[i]] == i and i < nns[i]]
    # N leaves take ids N-1 .. 2N-2, so N-1 interior ids are free, counting down from N-2 to the
    # root 0; this iteration's m merges take the top m of them, N-1-m .. N-2, in slot order.
    first_id = (n - 1) - len(lower)
    return nns, lower, first_id, nn


def test_checker_names_the_first_differing_cluster_in_the_pipeline():
    """The pipeline runs still name the first differing iteration, step and cluster (or node)."""
    nns, lower, first_id, nn = teaching_iteration_0()
    assert (lower[0], first_id) == (3, 29) and (nns[21], nn(21, 2)) == (24, 22)
    copies_nn = robust_ranking(1, 33, 4)[0]  # 33 equal copies, r = 4: only the tie rule decides
    swapped_nn = 2  # the swapped parity: odd slot 1 prefers 1 + 1
    # The upper slot merging: slot 3 creates no node, slot 4 does; every new id is the same count
    # of merges, so the first difference is the merge flag of slot 3, not a shifted id elsewhere.
    cases = {2: ("builtin:teaching", f"first differing cluster: iteration 0, step mutual_merges, cluster {lower[0]}: "
                                     "merging is True in the reference, False in yours"),
             # the window one short on each side: r - 1 = 2
             3: ("builtin:teaching", f"first differing cluster: iteration 0, step nearest_neighbours, cluster 21: nn is {nns[21]} "
                                     f"in the reference, {nn(21, 2)} in yours"),
             7: ("builtin:copies:n=33", f"first differing cluster: iteration 0, step nearest_neighbours, cluster 1: nn is "
                                        f"{copies_nn} in the reference, {swapped_nn} in yours")}
    for number, (scene, expected) in cases.items():
        (wrong,) = [WRONG / n for n in WRONG_VARIANTS if n.startswith(f"lesson{number:02d}_")
                    and "too_narrow" not in n and "float64" not in n]
        result = check(number, wrong, figure=False)
        first = result.cases[0]
        assert first.case.scene == scene and not first.matches and expected in first.summary, result.report()
    result = check(4, WRONG / "lesson04_forgets_new_node.py", figure=False)
    assert "iteration 0, cluster 3: next_position sends slot 3 to position 3" in result.report()


def test_a_pipeline_divergence_is_drawn_side_by_side(tmp_path, monkeypatch):
    """A step right on every boundary but wrong in a scene: the picture is the two runs, from ploc.viz."""
    mine = tmp_path / "radius_plus_one.py"
    mine.write_text("from ploc.lessons.helpers import distance\n\n"
                    "def nearest_neighbour(i, boxes, radius, ties, tie_key):\n"
                    "    if len(boxes) < 30:\n"
                    "        radius = radius  # small arrays: right\n"
                    "    else:\n"
                    "        radius = radius + 1  # large ones: one slot too far\n"
                    "    window = [j for j in range(max(0, i - radius), min(len(boxes), i + radius + 1)) if j != i]\n"
                    "    j = min(window, key=lambda j: (distance(boxes[i], boxes[j]), tie_key(i, j, ties)))\n"
                    "    return j, distance(boxes[i], boxes[j])\n")
    from ploc.lessons.checker import figure as checker_figure

    panels = []
    draw_panel = checker_figure._panel
    monkeypatch.setattr(checker_figure, "_panel", lambda ax, trace, view, step, options: panels.append(
        (view, draw_panel(ax, trace, view, step, options), ax.get_title())) or panels[-1][1])
    result = check(3, mine, figure=tmp_path / "runs.png")
    assert not result.boundary and not result.matches, result.report()
    assert result.figure == str(tmp_path / "runs.png") and (tmp_path / "runs.png").stat().st_size > 10_000
    # Both runs as the window strip (yours used to fall back to a simpler view: its nn lies one slot
    # past the window, which the strip now draws as an arc marked "outside its window").
    assert [(asked, shown) for asked, shown, _ in panels] == [("window", "window")] * 2, panels
    assert "OUTSIDE its window" in panels[1][2] and "OUTSIDE" not in panels[0][2], panels


def test_an_infinite_loop_stops_with_a_clear_message(tmp_path):
    mine = tmp_path / "loop.py"
    mine.write_text("def merges_at(i, nn):\n    while True:\n        pass\n")
    start = time.perf_counter()
    result = check(2, mine, figure=False, seconds=0.2)
    assert time.perf_counter() - start < 20
    text = result.report()
    assert not result.matches
    assert "raised TimeLimit: merges_at()(0, [1, 0]) did not return within 0.2 s: an infinite loop" in text, text


def test_the_time_limit_keeps_an_outer_timer():
    """A test runner's own SIGALRM timer survives the checker's per-call limit."""
    import signal

    from ploc.lessons.checker.limits import guarded

    fired = []
    previous = signal.signal(signal.SIGALRM, lambda *_: fired.append(True))
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.5)
        assert guarded(lambda x: x + 1, "f()")(1) == 2
        assert 0 < signal.getitimer(signal.ITIMER_REAL)[0] <= 0.5
        time.sleep(0.7)
        assert fired
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def test_a_loop_that_catches_exception_still_stops(tmp_path):
    mine = tmp_path / "stubborn.py"
    mine.write_text("def tie_key(i, j, ties):\n    while True:\n        try:\n            pass\n"
                    "        except Exception:\n            pass\n")
    result = check(7, mine, figure=False, seconds=0.1)
    assert not result.matches and "did not return within 0.1 s" in result.report()


def test_system_exit_never_passes(tmp_path, capsys):
    at_import = tmp_path / "exits.py"
    at_import.write_text("import sys\nsys.exit(0)\n")
    in_call = tmp_path / "exits_in_call.py"
    in_call.write_text("def merges_at(i, nn):\n    raise SystemExit(0)\n")
    hard = tmp_path / "hard_exit.py"
    hard.write_text("import os\n\ndef merges_at(i, nn):\n    os._exit(0)\n")
    result = check(2, at_import, figure=False)
    assert not result.matches and "could not be imported: LearnerExit" in result.problem
    result = check(2, in_call, figure=False)
    assert not result.matches and "raised SystemExit(0)" in result.report()
    for path in (at_import, in_call, hard):
        assert ploc(["lesson", "check", "2", str(path)]) == 1, path
    out = capsys.readouterr().out
    assert "ended the process (os._exit? a crash?); that never counts as a pass" in out


def test_prints_in_a_learners_file_keep_the_json_clean(tmp_path, capsys):
    mine = tmp_path / "chatty.py"
    mine.write_text(lessons.get(2).solution.read_text() + "\nprint('hello from the learner')\n")
    assert ploc(["lesson", "check", "2", str(mine), "--json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["matches"] and "hello from the learner" in out.err


def test_the_reference_itself_imported_is_not_an_answer(tmp_path):
    mine = tmp_path / "borrowed.py"
    mine.write_text("from ploc.reference.spec.sequential import tie_key\n")
    result = check(7, mine, figure=False)
    assert not result.matches and "is not written there" in result.problem and "sequential" in result.problem


def test_save_trace_writes_runs_that_view_compare_and_debug_open(tmp_path, capsys):
    from ploc.reference import Trace

    out = tmp_path / "mine.trace"
    assert ploc(["lesson", "check", "3", str(WRONG / "lesson03_window_one_short.py"), "--save-trace", str(out),
                 "--figure", str(tmp_path / "f.png")]) == 1
    text = capsys.readouterr().out
    reference = tmp_path / "mine.reference.trace"
    assert f"ploc compare {reference} {out}" in text and f"ploc view {out}" in text and f"ploc debug {reference} {out}" in text
    mine, ref = load_trace(out), load_trace(reference)
    assert mine.meta["execution"].startswith("lesson 3") and mine.meta["primitives"] == ref.meta["primitives"]
    assert ploc(["view", str(out), "--step", "search:0", "--cluster", "21", "--save", str(tmp_path / "v.png")]) == 0
    assert (tmp_path / "v.png").stat().st_size > 10_000
    assert ploc(["compare", str(reference), str(out)]) == 1
    assert "step nearest_neighbours, cluster 21" in capsys.readouterr().out
    assert ploc(["lesson", "check", "3", str(lessons.get(3).solution), "--save-trace", str(out)]) == 0
    assert ploc(["compare", str(reference), str(out)]) == 0


def test_checker_shows_the_learners_line_when_it_raises(tmp_path):
    mine = tmp_path / "ties.py"
    mine.write_text("def tie_key(i, j, ties):\n    return (abs(j - i), undefined_name)\n")
    text = check(7, mine, figure=False).report()
    assert "raised NameError: name 'undefined_name' is not defined at line 2" in text
    assert "stopped in iteration 0" in text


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
    result = check(5, mine, figure=False)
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
    # "The iterations tend to rise with r, but not step by step": the page's numbers, from the runs.
    iterations = {r: row["iterations"] for r, row in zip(radii, room)}
    assert (iterations[1], iterations[25]) == (26, 40) and iterations[50] == 37 < iterations[25]
    assert code.measure("builtin:room", (100,), repeats=1)[0]["iterations"] == 42
    plane = {r: row["iterations"] for r, row in zip((1, 50), code.measure("builtin:airplane", (1, 50), repeats=1))}
    assert plane == {1: 21, 50: 32}


def test_claims_of_lesson_4():
    """The page's reading of iteration 0 ("slot 3 picked 4 ... creates node 29, the first id of
    this iteration's ten merges"), worked out independently, and the reference's trace agrees."""
    nns, lower, first_id, _ = teaching_iteration_0()
    assert (nns[1], nns[3], nns[4]) == (3, 4, 3) and (lower[0], first_id, len(lower)) == (3, 29, 10)
    trace = build(load_scene("builtin:teaching"), Config(radius=3), impl="sequential", record=True).trace
    it = trace.iteration(0)
    assert it["nn"].tolist() == nns
    assert it["new_node"][3] == first_id and it["next_position"][4] == -1
    assert np.flatnonzero(it["new_node"] >= 0).tolist() == lower
    # The second part of the output builds at another radius, and says so.
    assert "at the default radius r = 14 with adaptive leaves (not the r = 3 above)" in lesson_output(4)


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
    # The fixed policy: collapsible by size, whatever the costs; C(v) is then the (dearer) leaf cost.
    assert code.dearer_leaves("builtin:teaching", "4") == (26, 9)


def test_claims_of_lesson_7():
    code = lessons.load_code(7)
    for n, paper, robust in code.iterations_per_rule():
        assert paper == n - 1 and robust == int(np.log2(n)), (n, paper, robust)
    # 8 copies, r = 4, every distance equal. paper: the lowest slot of the window, i.e. max(0, i - 4),
    # or slot 1 for slot 0 itself. robust: the first of the hand ranking (offset 1, parity).
    paper = [max(0, i - 4) if i != 0 else 1 for i in range(8)]
    assert paper == [1, 0, 0, 0, 0, 1, 2, 3] and code.first_iteration(8, "paper").tolist() == paper
    robust = [robust_ranking(i, 8, 4)[0] for i in range(8)]
    assert robust == [1, 0, 3, 2, 5, 4, 7, 6] and code.first_iteration(8, "robust").tolist() == robust
    assert all(topology and boxes for _, topology, boxes in code.same_tree_when_scaled("builtin:teaching"))
    raw = code.raw_areas()
    assert raw["huge, extent 3e38"][0] == np.inf and raw["tiny, extent 1e-30"][0] == 0.0
    assert all(np.isfinite(v[2]) and v[2] > 0 for v in raw.values())


def test_claims_of_lesson_8():
    code = lessons.load_code(8)
    config = Config(radius=4)
    good = build(load_scene("builtin:random:n=300"), config, impl="sequential", record=True).trace
    d = compare_traces(good, code.buggy_trace("builtin:random:n=300", config))
    assert (d.iteration, d.step) == (0, "nearest_neighbours")
    assert int(good.iteration(0)["nn"][d.index]) - d.index == config.radius  # "at offset +4"
    path = code.lineage(good, 0)
    assert len(path) == good.iterations and path[-1][2] in (1, 2)


def test_claims_of_lesson_9(tmp_path):
    """The SAH ranks the trees as the traced rays do; the heatmaps are drawn."""
    code = lessons.load_code(9)
    rows = code.trace_trees(width=32)
    by = {r["tree"]: r for r in rows}
    assert code.rank_agreement(rows), [(r["tree"], r["sah"], r["measured"]) for r in rows]
    assert by["PLOC r = 14"]["sah"] < by["PLOC r = 1"]["sah"] < by["LBVH"]["sah"]
    assert by["PLOC r = 14"]["measured"] < by["LBVH"]["measured"]
    assert all(r["visit_image"].shape == (32, 32) and r["visit_image"].max() > 5 for r in rows)
    (path,) = code.figures(tmp_path, rows)
    from PIL import Image

    with Image.open(path) as im:
        assert im.size[0] > 800 and len(im.convert("RGB").getcolors(1 << 20) or ()) > 50


def test_claims_of_lesson_9_on_another_scene():
    """`ploc lesson run 9 builtin:room`, as the page offers: there the two rankings disagree."""
    out = lesson_output(9, "builtin:room")
    assert "builtin:room (4,548 triangles)" in out and out.rstrip().endswith("measured ray cost: False"), out


def test_claims_of_lesson_10_side_by_side():
    """On lesson 9's airplane the builders rank as lesson 9 says: LBVH, then PLOC r = 1, then r = 14
    near the greedy tree; the heap builds the greedy tree exactly."""
    out = lesson_output(10)
    sah = {m[1].split(" (")[0].strip(): float(m[2]) for m in re.finditer(r"^  (.{58}) +(\d+\.\d+) ", out, re.M)}
    assert sah["LBVH"] > sah["PLOC r = 1"] > sah["PLOC r = 14"] > sah["exact"] >= sah["full sweep SAH"], sah
    assert sah["PLOC r = 14"] / sah["exact"] < 1.05
    heap, exact = re.search(r"SAH (\d+\.\d+); the exact greedy builder, SAH (\d+\.\d+)", out).groups()
    assert heap == exact


def test_claims_of_lesson_10(monkeypatch):
    """Walter et al.'s heap builds the greedy tree in n - 1 steps; a builder not registered is absent."""
    code = lessons.load_code(10)
    scene = load_scene("builtin:random:n=60")
    sah, steps = code.locally_ordered(scene.boxes)
    exact = build(scene, Config(), impl="exact").sah_cost()
    # n - 1 merges for n = 60 primitives, one per heap step; the exact greedy tree (lesson 2) is the oracle.
    assert steps == len(scene.boxes) - 1 == 59 and abs(sah - exact) <= 1e-9 * exact, (sah, exact)
    from ploc.reference.tools import executions

    registry = {k: v for k, v in executions.REGISTRY.items() if k not in ("hploc", "aac-fast")}
    monkeypatch.setattr(executions, "REGISTRY", registry)
    rows = {r["builder"].split(" (")[0]: r for r in code.compare("builtin:random:n=60")}
    assert "absent" in rows["H-PLOC"] and "absent" in rows["AAC fast"]
    assert abs(rows["PLOC r = 14"]["sah"] / rows["exact"]["sah"] - 1) < 0.05


# ---------------------------------------------------------------------------------------------
# The checker's own boundaries: precision, pictures, messages, files, output and option values

@pytest.mark.parametrize("number,name", [(3, "lesson03_float64_distance.py"), (5, "lesson05_float64_costs.py")])
def test_a_solution_deciding_in_float64_fails_and_is_told_so(number, name):
    """The float32 contract: a float32 tie that exact arithmetic breaks, and an order float32
    rounding inverts, both catch a step that decides in float64, and say that is what it did."""
    result = check(number, WRONG / name, figure=False)
    assert not result.matches
    cases = {p.rule.split(". Rule:")[0]: p for p in result.boundary}
    tie = next(p for c, p in cases.items() if "tie in float32" in c or "float32 tie" in c)
    order = next(p for c, p in cases.items() if "float32 rounding inverts" in c)
    for probe in (tie, order):
        assert "exact or float64" in probe.got and "float32" in probe.got, probe.lines()
    assert "(c_i * area) * n" not in result.report() or number == 5  # each exercise its own hints


def test_the_float32_cases_are_what_they_claim():
    """The boxes and costs of the float32 cases, checked with exact arithmetic (fractions)."""
    from fractions import Fraction

    from ploc.lessons.helpers import distance as helper_distance
    from ploc.reference.spec.sequential import distance

    search = importlib.import_module(lessons.get(3).package + ".checks")
    tie, inverted = [boxes for _, boxes, *_ in search.float32_cases()]
    assert distance(tie[1], tie[0]) == distance(tie[1], tie[2])
    assert search.exact_distance(tie[1], tie[2]) < search.exact_distance(tie[1], tie[0])
    assert distance(inverted[1], inverted[2]) < distance(inverted[1], inverted[0])
    assert search.exact_distance(inverted[1], inverted[0]) < search.exact_distance(inverted[1], inverted[2])
    collapse = importlib.import_module(lessons.get(5).package + ".checks")
    from ploc.reference.spec.collapse import collapse_decision

    for args, tie_in_float32 in ((collapse.FLOAT32_TIE, True), (collapse.FLOAT32_ORDER, False)):
        leaf, interior, _ = collapse_decision(*args, collapse.C_T, collapse.C_I, None)
        exact_leaf, exact_interior = collapse.exact_costs(*args, collapse.C_T, collapse.C_I)
        assert (leaf == interior) == tie_in_float32 and (leaf < interior) != (exact_leaf < exact_interior)
        assert exact_leaf != exact_interior and Fraction(float(interior)) != exact_interior
    # The learners' helper is the specification's distance, bit for bit (signed zeros included).
    rng = np.random.default_rng(7)
    for _ in range(2000):
        a, b = (tuple(np.float32(v) for v in rng.choice([-0.0, 0.0, 0.25, -1.5, 3.0], 6)) for _ in range(2))
        assert np.float32(helper_distance(a, b)).view(np.uint32) == np.float32(distance(a, b)).view(np.uint32)


def test_each_check_draws_its_picture_in_a_folder_of_its_own():
    wrong = WRONG / "lesson02_upper_slot_merges.py"
    first, second = (Path(check(2, wrong).figure) for _ in range(2))
    try:
        assert first != second and first.parent != second.parent and first.is_file() and second.is_file()
        assert first.parent.name.startswith("ploc-lesson-02-check-")
    finally:
        for p in (first, second):
            p.unlink(missing_ok=True)
            p.parent.rmdir()


def test_coincident_boxes_are_drawn_apart(tmp_path):
    """A tie between two copies: the learner's choice is drawn inset inside the reference's, and
    the picture says the boxes are the same."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    from ploc.lessons.checker import figure

    same = [0.0, 0.0, 0.0, 1.0, 1.0, 0.0]
    picture = {"boxes": [same, [2.0, 0.0, 0.0, 3.0, 1.0, 0.0], same], "i": 1, "radius": 1, "reference": 0, "yours": 2}
    ax = Figure().subplots()
    figure._window(ax, picture)
    rects = [r for r in ax.patches if isinstance(r, Rectangle)]
    assert rects[0].get_xy() != rects[2].get_xy() and rects[2].get_width() < rects[0].get_width()
    assert "slots 0 and 2 are the same box" in " ".join(ax.get_xlabel().split())


def test_whole_build_messages_name_the_real_cause(tmp_path):
    """An emptied slot given a position is told it was emptied (its cluster merged into the pair's
    node), not that it "is now" its old node."""
    mine = tmp_path / "swapped.py"
    mine.write_text("def compaction(clusters, nn, new_node):\n"
                    "    position, kept = [-1] * len(clusters), []\n"
                    "    for i in range(len(clusters)):\n"
                    "        lower = new_node[i] >= 0\n"
                    "        upper = nn[nn[i]] == i and new_node[nn[i]] >= 0\n"
                    "        if upper:  # the pair's new node, but in the upper slot's place\n"
                    "            position[i] = len(kept)\n"
                    "            kept.append(new_node[nn[i]])\n"
                    "        elif not lower:\n"
                    "            position[i] = len(kept)\n"
                    "            kept.append(clusters[i])\n"
                    "    return position, kept\n")
    text = check(4, mine, figure=False).report()
    assert ("next_position sends slot 4 to position 3, but slot 4 is emptied: its cluster 43 merged with slot 3's "
            "into node 29") in text, text
    assert "is now node" not in text


def test_a_missed_merge_is_named_at_its_slot_not_where_ids_shifted(tmp_path):
    """A merge rule right everywhere but at the last pair of teaching's iteration 0: one merge fewer
    shifts every new id, so the first differing id is slot 3's, whose merge is right; the checker
    names the slot whose flag differs and says why the ids moved."""
    nns, lower, first_id, _ = teaching_iteration_0()
    mine = tmp_path / "misses_one.py"
    mine.write_text("def merges_at(i, nn):\n"
                    f"    if len(nn) == {len(nns)} and i == {lower[-1]}:\n"
                    "        return False\n"
                    "    return nn[nn[i]] == i and i < nn[i]\n")
    result = check(2, mine, figure=False)
    first = result.cases[0]
    assert not result.boundary and not first.matches, result.report()
    assert first.summary.endswith(f"cluster {lower[-1]}: merging is True in the reference, False in yours"), first.summary
    assert f"first: slot {lower[0]}" in first.details[0] and "only because ids are counted" in first.details[0]


def test_a_run_that_goes_on_too_long_is_compared_where_it_left_the_reference(tmp_path):
    """A key that ties every candidate (the lowest slot wins: one merge per iteration on copies)
    runs far past the reference's iteration count; the report names its first divergence, in the
    steps' vocabulary, not only that it took too long."""
    from ploc.reference.spec.compare import PLACES
    from ploc.reference.spec.steps import STEPS

    mine = tmp_path / "flat.py"
    mine.write_text("def tie_key(i, j, ties):\n    return (j,)\n")
    result = check(7, mine, figure=False)
    copies = result.cases[0]
    assert copies.summary.startswith("stopped in iteration") and "needed more than" in copies.details[0]
    assert "first differing cluster: iteration 0, step nearest_neighbours" in copies.details[1], copies.details
    for case in result.cases:
        assert case.divergence is None or case.divergence.step in STEPS + PLACES, case.divergence


def test_lesson_8_leaves_the_files_it_names(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert ploc(["lesson", "run", "8"]) == 0
    out = capsys.readouterr().out
    good, bad = Path("ploc-lesson-08") / "good.trace", Path("ploc-lesson-08") / "buggy.trace"
    assert f"-o {good}" in out and f"ploc compare {good} {bad}" in out and f"ploc view {good}" in out
    assert load_trace(tmp_path / good).iterations > 0 and load_trace(tmp_path / bad).execution == "buggy"
    assert ploc(["compare", str(good), str(bad)]) == 1


def test_lesson_8_calls_the_tools_not_the_cli():
    text = lessons.get(8).code.read_text()
    assert "ploc.reference.cli" not in text


LOUD_PROGRAM = r"""
import re, sys
from ploc.lessons.checker.isolation import check_isolated
result = check_isolated(2, sys.argv[1])
# VmHWM: this process's own peak (ru_maxrss would count the forking parent's memory before exec).
peak = re.search(r"VmHWM:\s+(\d+) kB", open("/proc/self/status").read())[1]
print(result["matches"], peak, file=sys.__stdout__)
"""


def test_a_learners_huge_or_broken_output_is_bounded_and_shown(tmp_path):
    """300 MB printed by the learner's file: the parent keeps a head and a tail of it (its peak
    memory stays far below the output's size); bytes that are not UTF-8 and lone surrogates print."""
    import subprocess
    import sys

    loud = tmp_path / "loud.py"
    loud.write_text(lessons.get(2).solution.read_text() + 'import sys\nline = "x" * 999 + "\\n"\n'
                    "for _ in range(300_000):\n    sys.stdout.write(line)\n"
                    'sys.stdout.buffer.write(b"\\xff\\xfe not utf-8\\n")\nprint("\\udcff a lone surrogate")\n')
    done = subprocess.run([sys.executable, "-c", LOUD_PROGRAM, str(loud)], capture_output=True, timeout=120)
    matches, peak_kib = done.stdout.decode().split()
    assert matches == "True", done.stderr[-2000:]
    assert int(peak_kib) < 150 * 1024, f"the parent peaked at {int(peak_kib) // 1024} MiB for 300 MB of output"
    shown = done.stderr.decode("utf-8")
    assert len(shown) < 200_000 and "bytes of your program's output left out" in shown
    assert "\ufffd\ufffd not utf-8" in shown and "\\udcff a lone surrogate" in shown


@pytest.mark.parametrize("value", ["1e-9", "-1", "nan", "inf", "-inf", "2e9", "soon"])
def test_time_limits_that_are_no_time_limit_are_refused_in_one_line(value, capsys):
    with pytest.raises(SystemExit) as refused:  # argparse's usage error: exit 2, before any work
        ploc(["lesson", "check", "2", str(lessons.get(2).solution), f"--time-limit={value}"])
    assert refused.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "is not a time limit" in err and value in err, err


def test_save_trace_never_writes_over_an_input(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    mine = tmp_path / "mine.reference.py"
    mine.write_text(lessons.get(2).solution.read_text())
    before = mine.read_bytes()
    # The reference's trace is derived from --save-trace: mine.py -> mine.reference.py, the input.
    assert ploc(["lesson", "check", "2", "mine.reference.py", "--save-trace", "mine.py"]) == 2
    err = capsys.readouterr().err
    assert "mine.reference.py" in err and "is an input" in err and len(err.strip().splitlines()) == 1
    assert ploc(["lesson", "check", "2", "mine.reference.py", "--save-trace", "mine.reference.py"]) == 2
    assert mine.read_bytes() == before and not (tmp_path / "mine.py").exists()
    from ploc.reference.spec.errors import PlocError

    with pytest.raises(PlocError, match="is an input"):
        check(2, mine, save_trace=tmp_path / "mine.py", figure=False)
    assert mine.read_bytes() == before


def test_a_learners_file_named_like_an_option_is_a_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "-h").write_text(lessons.get(2).solution.read_text())
    assert ploc(["lesson", "check", "2", "--", "-h"]) == 0
    assert "from -h against the reference" in capsys.readouterr().out
    assert ploc(["lesson", "check", "2", "./-h", "--json"]) == 0
