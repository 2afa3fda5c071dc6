"""The report of lesson 11's check: the compile step, then one line per whole GL build.

It has the shape of the checker's CheckResult (matches, to_json, report), so `ploc lesson check`
prints and serialises it as it does the Python exercises' results.
"""

from __future__ import annotations

from dataclasses import dataclass, field

SHOWN = 2  # failing runs whose explanation the report prints


@dataclass
class ShaderCheck:
    lesson: int
    function: str
    file: str
    cases: list = field(default_factory=list)           # shader_judge.Outcome, one per run
    compile_errors: list = field(default_factory=list)
    problem: str | None = None
    traces: dict = field(default_factory=dict)
    figure: str | None = None
    boundary: list = field(default_factory=list)        # a shader is judged by whole builds only

    @property
    def matches(self) -> bool:
        return self.problem is None and bool(self.cases) and all(c.matches for c in self.cases)

    def to_json(self) -> dict:
        return {"lesson": self.lesson, "function": self.function, "file": self.file, "matches": self.matches,
                "problem": self.problem, "figure": self.figure, "traces": self.traces, "boundary": [],
                "compile_errors": list(self.compile_errors),
                "cases": [{"case": str(c.run), "matches": c.matches, "summary": c.summary, "details": c.details}
                          for c in self.cases]}

    def report(self) -> str:
        lines = [f"lesson {self.lesson}: checking {self.function} from {self.file} against the reference"]
        if self.problem:
            return "\n".join(lines + [f"  FAIL {self.problem}", "not yet: fix the first error above, then check again"])
        lines.append("  ok   compiles (OpenGL 4.3, with the window sizes of the runs below)")
        lines.append("  whole GL builds with your shader (trace against the reference's trace):")
        explained = 0  # the first failures in full; the later ones by their first line
        for c in self.cases:
            lines.append(f"  {'ok  ' if c.matches else 'FAIL'} {c.run}: {c.summary}")
            if not c.matches and explained < SHOWN:
                lines += [f"       {d}" for d in c.details]
                explained += 1
        t = self.traces
        if t:
            at = f" --step {t['step']} --cluster {t['cluster']}" if "step" in t else ""
            if "yours" in t:
                lines.append(f"  the first failing run ({t['case']}) is saved: yours {t['yours']}, the reference's "
                             f"{t['reference']}; open the first difference with (or add --open to this check)")
                lines.append(f"       ploc view {t['yours']}{at}")
                lines.append(f"       ploc debug {t['reference']} {t['yours']}{at}")
            else:
                lines.append(f"  your run on {t['case']} stopped there; the reference's run is saved as "
                             f"{t['reference']}: see what it does at that step with (or add --open to this check)")
                lines.append(f"       ploc view {t['reference']}{at}")
        verdict = ("your shader matches the reference on every run, bit for bit" if self.matches else
                   "not yet: the first difference above is where your search and the reference part ways")
        return "\n".join(lines + [verdict])
