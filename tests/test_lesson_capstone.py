"""Lesson 12's capstone, the whole PLOC loop: the worked solution matches every run's whole trace,
every deliberately wrong loop fails at the step, iteration and slot of its mistake with the
words that explain it, the traces of the first failure are saved where the report says and open
in `ploc view` at that step, and loops that cannot go on (no merge, an exception) end with a
message naming the earliest difference."""

from __future__ import annotations

from pathlib import Path

import pytest

from ploc.lessons.lesson12_capstone import loop_judge
from ploc.lessons.lesson12_capstone.checks import RUNS, judge
from ploc.reference.io.traces import load_trace

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = ROOT / "lessons" / "solutions"
WRONG = SOLUTIONS / "wrong"


def test_the_worked_solution_matches_every_run():
    result = judge(12, SOLUTIONS / "lesson12_ploc_loop.py", {})
    assert result.matches, result.report()
    assert len(result.cases) == len(RUNS) and result.traces == {}
    assert any(str(c.run).startswith("builtin:ant") for c in result.cases)  # the real mesh


# Each wrong loop: the first failing run, its first divergence, and the words of its hint.
WRONG_LOOPS = {
    "lesson12_ids_count_up.py": ("builtin:teaching (r = 3", "iteration 0, step mutual_merges, cluster 3: new_node",
                                 "in slot order (an exclusive scan"),
    "lesson12_sort_ties_reversed.py": ("builtin:copies:n=33 (r = 4, ties paper)", "step sort, position 0: order",
                                       "equal codes keep their input order"),
    "lesson12_new_nodes_last.py": ("builtin:teaching (r = 3", "iteration 0, step compaction, cluster 3: next_position",
                                   "keeps the surviving slots in their order"),
    "lesson12_float64_distance.py": ("builtin:teaching (r = 3", "step nearest_neighbours, cluster 3: distance",
                                     "ulp apart: the distance must be the given distance(a, b)"),
    "lesson12_window_one_short.py": ("builtin:teaching (r = 3", "step nearest_neighbours, cluster 21: nn",
                                     "is at an end of the window"),
    "lesson12_radius_fixed.py": ("builtin:random:n=200 (r = 16, ties robust, radius grow)",
                                 "step nearest_neighbours, cluster 0: nn", "(r = 1, 200 clusters)"),
}


@pytest.mark.parametrize("name", sorted(WRONG_LOOPS))
def test_every_wrong_loop_fails_where_its_mistake_is(name):
    result = judge(12, WRONG / name, {})
    report = result.report()
    assert not result.matches, report
    run, where, words = WRONG_LOOPS[name]
    failing = [c for c in result.cases if not c.matches]
    assert str(failing[0].run).startswith(run), report
    assert where in failing[0].summary, report
    assert words in report, report
    assert Path(result.traces["reference"]).is_file()
    assert f"ploc view {result.traces['yours'] if 'yours' in result.traces else result.traces['reference']}" in report


def test_the_float32_scenes_catch_a_loop_that_decides_in_float64():
    result = judge(12, WRONG / "lesson12_float64_distance.py", {})
    tie = next(c for c in result.cases if str(c.run).startswith("float32 tie"))
    order = next(c for c in result.cases if str(c.run).startswith("float32 order"))
    assert "nn is 2 in yours, 0 in the reference's" in tie.summary
    assert any("in exact arithmetic the two differ" in d for d in tie.details), tie.details
    assert any("in exact arithmetic slot 2 is nearer" in d for d in order.details), order.details


def test_the_first_failure_opens_in_ploc_view_at_its_step(tmp_path):
    """The saved traces are real traces: ploc view draws the learner's at the first difference."""
    from ploc.reference.cli.main import main

    out = tmp_path / "mine.trace"
    result = judge(12, WRONG / "lesson12_ids_count_up.py", {"save_trace": str(out)})
    assert result.traces["yours"] == str(out) and (tmp_path / "mine.reference.trace").is_file()
    assert result.traces["open"] == ["ploc", "view", str(out), "--step", "mutual_merges:0", "--cluster", "3"]
    assert load_trace(out).iterations == load_trace(tmp_path / "mine.reference.trace").iterations
    png = tmp_path / "first.png"
    assert main(["view", *result.traces["open"][2:], "--save", str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_a_loop_that_merges_nothing_is_stopped_with_the_earliest_difference(tmp_path):
    mine = tmp_path / "stuck.py"
    mine.write_text((SOLUTIONS / "lesson12_ploc_loop.py").read_text().replace(
        "merging = [nn[nn[i]] == i and i < nn[i] for i in range(len(clusters))]",
        "merging = [False] * len(clusters)"))
    result = judge(12, mine, {})
    first = result.cases[0]
    assert not first.matches and "step mutual_merges" in first.summary, first.summary
    assert any("merged no pair of clusters, so your loop would never end" in d for d in first.details), first.details


def test_an_exception_names_the_learners_line_and_the_difference_before_it(tmp_path):
    mine = tmp_path / "raises.py"
    text = (SOLUTIONS / "lesson12_ploc_loop.py").read_text()
    mine.write_text(text.replace("        k += 1\n", "        k += 1\n        if k == 2:\n            raise KeyError(k)\n"))
    outcome = loop_judge.judge_run(__import__("runpy").run_path(str(mine))["ploc_loop"], RUNS[0], path=mine)
    assert outcome.summary == "raised KeyError in iteration 2", outcome.summary
    line = next(k for k, t in enumerate(mine.read_text().split("\n"), 1) if "raise KeyError" in t)
    assert f"(raises.py line {line}, in ploc_loop)" in outcome.details[0]


def test_the_template_says_it_is_not_written_yet():
    result = judge(12, ROOT / "lessons" / "lesson12_capstone" / "exercise.py", {})
    assert not result.matches and "is not written yet" in result.problem


def test_a_loop_that_never_returns_is_stopped_by_the_time_limit(tmp_path):
    mine = tmp_path / "endless.py"
    mine.write_text((SOLUTIONS / "lesson12_ploc_loop.py").read_text().replace(
        "    log.morton(frame, codes, order)\n", "    log.morton(frame, codes, order)\n    while True:\n        pass\n"))
    outcome = loop_judge.judge_run(__import__("runpy").run_path(str(mine))["ploc_loop"], RUNS[0], seconds=1.0)
    assert outcome.summary == "did not finish" and "did not return within 1 s" in outcome.details[0]


def test_ploc_lesson_check_open_hands_the_first_difference_to_ploc_view(tmp_path, monkeypatch, capsys):
    """`--open` runs the `ploc view` command the report prints (here without a display, so view
    answers with its one-line refusal: the command reached it, at the difference's step)."""
    from ploc.reference.cli.main import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    code = main(["lesson", "check", "12", str(WRONG / "lesson12_ids_count_up.py"), "--open"])
    out, err = capsys.readouterr()
    assert code == 1 and "FAIL builtin:teaching (r = 3" in out
    assert "opening: ploc view " in err and "--step mutual_merges:0 --cluster 3" in err, err
    assert "ploc view needs a display" in err
