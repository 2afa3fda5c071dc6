"""What a check found, as data (`to_json`) and as the report `ploc lesson check` prints."""

from __future__ import annotations

from dataclasses import dataclass, field

from ploc.lessons.checker.probes import Probe
from ploc.reference.spec.compare import Divergence


@dataclass
class CaseResult:
    case: object            # a declaration.Case (or an exercise's own run)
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
