"""`ploc compare`, `ploc check` and `ploc scenes`: the small tools around builds and traces."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from ploc.reference.spec.bvh import sah_cost
from ploc.reference.spec.compare import compare_traces
from ploc.reference.tools.scenes import describe_builtins, load_scene, shared_scene_paths
from ploc.reference.spec.trace import Trace
from ploc.reference.spec.validate import validate
from ploc.reference.cli.common import emit_json
from ploc.reference.io import load_bvh, load_trace


def register(sub) -> None:
    p = sub.add_parser("compare", help="compare two traces; exit 0 if identical, 1 at the first divergence")
    p.add_argument("trace_a")
    p.add_argument("trace_b")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=run_compare)

    c = sub.add_parser("check", help="validate a BVH file against its scene")
    c.add_argument("bvh")
    c.add_argument("scene")
    c.add_argument("--json", action="store_true")
    c.set_defaults(run=run_check)

    s = sub.add_parser("scenes", help="list the built-in and shared scenes")
    s.add_argument("--json", action="store_true")
    s.set_defaults(run=run_scenes)


def run_compare(args) -> int:
    a, b = load_trace(args.trace_a), load_trace(args.trace_b)
    divergence = compare_traces(a, b)
    if args.json:
        emit_json({"identical": divergence is None,
                   "executions": [a.execution, b.execution],
                   "divergence": None if divergence is None else {**divergence.__dict__, "message": str(divergence)}})
    elif divergence is None:
        print(f"identical: {a.execution} and {b.execution} traces agree on every step "
              f"({a.iterations} iterations, digest {a.meta['digest'][:16]})")
    else:
        where = f" [{divergence.location}]" if divergence.location else ""
        print(f"{a.execution} (A) vs {b.execution} (B): {divergence}{where}")
    return 0 if divergence is None else 1


def run_check(args) -> int:
    bvh, meta = load_bvh(args.bvh)
    scene = load_scene(args.scene)
    verdict = validate(bvh, scene.boxes)
    report = {"bvh": args.bvh, "scene": scene.name, "valid": verdict.valid, "errors": verdict.errors,
              "nodes": bvh.node_count, "primitives": bvh.primitive_count, "digest": bvh.digest(),
              "digest_matches_file": bvh.digest() == meta.get("digest"),
              "sah_cost": sah_cost(bvh) if verdict.valid else None}
    ok = verdict.valid and report["digest_matches_file"]
    if args.json:
        emit_json(report)
    else:
        print(f"{args.bvh}: {verdict} for {scene.name} ({bvh.node_count} nodes, {bvh.primitive_count} primitives)")
        if not report["digest_matches_file"]:
            print("the arrays do not match the digest recorded in the file")
    return 0 if ok else 1


def run_scenes(args) -> int:
    rows = [(f"builtin:{name}", text) for name, text in describe_builtins()]
    rows += [(f"shared:{p.stem}", f"shared scene ({p})") for p in shared_scene_paths()]
    if args.json:
        emit_json([{"scene": name, "description": text} for name, text in rows])
        return 0
    table = Table(title="scenes")
    table.add_column("scene")
    table.add_column("description")
    for name, text in rows:
        table.add_row(name, text)
    Console().print(table)
    return 0
