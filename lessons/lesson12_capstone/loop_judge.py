"""Judge a learner's whole PLOC loop: run it on each scene, turn what it logged into a trace, and
compare that trace with the reference's, whole.

The learner's loop reports to a `Watched` log, which compares each report with the reference's
run as it arrives: the codes and the order after step 3, then every iteration's arrays in the
walk's order (clusters, nn, distance, new_node, next_position, as ploc.reference.spec.compare
walks them). The first difference stops the loop there, so a loop that would never end (no pair
merges) or that runs on from a wrong step costs nothing, and the report names the step,
iteration and slot. A loop that finishes is assembled into a trace (the nodes' boxes from the
merges it logged, unions of the input boxes; step 5, the collapse, by the specification) and
compared whole. Each run has a time limit.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ploc.lessons.lesson12_capstone.given import Log
from ploc.reference import Config, build, load_scene
from ploc.reference.spec.collapse import collapse_sequential
from ploc.reference.spec.compare import STEP_OF_FIELD, Divergence, compare_traces
from ploc.reference.spec.geometry import F32, frame_exponent, frame_scale
from ploc.reference.spec.result import binary_bvh
from ploc.reference.spec.trace import ITERATION_FIELDS, Trace, TraceRecorder

RUN_SECONDS = 20.0  # one scene; the worked solution needs well under a second on each of the capstone's


class Stop(Exception):
    """The learner's run parted from the reference's here (a Divergence), or could not go on."""

    def __init__(self, divergence: Divergence | None, note: str = "") -> None:
        super().__init__(divergence, note)
        self.divergence, self.note = divergence, note


def _first(a, b) -> int | None:
    a, b = np.asarray(a), np.asarray(b)
    n = min(len(a), len(b))
    if a.dtype.kind == "f" or b.dtype.kind == "f":
        differ = np.asarray(a[:n], np.float32).view(np.uint32) != np.asarray(b[:n], np.float32).view(np.uint32)
    else:
        differ = a[:n] != b[:n]
    hits = np.flatnonzero(differ)
    if hits.size:
        return int(hits[0])
    return None if len(a) == len(b) else n


def _value(a, i):
    return np.asarray(a)[i].item() if i < len(a) else "<missing>"


class Watched(Log):
    """The Log given to the learner: it notes the first report that differs from the reference's
    run (the earliest cause, even when the loop fails later) and stops the loop only where it
    cannot go on: an iteration that merges nothing (it would never end), or reports that are no
    arrays of numbers."""

    def __init__(self, reference: Trace) -> None:
        super().__init__()
        self.reference = reference
        self.n = reference.primitives
        self.first: Divergence | None = None

    def _differs(self, d: Divergence) -> None:
        if self.first is None:
            self.first = d

    def morton(self, frame, codes, order) -> None:
        super().morton(frame, codes, order)
        A = self.reference.arrays
        for step, name, mine, theirs, what in (("morton_codes", "code", self.codes, A["morton/codes"], "primitive"),
                                               ("sort", "order", self.order, A["sort/order"], "position")):
            try:
                mine_array = np.asarray(mine, theirs.dtype)
            except (OverflowError, ValueError, TypeError) as e:
                raise Stop(None, f"log.morton: the {name}s are not {theirs.dtype} integers ({e})") from None
            if (i := _first(mine_array, theirs)) is not None:
                self._differs(Divergence(step, name, i, None, _value(mine_array, i), _value(theirs, i), what))

    def iteration(self, clusters, nn, distance, new_node, next_position) -> None:
        super().iteration(clusters, nn, distance, new_node, next_position)
        k = len(self.rows) - 1
        row = {}
        for f, values in zip(ITERATION_FIELDS, self.rows[-1]):
            try:
                row[f] = np.asarray(values, np.float32 if f == "distance" else np.int64)
            except (OverflowError, ValueError, TypeError) as e:
                raise Stop(self.first, f"log.iteration({f}=...) at iteration {k}: not an array of numbers ({e})") from None
        if k >= self.reference.iterations:
            self._differs(Divergence("compaction", "count", None, self.reference.iterations, k + 1,
                                     self.reference.iterations, "entry"))
        else:
            ref = self.reference.iteration(k)
            for f in ITERATION_FIELDS:
                step, at = (("sort", None) if k == 0 else ("compaction", k - 1)) if f == "clusters" else \
                    (STEP_OF_FIELD[f], k)
                if (i := _first(row[f], ref[f])) is not None:
                    self._differs(Divergence(step, f, i, at, _value(row[f], i), _value(ref[f], i)))
                    break
        if len(row["clusters"]) > 1 and not (row["new_node"] >= 0).any():
            raise Stop(self.first, f"iteration {k} merged no pair of clusters, so your loop would never end")
        if k + 1 >= max(self.n, 2):
            raise Stop(self.first, f"your loop reached iteration {k} of N = {self.n} primitives: PLOC merges at "
                                   f"least one pair per iteration, so it ends after at most N - 1")


def assemble(log: Log, boxes: np.ndarray, config: Config, triangles) -> Trace:
    """The learner's run as a trace: its codes, order and iterations, the tree its merges made, and
    (when the Config collapses) the specification's collapse of that tree."""
    n = len(boxes)
    exponent = frame_exponent(boxes)
    record = TraceRecorder()
    record.morton(exponent, log.frame, np.array(log.codes, np.uint64), np.array(log.order, np.int32))
    for row in log.rows:
        record.iteration(*row)
    missing = sorted(set(range(n - 1)) - set(log.children))
    if missing:
        raise Stop(None, f"log.merge was never called for node {missing[0]} (of {len(missing)} missing): "
                         f"the N - 1 = {n - 1} interior nodes are 0 .. {n - 2}")
    lo = np.zeros((2 * n - 1, 3), np.float32)
    hi = np.zeros((2 * n - 1, 3), np.float32)
    left = np.full(2 * n - 1, -1, np.int32)
    right = np.full(2 * n - 1, -1, np.int32)
    order = np.array(log.order, np.int64)
    lo[n - 1:], hi[n - 1:] = boxes[order, 0], boxes[order, 1]
    for node in range(n - 2, -1, -1):  # children have larger ids than their parent: ids count down
        a, b = log.children[node]
        if not (node < a < 2 * n - 1 and node < b < 2 * n - 1):
            raise Stop(None, f"log.merge({node}, {a}, {b}): a child's id must be larger than its parent's "
                             f"and below 2N - 1 = {2 * n - 1}")
        left[node], right[node] = a, b
        lo[node] = np.where(lo[a] < lo[b], lo[a], lo[b])
        hi[node] = np.where(hi[a] > hi[b], hi[a], hi[b])
    binary = binary_bvh(lo, hi, left, right, order.astype(np.int32))
    record.nodes(lo, hi, binary.left, binary.right)
    bvh = collapse_sequential(binary, frame_scale(exponent), config, record) if config.collapses else binary
    return record.finish("lesson 12: your PLOC loop", config, bvh, triangles)


