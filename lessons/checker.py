"""`ploc lesson check N FILE`: run the learner's function inside the reference pipeline and judge it.

For each check case (a scene and a Config chosen to exercise the step: window edges, both tie
rules, ties everywhere, every leaf policy), the reference's trace is recorded by the sequential
specification, the learner's by lessons/pipeline.py with one step replaced; the two traces are
compared with ploc.reference.spec.compare.compare_traces, so "matches" means the same run bit for bit and
a mismatch names the first differing iteration, step and cluster (or node). A function the
pipeline cannot continue from (see pipeline.StepError), one that raises, or a template not yet
filled in, gets a message that says so and where, and the iterations recorded until then are
still compared with the reference's.
"""

from __future__ import annotations

import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.spec.compare import STEP_OF_FIELD, Divergence, compare_traces
from ploc.reference.spec.errors import PlocError
from ploc.reference.spec.geometry import frame_scale
from ploc.reference.spec.sequential import distance, tie_key
from ploc.reference.spec.trace import ITERATION_FIELDS, Trace, TraceRecorder

from ploc.lessons import get, load_module
from ploc.lessons import pipeline


@dataclass(frozen=True)
class Case:
    scene: str
    config: Config

    def __str__(self) -> str:
        c = self.config
        extra = f", leaves {c.leaves}" if c.collapses else ""
        return f"{self.scene} (r = {c.radius}, ties {c.ties}{extra})"


def _cases(*rows) -> tuple[Case, ...]:
    return tuple(Case(scene, Config(**kw)) for scene, kw in rows)


# Each exercise's cases: small enough that the sequential pipeline runs them in about a second.
CASES = {
    "merges_at": _cases(("builtin:teaching", dict(radius=3)), ("builtin:random:n=200", dict(radius=14, ties="paper")),
                        ("builtin:copies:n=33", dict(radius=2))),
    "nearest_neighbour": _cases(("builtin:teaching", dict(radius=3)), ("builtin:random:n=200", dict(radius=8, ties="paper")),
                                ("builtin:copies:n=33", dict(radius=4)), ("builtin:city:n=6", dict(radius=14))),
    "compaction": _cases(("builtin:teaching", dict(radius=3)), ("builtin:random:n=200", dict(radius=14))),
    "collapse_decision": _cases(("builtin:city:n=6", dict(leaves="adaptive")), ("builtin:teaching", dict(leaves="4")),
                                ("builtin:random:n=200", dict(leaves="adaptive", radius=4))),
    "pack_key": _cases(("builtin:teaching", dict(radius=3)), ("builtin:copies:n=33", dict(radius=4)),
                       ("builtin:random:n=200", dict(radius=8, ties="paper"))),
    "tie_key": _cases(("builtin:copies:n=33", dict(radius=4)), ("builtin:copies:n=33", dict(radius=4, ties="paper")),
                      ("builtin:city:n=6", dict(radius=4)), ("builtin:teaching", dict(radius=3, ties="paper"))),
}


@dataclass
class CaseResult:
    case: Case
    matches: bool
    summary: str            # one line
    details: list[str] = field(default_factory=list)


@dataclass
class CheckResult:
    lesson: int
    function: str
    file: str
    cases: list[CaseResult]
    problem: str | None = None  # the file could not be used at all (not found, no function, not written yet)

    @property
    def matches(self) -> bool:
        return self.problem is None and all(c.matches for c in self.cases)

    def to_json(self) -> dict:
        return {"lesson": self.lesson, "function": self.function, "file": self.file, "matches": self.matches,
                "problem": self.problem,
                "cases": [{"case": str(c.case), "matches": c.matches, "summary": c.summary, "details": c.details}
                          for c in self.cases]}

    def report(self) -> str:
        head = f"lesson {self.lesson}: checking {self.function}() from {self.file} against the reference"
        if self.problem:
            return f"{head}\n  {self.problem}"
        lines = [head]
        for c in self.cases:
            lines.append(f"  {'ok  ' if c.matches else 'FAIL'} {c.case}: {c.summary}")
            lines += [f"       {d}" for d in c.details]
        verdict = ("your function matches the reference on every case, bit for bit" if self.matches else
                   "not yet: the first difference above is where your step and the reference part ways")
        return "\n".join(lines + [verdict])


