"""Two builds of the native module, stage by stage, interleaved in one run (before/after a change).

    .venv/bin/python -m ploc.reference.cli.programs.native_ab BEFORE_MODULES AFTER_MODULES
        [--scenes igea_x3 dragon_res2_x50] [--rounds 3] [--repeats 3] [--json out/native_ab.json]

BEFORE_MODULES and AFTER_MODULES are folders holding a `_ploc_native` module each (e.g. an
earlier commit's build folder's modules/ and this tree's). Rounds alternate fresh processes of the
two (A B, B A, ...), so a burst of load from other processes on a shared machine hits both
alike; each process makes `--repeats` warm builds after one warm-up, binary and adaptive (radius
14, robust ties, 30-bit codes), and keeps each stage's best (the C++ build's own timers, keyed by
ploc/reference/spec/steps.py). The table gives, per stage, the median over rounds of those bests
for both modules, their ratio, the stage's modelled bytes (native_profile.stage_model) and its
bandwidth floor: those bytes over the two-thread copy bandwidth measured at the start of the run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from ploc.reference.cli.programs.cpu_bench import REPO, machine
from ploc.reference.cli.programs.native_profile import STAGES, copy_bandwidth_gbs, stage_model

CHILD = r"""
import json, sys
import numpy as np
from ploc.gpu.cuda import native
from ploc.gpu.cuda.bench.gpu_bench import tiled
from ploc.reference.spec.config import Config
from ploc.reference.tools.scenes import shared_scene_path

name, repeats = sys.argv[1], int(sys.argv[2])
base, _, copies = name.partition("_x")
triangles = np.load(shared_scene_path(base))
if copies:
    triangles = tiled(triangles, int(copies))
boxes = np.ascontiguousarray(np.stack([triangles.min(1), triangles.max(1)], 1) + np.float32(0))
del triangles
out = {"primitives": len(boxes)}
for tree, leaves in (("binary", "1"), ("adaptive", "adaptive")):
    config = Config(leaves=leaves)
    result = native.build_native(boxes, config)
    best = {}
    for _ in range(repeats):
        result = native.build_native(boxes, config)
        for k, v in result.extra["timings_ms"].items():
            best[k] = min(best.get(k, v), v)
    module = native.native_module()
    batch_begin = module.bench(boxes, native.cxx_config(module, config), 1)["batch_begin"]
    out[tree] = {"stages_ms": best, "batch_begin": batch_begin, "digest": result.bvh.digest()}
print(json.dumps(out))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--scenes", nargs="+", default=["igea_x3", "dragon_res2_x50"])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=REPO / "out" / "native_ab.json")
    args = parser.parse_args()
    folders = {"before": args.before.resolve(), "after": args.after.resolve()}
    report = {"machine_before": machine(), "date": time.strftime("%Y-%m-%d %H:%M"),
              "modules": {k: str(v) for k, v in folders.items()}, "bandwidth_gbs": copy_bandwidth_gbs(), "scenes": {}}
    bandwidth = report["bandwidth_gbs"]
    lines = [f"Copy bandwidth {bandwidth:.1f} GB/s (measured at the start); load average "
             f"{report['machine_before']['load_average'][0]:.1f} at the start.", ""]
    for name in args.scenes:
        runs = {"before": [], "after": []}
        for k in range(args.rounds):
            for which in (("before", "after") if k % 2 == 0 else ("after", "before")):
                env = dict(os.environ, PLOC_CUDA_MODULES=str(folders[which]))
                out = subprocess.run([sys.executable, "-c", CHILD, name, str(args.repeats)], env=env,
                                     capture_output=True, text=True, check=True)
                runs[which].append(json.loads(out.stdout.strip().splitlines()[-1]))
        first = runs["after"][0]
        n = first["primitives"]
        same = all(r[t]["digest"] == first[t]["digest"] for r in runs["before"] + runs["after"]
                   for t in ("binary", "adaptive"))
        entry = {"primitives": n, "runs": runs, "identical_trees": same, "load_average": os.getloadavg()}
        report["scenes"][name] = entry
        lines += [f"**{name}** ({n:,} primitives; median over {args.rounds} rounds of the best of {args.repeats}; "
                  f"trees identical: {same}; load average {entry['load_average'][0]:.1f} at the end)", "",
                  "| stage | before ms | after ms | before / after | model MB | bandwidth floor ms | after / floor |",
                  "|---|---:|---:|---:|---:|---:|---:|"]
        for stage in STAGES + ("total",):
            tree = "adaptive" if stage == "collapse" else "binary"
            model = stage_model(n, first[tree]["batch_begin"], 14, 256, tree == "adaptive")
            b = model[stage][0] if stage != "total" else sum(v[0] for k, v in model.items() if k != "collapse")
            floor = b / (bandwidth * 1e9) * 1e3
            med = {w: statistics.median(r[tree]["stages_ms"][stage] for r in runs[w]) for w in runs}
            label = "collapse (adaptive tree)" if stage == "collapse" else stage
            lines.append(f"| {label} | {med['before']:.2f} | {med['after']:.2f} | {med['before'] / med['after']:.2f}x | "
                         f"{b / 1e6:.1f} | {floor:.2f} | {med['after'] / floor:.2f}x |")
        lines.append("")
        print("\n".join(lines[-(len(STAGES) + 5):]), flush=True)
    report["machine_after"] = machine()
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=2) + "\n")
    args.json.with_suffix(".md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
