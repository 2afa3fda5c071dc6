"""`ploc build` and `ploc trace`: build a BVH, report it, optionally write the BVH and the trace."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from ..build import build
from ..bvh import save_bvh
from ..scenes import load_scene
from ..validate import validate
from .common import add_build_options, cluster_progress, config_from, emit_json


def register(sub) -> None:
    p = sub.add_parser("build", help="build a BVH and report it")
    add_build_options(p)
    p.add_argument("--out", "-o", help="write the BVH to this file (a zip of .npy arrays)")
    p.add_argument("--trace", help="also record the run and write the trace to this file")
    p.add_argument("--explain", action="store_true", help="print the build plan and why")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run_build)

    t = sub.add_parser("trace", help="build and write the trace of the run")
    add_build_options(t)
    t.add_argument("--output", "-o", required=True, help="trace file to write")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(run=run_trace, explain=False, out=None)


def build_report(scene, args, trace_path=None) -> tuple[dict, object]:
    config = config_from(args)
    with cluster_progress(len(scene), not args.json) as progress:
        result = build(scene, config, impl=args.impl, record=trace_path is not None, progress=progress)
    verdict = validate(result.bvh, scene.boxes)
    report = {
        "scene": scene.name,
        "impl": result.plan.impl,
        "primitives": len(scene),
        "radius": config.radius,
        "ties": config.ties,
        "leaves": config.leaves,
        "morton_bits": config.morton_bits,
        "iterations": result.iterations,
        "nodes": result.bvh.node_count,
        "leaf_count": result.bvh.leaf_count,
        "depth": result.bvh.depth(),
        "sah_cost": result.sah_cost(),
        "digest": result.digest,
        "valid": verdict.valid,
        "validation": str(verdict),
        "build_seconds": result.build_seconds,
        "plan": result.plan.to_json(),
    }
    if trace_path is not None:
        report["trace"] = str(result.trace.save(trace_path))
    return report, result


def print_report(report: dict, console: Console) -> None:
    table = Table(title=f"PLOC build of {report['scene']}", show_header=False)
    for key in ("impl", "primitives", "radius", "ties", "leaves", "morton_bits", "iterations", "nodes",
                "leaf_count", "depth"):
        table.add_row(key, str(report[key]))
    table.add_row("SAH cost", f"{report['sah_cost']:.3f}  (c_T = 3, c_I = 2)")
    table.add_row("build time", f"{report['build_seconds'] * 1e3:.1f} ms")
    table.add_row("valid", report["validation"])
    table.add_row("digest", report["digest"][:16])
    for key in ("bvh", "trace"):
        if key in report:
            table.add_row(f"{key} file", report[key])
    console.print(table)


def run_build(args) -> int:
    scene = load_scene(args.scene)
    report, result = build_report(scene, args, args.trace)
    if args.out:
        report["bvh"] = str(save_bvh(args.out, result.bvh, {"config": result.config.to_json(),
                                                           "execution": result.plan.impl, "scene": scene.name}))
    if args.json:
        emit_json(report)
    else:
        console = Console()
        if args.explain:
            console.print(result.plan.explain(), highlight=False)
        print_report(report, console)
    return 0 if report["valid"] else 1


def run_trace(args) -> int:
    scene = load_scene(args.scene)
    report, _ = build_report(scene, args, args.output)
    if args.json:
        emit_json(report)
    else:
        print_report(report, Console())
    return 0 if report["valid"] else 1
