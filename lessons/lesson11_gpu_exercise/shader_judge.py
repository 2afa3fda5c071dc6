"""Judge a learner's nearest-neighbour compute shader: compile it, run the whole GL build with it,
compare the trace with the reference's, and say where and why they part.

The learner's file takes the place of gpu/gl/shaders/nearest_neighbours.comp for the builds run
inside `programs.shader_overrides`; everything else is the GL execution as it ships. Compile
errors are reported at the learner's own lines: the driver numbers the lines of the text it
was given (the file with its #includes expanded and the host's #defines after #version), and
`programs.source_lines` says which file and line each of those came from.

Each run records its iterations through `_Watch`, which compares the learner's nearest
neighbours and distances with the reference's as the build goes (the first difference stops
it: a wrong search can leave a build without a single mutual pair, which would never end) and
refuses a neighbour outside the window before the GL build reads through it. A completed run
is then compared whole (ploc.reference.spec.compare). The GL work happens in a child process
with its own time limit, so a shader that loops forever costs the learner a clear message.
"""

from __future__ import annotations

import os
import pickle
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ploc.reference import Config, build, load_scene
from ploc.reference.spec.compare import Divergence, compare_traces
from ploc.reference.spec.geometry import frame_scale, surface_area
from ploc.reference.spec.trace import Trace, TraceRecorder

SHADER = "nearest_neighbours.comp"
RUN_SECONDS = 60.0  # every GL build of a check together, on llvmpipe: a few seconds when the shader is right
_ERROR = re.compile(r"^\s*\d+:(\d+)\((\d+)\):\s*(error|warning)\s*:?\s*(.*)$")


# ---------------------------------------------------------------------------------------------
# Compiling

def _define_sets(radii) -> list[tuple[tuple[str, object], ...]]:
    """The #define sets the GL build compiles the search with for these radii (iterations.search_kernel)."""
    from ploc.gpu.gl.iterations import SHARED_RADII, WG

    sets = []
    for r in radii:
        limit = next((x for x in SHARED_RADII if r <= x), None)
        d = (("WINDOW_CAPACITY", WG + 2 * limit),) if limit else (("WINDOW_IN_BUFFER", 1),)
        if d not in sets:
            sets.append(d)
    return sets


def map_compile_errors(message: str, origins: list[tuple[str, int]], file: str, text: str = "") -> list[str]:
    """The driver's error lines with each line number replaced by its file and line (and, for the
    learner's file, that line's text)."""
    own = text.split("\n")
    out = []
    for line in message.splitlines():
        match = _ERROR.match(line)
        if match is None:
            continue
        number, column, kind, text = int(match.group(1)), match.group(2), match.group(3), match.group(4)
        origin, at = origins[number - 1] if 0 < number <= len(origins) else ("?", number)
        where = f"{file}:{at}:{column}" if origin == SHADER else f"{origin} line {at} (included)"
        shown = f"  [{at:>3} | {own[at - 1].strip()}]" if origin == SHADER and 0 < at <= len(own) else ""
        out.append(f"{where}: {kind}: {text}{shown}")
    return out or [line.strip() for line in message.splitlines() if line.strip()][-3:]


def compile_problems(text: str, file: str, radii) -> list[str]:
    """[] when the shader compiles with every #define set the build uses, else the errors at their lines."""
    from ploc.gpu.gl import programs
    from ploc.gpu.gl.context import get_context

    ctx = get_context()
    problems: list[str] = []
    with programs.shader_overrides({SHADER: text}), ctx:
        for defines in _define_sets(radii):
            try:
                source, origins = programs.source_lines(SHADER, defines)
            except ValueError as e:
                return [f"{file}: {e}"]
            try:
                ctx.compute_shader(source).release()
            except Exception as e:  # moderngl.Error carries the driver's log
                flags = " ".join(f"{k}={v}" for k, v in defines)
                for line in map_compile_errors(str(e), origins, file, text):
                    entry = f"{line}   (compiled with {flags})"
                    if not any(p.split("   (")[0] == line for p in problems):
                        problems.append(entry)
    return problems


# ---------------------------------------------------------------------------------------------
# Running

class Stop(Exception):
    """The learner's run left the reference's at this iteration and slot (or went out of bounds)."""

    def __init__(self, iteration: int, slot: int, field: str, yours, reference, note: str = "") -> None:
        super().__init__(iteration, slot, field, yours, reference, note)  # all of them: it is pickled
        self.iteration, self.slot, self.field, self.yours, self.reference, self.note = \
            iteration, slot, field, yours, reference, note


