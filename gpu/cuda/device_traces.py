"""CUDA against native, whole trace against whole trace, where a GPU schedule breaks first.

The inputs sit on the GPU schedules' edges (device/iterate_cuda.cuh, block/window_search.cuh):
sizes 1, 2, 3, 5 (fewer clusters than the radius), 31-33 (a warp), 255-257 (a block and a merge
tile), 511-513 (two) and 5000 (many tiles, several grid strides); duplicate-heavy scenes (every
distance tied: the tie rules' adversarial case, docs/design.md §2); 63-bit codes; and every
Config option one at a time, radius 800 included (the window no longer fits in shared memory,
so the direct kernel runs). Each case builds both executions in debug mode and compares the
traces with ploc.reference.spec.compare, which names the first differing iteration, array and
index. The CUDA side runs with sync_check (config.h: Policy::sync_check), so a fault names its pass.

Without a GPU (gpu/cuda/device_check.sh's dry run) the native build is compared with the
vectorized reference instead: that checks the cases and the comparison, and the native side.

    python3 gpu/cuda/device_traces.py --against cuda|vectorized [--out trace_check.txt]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec.config import Config
from ploc.reference.spec.trace import TraceRecorder
from ploc.reference.spec.vectorized import build_vectorized

EDGE_SIZES = (1, 2, 3, 5, 31, 32, 33, 255, 256, 257, 511, 512, 513, 5000)
OPTION_SIZES = (3, 33, 257, 513, 5000)
BASE = [Config(ties=ties, leaves=leaves) for ties in ("robust", "paper") for leaves in ("1", "adaptive")]
OPTIONS = [Config(radius=1, leaves="adaptive"), Config(radius=100, ties="paper"), Config(radius=800),
           Config(morton_bits=63, leaves="adaptive"), Config(morton_extended=True, leaves="adaptive"),
           Config(morton_extended=True, morton_bits=63), Config(radius_schedule="grow", leaves="adaptive"),
           Config(leaves="4", ties="paper"), Config(c_t=1.5, c_i=4.0, leaves="adaptive")]
FLAT_OPTIONS = [Config(morton_axes="nonflat", leaves="adaptive"), Config(morton_axes="nonflat", morton_bits=63)]


def random_boxes(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-10.0, 10.0, (n, 3)).astype(np.float32)
    hi = lo + rng.uniform(0.0, 1.0, (n, 3)).astype(np.float32)
    return np.stack([lo, hi], axis=1)


def duplicate_boxes(n: int) -> np.ndarray:
    """n boxes drawn from n // 8 + 1 distinct ones: many equal codes and equal distances."""
    distinct = random_boxes(n // 8 + 1, 7)
    return distinct[np.random.default_rng(n).integers(0, len(distinct), n)]


def copies(n: int) -> np.ndarray:
    """n copies of one box: every distance tied."""
    return np.repeat(np.array([[[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]], np.float32), n, axis=0)


def flat_boxes(n: int) -> np.ndarray:
    """Centroids that do not spread along y: morton_axes="nonflat" changes the codes."""
    boxes = random_boxes(n, 11)
    boxes[:, 0, 1], boxes[:, 1, 1] = np.float32(0.5), np.float32(1.5)
    return boxes


def cases():
    for n in EDGE_SIZES:
        for config in BASE:
            yield f"random n={n}", random_boxes(n, n), config
    for n in (1, 2, 3, 5, 33, 257, 513, 5000):
        for config in BASE:
            yield f"duplicates n={n}", duplicate_boxes(n), config
            yield f"copies n={n}", copies(n), config
    for n in OPTION_SIZES:
        for config in OPTIONS:
            yield f"random n={n}", random_boxes(n, n + 1), config
        for config in FLAT_OPTIONS:
            yield f"flat n={n}", flat_boxes(n), config


def describe(config: Config) -> str:
    default = Config()
    changed = [f"{k}={v}" for k, v in config.to_json().items() if getattr(default, k) != v]
    return ", ".join(changed) or "defaults"


def traced(build, boxes: np.ndarray, config: Config, name: str, **knobs):
    recorder = TraceRecorder()
    output = build(boxes, config, recorder, **knobs)
    return output, recorder.finish(name, config, output.bvh)


def compare(a, b):
    """compare_traces, and where it cannot walk a trace (an error of its own), the first array
    and row that differ bit for bit, so every case still gets an answer."""
    try:
        return compare_traces(a, b)
    except Exception as error:  # noqa: BLE001 - reported in the answer, never hidden
        for name in sorted(set(a.arrays) | set(b.arrays)):
            x, y = a.arrays.get(name), b.arrays.get(name)
            if x is None or y is None or x.shape != y.shape or x.dtype != y.dtype:
                return f"array {name}: {None if x is None else x.shape} vs {None if y is None else y.shape}"
            rows = np.flatnonzero((x.view(np.uint8).reshape(len(x), -1) != y.view(np.uint8).reshape(len(y), -1))
                                  .any(axis=1)) if x.ndim and len(x) else []
            if len(rows):
                return f"array {name}, row {int(rows[0])}: {x[rows[0]]!r} vs {y[rows[0]]!r}"
        return None if isinstance(error, ValueError) else f"compare_traces failed: {error!r}"


def main() -> int:
    from ploc.gpu.cuda import native

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", choices=("cuda", "vectorized"), required=True)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    lines, failures, start = [], 0, time.perf_counter()
    for label, boxes, config in cases():
        expected, expected_trace = traced(native.build_native, boxes, config, "native")
        if args.against == "cuda":
            actual, actual_trace = traced(native.build_cuda, boxes, config, "cuda", sync_check=True)
        else:
            actual, actual_trace = traced(build_vectorized, boxes, config, "vectorized")
        divergence = compare(expected_trace, actual_trace)
        same_tree = actual.bvh.digest() == expected.bvh.digest()
        if divergence is None and same_tree:
            lines.append(f"same     {label}, {describe(config)}: {expected.iterations} iterations")
        else:
            failures += 1
            lines.append(f"DIFFERENT {label}, {describe(config)}: native vs {args.against}: "
                         f"{divergence or 'same trace but a different tree'}")
        print(lines[-1], flush=True)
    lines.append(f"{len(lines) - failures} of {len(lines)} cases identical (native vs {args.against}) "
                 f"in {time.perf_counter() - start:.1f} s")
    print(lines[-1])
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
