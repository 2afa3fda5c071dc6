"""`ploc lesson check N FILE`: judge the learner's function, directly and inside the reference pipeline.

Two kinds of cases, both compared with the reference:
- **boundary cases** (lessons/boundaries.py): the function called directly on the inputs where
  its step is easy to get wrong (exact float and cost ties, the key's bit boundary, ties at
  offsets above 1, windows at both ends of the array, n = 2 and 3). A failure shows the rule,
  the call with its inputs, and the reference's value beside the learner's (keys in hex,
  float32 with their bits);
- **pipeline runs** (CASES): a scene and a Config chosen to exercise the step; the reference's
  trace is recorded by the sequential specification, the learner's by lessons/pipeline.py with
  one step replaced, and the two are compared with ploc.reference.spec.compare.compare_traces,
  so "matches" means the same run bit for bit and a mismatch names the first differing
  iteration, step and cluster (or node).
The pipeline runs' reference traces are recorded before the learner's file is imported, so no
import-time code in it can change them. Every call of the learner's function runs under lessons/limits.py: a time limit with a
clear message (an infinite loop stops), and a `SystemExit` counts as a failure. `check_isolated`
(what the CLI runs) does the whole check in a child process, so not even `os._exit(0)` in a
learner's file can make the command exit 0. On a failure the checker draws the first difference
(lessons/checker_figure.py) to a PNG and, with `save_trace`, writes the learner's run and the
reference's as traces that `ploc view`, `ploc debug` and `ploc compare` open.
"""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys
import tempfile
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ploc.reference import Config, build, load_scene
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.spec.compare import STEP_OF_FIELD, Divergence, compare_traces
from ploc.reference.spec.errors import PlocError
from ploc.reference.spec.geometry import frame_scale
from ploc.reference.spec.sequential import distance, tie_key
from ploc.reference.spec.trace import ITERATION_FIELDS, Trace, TraceRecorder

from ploc.lessons import get, load_module
from ploc.lessons import pipeline
from ploc.lessons.boundaries import PROBES, Probe
from ploc.lessons.limits import DEFAULT_SECONDS, LearnerExit, TimeLimit, guarded, guarded_import

FIGURE_FOLDER = Path(tempfile.gettempdir()) / "ploc-lesson-check"
PACKAGE_ROOT = Path(__file__).resolve().parents[1]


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


# Each exercise's pipeline runs: small enough that the sequential pipeline runs them in about a second.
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
    divergence: Divergence | None = None


@dataclass
class CheckResult:
    lesson: int
    function: str
    file: str
    cases: list[CaseResult]
    boundary: list[Probe] = field(default_factory=list)   # the boundary cases that differ
    boundary_count: str = ""                             # what the boundary cases covered
    problem: str | None = None  # the file could not be used at all (not found, no function, not written yet)
    figure: str | None = None   # the picture of the first difference
    traces: dict = field(default_factory=dict)          # {"yours": path, "reference": path} when saved
    trace_note: str | None = None

    @property
    def matches(self) -> bool:
        return self.problem is None and not self.boundary and bool(self.cases) and all(c.matches for c in self.cases)

    def to_json(self) -> dict:
        return {"lesson": self.lesson, "function": self.function, "file": self.file, "matches": self.matches,
                "problem": self.problem, "figure": self.figure, "traces": self.traces,
                "boundary": [{"rule": p.rule, "call": p.call, "reference": p.expected, "yours": p.got}
                             for p in self.boundary],
                "cases": [{"case": str(c.case), "matches": c.matches, "summary": c.summary, "details": c.details}
                          for c in self.cases]}

    def report(self) -> str:
        head = f"lesson {self.lesson}: checking {self.function}() from {self.file} against the reference"
        if self.problem:
            return f"{head}\n  {self.problem}"
        lines = [head]
        if self.boundary:
            lines.append(f"  boundary cases (your function called directly): {len(self.boundary)} "
                         f"{'differs' if len(self.boundary) == 1 else 'differ'}"
                         + (" (the first few shown)" if len(self.boundary) > 1 else ""))
            for p in self.boundary:
                first, *rest = p.lines()
                lines.append(f"  FAIL {first}")
                lines += [f"       {x}" for x in rest]
        else:
            lines.append(f"  ok   boundary cases (your function called directly): all agree: {self.boundary_count}")
        lines.append("  pipeline runs (your function inside the build, trace against the reference's trace):")
        for c in self.cases:
            lines.append(f"  {'ok  ' if c.matches else 'FAIL'} {c.case}: {c.summary}")
            lines += [f"       {d}" for d in c.details]
        if self.figure:
            lines.append(f"  picture of the first difference: {self.figure}")
        if self.traces:
            y, r = self.traces["yours"], self.traces["reference"]
            lines.append(f"  your run is saved as {y}, the reference's as {r}; open them with")
            lines.append(f"       ploc view {y}        ploc compare {r} {y}        ploc debug {r} {y}")
        if self.trace_note:
            lines.append(f"  {self.trace_note}")
        verdict = ("your function matches the reference on every case, bit for bit" if self.matches else
                   "not yet: the first difference above is where your step and the reference part ways")
        return "\n".join(lines + [verdict])


