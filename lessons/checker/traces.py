"""`--save-trace`: the learner's run of the first case that differs, and the reference's beside it.

The reference's path is derived from the learner's (OUT.reference.trace); neither may be one of the
inputs (the learner's file above all), which `derived_paths` checks before anything runs.
"""

from __future__ import annotations

from pathlib import Path

from ploc.reference.io import save_trace
from ploc.reference.spec.errors import PlocError
from ploc.reference.spec.trace import Trace


def reference_path(out: Path) -> Path:
    out = Path(out)
    return out.with_name(out.stem + ".reference" + (out.suffix or ".trace"))


def derived_paths(out, inputs) -> tuple[Path, Path]:
    """(yours, reference) for --save-trace OUT, refused with one line when either is an input."""
    out = Path(out)
    outputs = (("--save-trace", out), ("the reference's trace (derived from --save-trace)", reference_path(out)))
    for name, path in outputs:
        for given in inputs:
            if Path(given).resolve() == path.resolve():
                raise PlocError(f"{name} would write {path}, which is an input ({given}); choose another "
                                "--save-trace name")
    if out.resolve() == reference_path(out).resolve():
        raise PlocError(f"--save-trace {out}: the two traces would share one path")
    return out, reference_path(out)


def save(result, runs, out: Path) -> None:
    """Writes into result.traces (or says in result.trace_note why nothing was written)."""
    chosen = next(((ref, trace) for ref, outcome, trace in runs if not outcome.matches and trace is not None), None)
    stopped = next((ref for ref, outcome, trace in runs if not outcome.matches and trace is None), None)
    if chosen is None and stopped is not None:
        result.trace_note = (f"--save-trace: your run on {stopped.case} stopped before the end, so there is no "
                             "complete trace of it to save; fix the error above first")
        return
    if chosen is None:
        chosen = next(((ref, trace) for ref, outcome, trace in runs if trace is not None), None)
    if chosen is None:
        result.trace_note = "--save-trace: no run finished, so there is no trace to save"
        return
    ref, trace = chosen
    out, other = derived_paths(out, [result.file])
    trace.meta["execution"] = f"lesson {result.lesson}: {result.function}() from {Path(result.file).name}"
    save_trace(trace, out)
    save_trace(Trace(dict(ref.trace.meta), dict(ref.trace.arrays)), other)
    result.traces = {"yours": str(out), "reference": str(other), "case": str(ref.case)}
