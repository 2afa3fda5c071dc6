"""`ploc verify`: check a trace from any PLOC implementation against the rules of PLOC, level by level.

    from ploc.reference.tools.verify import read_trace_data, verify
    report = verify(read_trace_data("their.trace"), scene_boxes)

rules.py names the rules (stable ids), levels 1-4 live in level1.py .. level4.py, engine.py runs
them, report.py says what was found. The checker recomputes everything with its own formulas
(formulas.py) and imports none of the specification's builders (the import-linter contract in
pyproject.toml); the comparison with a fresh reference run that closes level 4 is passed in as
`fresh` by the CLI (reference/cli/verify.py), which may run the builders.
"""

from ploc.reference.tools.verify.data import TraceData
from ploc.reference.tools.verify.engine import verify
from ploc.reference.tools.verify.report import Report, Violation
from ploc.reference.tools.verify.rules import LEVELS, RULES

__all__ = ["LEVELS", "RULES", "Report", "TraceData", "Violation", "verify", "read_trace_data"]


def read_trace_data(path):
    from ploc.reference.tools.verify.reader import read_trace_data as read

    return read(path)