@dataclass
class _Reference:
    case: Case
    scene: object
    trace: Trace
    run_config: Config


def check(number: int, path: str | Path, save_trace: str | Path | None = None, figure: str | Path | bool | None = None,
          seconds: float = DEFAULT_SECONDS) -> CheckResult:
    """Judge FILE's function for lesson `number`. `figure`: a PNG path, None for the default folder
    (FIGURE_FOLDER), False for none. `save_trace`: where to write the learner's run as a trace."""
    lesson = get(number)
    if lesson.exercise is None:
        raise PlocError(f"lesson {number} has no exercise; lessons with exercises: "
                        f"{', '.join(str(x.number) for x in _with_exercises())}")
    path = Path(path)
    if not path.is_file():
        raise PlocError(f"{path}: file not found (start from {_relative(lesson.template)})")
    name, step = lesson.exercise.function, lesson.exercise.step
    result = CheckResult(number, name, str(path), [])

    references = [_reference(case) for case in CASES[step]]  # before the learner's file runs
    try:
        module = guarded_import(lambda: load_module(path, f"learner_lesson_{number:02d}"), path.name, 10 * seconds)
    except (TimeLimit, LearnerExit, Exception) as e:  # the learner's file: any error is theirs to see
        result.problem = f"{path} could not be imported: {_describe(e, path)}"
        return result
    function = getattr(module, name, None)
    if not callable(function):
        result.problem = f"{path} defines no function {name}(); the template {_relative(lesson.template)} shows its signature"
        return result
    borrowed = _borrowed(function, path)
    if borrowed:
        result.problem = (f"{name}() in {path} is not written there: it is {borrowed}. Write the step yourself "
                          f"(the template {_relative(lesson.template)} says which helpers you may use)")
        return result
    mine = guarded(function, f"{name}()", seconds)

    result.boundary = PROBES[step](mine)
    result.boundary_count = _groups(step)
    unwritten = next((p for p in result.boundary if p.got.startswith("raised NotImplementedError")), None)
    if unwritten is not None:
        result.problem = (f"{name}() in {path} is not written yet: it {unwritten.got.split(': ', 1)[0]}; "
                          f"fill in its body, then run `ploc lesson check {number} {path}` again")
        result.boundary = []
        return result

    steps = pipeline.Steps(**{step: mine})
    runs = []
    for ref in references:
        outcome, trace = check_case(ref, steps, path)
        result.cases.append(outcome)
        runs.append((ref, outcome, trace))

    if figure is not False:
        result.figure = _picture(result, runs, number, figure)
    if save_trace is not None:
        _save_traces(result, runs, Path(save_trace))
    return result


def _reference(case: Case) -> _Reference:
    scene = load_scene(case.scene)
    expected = build(scene, case.config, impl="sequential", record=True)
    return _Reference(case, scene, expected.trace, expected.plan.run_config)  # the plan's clamped radius etc.