def check(number: int, path: str | Path) -> CheckResult:
    lesson = get(number)
    if lesson.exercise is None:
        raise PlocError(f"lesson {number} has no exercise; lessons with exercises: "
                        f"{', '.join(str(x.number) for x in _with_exercises())}")
    path = Path(path)
    if not path.is_file():
        raise PlocError(f"{path}: file not found (start from {_relative(lesson.template)})")
    name = lesson.exercise.function
    result = CheckResult(number, name, str(path), [])
    try:
        module = load_module(path, f"learner_lesson_{number:02d}")
    except Exception as e:  # the learner's file: any error is theirs to see, with its line
        result.problem = f"{path} could not be imported: {_describe(e, path)}"
        return result
    function = getattr(module, name, None)
    if not callable(function):
        result.problem = f"{path} defines no function {name}(); the template {_relative(lesson.template)} shows its signature"
        return result
    steps = pipeline.Steps(**{lesson.exercise.step: function})
    for case in CASES[lesson.exercise.step]:
        outcome = check_case(case, steps, path)
        result.cases.append(outcome)
        if outcome.summary.startswith("not written yet"):
            result.problem = (f"{name}() in {path} is not written yet: {outcome.details[0]}; "
                              f"fill in its body, then run `ploc lesson check {number} {path}` again")
            result.cases = []
            break
    return result


def check_case(case: Case, steps: pipeline.Steps, path: Path) -> CaseResult:
    scene = load_scene(case.scene)
    expected = build(scene, case.config, impl="sequential", record=True)
    reference, run_config = expected.trace, expected.plan.run_config  # the plan's clamped radius etc.
    recorder, progress = TraceRecorder(), pipeline.Progress()
    try:
        output = pipeline.build(primitive_boxes(scene.primitives), run_config, steps, recorder, progress)
    except NotImplementedError as e:
        return CaseResult(case, False, "not written yet", [f"it raises NotImplementedError({e})" if str(e) else
                                                           "it raises NotImplementedError"])
    except pipeline.StepError as e:
        return _stopped(case, reference, progress, f"the pipeline cannot continue: {e}", e)
    except Exception as e:  # the learner's code raised: show their line, then what still matched
        return _stopped(case, reference, progress, f"your function raised {_describe(e, path)}", e)
    mine = recorder.finish("lesson", ploc.reference.spec.config, output.bvh)
    divergence = compare_traces(reference, mine)
    if divergence is None:
        return CaseResult(case, True, f"same trace ({reference.iterations} iterations, digest {reference.meta['digest'][:12]})")
    return CaseResult(case, False, _first(divergence), _hints(divergence, reference, case.config))


def _stopped(case: Case, reference: Trace, progress: pipeline.Progress, why: str, error: Exception) -> CaseResult:
    k = getattr(error, "iteration", None)
    k = len(progress.iterations) - 1 if k is None else k
    where = "the collapse" if progress.stage == "collapse" else f"iteration {k}"
    details = [why]
    divergence = first_difference_in_prefix(reference, progress.iterations)
    if divergence is not None:
        details.append(_first(divergence))
        details += _hints(divergence, reference, case.config)
    else:
        done = k if progress.stage == "iterations" else len(progress.iterations)
        details.append(("the iteration before it agrees" if done == 1 else f"the {done} iterations before it agree")
                       + " with the reference" if done else "it is the first iteration")
    return CaseResult(case, False, f"stopped in {where}", details)