@dataclass(frozen=True)
class Run:
    label: str
    options: dict
    boxes: np.ndarray | None = None  # None: `label` is a scene name for load_scene

    @property
    def config(self) -> Config:
        return Config(**self.options)

    def __str__(self) -> str:
        c = self.config
        extra = (f", radius {c.radius_schedule}" if c.radius_schedule != "fixed" else "") + \
            (f", leaves {c.leaves}" if c.collapses else "")
        return f"{self.label} (r = {c.radius}, ties {c.ties}{extra})"

    def primitives(self) -> np.ndarray:
        return self.boxes if self.boxes is not None else load_scene(self.label).primitives


@dataclass
class Outcome:
    run: Run
    matches: bool
    summary: str
    details: list = field(default_factory=list)
    trace: Trace | None = None
    reference: Trace | None = None
    divergence: Divergence | None = None


def _frame_boxes(boxes: np.ndarray) -> list[tuple]:
    s = frame_scale(frame_exponent(boxes))
    return [tuple(F32(v) * s for v in (*b[0], *b[1])) for b in boxes]


def judge_run(function, run: Run, seconds: float = RUN_SECONDS, path: Path | None = None) -> Outcome:
    from ploc.lessons.checker.limits import LearnerExit, TimeLimit, guarded
    from ploc.reference.tools.build import primitive_boxes

    primitives = run.primitives()
    reference = build(primitives, run.config, impl="vectorized", record=True).trace
    boxes = primitive_boxes(primitives)
    log = Watched(reference)
    mine = guarded(function, "ploc_loop()", seconds)
    try:
        mine(_frame_boxes(boxes), run.config, log)
        trace = assemble(log, boxes, run.config, primitives if primitives.shape[1] == 3 else None)
    except Stop as stop:
        d = stop.divergence or log.first
        summary = _words(d) if d is not None else "stopped"
        note = [f"and then: {stop.note}" if d is not None else stop.note] if stop.note else []
        return Outcome(run, False, summary, hints(d, reference, run.config) + note, None, reference, d)
    except (TimeLimit, LearnerExit) as e:
        return Outcome(run, False, "did not finish", [str(e)], None, reference, log.first)
    except Exception as e:  # noqa: BLE001 (the learner's error, theirs to see)
        at = f" in iteration {len(log.rows)}" if log.rows else ""
        details = [f"{type(e).__name__}: {e}{_where_in(e, path)}"]
        if log.first is not None:  # the earliest cause, before the error
            details.append(f"before it: {_words(log.first)}")
            details += hints(log.first, reference, run.config)
        return Outcome(run, False, f"raised {type(e).__name__}{at}", details, None, reference, log.first)
    d = compare_traces(trace, reference)
    if d is None:
        return Outcome(run, True, "the whole trace matches, bit for bit", [], trace, reference)
    return Outcome(run, False, _words(d), hints(d, reference, run.config), trace, reference, d)


