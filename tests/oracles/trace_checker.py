"""The first-principles trace checker, as the tests use it: `ploc verify`'s checker (ploc.reference.tools.verify).

That checker recomputes every decision of a recorded run from the rules of PLOC and the
specification's stated formulas, with its own float32 arithmetic: it imports nothing of
ploc.reference.spec.geometry, morton, collapse, sequential or vectorized (an import-linter
contract holds it to that), so a bug in those files, shared by every execution that mirrors them,
still shows. Here a PLOC Lab trace is held to all four levels (levels 1-3 and the first-principles
half of 4, without the fresh reference run, which would share the bug), every check must have run,
and the Config's radius schedule is held to the checker's own statement of it.
"""

from __future__ import annotations

from ploc.reference.tools.verify import TraceData, verify
from ploc.reference.tools.verify.choices import grow_radius
from ploc.reference.tools.verify.formulas import surface_area

__all__ = ["TraceViolation", "check_trace", "grow_radius", "surface_area"]
FRESH_RUN = "the comparison with a fresh reference run (no scene given)"


class TraceViolation(AssertionError):
    """The trace breaks a rule of the algorithm; the message names the rule, the step and the place."""


def check_trace(trace, boxes, config=None) -> None:
    """Raise TraceViolation at the first rule the recorded run breaks; `boxes` is the (N, 2, 3) input."""
    config = config or trace.config
    if trace.primitives != len(boxes):
        raise TraceViolation(f"input: trace has {trace.primitives} primitives, the scene {len(boxes)}")
    for k in range(trace.iterations):
        expected = config.radius if config.radius_schedule == "fixed" else grow_radius(config.radius, k)
        if config.radius_at(k) != expected:
            raise TraceViolation(f"schedule: Config.radius_at({k}) = {config.radius_at(k)}, the schedule says {expected}")
    data = TraceData(dict(trace.meta, config=config.to_json()), trace.arrays, "trace")
    report = verify(data, boxes)
    if report.violation is not None:
        raise TraceViolation(str(report.violation))
    left = [u for r in report.levels.values() for u in r.unchecked if u != FRESH_RUN]
    if left or report.reached != 4:
        raise TraceViolation(f"incomplete: reached level {report.reached}; not checked: {left}")
