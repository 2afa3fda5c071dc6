"""Peak memory of one build, bytes per primitive: the native backend beside obvhs 0.4 and Embree 4.

    .venv/bin/python -m ploc.reference.cli.programs.native_memory [--scenes dragon_res2_x5 dragon_res2_x50]
        [--json out/native_memory.json]

Each builder runs in a fresh process of its own, given the boxes (or, for Embree, the
triangles) already in memory. The process's peak resident size is reset just before the build
(Linux: "5" written to /proc/self/clear_refs), so the peak read after it (VmHWM) minus the
resident size before it is what the build added: its working memory and its output tree, not
the caller's input. Native: the tree as `build()` returns it (binary, and the adaptive collapse),
with `PLOC_NATIVE_CACHE_BYTES=0` (no block cache: memory a build frees goes back at once), and
also the backend's own high-water mark of its working memory (`peak_device_bytes`). obvhs: its
`build_with_bvh` (PLOC, search distance 14) into a fresh builder and tree (gpu/cuda/bench/obvhs_ploc,
"memory" mode). Embree: `rtcCommitScene` at quality low and medium (its own BVH over the
triangles, which it reads through a shared buffer). Scenes as native_profile's: shared meshes and
NAME_xK tilings of them.

`--run N` instead builds one tiling of dragon_res2 of about N primitives (binary tree) and reports
its time and peak: the largest build a machine's free memory allows.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ploc.reference.cli.programs.cpu_bench import REPO, machine, obvhs_binary


def _status_kib(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field):
            return int(line.split()[1])
    raise RuntimeError(f"{field} not in /proc/self/status")


def _reset_peak() -> int:
    Path("/proc/self/clear_refs").write_text("5")
    return _status_kib("VmRSS:")


def _scene(name: str) -> np.ndarray:
    from ploc.gpu.cuda.bench.gpu_bench import tiled
    from ploc.reference.tools.scenes import shared_scene_path

    base, _, copies = name.partition("_x")
    triangles = np.load(shared_scene_path(base))
    return tiled(triangles, int(copies)) if copies else triangles


def _boxes(triangles: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.stack([triangles.min(1), triangles.max(1)], 1) + np.float32(0))


def child(kind: str, path: str) -> None:
    """One build in this fresh process; prints a JSON line."""
    triangles = np.load(path)
    if kind.startswith("embree-"):
        from ploc.reference.tools import embree

        before = _reset_peak()
        seconds = embree.build_seconds(triangles, kind.split("-", 1)[1])
        print(json.dumps({"before_kib": before, "peak_kib": _status_kib("VmHWM:"), "ms": seconds * 1e3}))
        return
    from ploc.gpu.cuda import native
    from ploc.reference.spec.config import Config

    boxes = _boxes(triangles)
    del triangles
    native.native_module()
    native.build_native(boxes[:1000], Config())  # the module, its pool and numpy's paths loaded
    config = Config(leaves="1" if kind == "native-binary" else "adaptive")
    before = _reset_peak()
    start = time.perf_counter()
    out = native.build_native(boxes, config)
    ms = (time.perf_counter() - start) * 1e3
    print(json.dumps({"before_kib": before, "peak_kib": _status_kib("VmHWM:"), "ms": ms,
                      "working_bytes": out.extra["peak_device_bytes"], "nodes": int(out.bvh.node_count)}))


def measure(kind: str, path: Path) -> dict:
    if kind == "obvhs":
        run = subprocess.run([str(obvhs_binary()), str(path), "memory"], capture_output=True, text=True, check=True)
        values = dict(line.split() for line in run.stdout.splitlines())
        return {"before_kib": int(values["rss_kib"]), "peak_kib": int(values["peak_kib"])}
    env = dict(os.environ, PLOC_NATIVE_CACHE_BYTES="0")
    run = subprocess.run([sys.executable, "-m", "ploc.reference.cli.programs.native_memory", "--child", kind, str(path)],
                         capture_output=True, text=True, check=True, env=env)
    return json.loads(run.stdout.strip().splitlines()[-1])


KINDS = ("native-binary", "native-adaptive", "obvhs", "embree-low", "embree-medium")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["dragon_res2_x5", "dragon_res2_x50"])
    parser.add_argument("--json", type=Path, default=REPO / "out" / "native_memory.json")
    parser.add_argument("--run", type=int, help="build one tiling of dragon_res2 of about this many primitives")
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return
    report = {"machine": machine(), "scenes": {}}
    with tempfile.TemporaryDirectory(prefix="native_memory_") as tmp:
        names = args.scenes
        if args.run:
            names = [f"dragon_res2_x{max(1, round(args.run / 202_520))}"]
        for name in names:
            triangles = _scene(name)
            n = len(triangles)
            tri_path, box_path = Path(tmp) / f"{name}.npy", Path(tmp) / f"{name}_boxes.npy"
            np.save(tri_path, triangles)
            np.save(box_path, _boxes(triangles))
            del triangles
            kinds = ("native-binary",) if args.run else KINDS
            entry = {"primitives": n}
            for kind in kinds:
                m = measure(kind, box_path if kind == "obvhs" else tri_path)
                m["bytes_per_primitive"] = (m["peak_kib"] - m["before_kib"]) * 1024 / n
                entry[kind] = m
                print(f"{name} ({n:,}) {kind}: {m['bytes_per_primitive']:.0f} B/primitive"
                      + (f", working {m['working_bytes'] / n:.0f} B/primitive" if "working_bytes" in m else "")
                      + (f", {m['ms']:.0f} ms" if "ms" in m else "")
                      + f"; load {os.getloadavg()[0]:.1f}", flush=True)
            report["scenes"][name] = entry
            os.remove(tri_path)
            os.remove(box_path)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
