"""The CUDA backend's benchmark at 1M and 10M primitives, run by gpu/cuda/device_check.sh.

    python3 gpu/cuda/bench/gpu_bench.py --json OUT.json [--backend cuda|native] [--copies 5 50]
                                        [--repeats 10] [--save-scene PATH]

The scenes are tiles of dragon_res2 (202,520 triangles) on a grid with gaps: x5 (1.01M) and x50
(10.1M). Per scene and tree (binary, and with the adaptive SAH collapse), radius 14, robust ties,
30-bit codes:
- total: `module.bench`, CUDA events around the device build from boxes already on the GPU to the
  tree on the GPU (no upload, no download, no synchronisation between steps); the median of
  `--repeats` builds after a warm-up. On the native backend, the host clock around build_full.
- per step: `module.build` with stage timings (a synchronisation between steps, so their sum is
  a little above the total), keyed by ploc/reference/spec/steps.py, the median of three builds;
- GB/s: a model, not a counter: the bytes a build must move if every pass reads and writes each
  array it needs once (model_bytes), over the median total, beside the card's peak (memory clock
  x bus width): the goals of docs/benchmarks-native.md (10M binary <= 2 ms, with the collapse
  <= 3 ms; 1M <= 0.3 ms) sit against that floor;
- device bytes per primitive: the high-water mark of the build's own allocations, input included.
At 1M the tree is also compared with the native backend's, array for array. --save-scene writes
the 1M triangles as .npy for the Nsight Compute step. Without a GPU, --backend native runs the
same on the CPU (the dry run).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO))


def tiled(triangles: np.ndarray, copies: int) -> np.ndarray:
    """`copies` copies of the scene on a square grid in x and z, 10% of its extent apart."""
    lo, hi = triangles.reshape(-1, 3).min(0), triangles.reshape(-1, 3).max(0)
    step = (hi - lo) * np.float32(1.1)
    side = int(np.ceil(np.sqrt(copies)))
    out = np.empty((copies * len(triangles), 3, 3), np.float32)
    for k in range(copies):
        offset = np.array([(k % side) * step[0], 0, (k // side) * step[2]], np.float32)
        out[k * len(triangles):(k + 1) * len(triangles)] = triangles + offset
    return out


def boxes_of(triangles: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.stack([triangles.min(1), triangles.max(1)], 1) + np.float32(0))


def model_bytes(n: int, batch_begin: list[int], collapse: bool) -> int:
    """Minimal DRAM traffic of one build (see the module docstring), from the iteration sizes."""
    b = 24 * n            # input check and frame (boxes read)
    b += 24 * n           # centroid bounds
    b += 24 * n + 8 * n   # Morton codes
    b += 4 * 2 * (8 + 4) * n + 4 * n  # radix sort: 4 passes of (code, index) read and written, indices made
    b += 4 * n + 24 * n + 32 * n + 32 * n  # leaves: order, gathered boxes, leaf nodes, first clusters
    c = n
    for t in range(len(batch_begin) - 1):
        m = batch_begin[t] - batch_begin[t + 1]
        b += 32 * c + 4 * c   # search: clusters in, nn out
        b += 8 * c            # count: nn, nn of nn
        b += 8 * c + 32 * c + 32 * (c - m) + 32 * m  # merge: flags again, clusters in and out, new nodes
        c -= m
    if collapse:
        nodes = 2 * n - 1
        b += 24 * n + 9 * n                 # leaf costs
        b += (n - 1) * (24 + 8 + 16 + 9)    # interior costs: box, children, their size and cost
        b += (n - 1) * (8 + 3 + 16 + 8)     # states top-down
        b += nodes * (5 + 8 + 8)            # compaction scan
        b += nodes * (5 + 8 + 32 + 16) + n * 16  # writes and primitive placement
    return b


def main() -> None:
    from ploc.gpu.cuda import native
    from ploc.reference.spec.config import Config

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, required=True)
    parser.add_argument("--backend", choices=("cuda", "native"), default="cuda")
    parser.add_argument("--copies", type=int, nargs="+", default=[5, 50], help="tiles of dragon_res2 per scene")
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--save-scene", type=Path, help="write the first scene's triangles here (.npy)")
    args = parser.parse_args()

    module = native.cuda_module() if args.backend == "cuda" else native.native_module()
    report = {"backend": args.backend, "device": module.device_description(),
              "peak_bandwidth_gbs": module.device_bandwidth_gbs(), "date": time.strftime("%Y-%m-%d %H:%M"),
              "cpu_cores": os.cpu_count(), "runs": []}
    print(report["device"], f"peak {report['peak_bandwidth_gbs']:.0f} GB/s", flush=True)
    folder = Path(os.environ.get("PLOC_SHARED_SCENES", REPO.parent / "shared" / "scenes"))
    dragon = np.load(folder / "dragon_res2.npy")
    for copies in args.copies:
        triangles = tiled(dragon, copies)
        if args.save_scene and copies == args.copies[0]:
            np.save(args.save_scene, triangles)
        boxes = boxes_of(triangles)
        del triangles
        n = len(boxes)
        for leaves, label in (("1", "binary"), ("adaptive", "adaptive collapse")):
            config = native.cxx_config(module, Config(leaves=leaves))
            module.bench(boxes, config, 1)  # warm-up: the pool, the module's first launches
            r = module.bench(boxes, config, args.repeats)
            ms = statistics.median(r["milliseconds"])
            steps = [module.build(boxes, config)["timings_ms"] for _ in range(3)]
            step_ms = {key: statistics.median(s[key] for s in steps) for key in steps[0]}
            bytes_ = model_bytes(n, r["batch_begin"], leaves != "1")
            peak = report["peak_bandwidth_gbs"]
            row = {"scene": f"dragon_res2 x{copies}", "primitives": n, "tree": label, "median_ms": ms,
                   "min_ms": min(r["milliseconds"]), "all_ms": r["milliseconds"], "step_ms": step_ms,
                   "iterations": r["iterations"], "model_bytes": bytes_, "model_gbs": bytes_ / (ms * 1e-3) / 1e9,
                   "bandwidth_floor_ms": bytes_ / (peak * 1e9) * 1e3 if peak > 0 else None,
                   "peak_device_bytes": r["peak_device_bytes"],
                   "device_bytes_per_primitive": r["peak_device_bytes"] / n}
            if args.backend == "cuda" and n <= 1_100_000:
                a = module.build(boxes, config)
                b = native.native_module().build(boxes, native.cxx_config(native.native_module(), Config(leaves=leaves)))
                row["same_tree_as_native"] = all(np.array_equal(a[k], b[k]) for k in a if isinstance(a[k], np.ndarray))
            report["runs"].append(row)
            share = f"{100 * row['model_gbs'] / peak:.0f}% of peak, floor {row['bandwidth_floor_ms']:.3f} ms" \
                if peak > 0 else "peak unknown"
            print(f"{row['scene']:>16} {n:>9} {label:>17}: {ms:8.3f} ms median ({row['min_ms']:.3f} min), "
                  f"{row['iterations']} iterations, {row['model_gbs']:7.1f} GB/s modelled ({share}), "
                  f"{row['device_bytes_per_primitive']:.0f} B/primitive peak"
                  + (f", same tree as native: {row['same_tree_as_native']}" if "same_tree_as_native" in row else ""),
                  flush=True)
            print("      steps (ms): " + ", ".join(f"{k} {v:.3f}" for k, v in step_ms.items()), flush=True)
            args.json.write_text(json.dumps(report, indent=2) + "\n")  # after every row: a cut-off run keeps its numbers


if __name__ == "__main__":
    main()
