"""The stress runner: every case, built by every registered PLOC execution, checked four ways.

For each case and config the sequential specification builds the reference run (with its trace);
then every execution builds the same input and must
- return a valid tree (ploc.reference.spec.validate: every primitive in exactly one leaf, exact boxes),
- record the reference's trace bit for bit (ploc.reference.spec.compare names the first divergence),
- finish: each iteration must lose at least one cluster (checked through the progress callback),
  and a watchdog dumps every thread's stack and exits if one build exceeds its time budget, so
  a hang in native code becomes a loud failure instead of a stuck CI job,
- raise nothing. An execution may refuse a config it does not implement (a ConfigError, e.g. an
  opt-in option of the specification it has not mirrored yet): that is reported apart, as
  "refused", since it is honest, but still a gap (tests/stress/test_options.py fails on it).
The executions are called directly, not through ploc.reference.tools.build: the plan would clamp a radius
above N and skip the collapse on N <= 2, hiding what an execution does with them.
"""

from __future__ import annotations

import contextlib
import faulthandler
import functools
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ploc.reference.tools import executions
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec.errors import ConfigError
from ploc.reference.tools.scenes import check_primitives
from ploc.reference.spec.trace import TraceRecorder
from ploc.reference.spec.validate import validate
from ploc.reference.tools.stress.cases import CASES, StressCase

REFERENCE = "sequential"
BUILD_BUDGET_SECONDS = 300.0  # per build; the largest case takes well under a second here


class Stuck(RuntimeError):
    """An iteration ended with as many clusters as it started with: the loop cannot finish."""


@dataclass
class Run:
    """One execution's build of one case and config (the fields the checks read)."""

    impl: str
    config: object
    output: object
    trace: object
    seconds: float

    @property
    def bvh(self):
        return self.output.bvh

    @property
    def digest(self) -> str:
        return self.output.bvh.digest()

    @property
    def iterations(self) -> int:
        return self.output.iterations


@dataclass
class Outcome:
    """How one execution fared on one case: configs passed, and what went wrong where."""

    impl: str
    configs: int = 0
    passed: int = 0
    seconds: float = 0.0
    failures: list[str] = field(default_factory=list)
    refused: list[str] = field(default_factory=list)
    unavailable: str | None = None

    @property
    def status(self) -> str:
        """pass, refused (no failure, but some configs refused), fail or unavailable."""
        if self.unavailable:
            return "unavailable"
        if self.failures:
            return "fail"
        return "refused" if self.refused else "pass"

    def to_json(self) -> dict:
        return {"impl": self.impl, "status": self.status, "configs": self.configs, "passed": self.passed,
                "seconds": self.seconds, "failures": self.failures, "refused": self.refused,
                "unavailable": self.unavailable}


@contextlib.contextmanager
def watchdog(seconds: float = BUILD_BUDGET_SECONDS):
    """Dump all stacks and exit the process if the block runs longer than `seconds`."""
    # The process's own stderr: a captured sys.stderr (pytest, contextlib.redirect_stderr) has no fd.
    faulthandler.dump_traceback_later(seconds, exit=True, file=sys.__stderr__)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


def _progress_guard(n: int):
    clusters = [n]

    def progress(count: int) -> None:
        if count >= clusters[0]:
            raise Stuck(f"an iteration went from {clusters[0]} to {count} clusters")
        clusters[0] = count
    return progress


def run_one(impl: str, boxes: np.ndarray, config) -> Run:
    """Build `boxes` with execution `impl` exactly as given (no plan), recording the trace."""
    build = executions.get(impl).load()
    recorder = TraceRecorder()
    start = time.perf_counter()
    with watchdog():
        output = build(boxes, config, recorder, _progress_guard(len(boxes)))
    seconds = time.perf_counter() - start
    return Run(impl, config, output, recorder.finish(impl, config, output.bvh), seconds)