class _Watch(TraceRecorder):
    """A TraceRecorder that compares each iteration of the learner's run with the reference's. It
    keeps the first difference (`first`) and lets the build go on, so the run ends as a whole trace
    to open at that difference; it stops the build only where going on would read outside the
    cluster array (a neighbour outside the window) or never end (an iteration without a merge)."""

    def __init__(self, reference: Trace, config: Config) -> None:
        super().__init__()
        self.reference, self.config = reference, config
        self.first: Stop | None = None

    def iteration(self, clusters, nn, distance, new_node, next_position) -> None:
        k = len(self._iterations)
        c = len(clusters)
        r = self.config.radius_at(k)
        slots = np.arange(c)
        outside = (nn < np.maximum(0, slots - r)) | (nn > np.minimum(c - 1, slots + r)) | (nn == slots)
        if self.first is None and k < self.reference.iterations:
            ref = self.reference.iteration(k)
            if len(ref["nn"]) == c:
                for name, mine, theirs in (("nn", nn, ref["nn"]), ("distance", distance, ref["distance"])):
                    mine = np.asarray(mine)
                    differ = mine.view(np.uint32) != theirs.view(np.uint32) if name == "distance" else mine != theirs
                    if differ.any():
                        i = int(np.flatnonzero(differ)[0])
                        self.first = Stop(k, i, name, mine[i].item(), theirs[i].item())
                        break
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            raise self.first or Stop(k, i, "nn", int(nn[i]), None, f"slot {int(nn[i])} is no candidate of slot {i}: "
                                                                   f"its window is {max(0, i - r)} .. "
                                                                   f"{min(c - 1, i + r)} without {i} itself")
        if c > 1 and not (np.asarray(new_node) >= 0).any():
            raise self.first or Stop(k, 0, "nn", None, None,
                                     f"iteration {k} merged no pair of clusters, so the build would never end")
        super().iteration(clusters, nn, distance, new_node, next_position)


def learner_run(text: str, primitives: np.ndarray, config: Config, reference: Trace):
    """The GL build with the learner's search: ("trace", Trace), ("differs", (Stop, Trace)) for a run
    that finished after a first difference, ("stop", Stop) for one that could not, or ("error", message)."""
    from ploc.gpu.gl import programs
    from ploc.gpu.gl.build import build_gl
    from ploc.reference.tools.build import primitive_boxes

    watch = _Watch(reference, config)
    try:
        with programs.shader_overrides({SHADER: text}):
            out = build_gl(primitive_boxes(primitives), config, watch)
    except Stop as stop:
        return "stop", stop
    except RuntimeError as e:
        return "error", str(e)
    triangles = primitives if primitives.shape[1] == 3 else None
    trace = watch.finish("gl", config, out.bvh, triangles)
    return ("trace", trace) if watch.first is None else ("differs", (watch.first, trace))


def run_all(text: str, jobs: list, seconds: float = RUN_SECONDS) -> tuple[list, str | None]:
    """learner_run for every (primitives, config, reference) in a child process, within `seconds`.
    Returns the outcomes in order (None for those not reached) and why the child stopped early."""
    with tempfile.TemporaryDirectory(prefix="ploc-lesson-11-") as tmp:
        given, taken = Path(tmp) / "jobs.pickle", Path(tmp) / "outcomes.pickle"
        given.write_bytes(pickle.dumps((text, jobs)))
        why = None
        try:
            child = f"from {__name__} import _child; _child({str(given)!r}, {str(taken)!r})"
            done = subprocess.run([sys.executable, "-c", child], timeout=seconds,
                                  stdin=subprocess.DEVNULL, capture_output=True, text=True, errors="replace")
            if done.returncode != 0:
                last = (done.stderr.strip().splitlines() or ["no message"])[-1]
                why = f"the GL build ended the process (exit status {done.returncode}: {last})"
        except subprocess.TimeoutExpired:
            why = (f"the GL builds did not finish within {seconds:g} s: does a loop in your shader never end "
                   "(a bound that is never reached, an index that never moves)?")
        outcomes = pickle.loads(taken.read_bytes()) if taken.is_file() else []
    return outcomes + [None] * (len(jobs) - len(outcomes)), why


