"""`ploc verify TRACE [SCENE]`: check a trace from any PLOC implementation, level by level.

Exit status as `ploc compare`: 0 when no rule of the levels the trace claims is broken (level 4
for the specification's choices, 3 for other declared choices; `--level` asks for another), 1 at
a broken rule, 2 for bad input. `--json` prints the report as JSON (the egui debugger reads it
as a breakpoint: `ploc debug TRACE --violation REPORT.json`).
"""

from __future__ import annotations

import sys

from rich.console import Console

from ploc.reference.cli.common import emit_json
from ploc.reference.spec.errors import PlocError, TraceError


def register(sub) -> None:
    p = sub.add_parser("verify", help="check a trace from any PLOC implementation against the rules of PLOC (levels 1-4)")
    p.add_argument("trace", nargs="?", help="a trace file (docs/trace-format.md), from PLOC Lab or any other implementation")
    p.add_argument("scene", nargs="?", help="the scene it was built from (builtin:..., a mesh, or an (N, 2, 3) .npy of boxes)")
    p.add_argument("--level", type=int, choices=(1, 2, 3, 4), help="the level to require (default: the one the trace claims)")
    p.add_argument("--reference", default="vectorized", metavar="IMPL",
                   help="the execution of the fresh reference run that closes level 4 (default vectorized, the "
                        "specification's own; native is bit-identical by the equivalence tests and faster on big scenes)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--rules", action="store_true", help="list the rules and levels, then exit")
    p.set_defaults(run=run_verify)


def print_rules() -> None:
    from ploc.reference.tools.verify import LEVELS, RULES

    for level, meaning in LEVELS.items():
        print(f"level {level}: {meaning}")
        for r in RULES:
            if r.level == level:
                print(f"  {r.id:20} {r.step:19} {r.sentence}")


def run_verify(args) -> int:
    from ploc.reference.tools.verify import read_trace_data, verify
    from ploc.reference.tools.verify.engine import PASSES

    if args.rules:
        print_rules()
        return 0
    if args.trace is None:
        raise PlocError("ploc verify needs a TRACE (or --rules to list the rules)")
    t = read_trace_data(args.trace)
    scene = boxes = None
    if args.scene:
        from ploc.reference.tools.scenes import load_scene

        scene = load_scene(args.scene)
        boxes = scene.boxes
        if len(boxes) != t.n:
            raise TraceError(f"{args.trace}: the trace has {t.n} primitives, the scene {args.scene} {len(boxes)}")
    fresh, no_fresh = None, "no scene given"
    if scene is not None and full_trace(t) and isinstance(t.meta.get("config"), dict):
        fresh = lambda: fresh_divergence(t, scene, args.reference)  # noqa: E731
    elif scene is not None:
        no_fresh = "the trace lacks arrays every PLOC Lab run records"
    entries = int(t["iterations/offsets"][-1]) if t.has("iterations/offsets") else 0
    with _progress(PASSES * entries, not args.json) as progress:
        report = verify(t, boxes, progress, fresh, no_fresh)
    if args.level:
        report.required = args.level
    if args.json:
        emit_json(report.to_json())
    else:
        for line in report.lines():
            print(line)
    return report.exit_code()


def full_trace(t) -> bool:
    """Does the trace hold every array the format always writes (what compare_traces walks)?"""
    from ploc.reference.spec.schema import trace as schema

    return all(a.name in t.arrays for a in schema.ARRAYS if a.presence == "always")


def fresh_divergence(t, scene, impl: str = "vectorized"):
    """The first divergence between the trace and a fresh reference run of `scene` (compare's walk), or None.
    The checker (ploc.reference.tools.verify) never runs a builder; this closes its level 4."""
    from ploc.reference.spec.compare import compare_traces
    from ploc.reference.spec.config import Config
    from ploc.reference.spec.trace import Trace
    from ploc.reference.tools.build import build

    reference = build(scene, Config.from_json(t.meta["config"]), impl=impl, record=True).trace
    return compare_traces(Trace(t.meta, t.arrays), reference)


class _progress:
    """A rich progress bar over the iteration entries each pass walks, on a terminal and long traces only."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.enabled = total, enabled and total >= 600_000 and sys.stderr.isatty()

    def __enter__(self):
        if not self.enabled:
            return None
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        self.bar = Progress(TextColumn("verifying"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"), TimeElapsedColumn(),
                            console=Console(stderr=True), transient=True)
        self.bar.__enter__()
        self.task = self.bar.add_task("verify", total=self.total)
        return lambda entries: self.bar.advance(self.task, entries)

    def __exit__(self, *exc):
        if self.enabled:
            self.bar.update(self.task, completed=self.total)  # a pass a failed level skips still ends the bar
            self.bar.__exit__(*exc)
        return False
