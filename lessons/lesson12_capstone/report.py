"""The report of lesson 12's check: one line per scene, then where to open the first difference."""

from __future__ import annotations

import shlex
from dataclasses import dataclass

from ploc.lessons.checker.whole_runs import WholeRunCheck


@dataclass
class LoopCheck(WholeRunCheck):
    RUNS = "  whole runs (your loop's trace against the reference's, every array):"
    MATCHES = "your loop matches the reference on every run, bit for bit: you have written PLOC"
    NOT_YET = "not yet: the first difference above is where your loop and the reference part ways"

    def heading(self) -> str:
        return f"lesson {self.lesson}: checking {self.function}() from {self.file} against the reference"

    def open_yours(self, t: dict) -> list[str]:
        return [shlex.join(t["open"]), shlex.join(t["debug"])]

    def open_reference(self, t: dict) -> list[str]:
        return [shlex.join(t["open"])]
