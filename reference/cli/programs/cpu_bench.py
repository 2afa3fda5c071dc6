"""The native backend against independent CPU builders, side by side in one run (docs/benchmarks-native.md).

    .venv/bin/python -m ploc.reference.cli.programs.cpu_bench [--scenes bunny dragon_res2 igea_x3] [--rounds 7]
        [--cold] [--json PATH]

Builders, all on every core of this machine and all timed from primitives already in memory:
- native: this repo's PLOC (gpu/cuda, Thrust on OpenMP), radius 14, robust ties, 30-bit codes;
  the C++ build_full call on the host clock (input check, frame, codes, sort, clustering and, for
  the collapsed variant, the SAH collapse; no Python);
- obvhs: the Rust crate obvhs 0.4's PLOC at search distance 14 (rayon), gpu/cuda/bench/obvhs_ploc,
  timing only its build_with_bvh call, builder and tree reused between builds as its docs advise;
- Embree: rtcCommitScene at RTC_BUILD_QUALITY_MEDIUM (binned SAH, BVH4/8 with leaves), through
  reference/tools/embree.py.
Rounds interleave the builders (native, obvhs, Embree, native, ...) so that a burst of load from
other processes on a shared machine hits all of them alike; each round takes the median of
`--repeats` builds, each builder's after one untimed build of its own, and the report takes the
median over rounds. Ratios > 1 mean native is faster.
Scenes are shared meshes (../shared/scenes) or NAME_xK, K tiled copies (gpu_bench.tiled).
`--cold` adds, per round, one real `ploc build --impl native --json` process (its build_seconds,
a CLI user's single build) against the first build of the fresh obvhs process of that round.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[3]
OBVHS_DIR = REPO / "gpu" / "cuda" / "bench" / "obvhs_ploc"
OBVHS_BIN = OBVHS_DIR / "target" / "release" / "obvhs_ploc"


def obvhs_binary() -> Path:
    if not OBVHS_BIN.exists():
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=OBVHS_DIR, check=True)
    return OBVHS_BIN


def machine() -> dict:
    model = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                  if line.startswith("model name")), platform.processor())
    return {"cpu": model, "cores": os.cpu_count(), "load_average": os.getloadavg(), "date": time.strftime("%Y-%m-%d")}


def warm_builds(module, boxes, config, repeats: int) -> list[float]:
    """Milliseconds of `repeats` native builds after one untimed build, as obvhs_ploc times its
    builder: both builders then start their timed builds with their threads running and their
    memory mapped, whatever ran between the rounds."""
    return module.bench(boxes, config, repeats + 1)["milliseconds"][1:]


def main() -> None:
    from ploc.gpu.cuda import native
    from ploc.reference.tools import embree
    from ploc.reference.tools.scenes import shared_scenes_dir

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["bunny", "dragon_res2"])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cold", action="store_true", help="also a cold CLI build against obvhs's first build, per round")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    import tempfile

    from ploc.gpu.cuda.bench.gpu_bench import tiled

    tmp = tempfile.TemporaryDirectory(prefix="cpu_bench_")

    from ploc.reference.spec.config import Config

    module = native.native_module()
    binary_tree = native.cxx_config(module, Config())
    adaptive = native.cxx_config(module, Config(leaves="adaptive"))
    binary = obvhs_binary()
    folder = shared_scenes_dir()
    report = {"machine_before": machine(), "scenes": {}}
    for name in args.scenes:
        base, _, copies = name.partition("_x")
        path = folder / f"{base}.npy"
        triangles = np.load(path)
        if copies:
            triangles = tiled(triangles, int(copies))
            path = Path(tmp.name) / f"{name}.npy"
            np.save(path, triangles)
        boxes = np.ascontiguousarray(np.stack([triangles.min(1), triangles.max(1)], 1) + np.float32(0))
        times = {"native": [], "native_adaptive": [], "obvhs": [], "embree_medium": []}
        if args.cold:
            times.update(native_cold_cli=[], obvhs_cold=[])
        cli = [str(Path(sys.executable).parent / "ploc"), "build", str(path), "--impl", "native", "--json", "--no-metrics"]
        module.bench(boxes, binary_tree, 1)  # warm-up (threads, page faults)
        for _ in range(args.rounds):
            times["native"].append(statistics.median(warm_builds(module, boxes, binary_tree, args.repeats)))
            run = subprocess.run([str(binary), str(path), str(args.repeats)], capture_output=True, text=True, check=True)
            times["obvhs"].append(statistics.median(float(line.split()[1]) for line in run.stdout.split("\n") if line))
            if args.cold:
                times["obvhs_cold"] += [float(line.split()[1]) for line in run.stderr.splitlines()
                                        if line.startswith("cold ")]
                out = subprocess.run(cli, capture_output=True, text=True, check=True)
                times["native_cold_cli"].append(json.loads(out.stdout)["build_seconds"] * 1e3)
            times["embree_medium"].append(statistics.median(
                [embree.build_seconds(triangles, "medium") * 1e3 for _ in range(args.repeats + 1)][1:]))
            times["native_adaptive"].append(statistics.median(warm_builds(module, boxes, adaptive, args.repeats)))
        median = {k: statistics.median(v) for k, v in times.items()}
        report["scenes"][name] = {
            "triangles": len(triangles), "median_ms": median, "rounds_ms": times,
            "obvhs_over_native": median["obvhs"] / median["native"],
            "embree_over_native": median["embree_medium"] / median["native"],
            "embree_over_native_adaptive": median["embree_medium"] / median["native_adaptive"],
            "load_average": os.getloadavg(),
        }
        if args.cold:
            report["scenes"][name]["obvhs_cold_over_native_cold_cli"] = median["obvhs_cold"] / median["native_cold_cli"]
        s = report["scenes"][name]
        print(f"{name} ({len(triangles)} triangles): native {median['native']:.2f} ms, native+collapse "
              f"{median['native_adaptive']:.2f} ms, obvhs {median['obvhs']:.2f} ms, Embree medium "
              f"{median['embree_medium']:.2f} ms -> obvhs/native {s['obvhs_over_native']:.2f}x, "
              f"Embree/native {s['embree_over_native']:.2f}x (vs collapsed {s['embree_over_native_adaptive']:.2f}x)"
              + (f"; cold CLI {median['native_cold_cli']:.1f} ms, obvhs cold {median['obvhs_cold']:.1f} ms -> "
                 f"{s['obvhs_cold_over_native_cold_cli']:.2f}x" if args.cold else "")
              + f"; load {s['load_average'][0]:.1f}", flush=True)
        del triangles, boxes
    report["machine_after"] = machine()
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
