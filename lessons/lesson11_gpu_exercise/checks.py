"""The exercise of lesson 11, the nearest-neighbour search as a GLSL compute shader: its runs and
its judge (shader_judge.py), which compiles the learner's shader, runs the whole GL build with it
and compares the trace with the reference's.

The runs: both tie rules on scenes with equal distances (copies), windows at both ends of small
arrays (r = 1 and 3 on 40 boxes), a 3D city, a window wider than shared memory (r = 600: the
shader reads the boxes from the buffer), a real mesh, and two scenes of three boxes where
float32 and exact arithmetic disagree: a tie in float32 that exact arithmetic breaks, and an
order that float32 rounding inverts. A shader that decides in double precision, or sums the
surface area in another order, fails there with a message saying so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ploc.lessons.declaration import Exercise
from ploc.lessons.lesson11_gpu_exercise.shader_judge import RUN_SECONDS, Run, judge_shader, save_runs

# Three boxes each, already in the normalised frame (largest coordinate in [0.5, 1), so the frame
# scale is 1 and every value is exact), sorted as listed; slot 1 chooses between slots 0 and 2.
FLOAT32_TIE = np.array([[[-0.4938308596611023, 0.0, 0.0], [0.0, 0.3657139539718628, 0.5075997114181519]],
                        [[0.0, 0.0, 0.0], [0.0009765625, 0.0009765625, 0.0009765625]],
                        [[0.0, 0.0, 0.0], [0.3040145933628082, 0.4383525252342224, 0.6526323556900024]]], np.float32)
FLOAT32_ORDER = np.array([[[-0.434719443321228, 0.0, 0.0], [0.0, 0.553790807723999, 0.24151013791561127]],
                          [[0.0, 0.0, 0.0], [0.0009765625, 0.0009765625, 0.0009765625]],
                          [[0.0, 0.0, 0.0], [0.42005595564842224, 0.31901928782463074, 0.4684903025627136]]],
                         np.float32)

RUNS = (
    Run("builtin:teaching", dict(radius=3)),
    Run("builtin:teaching", dict(radius=1, ties="paper")),
    Run("builtin:copies:n=33", dict(radius=4)),
    Run("builtin:copies:n=33", dict(radius=4, ties="paper")),
    Run("builtin:random:n=200", dict(radius=8, ties="paper")),
    Run("builtin:city:n=6", dict(radius=14)),
    Run("builtin:random:n=300", dict(radius=600)),
    Run("float32 tie: d(1, 0) = d(1, 2) in float32, not exactly", dict(radius=1), FLOAT32_TIE),
    Run("float32 order: d(1, 0) < d(1, 2) in float32, > exactly", dict(radius=1), FLOAT32_ORDER),
    Run("builtin:nut", dict(radius=14)),
)


def judge(number: int, path, options=None):
    """The CheckResult of the learner's shader (what `ploc lesson check 11 FILE` reports)."""
    from ploc.lessons.lesson11_gpu_exercise.report import ShaderCheck

    options = options or {}
    get = options.get if isinstance(options, dict) else lambda k, d=None: getattr(options, k, d)
    path = Path(path)
    result = ShaderCheck(number, "nearest_neighbours.comp", str(path))
    problems, outcomes = judge_shader(path, RUNS, RUN_SECONDS)
    result.compile_errors = problems
    result.cases = outcomes
    if problems:
        result.problem = "your shader does not compile:\n    " + "\n    ".join(problems)
        return result
    save = get("save_trace")
    result.traces = save_runs(outcomes, Path(save) if save else None)
    return result


EXERCISE = Exercise(
    function="nearest_neighbours.comp",
    summary="the nearest-neighbour search as a GLSL compute shader, run in the whole GL build",
    solution="lesson11_nearest_neighbours.comp",
    template="exercise.comp",
    judge=judge,
    quoted_wrong="lesson11_decides_in_double.comp",
    answers=(r"for \(int j = max\(0, i - radius\); j <= ",),
)