def check_case(ref: _Reference, steps: pipeline.Steps, path: Path) -> tuple[CaseResult, Trace | None]:
    case, reference = ref.case, ref.trace
    recorder, progress = _Bounded(reference.iterations + 2), pipeline.Progress()
    try:
        output = pipeline.build(primitive_boxes(ref.scene.primitives), ref.run_config, steps, recorder, progress)
    except NotImplementedError as e:
        return CaseResult(case, False, "not written yet", [f"it raises NotImplementedError({e})" if str(e) else
                                                           "it raises NotImplementedError"]), None
    except pipeline.StepError as e:
        return _stopped(case, reference, progress, f"the pipeline cannot continue: {e}", e), None
    except _TooLong as e:
        return _stopped(case, reference, progress, str(e), e), None
    except (TimeLimit, LearnerExit, Exception) as e:  # the learner's code raised: show their line, then what matched
        return _stopped(case, reference, progress, f"your function raised {_describe(e, path)}", e), None
    triangles = ref.scene.primitives if ref.scene.primitives.shape[1] == 3 else None  # boxes: no triangles
    mine = recorder.finish("lesson (yours)", reference.config, output.bvh, triangles)
    divergence = compare_traces(reference, mine)
    if divergence is None:
        return CaseResult(case, True, f"same trace ({reference.iterations} iterations, "
                                      f"digest {reference.meta['digest'][:12]})"), mine
    return CaseResult(case, False, _first(divergence), _hints(divergence, reference, ref.run_config),
                      divergence), mine


class _TooLong(Exception):
    def __init__(self, limit: int):
        self.iteration = limit
        super().__init__(f"your run needed more than {limit} iterations, where the reference needs {limit - 2}: "
                         "stopped there (it has already gone another way)")


class _Bounded(TraceRecorder):
    """A recorder that stops a run going far past the reference's iteration count (a wrong rule can
    make every iteration merge one pair: N - 1 iterations), so a check stays fast."""

    def __init__(self, limit: int):
        super().__init__()
        self.limit = limit

    def iteration(self, *args) -> None:
        super().iteration(*args)
        if len(self._iterations) > self.limit:
            raise _TooLong(self.limit)


def _stopped(case: Case, reference: Trace, progress: pipeline.Progress, why: str, error: BaseException) -> CaseResult:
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
    return CaseResult(case, False, f"stopped in {where}", details, divergence)


def first_difference_in_prefix(reference: Trace, rows: list[dict]) -> Divergence | None:
    """The first difference between the iterations a stopped run recorded and the reference's."""
    for k, row in enumerate(rows):
        if k >= reference.iterations:
            return Divergence("iterations", "count", None, k, reference.iterations, f"more than {k}")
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
    return f"first differing {d.what}: {where}: {d.field} is {_value(d.field, d.a)} in the reference, " \
           f"{_value(d.field, d.b)} in yours"


def _value(name: str, v) -> str:
    """float32 fields with their bits, so a last-bit difference is visible."""
    if isinstance(v, float) and name in ("distance", "cost_leaf", "cost_interior", "cost", "area"):
        from ploc.lessons.boundaries import f32

        return f32(np.float32(v)).replace(" (float, not float32)", "")
    return repr(v)


def _hints(d: Divergence, reference: Trace, config: Config) -> list[str]:
    hints = []
    if d.field in ("distance", "cost_leaf", "cost_interior", "cost", "area") and _close(d.a, d.b):
        hints.append("the values agree to about 7 digits but not bit for bit: compute in float32 with the "
                     "reference's helpers and its evaluation order, e.g. (c_i * area) * n")
    if d.step == "nearest_neighbours" and d.iteration is not None and d.index is not None:
        hints += _window(reference, d.iteration, d.index, config)
    if d.step == "mutual_merges" and d.iteration is not None and d.index is not None:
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


