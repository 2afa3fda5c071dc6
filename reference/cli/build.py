"""`ploc build` and `ploc trace`: build a BVH, report it, optionally write the BVH and the trace."""

from __future__ import annotations

from pathlib import Path

from rich.console import Console
from rich.table import Table

from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.schema import config as schema

from ploc.reference.tools.build import build
from ploc.reference.tools.refit import DEFAULT_THRESHOLD, DEFORMATIONS
from ploc.reference.tools.scenes import load_scene
from ploc.reference.spec.validate import validate
from ploc.reference.io import save_bvh, save_trace
from ploc.reference.cli.common import (add_build_options, auto_from, check_outputs, check_paper_ties,
                                      check_paper_ties_spec, check_scene_arg, cluster_progress, config_from, emit_json)


def register(sub) -> None:
    p = sub.add_parser("build", help="build a BVH and report it")
    add_build_options(p)
    p.add_argument("--out", "-o", help="write the BVH to this file (a zip of .npy arrays)")
    p.add_argument("--trace", help="also record the run and write the trace to this file")
    p.add_argument("--explain", action="store_true", help="print the build plan and why")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    # Quality metrics (reference/tools/metrics/summary.py): computed for --json unless --no-metrics.
    p.add_argument("--metrics", action="store_true", help="also compute the quality metrics for the table")
    p.add_argument("--no-metrics", action="store_true", help="skip the quality metrics in --json")
    # Animations (reference/tools/refit.py): SCENE may be a folder of .npy frames or an (F, N, 3, 3) .npy.
    p.add_argument("--frames", type=int, help="animate SCENE procedurally over this many frames (--deform)")
    p.add_argument("--deform", choices=DEFORMATIONS, default=None, help="the procedural animation (default wave)")
    p.add_argument("--refit-threshold", type=float, default=None,
                   help=f"refit a frame while its SAH cost is below (1 + T) x the last rebuild's (default {DEFAULT_THRESHOLD})")
    p.set_defaults(run=run_build)

    t = sub.add_parser("trace", help="build and write the trace of the run")
    add_build_options(t)
    t.add_argument("--output", "-o", required=True, help="trace file to write")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(run=run_trace, explain=False, out=None)


