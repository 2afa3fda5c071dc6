"""What bounds the native window search on this CPU: its arithmetic against its bandwidth floor.

    .venv/bin/python -m ploc.reference.cli.programs.window_bound [--scene igea_x3] [--radii 4 8 14 21 28]
        [--window 65536] [--repeats 40] [--json out/window_bound.json]

#25 asks each stage of the native build to run within 1.5x of its bandwidth floor
(native_profile.stage_model's bytes over the copy bandwidth). This program says whether the
nearest-neighbour search can, on the machine it runs on, from three measurements made here:

1. The vector pipes (api.h vector_pipes): this core's clock, and how many 8-float max, add and
   multiply instructions it retires a cycle, alone and in pairs of two kinds; a pair no faster
   than one kind alone shares its pipes.
2. The tile (api.h window_bench): the build's own WindowTileSearch on one thread over the first
   iteration's clusters, in a window small enough for L2, at several radii. Per block of 8
   clusters its time is a + b·r: b the cost of one offset (8 pairs), a the rest (the boxes'
   transposes, the minima's decoding, the loop). Then the whole first iteration, from memory.
3. The floor: the scene's clusters per iteration (a build's batch_begin), the stage's modelled
   bytes (36 a cluster and iteration) over the copy bandwidth of all threads.

The budget is the cycles a cluster and iteration may take on each core for the stage to run at
1.5x its floor. For the AVX2 tile, the distance arithmetic alone needs `pairs per cluster / 8`
times the cycles of one offset's float min/max/add/sub (window_avx2.h: 6 min/max, 3
subtractions, 2 additions per 8 pairs) at the measured rate of the pipes they share. Where that
exceeds the budget, no tile of this formulation can meet the goal on this CPU. (The AVX-512 and
portable tiles get the measurement and the budget, not the bound: the pipes are measured for
8-float instructions.)
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from ploc.reference.cli.programs.cpu_bench import REPO, machine
from ploc.reference.cli.programs.native_profile import boxes_of, cluster_counts, copy_bandwidth_gbs, load_scene
from ploc.reference.tools.scenes import load_scene as load_spec
from ploc.reference.tools.scenes import shared_scenes_dir

LANES = {"avx2": 8, "avx512": 16}  # clusters a block of the tile; the portable tile counted in blocks of 8
SHARED_PIPE_OPS = 11  # per AVX2 block and offset: 3 max, 3 min, 3 sub, 2 add (window_avx2.h half_union_area_x8)
BYTES_PER_CLUSTER = 36  # native_profile.stage_model: the cluster in, nn out, per iteration
GOAL = 1.5


def fit_line(x, y) -> tuple[float, float]:
    """(a, b) of the least-squares line y = a + b·x."""
    b, a = np.polyfit(np.asarray(x, float), np.asarray(y, float), 1)
    return float(a), float(b)


def pairs_per_cluster(counts: list[int], radius: int, tile: int) -> float:
    """Pairs the window search evaluates per cluster and iteration, the tiles' overlap included
    (native_profile.stage_model's count)."""
    pairs = sum(c * min(radius, c - 1) * (1 + min(radius, c - 1) / tile) for c in counts)
    return pairs / sum(counts)


def budget_cycles(counts: list[int], bandwidth_gbs: float, clock_ghz: float, threads: int) -> float:
    """Cycles a cluster and iteration may take on each of `threads` cores for the search to run at
    GOAL times its floor: the floor's bytes over the bandwidth, times GOAL, over the clusters."""
    floor_s = BYTES_PER_CLUSTER * sum(counts) / (bandwidth_gbs * 1e9)
    return GOAL * floor_s * clock_ghz * 1e9 * threads / sum(counts)


def verdict(budget: float, arithmetic: float | None, measured: float) -> str:
    """The table's conclusion, in cycles a cluster and iteration on each core; `arithmetic` None
    where the tile's arithmetic bound is not known (another tile than AVX2's)."""
    if measured <= budget:
        return f"The tile as measured fits the budget: the search can run within {GOAL}x its floor here."
    if arithmetic is None:
        return f"The tile as measured exceeds the budget by {measured - budget:.1f} cycles."
    if arithmetic >= budget:
        return "The distance arithmetic alone exceeds the budget: no tile of this formulation meets the goal on this CPU."
    return (f"The distance arithmetic takes {arithmetic:.1f} of the budget's {budget:.1f} cycles; the tile's other work "
            f"(transposes, minima, decoding, loop), {measured - arithmetic:.1f} cycles as measured, would have to fit in "
            f"the remaining {budget - arithmetic:.1f}, with the arithmetic at exactly the pipes' rate.")


def scene_boxes(name: str) -> np.ndarray:
    if name.startswith("builtin:"):
        return load_spec(name).boxes
    triangles, why = load_scene(name, shared_scenes_dir())
    if triangles is None:
        raise SystemExit(f"window_bound: scene {name}: {why} (try --scene builtin:random:n=1000000)")
    return boxes_of(triangles)


def main() -> None:
    from ploc.gpu.cuda import native
    from ploc.reference.spec.config import Config

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="igea_x3", help="a shared scene, NAME_xK (K tiled copies) or builtin:...")
    parser.add_argument("--radii", nargs="+", type=int, default=[4, 8, 14, 21, 28])
    parser.add_argument("--radius", type=int, default=14, help="the build's radius, for the floor")
    parser.add_argument("--window", type=int, default=65536, help="clusters of the L2-resident window")
    parser.add_argument("--repeats", type=int, default=40)
    parser.add_argument("--json", type=Path, default=REPO / "out" / "window_bound.json")
    args = parser.parse_args()
    if min(args.radii) < 1 or len(set(args.radii)) < 2:
        parser.error("--radii needs at least two different radii of 1 or more")

    module = native.native_module()
    boxes = scene_boxes(args.scene)
    n = len(boxes)
    window = min(args.window, n)
    threads = int(os.environ.get("OMP_NUM_THREADS") or os.cpu_count() or 1)
    pipes = module.vector_pipes()
    ghz = pipes["clock_ghz"]
    if ghz <= 0:
        raise SystemExit("window_bound: no clock measurement on this CPU (x86-64 only)")

    cache = {}
    for r in args.radii:
        out = module.window_bench(boxes, native.cxx_config(module, Config(radius=r)), window, args.repeats)
        cache[r] = {"ms": min(out["milliseconds"]), "radius": out["radius"], "tile": out["tile"]}
    tile_kind = cache[args.radii[0]]["tile"]
    lanes = LANES.get(tile_kind, 8)
    blocks = window / lanes
    per_block = {r: cache[r]["ms"] * 1e-3 * ghz * 1e9 / blocks for r in args.radii}
    a, b = fit_line([cache[r]["radius"] for r in args.radii], [per_block[r] for r in args.radii])
    config = native.cxx_config(module, Config(radius=args.radius))
    full = module.window_bench(boxes, config, n, max(3, args.repeats // 10))

    batch_begin = module.bench(boxes, config, 1)["batch_begin"]
    counts = cluster_counts(n, batch_begin)
    bandwidth = copy_bandwidth_gbs(threads=threads)
    pairs = pairs_per_cluster(counts, args.radius, native.cxx_policy(module).search_tile)  # the build's tile
    # The bound counts window_avx2.h's instructions at the measured rate of 8-float ones: known
    # for the AVX2 tile only.
    shared_rate = pipes["max_add_per_cycle"]
    arithmetic = pairs / lanes * SHARED_PIPE_OPS / shared_rate if tile_kind == "avx2" and shared_rate > 0 else None
    measured = pairs / lanes * b + a / lanes
    budget = budget_cycles(counts, bandwidth, ghz, threads)
    first_iteration = min(full["milliseconds"]) * 1e-3 * ghz * 1e9 / n

    report = {
        "machine": machine(), "date": time.strftime("%Y-%m-%d %H:%M"), "scene": args.scene, "primitives": n,
        "tile": tile_kind, "lanes": lanes, "threads": threads, "pipes": pipes, "window": window,
        "radii": {str(r): {**cache[r], "cycles_per_block": per_block[r]} for r in args.radii},
        "fit": {"overhead_cycles_per_block": a, "cycles_per_offset": b},
        "first_iteration_cycles_per_cluster": first_iteration, "bandwidth_gbs": bandwidth,
        "clusters_per_iteration": counts, "pairs_per_cluster": pairs,
        "cycles_per_cluster": {"budget_at_1.5x": budget, "arithmetic_alone": arithmetic, "tile_measured": measured},
    }
    lines = [
        f"**{args.scene}** ({n:,} primitives), {report['tile']} tile, {threads} threads, clock {ghz:.2f} GHz "
        f"(a chain of dependent adds), copy bandwidth {bandwidth:.1f} GB/s",
        "",
        f"Vector instructions a cycle (8 floats each): max {pipes['max_per_cycle']:.2f}, add {pipes['add_per_cycle']:.2f}, "
        f"multiply {pipes['mul_per_cycle']:.2f}; max and add in turn {pipes['max_add_per_cycle']:.2f} "
        f"(shared pipes if no more than either), max and multiply in turn {pipes['max_mul_per_cycle']:.2f}.",
        "",
        f"The tile on one thread over the first {window:,} clusters (L2), best of {args.repeats}:",
        "",
        f"| radius | ms | cycles per block of {lanes} clusters |",
        "|---:|---:|---:|",
        *[f"| {cache[r]['radius']} | {cache[r]['ms']:.3f} | {per_block[r]:.1f} |" for r in args.radii],
        "",
        f"Fit per block: {a:.1f} cycles + {b:.2f} cycles per offset ({lanes} pairs)"
        + (f"; the float min/max/add/sub of one offset alone take {SHARED_PIPE_OPS / shared_rate:.2f} at the measured "
           f"rate" if arithmetic is not None else "")
        + f". The whole first iteration from memory at r = {args.radius}: {first_iteration:.1f} cycles a cluster on one "
        f"thread.",
        "",
        f"At r = {args.radius}, {pairs:.2f} pairs a cluster and iteration over {len(counts)} iterations "
        f"({sum(counts):,} cluster-iterations). Cycles a cluster and iteration on each core:",
        "",
        "| | cycles |",
        "|---|---:|",
        f"| budget: the search at {GOAL}x its bandwidth floor | {budget:.1f} |",
        *([f"| the distance arithmetic alone, at the pipes' rate | {arithmetic:.1f} |"] if arithmetic is not None else []),
        f"| the tile as measured (fit) | {measured:.1f} |",
        "",
        verdict(budget, arithmetic, measured),
    ]
    print("\n".join(lines), flush=True)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.json.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n")
    tmp.replace(args.json)
    md = args.json.with_suffix(".md")
    md.with_suffix(".md.tmp").write_text("\n".join(lines) + "\n")
    md.with_suffix(".md.tmp").replace(md)


if __name__ == "__main__":
    main()
