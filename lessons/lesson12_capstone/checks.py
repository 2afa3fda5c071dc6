"""The capstone of lesson 12, the whole PLOC loop: its runs and its judge (loop_judge.py), which runs
the learner's loop on each scene, turns what it logged into a trace and compares the trace whole.

The runs: the teaching scene under both tie rules and two radii, copies (equal Morton codes, so
the sort's tie order shows, and equal distances everywhere), a 3D city, a radius that grows over
the iterations, the two three-box scenes where float32 and exact arithmetic disagree (lesson 11),
and a real mesh (pyvista's ant, 912 triangles).
"""

from __future__ import annotations

from pathlib import Path

from ploc.lessons.declaration import Exercise
from ploc.lessons.lesson11_gpu_exercise.checks import FLOAT32_ORDER, FLOAT32_TIE
from ploc.lessons.lesson12_capstone.loop_judge import RUN_SECONDS, Outcome, Run, judge_run, save_first_failure

RUNS = (
    Run("builtin:teaching", dict(radius=3)),
    Run("builtin:teaching", dict(radius=1, ties="paper")),
    Run("builtin:teaching", dict(radius=3, leaves="adaptive")),
    Run("builtin:copies:n=33", dict(radius=4, ties="paper")),
    Run("builtin:copies:n=33", dict(radius=4)),
    Run("builtin:city:n=6", dict(radius=14)),
    Run("builtin:random:n=200", dict(radius=16, radius_schedule="grow")),
    Run("float32 tie: d(1, 0) = d(1, 2) in float32, not exactly", dict(radius=1), FLOAT32_TIE),
    Run("float32 order: d(1, 0) < d(1, 2) in float32, > exactly", dict(radius=1), FLOAT32_ORDER),
    Run("builtin:ant", dict(radius=14)),
)


def judge(number: int, path, options=None):
    """The CheckResult of the learner's loop (what `ploc lesson check 12 FILE` reports)."""
    from ploc.lessons import load_module
    from ploc.lessons.checker.limits import LearnerExit, TimeLimit, guarded_import
    from ploc.lessons.lesson12_capstone.report import LoopCheck

    options = options or {}
    get = options.get if isinstance(options, dict) else lambda k, d=None: getattr(options, k, d)
    path = Path(path)
    result = LoopCheck(number, "ploc_loop", str(path))
    try:
        module = guarded_import(lambda: load_module(path.resolve(), "learner_lesson_12"), path.name, 20.0)
    except (TimeLimit, LearnerExit, Exception) as e:  # the learner's file: any error is theirs to see
        result.problem = f"{path} could not be imported: {type(e).__name__}: {e}"
        return result
    function = getattr(module, "ploc_loop", None)
    if not callable(function):
        result.problem = f"{path} defines no function ploc_loop(frame_boxes, config, log)"
        return result
    seconds = max(RUN_SECONDS, float(get("seconds") or 0))
    for run in RUNS:
        outcome = judge_run(function, run, seconds, path.resolve())
        result.cases.append(outcome)
        if outcome.summary == "raised NotImplementedError":
            result.problem = f"ploc_loop() in {path} is not written yet: fill in its body, then check again"
            result.cases = []
            return result
        if outcome.summary == "did not finish":  # the same loop would spend its limit on every scene
            result.cases += [Outcome(later, False, "not run (the run above did not finish)")
                             for later in RUNS[len(result.cases):]]
            break
    save = get("save_trace")
    result.traces = save_first_failure(result.cases, Path(save) if save else None)
    return result


EXERCISE = Exercise(
    function="ploc_loop",
    summary="the capstone: the whole PLOC loop (codes, sort, search, merges, compaction) in one function",
    solution="lesson12_ploc_loop.py",
    template="exercise.py",
    judge=judge,
    quoted_wrong="lesson12_ids_count_up.py",
)