def _where_in(e: BaseException, path: Path | None) -> str:
    """' (your file, line L, in NAME)' for the deepest frame of the traceback in the learner's file."""
    import traceback

    frames = [f for f in traceback.extract_tb(e.__traceback__) if path is not None and Path(f.filename) == path]
    return f" ({path.name} line {frames[-1].lineno}, in {frames[-1].name})" if frames else ""


def hints(d: Divergence | None, reference: Trace, config: Config) -> list[str]:
    """What a difference at this step usually means (the search's own explanation is lesson 11's)."""
    if d is None:
        return []
    if d.step == "nearest_neighbours" and d.iteration is not None and d.index is not None:
        from ploc.lessons.lesson11_gpu_exercise.shader_judge import Stop as SearchStop
        from ploc.lessons.lesson11_gpu_exercise.shader_judge import explain

        try:
            return explain(SearchStop(d.iteration, d.index, d.field, d.a, d.b), reference, config,
                           formula="the given distance(a, b), float32 in the specification's order")
        except (IndexError, TypeError, ValueError):
            return []
    return {
        "morton_codes": ["each code is morton_code(frame, box) of the primitive's own box, in input order"],
        "sort": ["the order is by (code, primitive index): primitives with equal codes keep their input order"],
        "mutual_merges": ["slots i and nn(i) merge when nn(nn(i)) == i; the lower slot makes the node, with children "
                          "(clusters[i], clusters[nn(i)]); this iteration's m new nodes take the ids next_free - m .. "
                          "next_free - 1 in slot order (an exclusive scan of the merge flags)"],
        "compaction": ["the next array keeps the surviving slots in their order: a merging slot holds its new node "
                       "in its own place, the upper slot of each pair is emptied (next_position -1)"],
    }.get(d.step, [])


def _words(d: Divergence) -> str:
    return str(d).replace(" in A,", " in yours,").replace(" in B", " in the reference's")


def view_arguments(d: Divergence | None) -> list[str]:
    """`ploc view`/`ploc debug` options that open a trace where `d` is."""
    if d is None:
        return []
    if d.iteration is None:
        return ["--step", d.step] if d.step in ("morton_codes", "sort", "collapse") else []
    step = d.step if d.step in ("nearest_neighbours", "mutual_merges", "compaction") else "nearest_neighbours"
    out = ["--step", f"{step}:{d.iteration}"]
    if d.what == "cluster" and d.index is not None:
        out += ["--cluster", str(d.index)]
    return out


def save_first_failure(outcomes: list[Outcome], out: Path | None) -> dict:
    """The first failing run's traces (the learner's where it finished, the reference's always),
    into `out` and OUT.reference.trace, or a fresh folder of this check's own, with the commands."""
    failing = next((o for o in outcomes if not o.matches and o.reference is not None), None)
    if failing is None:
        return {}
    from ploc.reference.io.traces import save_trace

    if out is None:
        folder = Path(tempfile.mkdtemp(prefix="ploc-lesson-12-"))
        out, reference_path = folder / "yours.trace", folder / "reference.trace"
    else:
        reference_path = out.with_name(out.stem + ".reference" + (out.suffix or ".trace"))
    save_trace(failing.reference, reference_path)
    at = view_arguments(failing.divergence)
    saved = {"reference": str(reference_path), "case": str(failing.run), "at": at}
    if failing.trace is not None:
        save_trace(failing.trace, out)
        saved["yours"] = str(out)
        saved["open"] = ["ploc", "view", str(out), *at]
        saved["debug"] = ["ploc", "debug", str(reference_path), str(out), *at]
    else:
        saved["open"] = ["ploc", "view", str(reference_path), *at]
    return saved
