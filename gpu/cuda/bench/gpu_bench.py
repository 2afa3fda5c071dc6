"""The CUDA backend's benchmark (issue 4, item 6), run by gpu/cuda/device_check.sh on a GPU machine.

    python3 gpu/cuda/bench/gpu_bench.py --json OUT.json [--repeats 10] [--check-native]

Scenes beyond the shared ones are tiles of dragon_res2 (202,520 triangles) on a grid with gaps:
x5 (1.01M) and x50 (10.1M). Each build is timed with CUDA events around the whole device build
from boxes already on the GPU to the tree on the GPU (no upload, no download), radius 14, robust
ties, 30-bit codes, binary (leaves 1) and with the adaptive SAH collapse; the median of
`--repeats` builds after one warm-up.

Achieved bandwidth is a model, not a counter: the bytes a build must move if every pass reads
and writes each array it needs exactly once (listed in model_bytes), divided by the median time,
against the card's peak (memory clock x bus width). Peak device memory is the high-water mark of
the build's own allocations (input boxes included), per triangle.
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

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, required=True)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--check-native", action="store_true", help="compare the trees with the native backend")
    args = parser.parse_args()

    cuda = native.cuda_module()
    report = {"device": cuda.device_description(), "peak_bandwidth_gbs": cuda.device_bandwidth_gbs(),
              "date": time.strftime("%Y-%m-%d %H:%M"), "cpu_cores": os.cpu_count(), "runs": []}
    print(report["device"], f"peak {report['peak_bandwidth_gbs']:.0f} GB/s", flush=True)
    from ploc.reference.tools.scenes import shared_scenes_dir

    dragon = np.load(shared_scenes_dir() / "dragon_res2.npy")
    scenes = [("bunny", np.load(shared_scenes_dir() / "bunny.npy")), ("dragon_res2", dragon),
              ("dragon_res2 x5", tiled(dragon, 5)), ("dragon_res2 x50", tiled(dragon, 50))]
    for name, triangles in scenes:
        boxes = boxes_of(triangles)
        n = len(boxes)
        for leaves, label in ((1, "binary"), (0, "adaptive collapse")):
            cuda.bench(boxes, 14, "robust", leaves, 30, 3.0, 2.0, 1)  # warm-up: pool, module load
            r = cuda.bench(boxes, 14, "robust", leaves, 30, 3.0, 2.0, args.repeats)
            ms = statistics.median(r["milliseconds"])
            bytes_ = model_bytes(n, r["batch_begin"], leaves != 1)
            row = {"scene": name, "triangles": n, "tree": label, "median_ms": ms, "min_ms": min(r["milliseconds"]),
                   "all_ms": r["milliseconds"], "iterations": r["iterations"], "model_bytes": bytes_,
                   "model_gbs": bytes_ / (ms * 1e-3) / 1e9, "peak_device_bytes": r["peak_device_bytes"],
                   "peak_bytes_per_triangle": r["peak_device_bytes"] / n}
            if args.check_native and n <= 1_100_000:
                config = dict(radius=14, ties="robust", max_leaf_size=leaves, morton_bits=30, c_t=3.0, c_i=2.0)
                a = cuda.build(boxes, **config)
                b = native.native_module().build(boxes, **config)
                key = "prims" if leaves != 1 else "order"
                row["same_tree_as_native"] = bool(all(np.array_equal(a[k], b[k]) for k in a
                                                      if isinstance(a[k], np.ndarray)) and key in a)
            report["runs"].append(row)
            peak = report["peak_bandwidth_gbs"]
            share = f"{100 * row['model_gbs'] / peak:.0f}% of peak" if peak > 0 else "peak unknown"
            print(f"{name:>16} {n:>9} {label:>17}: {ms:8.3f} ms median ({row['min_ms']:.3f} min), "
                  f"{row['iterations']} iterations, {row['model_gbs']:7.1f} GB/s modelled ({share}), "
                  f"{row['peak_bytes_per_triangle']:.0f} B/triangle peak"
                  + (f", same tree as native: {row['same_tree_as_native']}" if "same_tree_as_native" in row else ""),
                  flush=True)
            args.json.write_text(json.dumps(report, indent=2) + "\n")  # after every row: a cut-off run keeps its numbers


if __name__ == "__main__":
    main()
