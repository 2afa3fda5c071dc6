"""The report of lesson 11's check: the compile step, then one line per whole GL build."""

from __future__ import annotations

from dataclasses import dataclass, field

from ploc.lessons.checker.whole_runs import WholeRunCheck


@dataclass
class ShaderCheck(WholeRunCheck):
    compile_errors: list = field(default_factory=list)

    RUNS = "  whole GL builds with your shader (trace against the reference's trace):"
    MATCHES = "your shader matches the reference on every run, bit for bit"
    NOT_YET = "not yet: the first difference above is where your search and the reference part ways"

    def extra_json(self) -> dict:
        return {"compile_errors": list(self.compile_errors)}

    def problem_lines(self) -> list[str]:
        return [f"  FAIL {self.problem}", "not yet: fix the first error above, then check again"]

    def before_runs(self) -> list[str]:
        return ["  ok   compiles (OpenGL 4.3, with the window sizes of the runs below)", self.RUNS]

    @staticmethod
    def _at(t: dict) -> str:
        return f" --step {t['step']} --cluster {t['cluster']}" if "step" in t else ""

    def open_yours(self, t: dict) -> list[str]:
        return [f"ploc view {t['yours']}{self._at(t)}", f"ploc debug {t['reference']} {t['yours']}{self._at(t)}"]

    def open_reference(self, t: dict) -> list[str]:
        return [f"ploc view {t['reference']}{self._at(t)}"]