def _borrowed(function, path: Path) -> str | None:
    """Where `function` comes from when the learner's file only imported it from PLOC Lab itself."""
    target = getattr(function, "__wrapped__", function)
    try:
        source = Path(inspect.getsourcefile(target) or "").resolve()
    except TypeError:
        return None
    if source == path.resolve() or PACKAGE_ROOT not in source.parents:
        return None
    if (PACKAGE_ROOT / "lessons" / "solutions") in source.parents:
        return f"imported from the worked solution {source.relative_to(PACKAGE_ROOT)}"
    return f"{target.__module__}.{target.__name__}, imported from {source.relative_to(PACKAGE_ROOT)}"


def _groups(step: str) -> str:
    """What the boundary cases of `step` cover, for the report's "ok" line."""
    from ploc.lessons import boundaries

    distances, codes = boundaries.key_inputs()
    points = len(distances) * len(codes)
    return {"merges_at": f"{len(boundaries.MERGE_ARRAYS) + 3} nearest-neighbour arrays, every slot",
            "nearest_neighbour": f"{len(boundaries.search_inputs())} searches (both array ends, n = 2 and 3, "
                                 "ties at offsets 1 and 2, both rules)",
            "compaction": f"{len(boundaries.COMPACTION_ARRAYS)} arrays (n = 2 and 3, pairs at both ends and at "
                          "offsets above 1)",
            "collapse_decision": f"{len(boundaries.collapse_inputs())} nodes (exact cost ties, one float32 step "
                                 "either side, the fixed policy at max_leaf, float32 rounding)",
            "pack_key": f"{points * (points - 1) // 2 + 3} key comparisons (the bit boundary at tie code 2^32 - 1, "
                        "zero, subnormal and infinite distances)",
            "tie_key": "20 rankings (10 slots x 2 rules, offsets 1 .. 4)"}[step]


# ---------------------------------------------------------------------------------------------
# The picture and the saved traces

def _picture(result: CheckResult, runs, number: int, figure) -> str | None:
    if result.matches:
        return None
    from ploc.lessons import checker_figure

    path = Path(figure) if figure not in (None, True) else FIGURE_FOLDER / f"lesson-{number:02d}-first-difference.png"
    title = f"lesson {number}, {result.function}(): the first difference"
    try:
        if result.boundary:
            first = result.boundary[0]
            return str(checker_figure.draw_probe(first, path, checker_figure._wrap(
                f"{title}: {first.rule.split('. Rule:')[0]}", 110)))
        for ref, outcome, trace in runs:
            if outcome.divergence is not None and outcome.divergence.step in ("nearest_neighbours", "mutual_merges",
                                                                              "compaction", "collapse"):
                mine = trace if trace is not None else None
                if mine is None:
                    return str(checker_figure.draw_traces(ref.trace, ref.trace, outcome.divergence, path,
                                                          f"{title}: {ref.case}: {_first(outcome.divergence)} "
                                                          "(your run stopped; both panels show the reference)"))
                return str(checker_figure.draw_traces(ref.trace, mine, outcome.divergence, path,
                                                      f"{title}: {ref.case}: {_first(outcome.divergence)}"))
    except Exception as e:  # noqa: BLE001 (a picture must never hide the report)
        result.trace_note = f"(the picture could not be drawn: {type(e).__name__}: {e})"
    return None


def _save_traces(result: CheckResult, runs, out: Path) -> None:
    """The learner's run of the first case that differs (else the first case), and the reference's."""
    chosen = next(((ref, trace) for ref, outcome, trace in runs if not outcome.matches and trace is not None), None)
    stopped = next((ref for ref, outcome, trace in runs if not outcome.matches and trace is None), None)
    if chosen is None and stopped is not None and not any(not o.matches and t is not None for _, o, t in runs):
        result.trace_note = (f"--save-trace: your run on {stopped.case} stopped before the end, so there is no "
                             "complete trace of it to save; fix the error above first")
        return
    if chosen is None:
        chosen = next(((ref, trace) for ref, outcome, trace in runs if trace is not None), None)
    if chosen is None:
        result.trace_note = "--save-trace: no run finished, so there is no trace to save"
        return
    ref, trace = chosen
    reference_path = out.with_name(out.stem + ".reference" + (out.suffix or ".trace"))
    trace.meta["execution"] = f"lesson {result.lesson}: {result.function}() from {Path(result.file).name}"
    trace.save(out)
    reference = Trace(dict(ref.trace.meta), dict(ref.trace.arrays))
    reference.save(reference_path)
    result.traces = {"yours": str(out), "reference": str(reference_path), "case": str(ref.case)}