def _child(given: str, taken: str) -> None:
    """The child: run the jobs in order, rewriting the outcomes file after each (a hang loses none)."""
    text, jobs = pickle.loads(Path(given).read_bytes())
    outcomes = []
    for primitives, config, reference in jobs:
        outcomes.append(learner_run(text, primitives, config, reference))
        partial = Path(taken).with_suffix(".partial")
        partial.write_bytes(pickle.dumps(outcomes))
        os.replace(partial, taken)


# ---------------------------------------------------------------------------------------------
# Explaining a difference

def _bits(x) -> str:
    return f"{float(np.float32(x))!r} (bits 0x{int(np.float32(x).view(np.uint32)):08x})"


def _frame_boxes(trace: Trace, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The boxes of iteration k's clusters in the normalised frame, as the search sees them."""
    nodes = trace.iteration(k)["clusters"]
    scale = frame_scale(int(trace.arrays["frame/exponent"][0]))
    return trace.arrays["nodes/lo"][nodes] * scale, trace.arrays["nodes/hi"][nodes] * scale


def _d32(lo, hi, i, j) -> np.float32:
    return np.float32(surface_area(np.minimum(lo[i], lo[j]), np.maximum(hi[i], hi[j])))


def _d_exact(lo, hi, i, j) -> float:
    d = np.maximum(hi[i], hi[j]).astype(np.float64) - np.minimum(lo[i], lo[j]).astype(np.float64)
    return float(2.0 * ((d[0] * d[1] + d[1] * d[2]) + d[2] * d[0]))


SHADER_FORMULA = "common.glsl's surface_area of the union, in float32, `precise`, summed in its order"


def explain(stop: Stop, reference: Trace, config: Config, formula: str = SHADER_FORMULA) -> list[str]:
    """What the first difference of the search says about the search, in a few lines."""
    k, i = stop.iteration, stop.slot
    if stop.note and stop.reference is None:
        return [f"iteration {k}, slot {i}: {stop.note}"]
    lo, hi = _frame_boxes(reference, k)
    c, r = len(lo), config.radius_at(k)
    ref_j = int(reference.iteration(k)["nn"][i])
    ref_d = reference.iteration(k)["distance"][i]
    window = f"the window of slot {i} is {max(0, i - r)} .. {min(c - 1, i + r)} (r = {r}, {c} clusters)"
    if stop.field == "distance":
        lines = [f"iteration {k}, slot {i}: both pick slot {ref_j}, but your distance is {_bits(stop.yours)} and "
                 f"the float32 formula's is {_bits(ref_d)}"]
        ulps = abs(int(np.float32(stop.yours).view(np.int32)) - int(np.float32(ref_d).view(np.int32)))
        lines.append(f"{ulps} ulp apart: the distance must be {formula}; another precision (double) or another "
                     "order of the sums rounds differently")
        return lines
    j = int(stop.yours)
    lines = [f"iteration {k}, slot {i}: your nearest neighbour is slot {j}, the reference's is slot {ref_j}; {window}"]
    if not (max(0, i - r) <= j <= min(c - 1, i + r)) or j == i:
        why = ("your shader accepted no candidate (nn = -1)" if j == -1 else
               f"slot {j} is the cluster itself, never its own neighbour" if j == i else f"slot {j} is not a candidate")
        return lines + [why]
    dj, dref = _d32(lo, hi, i, j), np.float32(ref_d)
    exact_j, exact_ref = _d_exact(lo, hi, i, j), _d_exact(lo, hi, i, ref_j)
    if dj == dref:
        rule = ("paper: the lowest slot j wins" if config.ties == "paper" else
                "robust: the nearer offset |j - i| wins, and at equal offsets even slots prefer i + 1, odd ones i - 1")
        lines.append(f"a tie in float32: d({i}, {j}) = d({i}, {ref_j}) = {_bits(dj)}; the tie rule decides "
                     f"(ties = {config.ties}, {rule})")
        if exact_j != exact_ref:
            lines.append(f"in exact arithmetic the two differ ({exact_j!r} against {exact_ref!r}): PLOC decides on "
                         "the float32 distances, so a search in another precision breaks this tie differently")
        return lines
    lines.append(f"d({i}, {ref_j}) = {_bits(dref)} is smaller than d({i}, {j}) = {_bits(dj)}")
    if (exact_j < exact_ref) != (dj < dref):
        return lines + [f"in exact arithmetic slot {j} is nearer ({exact_j!r} against {exact_ref!r}); in float32 it "
                        f"is not: PLOC decides on the float32 distances ({formula})"]
    if ref_j in (i - r, i + r, max(0, i - r), min(c - 1, i + r)):
        lines.append(f"slot {ref_j} is at an end of the window: does your loop reach both ends, i - r and i + r "
                     "(clamped to 0 .. c - 1)?")
    return lines


# ---------------------------------------------------------------------------------------------
# The check

@dataclass(frozen=True)
class Run:
    """One run of the check: a scene (a name, or boxes with a label) and the Config's options."""

    label: str
    options: dict
    boxes: np.ndarray | None = None  # None: `label` is a scene name for load_scene

    @property
    def config(self) -> Config:
        return Config(**self.options)

    def __str__(self) -> str:
        c = self.config
        return f"{self.label} (r = {c.radius}, ties {c.ties})"

    def primitives(self) -> np.ndarray:
        return self.boxes if self.boxes is not None else load_scene(self.label).primitives


@dataclass
class Outcome:
    run: Run
    matches: bool
    summary: str
    details: list
    trace: Trace | None = None
    reference: Trace | None = None
    at: tuple[int, int] | None = None  # (iteration, slot) of the first difference


def _where(d: Divergence) -> tuple[int, int] | None:
    return (d.iteration, d.index) if d.iteration is not None and d.index is not None else None


def judge_shader(path: Path, runs: tuple[Run, ...], seconds: float = RUN_SECONDS) -> tuple[list[str], list[Outcome]]:
    """(compile problems, one Outcome per run); no runs are made when the shader does not compile."""
    text = path.read_text(errors="replace")
    problems = compile_problems(text, path.name, sorted({run.config.radius for run in runs}))
    if problems:
        return problems, []
    references, jobs = [], []
    for run in runs:
        primitives = run.primitives()
        references.append(build(primitives, run.config, impl="vectorized", record=True).trace)
        jobs.append((primitives, run.config, references[-1]))
    outcomes, why = run_all(text, jobs, seconds)
    results = []
    for run, reference, outcome in zip(runs, references, outcomes):
        if outcome is None:
            results.append(Outcome(run, False, "not run", [why or "the check stopped before this run"], None, reference))
            continue
        kind, value = outcome
        if kind in ("stop", "differs"):
            stop, trace = (value, None) if kind == "stop" else value
            at = f"iteration {stop.iteration}, step nearest_neighbours, cluster {stop.slot}"
            summary = f"first divergence at {at}: {stop.field} differs" if stop.reference is not None or \
                stop.yours is not None else f"stopped at {at}"
            results.append(Outcome(run, False, summary, explain(stop, reference, run.config), trace, reference,
                                   (stop.iteration, stop.slot)))
        elif kind == "error":
            results.append(Outcome(run, False, "the GL build failed", [value], None, reference))
        else:
            d = compare_traces(reference, value)
            if d is None:
                results.append(Outcome(run, True, "matches, bit for bit", [], value, reference))
            else:
                # The search's own arrays agreed (the watch compared them), so this lies in what follows it.
                results.append(Outcome(run, False, str(d).replace(" in A,", " in the reference,").replace(
                    " in B", " in yours"), [], value, reference, _where(d)))
    return [], results


def save_runs(outcomes: list[Outcome], out: Path | None) -> dict:
    """The first failing run's traces, for ploc view, compare and debug: the learner's where it
    finished, the reference's always. Into `out` (and OUT.reference.trace) or a fresh folder."""
    failing = next((o for o in outcomes if not o.matches and o.reference is not None), None)
    if failing is None:
        return {}
    from ploc.reference.io.traces import save_trace

    if out is None:  # a folder of this run's own: another check never overwrites it
        folder = Path(tempfile.mkdtemp(prefix="ploc-lesson-11-"))
        out, reference_path = folder / "yours.trace", folder / "reference.trace"
    else:
        reference_path = out.with_name(out.stem + ".reference" + (out.suffix or ".trace"))
    save_trace(failing.reference, reference_path)
    saved = {"reference": str(reference_path), "case": str(failing.run)}
    if failing.trace is not None:
        failing.trace.meta["execution"] = "lesson 11: your nearest_neighbours.comp"
        save_trace(failing.trace, out)
        saved["yours"] = str(out)
    at = []
    if failing.at is not None:
        k, slot = failing.at
        saved["step"], saved["cluster"] = f"nearest_neighbours:{k}", slot
        at = ["--step", saved["step"], "--cluster", str(slot)]
    saved["open"] = ["ploc", "view", saved.get("yours", str(reference_path)), *at]
    return saved
