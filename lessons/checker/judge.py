"""`check`: judge a learner's function for one lesson, directly and inside the reference pipeline.

Everything about the exercise comes from its declaration (the lesson's checks.py): the boundary
cases (`probe`) call the function directly on the inputs where its step is easy to get wrong; the
pipeline runs (`runs`, checker/runs.py) run it inside the specification's build and compare
trace against trace. An exercise that is no Python step gives its own `judge`.
"""

from __future__ import annotations

from pathlib import Path

from ploc.lessons.checker import figure as pictures
from ploc.lessons.checker import runs as pipeline_runs
from ploc.lessons.checker import traces
from ploc.lessons.checker.learner import Unusable, load
from ploc.lessons.checker.limits import DEFAULT_SECONDS, guarded
from ploc.lessons.checker.report import CheckResult
from ploc.reference.spec.errors import PlocError


def exercise_of(number: int):
    from ploc.lessons import LESSONS, get

    lesson = get(number)
    if lesson.exercise is None:
        raise PlocError(f"lesson {number} has no exercise; lessons with exercises: "
                        f"{', '.join(str(x.number) for x in LESSONS if x.exercise)}")
    return lesson, lesson.exercise


def relative(p: Path | None) -> str:
    from ploc.lessons import ROOT

    return str(p.relative_to(ROOT.parent)) if p else "?"


def check(number: int, path: str | Path, save_trace: str | Path | None = None, figure: str | Path | bool | None = None,
          seconds: float = DEFAULT_SECONDS) -> CheckResult:
    """Judge FILE's function for lesson `number`. `figure`: a PNG path, None for a new file of this
    run's own (checker/figure.py), False for none. `save_trace`: where to write the learner's run."""
    lesson, exercise = exercise_of(number)
    path = Path(path)
    if not path.is_file():
        raise PlocError(f"{path}: file not found (start from {relative(lesson.template)})")
    if save_trace is not None:
        traces.derived_paths(save_trace, [path])
    if exercise.judge is not None:
        return exercise.judge(number, path, {"save_trace": save_trace, "figure": figure, "seconds": seconds})
    name = exercise.function
    result = CheckResult(number, name, str(path), [])

    references = [pipeline_runs.reference(case) for case in exercise.runs]  # before the learner's file runs
    try:
        function = load(path, number, name, relative(lesson.template), 10 * seconds)
    except Unusable as e:
        result.problem = str(e)
        return result
    mine = guarded(function, f"{name}()", seconds)

    result.boundary = exercise.probe(mine)
    result.boundary_count = exercise.covers()
    unwritten = next((p for p in result.boundary if p.got.startswith("raised NotImplementedError")), None)
    if unwritten is not None:
        result.problem = (f"{name}() in {path} is not written yet: it {unwritten.got.split(': ', 1)[0]}; "
                          f"fill in its body, then run `ploc lesson check {number} {path}` again")
        result.boundary = []
        return result

    steps = exercise.plug(mine)
    runs = []
    for ref in references:
        outcome, trace = pipeline_runs.check_case(ref, steps, path, exercise)
        result.cases.append(outcome)
        runs.append((ref, outcome, trace))

    if figure is not False:
        result.figure = pictures.picture(result, runs, number, figure)
    if save_trace is not None:
        traces.save(result, runs, Path(save_trace))
    return result