# ---------------------------------------------------------------------------------------------
# Isolation: the check in a child process (what `ploc lesson check` runs)

def check_isolated(number: int, path: str | Path, save_trace=None, figure=None, seconds: float = DEFAULT_SECONDS,
                   deadline: float = 300.0) -> dict:
    """Run `check` in a child process and return its JSON with "report" added.

    The child writes its result to a file the parent names; a child that ends without writing
    it (a learner's os._exit, a crash, the deadline) is a failure with a message, never a pass."""
    get(number)  # a bad lesson number is the caller's error (exit 2), before any child starts
    if not Path(path).is_file():
        raise PlocError(f"{path}: file not found (start from {_relative(get(number).template)})")
    with tempfile.TemporaryDirectory(prefix="ploc-check-") as tmp:
        out = Path(tmp) / "result.json"
        cmd = [sys.executable, "-m", "ploc.lessons.checker", str(number), str(path), "--result", str(out),
               "--seconds", str(seconds)]
        if save_trace is not None:
            cmd += ["--save-trace", str(save_trace)]
        if figure is not None:
            cmd += ["--figure", str(figure) if figure is not False else "none"]
        try:
            # What the learner's code prints goes to stderr, so `--json` stays one clean object.
            done = subprocess.run(cmd, timeout=deadline, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                                  env=dict(os.environ, MPLBACKEND="Agg"))
            code = done.returncode
            if done.stdout or done.stderr:
                sys.stderr.write(done.stdout + done.stderr)
        except subprocess.TimeoutExpired:
            code = None
        if out.is_file():
            data = json.loads(out.read_text())
            if data.get("error"):
                raise PlocError(data["error"])
            return data
    lesson = get(number)
    why = (f"the check did not finish within {deadline:g} s" if code is None else
           f"the check ended with exit status {code} before it had judged your function: something in {path} "
           "ended the process (os._exit? a crash?); that never counts as a pass")
    return {"lesson": number, "function": lesson.exercise.function if lesson.exercise else None, "file": str(path),
            "matches": False, "problem": why, "cases": [], "boundary": [], "figure": None, "traces": {},
            "report": f"lesson {number}: checking {path} against the reference\n  {why}"}


def main(argv=None) -> int:
    import argparse

    p = argparse.ArgumentParser(description="the checker's child process (ploc lesson check runs it)")
    p.add_argument("number", type=int)
    p.add_argument("file")
    p.add_argument("--result", required=True)
    p.add_argument("--seconds", type=float, default=DEFAULT_SECONDS)
    p.add_argument("--save-trace")
    p.add_argument("--figure")
    args = p.parse_args(argv)
    figure = None if args.figure is None else (False if args.figure == "none" else args.figure)
    try:
        result = check(args.number, args.file, save_trace=args.save_trace, figure=figure, seconds=args.seconds)
        data = dict(result.to_json(), report=result.report())
    except PlocError as e:
        data = {"error": str(e)}
    from ploc.reference.spec.files import atomic_path
    with atomic_path(Path(args.result)) as tmp:
        tmp.write_text(json.dumps(data))
    return 0


def _relative(p: Path | None) -> str:
    from ploc.lessons import ROOT

    return str(p.relative_to(ROOT.parent)) if p else "?"


def _with_exercises():
    from ploc.lessons import LESSONS

    return [x for x in LESSONS if x.exercise]


if __name__ == "__main__":
    sys.exit(main())