def first_difference_in_prefix(reference: Trace, rows: list[dict]) -> Divergence | None:
    """The first difference between the iterations a stopped run recorded and the reference's."""
    for k, row in enumerate(rows):
        if k >= ploc.reference.iterations:
            return Divergence("iterations", "count", None, k, ploc.reference.iterations, f"more than {k}")
        expected = reference.iteration(k)
        for f in ITERATION_FIELDS:
            if f not in row:
                return None
            a = expected[f]
            b = np.asarray(row[f]).astype(a.dtype, copy=False) if len(row[f]) else np.zeros(0, a.dtype)
            n = min(len(a), len(b))
            same = (a[:n].view(np.uint32) == b[:n].view(np.uint32)) if a.dtype.kind == "f" else a[:n] == b[:n]
            bad = np.flatnonzero(~same)
            if bad.size or len(a) != len(b):
                i = int(bad[0]) if bad.size else n
                return Divergence(STEP_OF_FIELD[f], f, i, k, a[i].item() if i < len(a) else "<missing>",
                                  b[i].item() if i < len(b) else "<missing>")
    return None


def _first(d: Divergence) -> str:
    where = ", ".join(x for x in (f"iteration {d.iteration}" if d.iteration is not None else "",
                                  f"step {d.step}", f"{d.what} {d.index}" if d.index is not None else "") if x)
    return f"first differing {d.what}: {where}: {d.field} is {d.a!r} in the reference, {d.b!r} in yours"


def _hints(d: Divergence, reference: Trace, config: Config) -> list[str]:
    hints = []
    if d.field in ("distance", "cost_leaf", "cost_interior", "cost", "area") and _close(d.a, d.b):
        hints.append("the values agree to about 7 digits but not bit for bit: compute in float32 with the "
                     "reference's helpers and its evaluation order, e.g. (c_i * area) * n")
    if d.step == "search" and d.iteration is not None and d.index is not None:
        hints += _window(reference, d.iteration, d.index, config)
    if d.step == "merge" and d.iteration is not None and d.index is not None:
        nn = reference.iteration(d.iteration)["nn"]
        i = d.index
        hints.append(f"in the reference, nn({i}) = {nn[i]} and nn({nn[i]}) = {nn[nn[i]]}")
    return hints


def _window(reference: Trace, k: int, i: int, config: Config) -> list[str]:
    """The reference's view of cluster i's search: its window's candidates by distance."""
    it = reference.iteration(k)
    s = frame_scale(int(reference.arrays["frame/exponent"][0]))
    lo, hi = reference.arrays["nodes/lo"][it["clusters"]] * s, reference.arrays["nodes/hi"][it["clusters"]] * s
    r = min(config.radius_at(k), max(len(lo) - 1, 1))
    window = [j for j in range(max(0, i - r), min(len(lo), i + r + 1)) if j != i]
    box = lambda j: (*lo[j], *hi[j])  # noqa: E731
    ranked = sorted(window, key=lambda j: (distance(box(i), box(j)), tie_key(i, j, config.ties)))
    shown = ", ".join(f"{j}: {float(distance(box(i), box(j))):.6g}" for j in ranked[:6])
    return [f"the window of cluster {i} at iteration {k} is slots {window[0]} .. {window[-1]} "
            f"(r = {r}, {len(it['clusters'])} clusters); nearest first: {shown}"]


def _close(a, b) -> bool:
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        return False
    return a != b and abs(a - b) <= 1e-5 * max(abs(a), abs(b))


def _describe(e: BaseException, path: Path) -> str:
    """The exception and the learner's own line that raised it (frames in other files are noise)."""
    frames = [f for f in traceback.extract_tb(e.__traceback__) if Path(f.filename).resolve() == path.resolve()]
    if isinstance(e, SyntaxError) and e.lineno:
        return f"SyntaxError at line {e.lineno}: {e.msg}"
    where = f" at line {frames[-1].lineno} ({frames[-1].line})" if frames else ""
    return f"{type(e).__name__}: {e}{where}"


def _relative(p: Path | None) -> str:
    from ploc.lessons import ROOT

    return str(p.relative_to(ROOT.parent)) if p else "?"


def _with_exercises():
    from ploc.lessons import LESSONS

    return [x for x in LESSONS if x.exercise]
