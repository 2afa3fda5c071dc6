"""The report of an exercise judged by whole runs only (the GPU exercise, the capstone).

Such a check has no boundary cases: it runs the learner's code through whole builds and compares
each run's trace with the reference's. It has the shape of the checker's CheckResult (matches,
to_json, report), so `ploc lesson check` prints and serialises it as it does the other exercises'
results. An exercise subclasses it for its own words: the heading, what a problem looks like, the
commands that open the first difference, the verdicts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

SHOWN = 2  # failing runs whose explanation the report prints


@dataclass
class WholeRunCheck:
    lesson: int
    function: str
    file: str
    cases: list = field(default_factory=list)           # the exercise's Outcome, one per run
    problem: str | None = None
    traces: dict = field(default_factory=dict)
    figure: str | None = None
    boundary: list = field(default_factory=list)        # judged by whole runs only: always empty

    RUNS = "  whole runs (your trace against the reference's):"
    MATCHES = "your code matches the reference on every run, bit for bit"
    NOT_YET = "not yet: the first difference above is where your code and the reference part ways"

    @property
    def matches(self) -> bool:
        return self.problem is None and bool(self.cases) and all(c.matches for c in self.cases)

    def extra_json(self) -> dict:
        return {}

    def to_json(self) -> dict:
        return {"lesson": self.lesson, "function": self.function, "file": self.file, "matches": self.matches,
                "problem": self.problem, "figure": self.figure, "traces": self.traces, "boundary": [],
                **self.extra_json(),
                "cases": [{"case": str(c.run), "matches": c.matches, "summary": c.summary, "details": c.details}
                          for c in self.cases]}

    def heading(self) -> str:
        return f"lesson {self.lesson}: checking {self.function} from {self.file} against the reference"

    def problem_lines(self) -> list[str]:
        return [f"  {self.problem}"]

    def before_runs(self) -> list[str]:
        return [self.RUNS]

    def open_yours(self, t: dict) -> list[str]:
        """The commands that open the learner's saved trace at its first difference."""
        raise NotImplementedError

    def open_reference(self, t: dict) -> list[str]:
        """The command that opens the reference's trace where the learner's run stopped."""
        raise NotImplementedError

    def report(self) -> str:
        lines = [self.heading()]
        if self.problem:
            return "\n".join(lines + self.problem_lines())
        lines += self.before_runs()
        explained = 0  # the first failures in full; the later ones by their first line
        for c in self.cases:
            lines.append(f"  {'ok  ' if c.matches else 'FAIL'} {c.run}: {c.summary}")
            if not c.matches and explained < SHOWN:
                lines += [f"       {d}" for d in c.details]
                explained += 1
        t = self.traces
        if t and "yours" in t:
            lines.append(f"  the first failing run ({t['case']}) is saved: yours {t['yours']}, the reference's "
                         f"{t['reference']}; open the first difference with (or add --open to this check)")
            lines += [f"       {command}" for command in self.open_yours(t)]
        elif t:
            lines.append(self.stopped_line(t))
            lines += [f"       {command}" for command in self.open_reference(t)]
        return "\n".join(lines + [self.MATCHES if self.matches else self.NOT_YET])

    def stopped_line(self, t: dict) -> str:
        return (f"  your run on {t['case']} stopped there; the reference's run is saved as {t['reference']}: "
                f"see what it does at that step with (or add --open to this check)")
