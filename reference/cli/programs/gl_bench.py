"""Benchmark of the GL execution (not a test): per-stage times and totals, next to the numpy twin.

    python -m ploc.reference.cli.programs.gl_bench [SCENE] [--radius 14] [--leaves adaptive] [--repeat 3] [--markdown]
    python -m ploc.reference.cli.programs.gl_bench SCENE SCENE ... [--markdown]     whole-build times of several scenes

Untimed builds give the totals (best of --repeat, shaders already compiled, GL and numpy runs
interleaved); --repeat more builds with a finish() after every stage give the per-stage split
(each stage's best), so the slow step is visible. Stages are named as every execution names them
(ploc.reference.spec.steps: "nearest_neighbours", "mutual_merges+compaction", ..., "total"). For
iterations.py's READBACK_EVERY (how often the host reads the cluster count) it measures what the
choice trades, one count read against one empty iteration, and times whole builds for several
values. Prints the driver, so numbers
from different machines are never compared by accident.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ploc.reference import Config, load_scene
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.spec.steps import TOTAL
from ploc.reference.spec.vectorized import build_vectorized

from ploc.gpu.gl import iterations
from ploc.gpu.gl.iterations import Iterations
from ploc.gpu.gl.build import build_gl, device_for, initial_state
from ploc.gpu.gl.context import denormals_preserved, describe, get_context
from ploc.gpu.gl.timing import StageTimer


def best_times(repeat: int, runs: dict) -> dict:
    """Best wall time of each callable, the runs interleaved so that a change of machine load
    between rounds affects every one of them alike."""
    best = dict.fromkeys(runs, float("inf"))
    for _ in range(repeat):
        for name, fn in runs.items():
            start = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


def loop_costs(ctx, samples: int = 200) -> dict:
    """What READBACK_EVERY trades: the cost of one read of the cluster count, against the cost of
    one iteration issued after the last (four dispatches of zero workgroups and their barriers),
    each the best of `samples` measurements with a finish() after it."""
    with ctx:
        d = device_for(ctx)
        try:
            state = d.buffer("state", data=initial_state(1))  # one cluster: every iteration is empty
            loop = Iterations(d, 2, state, d.buffer("nodes", 48), d.buffer("children", 16),
                              [d.buffer("clusters a", 64), d.buffer("clusters b", 64)])
            config = Config()

            def best(fn) -> float:
                out = float("inf")
                for k in range(samples):
                    ctx.finish()
                    start = time.perf_counter()
                    fn(k)
                    ctx.finish()
                    out = min(out, time.perf_counter() - start)
                return out

            return {"count_read_s": best(loop.cluster_count), "empty_iteration_s": best(lambda k: loop.issue(k, config))}
        finally:
            d.release()


def measure(scene_spec: str, config: Config, repeat: int) -> dict:
    scene = load_scene(scene_spec)
    boxes = primitive_boxes(scene.primitives)
    ctx = get_context()
    build_gl(boxes, config)  # compile every shader this configuration needs
    totals = best_times(repeat, {"gl": lambda: build_gl(boxes, config),
                                 "vectorized": lambda: build_vectorized(boxes, config)})
    stages, calls = {}, {}
    for _ in range(repeat):  # per stage, the best of the timed builds: the machine may be shared
        timer = StageTimer(ctx)
        out = build_gl(boxes, config, timer=timer)
        for stage, seconds in timer.seconds.items():
            stages[stage] = min(stages.get(stage, float("inf")), seconds)
        calls = timer.calls
    default = iterations.READBACK_EVERY

    def with_readback(every):
        def run():
            iterations.READBACK_EVERY = every
            try:
                build_gl(boxes, config)
            finally:
                iterations.READBACK_EVERY = default
        return run

    readback = best_times(repeat, {every: with_readback(every) for every in (1, 4, 8, 16, 64)})
    driver = {**describe(ctx), "denormals_preserved": denormals_preserved(ctx)}
    return {"scene": scene_spec, "primitives": len(boxes), "iterations": out.iterations, "config": config.to_json(),
            "driver": driver, "totals_s": totals, "timed_total_s": stages[TOTAL], "stages_s": stages,
            "stage_calls": calls, "readback_every_s": readback, "readback_default": default,
            "loop_costs_s": loop_costs(ctx)}


def totals(specs: list[str], config: Config, repeat: int) -> list[dict]:
    """Whole-build times of gl and vectorized on several scenes (best of `repeat`, interleaved)."""
    rows = []
    for spec in specs:
        boxes = primitive_boxes(load_scene(spec).primitives)
        build_gl(boxes, config)
        best = best_times(repeat, {"gl": lambda: build_gl(boxes, config),
                                   "vectorized": lambda: build_vectorized(boxes, config)})
        rows.append({"scene": spec, "primitives": len(boxes), **{f"{k}_s": v for k, v in best.items()}})
    return rows


def totals_markdown(rows: list[dict]) -> str:
    lines = ["| scene | primitives | gl ms | vectorized ms | gl / vectorized |", "|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {Path(r['scene']).stem} | {r['primitives']} | {r['gl_s'] * 1e3:.1f} | "
                     f"{r['vectorized_s'] * 1e3:.1f} | {r['gl_s'] / r['vectorized_s']:.2f} |")
    return "\n".join(lines)


def markdown(r: dict) -> str:
    lines = [f"`{r['scene']}`: {r['primitives']} primitives, {r['iterations']} iterations, "
             f"radius {r['config']['radius']}, leaves {r['config']['leaves']}; driver {r['driver']['renderer']}, "
             f"{r['driver']['version']}", "",
             "| stage | ms | times entered | share |", "|---|---:|---:|---:|"]
    total = r["timed_total_s"]
    steps = {stage: seconds for stage, seconds in r["stages_s"].items() if stage != TOTAL}
    for stage, seconds in steps.items():
        lines.append(f"| {stage} | {seconds * 1e3:.1f} | {r['stage_calls'][stage]} | {seconds / total:.0%} |")
    between = total - sum(steps.values())
    lines.append(f"| (read backs between the steps) | {between * 1e3:.1f} | | {between / total:.0%} |")
    lines.append(f"| **{TOTAL}** (each stage's best; a finish() after each) | {total * 1e3:.1f} | | |")
    lines += ["", "| build (untimed, best of repeats) | ms |", "|---|---:|"]
    for impl, seconds in r["totals_s"].items():
        lines.append(f"| {impl} | {seconds * 1e3:.1f} |")
    costs = r["loop_costs_s"]
    lines += ["", f"One read of the cluster count: {costs['count_read_s'] * 1e6:.1f} us; one empty iteration "
              f"(after the last): {costs['empty_iteration_s'] * 1e6:.1f} us.",
              "", "| READBACK_EVERY (iterations per count read) | build ms |", "|---:|---:|"]
    for every, seconds in r["readback_every_s"].items():
        mark = " (default)" if int(every) == r["readback_default"] else ""
        lines.append(f"| {every}{mark} | {seconds * 1e3:.1f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scene", nargs="*", default=["shared:bunny"],
                   help="scene specs; shared:NAME is a mesh of the shared scenes folder. One scene: the per-stage "
                        "report; several: a table of whole-build times")
    p.add_argument("--radius", type=int, default=14)
    p.add_argument("--ties", default="robust")
    p.add_argument("--leaves", default="adaptive")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--markdown", action="store_true", help="print Markdown tables instead of JSON")
    args = p.parse_args(argv)
    specs = [resolve(p, spec) for spec in args.scene]
    config = Config(radius=args.radius, ties=args.ties, leaves=args.leaves)
    if len(specs) > 1:
        rows = totals(specs, config, args.repeat)
        print(totals_markdown(rows) if args.markdown else json.dumps(rows, indent=2))
        return 0
    result = measure(specs[0], config, args.repeat)
    print(markdown(result) if args.markdown else json.dumps(result, indent=2))
    return 0


def resolve(parser, spec: str) -> str:
    if not spec.startswith("shared:"):
        return spec
    from ploc.reference.tools.scenes import shared_scenes_dir

    folder = shared_scenes_dir()
    if folder is None:
        parser.error("no shared scenes folder (../shared/scenes or $PLOC_SHARED_SCENES)")
    return str(folder / f"{spec[len('shared:'):]}.npy")


if __name__ == "__main__":
    raise SystemExit(main())
