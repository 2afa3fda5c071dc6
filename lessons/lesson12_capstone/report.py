"""The report of lesson 12's check: one line per scene, then where to open the first difference.

It has the shape of the checker's CheckResult (matches, to_json, report), so `ploc lesson check`
prints and serialises it as it does the other exercises' results.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass, field

SHOWN = 2  # failing runs whose explanation the report prints


@dataclass
class LoopCheck:
    lesson: int
    function: str
    file: str
    cases: list = field(default_factory=list)           # loop_judge.Outcome, one per run
    problem: str | None = None
    traces: dict = field(default_factory=dict)
    figure: str | None = None
    boundary: list = field(default_factory=list)        # the capstone is judged by whole runs only

    @property
    def matches(self) -> bool:
        return self.problem is None and bool(self.cases) and all(c.matches for c in self.cases)

    def to_json(self) -> dict:
        return {"lesson": self.lesson, "function": self.function, "file": self.file, "matches": self.matches,
                "problem": self.problem, "figure": self.figure, "traces": self.traces, "boundary": [],
                "cases": [{"case": str(c.run), "matches": c.matches, "summary": c.summary, "details": c.details}
                          for c in self.cases]}

    def report(self) -> str:
        lines = [f"lesson {self.lesson}: checking {self.function}() from {self.file} against the reference"]
        if self.problem:
            return "\n".join(lines + [f"  {self.problem}"])
        lines.append("  whole runs (your loop's trace against the reference's, every array):")
        explained = 0  # the first failures in full; the later ones by their first line
        for c in self.cases:
            lines.append(f"  {'ok  ' if c.matches else 'FAIL'} {c.run}: {c.summary}")
            if not c.matches and explained < SHOWN:
                lines += [f"       {d}" for d in c.details]
                explained += 1
        t = self.traces
        if t:
            if "yours" in t:
                lines.append(f"  the first failing run ({t['case']}) is saved: yours {t['yours']}, the reference's "
                             f"{t['reference']}; open the first difference with (or add --open to this check)")
                lines.append(f"       {shlex.join(t['open'])}")
                lines.append(f"       {shlex.join(t['debug'])}")
            else:
                lines.append(f"  your run on {t['case']} stopped there; the reference's is saved as {t['reference']}: "
                             f"see what it does at that step with (or add --open to this check)")
                lines.append(f"       {shlex.join(t['open'])}")
        verdict = ("your loop matches the reference on every run, bit for bit: you have written PLOC" if self.matches
                   else "not yet: the first difference above is where your loop and the reference part ways")
        return "\n".join(lines + [verdict])