@functools.lru_cache(maxsize=None)
def case_input(name: str) -> tuple[np.ndarray, np.ndarray]:
    """(primitives, boxes) of a case, through the same boundary validation as any scene."""
    from ploc.reference.tools.stress.cases import get_case

    case = get_case(name)
    primitives = check_primitives(case.primitives(), f"stress case {name}")
    return primitives, primitive_boxes(primitives)


@functools.lru_cache(maxsize=None)
def reference_runs(name: str) -> tuple[list[Run], list[str]]:
    """The sequential runs of a case (one per config) and the problems found with them."""
    from ploc.reference.tools.stress.cases import get_case

    case = get_case(name)
    primitives, boxes = case_input(name)
    runs, problems = [], []
    for config in case.configs:
        label = _label(config)
        try:
            run = run_one(REFERENCE, boxes, config)
        except Exception as error:  # a crash of the specification is the finding
            problems.append(f"{label}: the reference raised {type(error).__name__}: {error}")
            continue
        verdict = validate(run.bvh, boxes)
        if not verdict.valid:
            problems.append(f"{label}: reference tree {verdict}")
        runs.append(run)
    if case.expect is not None and len(runs) == len(case.configs):
        problem = case.expect(runs, primitives)
        if problem:
            problems.append(f"expectation: {problem}")
    return runs, problems


def check_case(case: StressCase, impl: str) -> Outcome:
    """Build `case` with `impl` under each of its configs; every problem is a failure message."""
    outcome = Outcome(impl=impl, configs=len(case.configs))
    reason = executions.get(impl).unavailable()
    if reason:
        outcome.unavailable = reason
        return outcome
    references, problems = reference_runs(case.name)
    outcome.failures += problems
    if problems:
        return outcome
    _, boxes = case_input(case.name)
    for config, reference in zip(case.configs, references):
        label = _label(config)
        try:
            # A fresh build, the reference's too: for it the comparison is a second run's
            # determinism; its correctness is judged by tests/oracles (tests/stress/test_cases.py).
            run = run_one(impl, boxes, config)
        except ConfigError as error:
            outcome.refused.append(f"{label}: {error}")
            continue
        except Exception as error:
            outcome.failures.append(f"{label}: raised {type(error).__name__}: {error}")
            continue
        outcome.seconds += run.seconds
        problem = _compare(reference, run, boxes)
        if problem:
            outcome.failures.append(f"{label}: {problem}")
        else:
            outcome.passed += 1
    return outcome


def _compare(reference: Run, run: Run, boxes: np.ndarray) -> str | None:
    verdict = validate(run.bvh, boxes)
    if not verdict.valid:
        return str(verdict)
    if run.bvh.primitive_count != len(boxes):
        return f"{run.bvh.primitive_count} primitives in the tree, {len(boxes)} in the scene"
    divergence = compare_traces(reference.trace, run.trace)
    if divergence is not None:
        return f"differs from {REFERENCE}: {divergence}"
    if run.digest != reference.digest:
        return "digest differs from the reference although the traces agree"
    return None


def _label(config) -> str:
    from ploc.reference.spec.config import Config

    default = Config()
    changed = {k: v for k, v in config.to_json().items() if v != getattr(default, k)}
    return ", ".join(f"{k}={v}" for k, v in changed.items()) or "defaults"


def selected_cases(names=None, groups=None) -> list[StressCase]:
    """The cases named in `names` (a full name, or else a part of names) whose group is in `groups`."""
    known = {case.name for case in CASES}

    def named(case) -> bool:
        return any(case.name == part if part in known else part in case.name for part in names)
    return [case for case in CASES if (not groups or case.group in groups) and (not names or named(case))]


def run_cases(cases: list[StressCase], impls: list[str], progress=None) -> dict[str, dict[str, Outcome]]:
    """{case name: {impl: Outcome}}; `progress(case, impl)` is called before each pair."""
    results: dict[str, dict[str, Outcome]] = {}
    for case in cases:
        results[case.name] = {}
        for impl in impls:
            if progress is not None:
                progress(case, impl)
            results[case.name][impl] = check_case(case, impl)
    return results
