"""Scale and memory benchmark: 10M triangles per execution, and peak memory per triangle.

A shared scene (dragon_res2, 202,520 triangles) is tiled on a grid of copies with offsets (x 50
gives 10,126,000 triangles). Each execution builds it in a fresh Python process, so the process's
high-water mark (getrusage ru_maxrss) belongs to that build alone and is comparable across
executions, numpy or C++ or driver memory alike. The child reports
- the resident memory just before the build (interpreter, input triangles and boxes),
- the peak during the build, and (peak - before) / N: what the build itself needs per triangle,
- for numpy executions, tracemalloc's peak of traced allocations during the build (a second,
  independent figure: numpy reports its buffers to tracemalloc),
- the build time, the digest, and the validator's verdict (checked after the measurement).
Executions too slow for 10M here (sequential, plain Python) run at a stated smaller size. This is a
benchmark, not a test (`ploc stress --bench scale`; results in docs/benchmarks-stress.md);
tests/stress/test_scale.py checks one million triangles with the vectorized execution.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

DEFAULT_TRIANGLES = 10_000_000
BASE_SCENE = "dragon_res2"
# Smaller sizes where 10M cannot be built here: plain Python takes about 90 s per 200k triangles;
# llvmpipe caps a GL storage buffer at 128 MiB, which the collapse's node buffer (80 bytes per
# triangle) exceeds above 1.6M triangles.
SIZE_LIMITS = {"sequential": 200_000, "gl": 1_000_000}


def tile(base: np.ndarray, copies: int) -> np.ndarray:
    """`copies` translated copies of `base` (N, 3, 3) on a near-cubic grid, 25% apart, float32.

    Written copy by copy into one array, so the peak is the result plus one copy."""
    lo, hi = base.reshape(-1, 3).min(axis=0), base.reshape(-1, 3).max(axis=0)
    step = (hi - lo) * np.float32(1.25)
    side = int(np.ceil(copies ** (1 / 3)))
    out = np.empty((len(base) * copies, 3, 3), np.float32)
    for k in range(copies):
        cell = np.array([k % side, (k // side) % side, k // (side * side)], np.float32)
        out[k * len(base):(k + 1) * len(base)] = base + cell * step
    return out


def tiled_scene(triangles: int) -> np.ndarray:
    """The first `triangles` of dragon_res2 tiled enough times (a prefix of whole copies plus part of one)."""
    from ploc.reference.tools.scenes import shared_scene_path

    base = np.load(shared_scene_path(BASE_SCENE))
    copies = -(-triangles // len(base))
    return tile(base, copies)[:triangles]


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def child(impl: str, triangles: int, leaves: str, traced: bool) -> dict:
    """Runs in the fresh process: build, measure, then validate."""
    import tracemalloc

    from ploc.reference.tools import executions
    from ploc.reference.tools.build import primitive_boxes
    from ploc.reference.spec.config import Config
    from ploc.reference.spec.validate import validate

    primitives = tiled_scene(triangles)
    boxes = np.ascontiguousarray(primitive_boxes(primitives))
    build = executions.get(impl).load()
    config = Config(leaves=leaves)
    before = _rss_bytes()
    if traced:
        tracemalloc.start()
    start = time.perf_counter()
    output = build(boxes, config, None, None)
    seconds = time.perf_counter() - start
    traced_peak = tracemalloc.get_traced_memory()[1] if traced else None
    if traced:
        tracemalloc.stop()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    verdict = validate(output.bvh, boxes)
    return {"impl": impl, "triangles": triangles, "leaves": leaves, "seconds": seconds,
            "rss_before_build": before, "peak_rss": peak, "build_bytes_per_triangle": (peak - before) / triangles,
            "peak_bytes_per_triangle": peak / triangles,
            "tracemalloc_peak_bytes_per_triangle": None if traced_peak is None else traced_peak / triangles,
            "digest": output.bvh.digest(), "valid": verdict.valid, "iterations": output.iterations,
            "threads": os.environ.get("OMP_NUM_THREADS")}


def measure(impl: str, triangles: int, leaves: str = "1", traced: bool = False, timeout: float = 3600) -> dict:
    """One child process; its JSON line, or what went wrong."""
    command = [sys.executable, "-m", "ploc.reference.tools.stress.scale", "--child", impl, str(triangles), leaves, str(int(traced))]
    done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    if done.returncode != 0:
        return {"impl": impl, "triangles": triangles, "leaves": leaves, "error": done.stderr.strip()[-2000:]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def run(impls=None, triangles: int = DEFAULT_TRIANGLES, progress: bool = True) -> dict:
    from ploc.reference.tools import executions

    impls = impls or [name for name in executions.names() if executions.get(name).unavailable() is None]
    rows = []
    for impl in impls:
        size = min(triangles, SIZE_LIMITS.get(impl, triangles))
        for leaves in ("1", "adaptive"):
            if progress:
                print(f"scale: {impl} {size} triangles leaves={leaves} ...", file=sys.stderr, flush=True)
            rows.append(measure(impl, size, leaves))
        if impl == "vectorized":  # (tracemalloc on the sequential build's millions of tuples takes 9 minutes)
            rows.append(dict(measure(impl, size, "1", traced=True), note="tracemalloc run"))
    same = {}
    for row in rows:
        if "digest" in row and "note" not in row:
            same.setdefault((row["triangles"], row["leaves"]), set()).add(row["digest"])
    return {"base_scene": BASE_SCENE, "rows": rows, "machine": _machine(),
            "digests_agree": all(len(d) == 1 for d in same.values())}


def _machine() -> dict:
    return {"cpus": os.cpu_count(), "memory_bytes": os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"),
            "python": sys.version.split()[0], "numpy": np.__version__}


def table(document: dict):
    from rich.table import Table

    t = Table(title=f"scale: {BASE_SCENE} tiled; peak memory per triangle (fresh process per row)")
    for column in ("execution", "triangles", "leaves", "build s", "RSS before", "peak RSS", "build B/tri",
                   "peak B/tri", "tracemalloc B/tri", "valid", "digest"):
        t.add_column(column, justify="right")
    for row in document["rows"]:
        if "error" in row:
            t.add_row(row["impl"], str(row["triangles"]), row["leaves"], "error", row["error"][-80:])
            continue
        traced = row["tracemalloc_peak_bytes_per_triangle"]
        t.add_row(row["impl"], f"{row['triangles']:,}", row["leaves"], f"{row['seconds']:.1f}",
                  f"{row['rss_before_build'] / 2**30:.2f} GiB", f"{row['peak_rss'] / 2**30:.2f} GiB",
                  f"{row['build_bytes_per_triangle']:.0f}", f"{row['peak_bytes_per_triangle']:.0f}",
                  "" if traced is None else f"{traced:.0f}", str(row["valid"]), row["digest"][:12])
    t.caption = f"digests of equal sizes agree across executions: {document['digests_agree']}"
    return t


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        impl, triangles, leaves, traced = sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5] == "1"
        print(json.dumps(child(impl, triangles, leaves, traced)))
    else:
        from rich.console import Console

        Console().print(table(run(sys.argv[1:] or None)))