def build_report(scene, args, trace_path=None) -> tuple[dict, object]:
    config = config_from(args)
    check_paper_ties(scene, config)
    with cluster_progress(len(scene), not args.json) as progress:
        result = build(scene, config, impl=args.impl, record=trace_path is not None, progress=progress,
                       auto=auto_from(args))
    config = result.config  # with the plan's choices for the fields left to it
    verdict = validate(result.bvh, scene.boxes)
    report = {
        "scene": scene.name,
        "impl": result.plan.impl,
        "primitives": len(scene),
        **config.to_json(),  # every Config field, by the table's names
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
    if getattr(args, "metrics", False) or (args.json and not getattr(args, "no_metrics", True)):
        from ploc.reference.tools.metrics.summary import tree_metrics

        report["metrics"] = tree_metrics(scene, result)
    if trace_path is not None:
        report["trace"] = str(save_trace(result.trace, trace_path))
    return report, result


def print_report(report: dict, console: Console) -> None:
    table = Table(title=f"PLOC build of {report['scene']}", show_header=False)
    for key in ("impl", "primitives", *(f.name for f in schema.FIELDS), "iterations", "nodes", "leaf_count", "depth"):
        table.add_row(key, str(report[key]))
    table.add_row("SAH cost", f"{report['sah_cost']:.3f}  (c_T = {report['c_t']:g}, c_I = {report['c_i']:g})")
    table.add_row("build time", f"{report['build_seconds'] * 1e3:.1f} ms")
    metrics = report.get("metrics", {})
    if "node_visits" in metrics.get("ray_cost", {}):
        ray = metrics["ray_cost"]
        table.add_row("ray cost", f"{ray['node_visits']:.2f} node visits, {ray['prim_tests']:.2f} triangle tests per ray")
    elif "skipped" in metrics.get("ray_cost", {}):
        table.add_row("ray cost", f"not measured: {metrics['ray_cost']['skipped']}")
    if "overall" in metrics.get("window_error", {}):
        table.add_row("window error", f"{100 * metrics['window_error']['overall']:.1f}% of searches")
    if "agree" in metrics.get("embree_agreement", {}):
        table.add_row("Embree hits", "agree on every ray" if metrics["embree_agreement"]["agree"] else "DISAGREE")
    table.add_row("valid", report["validation"])
    table.add_row("digest", report["digest"][:16])
    for key in ("bvh", "trace"):
        if key in report:
            table.add_row(f"{key} file", report[key])
    console.print(table)


def run_build(args) -> int:
    from ploc.reference.tools.refit import is_animation_file

    check_scene_arg(args.scene)
    if args.frames is not None or is_animation_file(args.scene):
        return run_animation(args)
    for option, value in (("--deform", args.deform), ("--refit-threshold", args.refit_threshold)):
        if value is not None:
            raise ConfigError(f"{option} animates a scene: give --frames N (or a folder or (F, N, 3, 3) .npy of frames)")
    if args.metrics and args.no_metrics:
        raise ConfigError("--metrics and --no-metrics contradict each other; give one")
    if args.explain and args.json:
        raise ConfigError("--explain prints the plan as text; with --json the plan is the report's 'plan' entry")
    check_outputs((args.out, "--out"), (args.trace, "--trace"), inputs=[args.scene])
    check_paper_ties_spec(args.scene, args)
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
            console.print(result.plan.explain(), highlight=False, soft_wrap=True)
        print_report(report, console)
    return 0 if report["valid"] else 1


def run_animation(args) -> int:
    """Build frame 0, then refit or rebuild each next frame; one table row per frame."""
    from ploc.reference.io.limits import MAX_FRAMES, MAX_PRIMITIVES
    from ploc.reference.io.files import check_output_path
    from ploc.reference.tools.refit import build_animation, deformed, load_animation

    for option, given in (("--trace", args.trace), ("--explain", args.explain), ("--metrics", args.metrics)):
        if given:
            raise ConfigError(f"{option} is not available for an animation (each frame is a build or a refit); "
                              f"build one frame's scene without --frames for it")
    if args.out is not None:  # a folder of frame_NNNN.bvh files
        if args.out == "" or (Path(args.out).exists() and not Path(args.out).is_dir()):
            raise ConfigError(f"{args.out!r}: --out of an animation names a folder for its frame_NNNN.bvh files")
    if args.frames is not None:
        if args.frames < 1:
            raise ConfigError(f"--frames must be at least 1, got {args.frames}")
        MAX_FRAMES.check(args.frames, "--frames", "frame count", ConfigError)
        scene = load_scene(args.scene)
        animation = deformed(scene.primitives, args.deform or "wave", args.frames, scene.name)
    else:
        if args.deform is not None:
            raise ConfigError("--deform animates one scene procedurally: give --frames N with it")
        animation = load_animation(args.scene)
        MAX_FRAMES.check(len(animation), animation.name, "frame count", ConfigError)
    config = config_from(args)
    first = animation.frame(0)
    MAX_PRIMITIVES.check(len(first) * len(animation), animation.name, "primitives over all frames", ConfigError)
    check_paper_ties(load_scene_array(first, animation.name), config)
    threshold = DEFAULT_THRESHOLD if args.refit_threshold is None else args.refit_threshold
    if args.out:
        for k in range(len(animation)):
            check_output_path(f"{args.out}/frame_{k:04d}.bvh", "--out frame")
    results = build_animation(animation, config, args.impl, threshold, auto_from(args), check=True)
    args.refit_threshold = threshold
    frames = [r.to_json() for r in results]
    if args.out:
        for r, row in zip(results, frames):
            row["bvh"] = str(save_bvh(f"{args.out}/frame_{r.frame:04d}.bvh", r.bvh, {"frame": r.frame, "action": r.action}))
    report = {"animation": animation.name, "threshold": args.refit_threshold, "frames": frames,
              "builds": sum(r.action == "build" for r in results), "refits": sum(r.action == "refit" for r in results),
              "seconds": sum(r.seconds for r in results), "valid": all(r.valid for r in results)}
    if args.json:
        emit_json(report)
    else:
        table = Table(title=f"{animation.name}: refit while SAH < (1 + {args.refit_threshold}) x last rebuild")
        for column in ("frame", "action", "SAH cost", "growth", "time", "valid"):
            table.add_column(column, justify="right")
        for r in results:
            growth = f"{r.growth:.3f}" if r.refit_growth is None else f"refit: {r.refit_growth:.3f}"
            table.add_row(str(r.frame), r.action, f"{r.sah_cost:.2f}", growth, f"{r.seconds * 1e3:.1f} ms", str(r.valid))
        table.caption = f"{report['builds']} builds, {report['refits']} refits, {report['seconds']:.2f} s in all"
        Console().print(table)
    return 0 if report["valid"] else 1


def load_scene_array(primitives, name):
    from ploc.reference.spec.scene import Scene

    return Scene(name, primitives)


def run_trace(args) -> int:
    check_scene_arg(args.scene)
    check_outputs((args.output, "--output"), inputs=[args.scene])
    check_paper_ties_spec(args.scene, args)
    scene = load_scene(args.scene)
    report, _ = build_report(scene, args, args.output)
    if args.json:
        emit_json(report)
    else:
        print_report(report, Console())
    return 0 if report["valid"] else 1
