"""Per-stage profile of the native build beside its bounds, obvhs 0.4's PLOC and Embree, in one run.

    .venv/bin/python -m ploc.reference.cli.programs.native_profile [--scenes bunny dragon_res2 igea igea_x3 dragon_res2_x50]
        [--repeats 7] [--cold-runs 3] [--json out/native_profile.json] [--markdown out/native_profile.md]

Scenes are the shared ones (../shared/scenes, or $PLOC_SHARED_SCENES), and tiles of them named
NAME_xK (K copies on a grid with gaps, gpu_bench.tiled): igea_x3 (806k) and dragon_res2_x50
(10.1M). A scene whose file is absent is skipped with the reason in the report.

Per scene, radius 14, robust ties, 30-bit codes, the binary tree (obvhs's kind) and the adaptive
SAH collapse (for the collapse stage and the SAH beside Embree's):
- warm: `native.build_native` (the registered execution: the Python wrapper and the C++ build)
  `--repeats` times in this process; each stage is the best of those builds, from the C++
  build's own timers (`extra["timings_ms"]`, keyed by ploc/reference/spec/steps.py), and
  "wrapper" is the wall time of the call minus the C++ total. "C++ build" is `module.bench` (the
  host clock around build_full, no Python), best of `--repeats`.
- cold: `--cold-runs` fresh processes, each building once through `ploc.reference.build` as
  `ploc build` does (stages from the same timers, wrapper = build_seconds - C++ total), and the
  same number of real `ploc build --impl native --json` processes, whose build_seconds is the
  "single cold CLI build"; medians.
- bounds: each stage's modelled bytes (every array a pass needs, read or written once, from the
  iteration sizes of this build) over the machine's memory bandwidth measured in this run (a
  two-thread copy of 256 MiB, STREAM's "copy" counting), and its modelled operations over the
  nominal vector rate (cores x 16 float32 lanes x 2 operations per cycle x the clock). Both
  models are stated in `stage_model` below; a stage faster than its bandwidth bound runs from
  cache (small scenes fit in L2/L3).
- obvhs: gpu/cuda/bench/obvhs_ploc (its PLOC at search distance 14, rayon, built with cargo on
  first use): warm is the best of `--repeats` builds in one process, cold the first build of each
  of `--cold-runs` fresh processes (median).
- Embree: rtcCommitScene at build quality low (its Morton builder) and medium (binned SAH), best
  of `--repeats`; SAH (c_T = 3, c_I = 2) of Embree's binary tree with leaves <= 8 through
  rtcBuildBVH (ploc.reference.tools.embree.embree_bvh; single-threaded Python callbacks, so only
  up to `--embree-sah-max` primitives).
Scenes above `--large` primitives (10M) take `--repeats-large` warm builds and one cold run of
each kind. `--native-py` and `--modules` profile another state of the wrapper and the C++ module
(e.g. an earlier commit's, for docs/benchmarks-native.md's before/after tables: the same script,
the same machine, its own run).
Ratios > 1 mean native is faster. The load average before and after goes in the report: on a
shared machine only ratios from one run mean anything.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from ploc.gpu.cuda.bench.gpu_bench import tiled
from ploc.reference.cli.programs.cpu_bench import REPO, machine, obvhs_binary

STAGES = ("boxes", "morton_codes", "sort", "nearest_neighbours", "mutual_merges+compaction", "collapse")
DEFAULT_SCENES = ("bunny", "dragon_res2", "igea", "igea_x3", "dragon_res2_x50")
LANES, OPS_PER_CYCLE = 16, 2  # AVX-512 float32 lanes, vector operations issued per cycle and core


# --- the machine ---------------------------------------------------------------------------------

def copy_bandwidth_gbs(mib: int = 256, threads: int = 2, rounds: int = 5) -> float:
    """STREAM-like copy bandwidth: `threads` threads each copying its share (numpy releases the GIL);
    bytes read + bytes written over the best time."""
    n = mib * (1 << 20) // 8
    src, dst = np.ones(n), np.empty(n)
    np.copyto(dst, src)  # first touch
    parts = np.array_split(np.arange(n), threads)
    spans = [(int(p[0]), int(p[-1]) + 1) for p in parts]
    best = float("inf")
    for _ in range(rounds):
        workers = [threading.Thread(target=np.copyto, args=(dst[a:b], src[a:b])) for a, b in spans]
        t = time.perf_counter()
        for w in workers:
            w.start()
        for w in workers:
            w.join()
        best = min(best, time.perf_counter() - t)
    return 2 * n * 8 / best / 1e9


def vector_gops() -> float:
    """Nominal vector operation rate: cores x 16 float32 lanes x 2 per cycle x clock (GHz)."""
    mhz = [float(line.split(":")[1]) for line in Path("/proc/cpuinfo").read_text().splitlines()
           if line.startswith("cpu MHz")]
    return (os.cpu_count() or 1) * LANES * OPS_PER_CYCLE * (max(mhz) / 1e3 if mhz else 2.0)


# --- the scenes ----------------------------------------------------------------------------------

def load_scene(name: str, folder: Path | None) -> tuple[np.ndarray | None, str]:
    """(triangles, '') or (None, why it is skipped)."""
    if folder is None:
        return None, "no shared scenes folder (../shared/scenes or $PLOC_SHARED_SCENES)"
    base, _, copies = name.partition("_x")
    path = folder / f"{base}.npy"
    if not path.exists():
        return None, f"{path} is absent"
    triangles = np.load(path)
    return (tiled(triangles, int(copies)) if copies else triangles), ""


def boxes_of(triangles: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.stack([triangles.min(1), triangles.max(1)], 1) + np.float32(0))


# --- the model of each stage ---------------------------------------------------------------------

def cluster_counts(n: int, batch_begin: list[int]) -> list[int]:
    """Clusters at the start of each iteration: iteration t merges b(t) - b(t+1) pairs."""
    counts = [n]
    for t in range(len(batch_begin) - 2):
        counts.append(counts[-1] - (batch_begin[t] - batch_begin[t + 1]))
    return counts


def stage_model(n: int, batch_begin: list[int], radius: int, tile: int, collapse: bool) -> dict:
    """{stage: (bytes, operations)}: the traffic if each pass reads and writes each array it needs
    once, and the arithmetic of the passes as written (per element: the float and integer
    operations of geometry.h / morton.h / window.h / merge.h)."""
    counts = cluster_counts(n, batch_begin)
    merges = [batch_begin[t] - batch_begin[t + 1] for t in range(len(batch_begin) - 1)]
    pairs = sum(c * min(radius, c - 1) * (1 + min(radius, c - 1) / tile) for c in counts)
    m = {
        # read the boxes; per box 6 finite tests, 6 sign tests, 6 abs/max, 3 order tests
        "boxes": (24 * n, 21 * n),
        # centroid bounds (read boxes) and codes (read boxes, write 8-byte codes); per box 12 frame
        # multiplies, 6 centroid ops, 6 min/max, 15 quantisation ops, 30 spread and interleave ops
        "morton_codes": (24 * n + 24 * n + 8 * n, 69 * n),
        # 3 radix passes of (histogram read, then read and write (key, index)), the first over the
        # 8-byte codes; then the leaves: order, gathered boxes, leaf nodes, the first clusters
        "sort": ((8 + 16 + 8) * n + 2 * (4 + 16) * n + (4 + 24 + 24 + 8 + 32) * n, 3 * 9 * n + 16 * n),
        # per iteration: clusters in, nn out; per pair 15 float ops (union 6, extents 3, area 6)
        # and 2 key packs and minima
        "nearest_neighbours": (sum(36 * c for c in counts), int(pairs * 21 + sum(6 * c for c in counts))),
        # flag count (nn, nn of nn), then flags again, clusters in and out, new nodes and children
        "mutual_merges+compaction": (sum(8 * c + 8 * c + 32 * c + 32 * (c - k) + 32 * k
                                         for c, k in zip(counts, merges)),
                                     sum(14 * c + 6 * k for c, k in zip(counts, merges))),
        "collapse": (0, 0),
    }
    if collapse:
        nodes = 2 * n - 1
        b = 24 * n + 9 * n + (n - 1) * (24 + 8 + 16 + 9) + (n - 1) * (8 + 3 + 16 + 8) + nodes * (5 + 8 + 8) \
            + nodes * (5 + 8 + 32 + 16) + n * 16
        m["collapse"] = (b, 40 * nodes)
    return m


# --- the builders --------------------------------------------------------------------------------

def native_warm(native, module, boxes, config, repeats: int) -> dict:
    from ploc.reference.spec.bvh import sah_cost

    stages: dict[str, list[float]] = {}
    walls = []
    native.build_native(boxes, config)  # warm-up: the thread pool, the reuse cache
    for _ in range(repeats):
        t = time.perf_counter()
        out = native.build_native(boxes, config)
        wall = (time.perf_counter() - t) * 1e3
        walls.append(wall)
        timings = out.extra["timings_ms"]
        for k, v in timings.items():
            stages.setdefault(k, []).append(v)
        stages.setdefault("wrapper", []).append(wall - timings["total"])
    cxx = module.bench(boxes, native.cxx_config(module, config), repeats)
    return {"stages_ms": {k: min(v) for k, v in stages.items()}, "build_ms": min(walls),
            "cxx_build_ms": min(cxx["milliseconds"]), "batch_begin": cxx["batch_begin"],
            "iterations": cxx["iterations"], "sah": sah_cost(out.bvh), "digest": out.bvh.digest()}


def use_native(path: str) -> None:
    """Make `ploc.gpu.cuda.native` the wrapper file at `path` (another state to compare with,
    e.g. an earlier commit's);
    its C++ module comes from $PLOC_CUDA_MODULES as usual."""
    import importlib.util

    import ploc.gpu.cuda as package

    spec = importlib.util.spec_from_file_location("ploc.gpu.cuda.native", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["ploc.gpu.cuda.native"] = module
    spec.loader.exec_module(module)
    package.native = module


def cli_child(argv: list[str]) -> None:
    """`ploc ARGV...` in this process, with the wrapper of --native-py (another state's CLI)."""
    from ploc.reference.cli.main import main as ploc_main

    sys.argv = ["ploc", *argv]
    ploc_main()


def cold_child(path: str, leaves: str) -> None:
    """One build in this fresh process, as `ploc build` runs it; prints a JSON line."""
    from ploc.reference import build
    from ploc.reference.spec.config import Config
    from ploc.reference.tools.scenes import load_scene as load

    scene = load(path)
    result = build(scene, Config(leaves=leaves), impl="native")
    timings = result.output.extra["timings_ms"]
    stages = dict(timings, wrapper=result.build_seconds * 1e3 - timings["total"])
    print(json.dumps({"build_ms": result.build_seconds * 1e3, "stages_ms": stages}))


def native_cold(path: Path, leaves: str, runs: int, native_py: str | None) -> dict:
    stage_runs, cli = [], []
    python = sys.executable
    wrapper = ["--native-py", native_py] if native_py else []
    ploc = [python, __file__, *wrapper, "--cli-child"] if native_py else [str(Path(python).parent / "ploc")]
    for _ in range(runs):
        out = subprocess.run([python, __file__, *wrapper, "--cold-child", str(path), "--leaves", leaves],
                             capture_output=True, text=True, check=True)
        stage_runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
        out = subprocess.run([*ploc, "build", str(path), "--impl", "native", "--leaves", leaves, "--json",
                              "--no-metrics"], capture_output=True, text=True, check=True)
        cli.append(json.loads(out.stdout)["build_seconds"] * 1e3)
    keys = stage_runs[0]["stages_ms"]
    return {"stages_ms": {k: statistics.median(r["stages_ms"][k] for r in stage_runs) for k in keys},
            "build_ms": statistics.median(r["build_ms"] for r in stage_runs),
            "cli_build_ms": statistics.median(cli), "cli_runs_ms": cli}


def obvhs(path: Path, repeats: int, cold_runs: int) -> dict:
    binary = obvhs_binary()
    run = subprocess.run([str(binary), str(path), str(repeats)], capture_output=True, text=True, check=True)
    warm = [float(line.split()[1]) for line in run.stdout.splitlines() if line.startswith("ms ")]
    cold = []
    for _ in range(cold_runs):
        run = subprocess.run([str(binary), str(path), "0"], capture_output=True, text=True, check=True)
        cold += [float(line.split()[1]) for line in run.stderr.splitlines() if line.startswith("cold ")]
    return {"warm_ms": min(warm), "cold_ms": statistics.median(cold), "cold_runs_ms": cold}


def embree_runs(triangles, boxes, repeats: int, sah_max: int) -> dict:
    from ploc.reference.spec.bvh import sah_cost
    from ploc.reference.tools import embree

    reason = embree.unavailable()
    if reason:
        return {"skipped": reason}
    out = {}
    for quality in ("low", "medium"):
        ms = min(embree.build_seconds(triangles, quality) * 1e3 for _ in range(repeats))
        sah = sah_cost(embree.embree_bvh(boxes, quality)) if len(boxes) <= sah_max else None
        out[quality] = {"ms": ms, "sah": sah}
    return out


# --- the report ----------------------------------------------------------------------------------

def stage_rows(entry: dict, bandwidth: float, gops: float, tree: str) -> list[dict]:
    warm, cold = entry["native"][tree]["warm"], entry["native"][tree].get("cold", {})
    model = entry["model"][tree]
    rows = []
    for stage in STAGES + ("wrapper", "total"):
        if stage == "collapse" and tree == "binary":
            continue
        b, ops = model.get(stage, (0, 0)) if stage != "total" else \
            tuple(map(sum, zip(*model.values())))
        rows.append({"stage": stage, "warm_ms": warm["stages_ms"].get(stage),
                     "cold_ms": cold.get("stages_ms", {}).get(stage),
                     "model_mb": b / 1e6, "bandwidth_bound_ms": b / (bandwidth * 1e9) * 1e3,
                     "model_gops": ops / 1e9, "arithmetic_bound_ms": ops / (gops * 1e9) * 1e3})
    return rows


def fmt(v, digits=2) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


def markdown(report: dict) -> str:
    bw, gops = report["bandwidth_gbs"], report["vector_gops"]
    m0, m1 = report["machine_before"], report["machine_after"]
    lines = [f"Machine: {m0['cpu']}, {m0['cores']} cores, copy bandwidth {bw:.1f} GB/s (measured in this run), "
             f"nominal {gops:.0f} G vector ops/s; load average {m0['load_average'][0]:.1f} before, "
             f"{m1['load_average'][0]:.1f} after; {report['date']}.", ""]
    for name, entry in report["scenes"].items():
        if "skipped" in entry:
            lines += [f"**{name}**: skipped ({entry['skipped']})", ""]
            continue
        for tree in ("binary", "adaptive"):
            lines += [f"**{name}** ({entry['primitives']:,} primitives, {tree}, "
                      f"{entry['native'][tree]['warm']['iterations']} iterations)", "",
                      "| stage | warm ms (best of k) | cold ms (median) | model MB | bandwidth bound ms | "
                      "model Gop | arithmetic bound ms |", "|---|---:|---:|---:|---:|---:|---:|"]
            for r in stage_rows(entry, bw, gops, tree):
                lines.append(f"| {r['stage']} | {fmt(r['warm_ms'])} | {fmt(r['cold_ms'])} | {r['model_mb']:.1f} | "
                             f"{r['bandwidth_bound_ms']:.3f} | {r['model_gops']:.3f} | {r['arithmetic_bound_ms']:.3f} |")
            lines.append("")
    lines += ["| scene | N | native C++ warm | native build() warm | obvhs warm | obvhs / C++ | obvhs / build() | "
              "native cold CLI | obvhs cold | cold ratio | Embree low ms (SAH) | Embree medium ms (SAH) | "
              "native + collapse warm (SAH) | PLOC binary SAH | Embree medium / native + collapse |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, e in report["scenes"].items():
        if "skipped" in e:
            continue
        b, a = e["native"]["binary"], e["native"]["adaptive"]
        o, em = e.get("obvhs", {}), e.get("embree", {})
        ratio = lambda x, y: f"**{x / y:.2f}x**" if x and y else "—"  # noqa: E731
        emb = lambda q: f"{em[q]['ms']:.1f} ({fmt(em[q]['sah'], 1)})" if q in em else "—"  # noqa: E731
        lines.append(
            f"| {name} | {e['primitives']:,} | {b['warm']['cxx_build_ms']:.2f} | {b['warm']['build_ms']:.2f} | "
            f"{fmt(o.get('warm_ms'))} | {ratio(o.get('warm_ms'), b['warm']['cxx_build_ms'])} | "
            f"{ratio(o.get('warm_ms'), b['warm']['build_ms'])} | {fmt(b.get('cold', {}).get('cli_build_ms'))} | "
            f"{fmt(o.get('cold_ms'))} | {ratio(o.get('cold_ms'), b.get('cold', {}).get('cli_build_ms'))} | "
            f"{emb('low')} | {emb('medium')} | {a['warm']['build_ms']:.2f} ({a['warm']['sah']:.1f}) | "
            f"{b['warm']['sah']:.1f} | {ratio(em.get('medium', {}).get('ms'), a['warm']['build_ms'])} |")
    return "\n".join(lines) + "\n"


def before_after(before: dict, after: dict) -> str:
    """Markdown: per scene, each stage's warm and cold milliseconds in both runs (binary tree, and
    the collapse stage from the adaptive one), and the totals."""
    lines = [f"Before: {before['date']}, load average {before['machine_before']['load_average'][0]:.1f} -> "
             f"{before['machine_after']['load_average'][0]:.1f}, copy bandwidth {before['bandwidth_gbs']:.1f} GB/s. "
             f"After: {after['date']}, load average {after['machine_before']['load_average'][0]:.1f} -> "
             f"{after['machine_after']['load_average'][0]:.1f}, copy bandwidth {after['bandwidth_gbs']:.1f} GB/s.", ""]
    for name, a in after["scenes"].items():
        b = before["scenes"].get(name, {})
        if "skipped" in a or "skipped" in b or not b:
            continue
        lines += [f"**{name}** ({a['primitives']:,} primitives; warm: best of {a.get('repeats', '?')}, cold: median of "
                  f"{a.get('cold_runs', '?')} fresh processes)", "",
                  "| stage | warm before | warm after | warm x | cold before | cold after | bandwidth bound (after run) |",
                  "|---|---:|---:|---:|---:|---:|---:|"]
        rows_after = {r["stage"]: r for r in stage_rows(a, after["bandwidth_gbs"], after["vector_gops"], "binary")}
        rows_collapse = {r["stage"]: r for r in stage_rows(a, after["bandwidth_gbs"], after["vector_gops"], "adaptive")}
        for stage in STAGES + ("wrapper", "total"):
            tree = "adaptive" if stage == "collapse" else "binary"
            wb = b["native"][tree]["warm"]["stages_ms"].get(stage)
            wa = a["native"][tree]["warm"]["stages_ms"].get(stage)
            cb = b["native"][tree]["cold"]["stages_ms"].get(stage)
            ca = a["native"][tree]["cold"]["stages_ms"].get(stage)
            bound = (rows_collapse if stage == "collapse" else rows_after)[stage]["bandwidth_bound_ms"]
            label = "collapse (adaptive tree)" if stage == "collapse" else stage
            lines.append(f"| {label} | {fmt(wb)} | {fmt(wa)} | {fmt(wb / wa, 1) + 'x' if wa and wb else '—'} | {fmt(cb)} | "
                         f"{fmt(ca)} | {bound:.2f} |")
        lines.append(f"| `build()` wall, warm / single cold CLI build | {fmt(b['native']['binary']['warm']['build_ms'])} | "
                     f"{fmt(a['native']['binary']['warm']['build_ms'])} | | "
                     f"{fmt(b['native']['binary']['cold']['cli_build_ms'])} | {fmt(a['native']['binary']['cold']['cli_build_ms'])} | |")
        lines.append("")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=list(DEFAULT_SCENES))
    parser.add_argument("--repeats", type=int, default=7, help="warm builds per builder (best of)")
    parser.add_argument("--cold-runs", type=int, default=3, help="fresh processes per cold measurement (median)")
    parser.add_argument("--large", type=int, default=2_000_000,
                        help="scenes above this many primitives get --repeats-large warm builds and one cold run")
    parser.add_argument("--repeats-large", type=int, default=3)
    parser.add_argument("--embree-sah-max", type=int, default=300_000,
                        help="largest scene whose Embree SAH is measured (single-threaded Python callbacks)")
    parser.add_argument("--no-obvhs", action="store_true")
    parser.add_argument("--no-embree", action="store_true")
    parser.add_argument("--json", type=Path, default=REPO / "out" / "native_profile.json")
    parser.add_argument("--markdown", type=Path, default=REPO / "out" / "native_profile.md")
    parser.add_argument("--native-py", help="profile this copy of gpu/cuda/native.py (e.g. an earlier commit's), with the "
                                            "C++ module of --modules")
    parser.add_argument("--modules", help="folder of the _ploc_native module to profile ($PLOC_CUDA_MODULES)")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE.json", "AFTER.json"),
                        help="print the before/after stage tables of two reports of this script, and exit")
    parser.add_argument("--cold-child", help=argparse.SUPPRESS)
    parser.add_argument("--cli-child", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    parser.add_argument("--leaves", default="1", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.modules:
        os.environ["PLOC_CUDA_MODULES"] = str(Path(args.modules).resolve())
    if args.native_py:
        args.native_py = str(Path(args.native_py).resolve())
        use_native(args.native_py)
    if args.compare:
        print(before_after(*(json.loads(p.read_text()) for p in args.compare)), end="")
        return
    if args.cli_child is not None:
        cli_child(args.cli_child)
        return
    if args.cold_child:
        cold_child(args.cold_child, args.leaves)
        return

    from ploc.gpu.cuda import native
    from ploc.reference.spec.config import Config
    from ploc.reference.tools.scenes import shared_scenes_dir

    module = native.native_module()
    folder = shared_scenes_dir()
    report = {"machine_before": machine(), "date": time.strftime("%Y-%m-%d %H:%M"), "scenes": {},
              "native_py": args.native_py or str(Path(native.__file__).resolve()),
              "modules": str(native.native_module().__file__)}
    report["bandwidth_gbs"] = copy_bandwidth_gbs()
    report["vector_gops"] = vector_gops()
    print(f"copy bandwidth {report['bandwidth_gbs']:.1f} GB/s, nominal {report['vector_gops']:.0f} Gop/s", flush=True)
    policy = module.Policy()
    with tempfile.TemporaryDirectory(prefix="native_profile_") as tmp:
        for name in args.scenes:
            triangles, why = load_scene(name, folder)
            if triangles is None:
                report["scenes"][name] = {"skipped": why}
                print(f"{name}: skipped ({why})", flush=True)
                continue
            path = folder / f"{name}.npy"
            if not path.exists():  # a tiled scene: the CLI and obvhs read it from a file
                path = Path(tmp) / f"{name}.npy"
                np.save(path, triangles)
            boxes = boxes_of(triangles)
            n = len(boxes)
            large = n > args.large
            repeats = args.repeats_large if large else args.repeats
            cold_runs = 1 if large else args.cold_runs
            entry = {"primitives": n, "native": {}, "model": {}, "repeats": repeats, "cold_runs": cold_runs}
            for tree, leaves in (("binary", "1"), ("adaptive", "adaptive")):
                config = Config(leaves=leaves)
                warm = native_warm(native, module, boxes, config, repeats)
                entry["native"][tree] = {"warm": warm, "cold": native_cold(path, leaves, cold_runs, args.native_py)}
                model = stage_model(n, warm["batch_begin"], config.radius, policy.search_tile, leaves != "1")
                entry["model"][tree] = model
                print(f"{name} {tree}: C++ {warm['cxx_build_ms']:.2f} ms, build() {warm['build_ms']:.2f} ms, cold CLI "
                      f"{entry['native'][tree]['cold']['cli_build_ms']:.2f} ms; stages "
                      + ", ".join(f"{k} {v:.2f}" for k, v in warm["stages_ms"].items()), flush=True)
            if not args.no_obvhs:
                entry["obvhs"] = obvhs(path, repeats, cold_runs)
                print(f"{name} obvhs: warm {entry['obvhs']['warm_ms']:.2f} ms, cold {entry['obvhs']['cold_ms']:.2f} ms",
                      flush=True)
            if not args.no_embree:
                entry["embree"] = embree_runs(triangles, boxes, repeats, args.embree_sah_max)
                print(f"{name} Embree: {entry['embree']}", flush=True)
            report["scenes"][name] = entry
            del triangles, boxes
            report["machine_after"] = machine()
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(report, indent=2) + "\n")  # after every scene: a cut-off run keeps its numbers
    report["machine_after"] = machine()
    args.json.write_text(json.dumps(report, indent=2) + "\n")
    args.markdown.write_text(markdown(report))
    print(markdown(report))


if __name__ == "__main__":
    main()
