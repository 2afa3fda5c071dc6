"""The pipeline runs: the reference's trace of each case, the learner's run beside it, compared.

The reference's traces are recorded by the sequential specification before the learner's file is
imported (`reference`), so no import-time code in it can change them. The learner's run is the
specification's build with the exercise's step plugged in (lessons/pipeline.py); both traces are
compared by ploc.reference.spec.compare.compare_traces, the one first-divergence walk, so a
"match" is the same run bit for bit and a mismatch names the first differing iteration, step and
cluster (or node). A run that stops early (a StepError, an exception, far too many iterations) is
compared the same way on the iterations it finished.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ploc.lessons import pipeline
from ploc.lessons.checker import hints
from ploc.lessons.checker.learner import describe
from ploc.lessons.checker.limits import LearnerExit, TimeLimit
from ploc.lessons.checker.report import CaseResult
from ploc.reference import Config, build, load_scene
from ploc.reference.spec.compare import Divergence, compare_traces
from ploc.reference.spec.trace import ITERATION_FIELDS, Trace, TraceRecorder
from ploc.reference.tools.build import primitive_boxes


@dataclass
class Reference:
    case: object
    scene: object
    trace: Trace
    run_config: Config


def reference(case) -> Reference:
    scene = load_scene(case.scene)
    expected = build(scene, case.config, impl="sequential", record=True)
    return Reference(case, scene, expected.trace, expected.plan.run_config)  # the plan's clamped radius etc.


def check_case(ref: Reference, steps, path: Path, exercise) -> tuple[CaseResult, Trace | None]:
    case, expected = ref.case, ref.trace
    recorder, progress = Bounded(expected.iterations + 2), pipeline.Progress()
    try:
        output = pipeline.build(primitive_boxes(ref.scene.primitives), ref.run_config, steps, recorder, progress)
    except NotImplementedError as e:
        return CaseResult(case, False, "not written yet", [f"it raises NotImplementedError({e})" if str(e) else
                                                           "it raises NotImplementedError"]), None
    except pipeline.StepError as e:
        return stopped(ref, progress, f"the pipeline cannot continue: {e}", e, exercise), None
    except TooLong as e:
        return stopped(ref, progress, str(e), e, exercise), None
    except (TimeLimit, LearnerExit, Exception) as e:  # the learner's code raised: show their line, then what matched
        return stopped(ref, progress, f"your function raised {describe(e, path)}", e, exercise), None
    triangles = ref.scene.primitives if ref.scene.primitives.shape[1] == 3 else None  # boxes: no triangles
    mine = recorder.finish("lesson (yours)", expected.config, output.bvh, triangles)
    divergence = compare_traces(expected, mine)
    if divergence is None:
        return CaseResult(case, True, f"same trace ({expected.iterations} iterations, "
                                      f"digest {expected.meta['digest'][:12]})"), mine
    shown = hints.merge_flags(divergence, expected, mine)
    details = hints.flag_note(shown, divergence) + hints.shared(shown, expected, ref.run_config) \
        + exercise.hints(shown, expected, ref.run_config)
    return CaseResult(case, False, hints.first(shown), details, shown), mine


class TooLong(Exception):
    def __init__(self, limit: int):
        self.iteration = limit
        super().__init__(f"your run needed more than {limit} iterations, where the reference needs {limit - 2}: "
                         "stopped there (it has already gone another way)")


class Bounded(TraceRecorder):
    """A recorder that stops a run going far past the reference's iteration count (a wrong rule can
    make every iteration merge one pair: N - 1 iterations), so a check stays fast."""

    def __init__(self, limit: int):
        super().__init__()
        self.limit = limit

    def iteration(self, *args) -> None:
        super().iteration(*args)
        if len(self._iterations) > self.limit:
            raise TooLong(self.limit)


def stopped(ref: Reference, progress: pipeline.Progress, why: str, error: BaseException, exercise) -> CaseResult:
    expected = ref.trace
    k = getattr(error, "iteration", None)
    k = len(progress.iterations) - 1 if k is None else k
    where = "the collapse" if progress.stage == "collapse" else f"iteration {k}"
    details = [why]
    divergence = prefix_divergence(expected, progress.iterations)
    if divergence is not None:
        details.append(hints.first(divergence))
        details += hints.shared(divergence, expected, ref.run_config) + exercise.hints(divergence, expected,
                                                                                      ref.run_config)
    else:
        done = k if progress.stage == "iterations" else len(progress.iterations)
        details.append(("the iteration before it agrees" if done == 1 else f"the {done} iterations before it agree")
                       + " with the reference" if done else "it is the first iteration")
    return CaseResult(ref.case, False, f"stopped in {where}", details, divergence)


def prefix_divergence(expected: Trace, rows: list[dict]) -> Divergence | None:
    """The first difference between the iterations a stopped run recorded and the reference's.

    The recorded rows become the iterations of a trace that is otherwise the reference's (its last
    row may lack the fields of the steps it did not reach: those are the reference's own), and the
    reference is cut to as many iterations, so compare_traces walks exactly what the run did."""
    k = min(len(rows), expected.iterations)
    if k:
        filled = []
        for m, row in enumerate(rows[:k]):
            want = expected.iteration(m)
            count = len(row.get("clusters", want["clusters"]))
            filled.append({f: np.asarray(row[f]) if f in row else np.resize(want[f], count) for f in ITERATION_FIELDS})
        divergence = compare_traces(_cut(expected, k, None), _cut(expected, k, filled))
        if divergence is not None:
            return divergence
    if len(rows) > expected.iterations:  # the same iterations, and then more
        return Divergence("compaction", "count", None, expected.iterations, expected.iterations,
                          f"more than {expected.iterations}", array="iterations/offsets",
                          element=expected.iterations + 1)
    return None


def _cut(trace: Trace, k: int, rows: list[dict] | None) -> Trace:
    arrays = dict(trace.arrays)
    if rows is None:
        end = int(trace.arrays["iterations/offsets"][k])
        arrays["iterations/offsets"] = trace.arrays["iterations/offsets"][:k + 1]
        for f in ITERATION_FIELDS:
            arrays[f"iterations/{f}"] = trace.arrays[f"iterations/{f}"][:end]
    else:
        counts = [len(r["clusters"]) for r in rows]
        arrays["iterations/offsets"] = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        for f in ITERATION_FIELDS:
            dtype = trace.arrays[f"iterations/{f}"].dtype
            arrays[f"iterations/{f}"] = np.concatenate([r[f] for r in rows]).astype(dtype)
    return Trace(dict(trace.meta), arrays)
