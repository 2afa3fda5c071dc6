"""Digests of the native backend's trees over a fixed grid of configurations, to compare two states.

    .venv/bin/python -m ploc.reference.cli.programs.native_digests OUT.json
    .venv/bin/python -m ploc.reference.cli.programs.native_digests --compare BEFORE.json AFTER.json

A change that must keep every tree bit for bit (a speed change, a header reorganisation) is
checked by writing the digests with the old module ($PLOC_CUDA_MODULES pointing at its folder)
and the new one, then comparing: the first configuration that differs is named. The grid: built-in
scenes of 2 to 40,000 boxes (random, city, copies, room, teaching) and the shared teapot, bunny and
dragon_res2 where present; r = 1, 2, 14, 100 (14 and 25 above 100k boxes); both tie rules; binary,
adaptive and 4-primitive leaves; search tiles 256 and 7 (r = 14). Per configuration: sha256 of the
canonical tree, of the binary tree, and the iteration count.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

BUILTINS = ("builtin:teaching", "builtin:city", "builtin:city:n=40", "builtin:copies", "builtin:random",
            "builtin:room", "builtin:random:n=2", "builtin:random:n=3", "builtin:random:n=33",
            "builtin:random:n=257", "builtin:random:n=40000")
SHARED = ("teapot", "bunny", "dragon_res2")


def tree_digest(bvh) -> str:
    h = hashlib.sha256()
    for a in (bvh.lo, bvh.hi, bvh.left, bvh.right, bvh.first, bvh.count, bvh.prims):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def digests() -> dict:
    from ploc.gpu.cuda import native
    from ploc.reference.spec.config import Config
    from ploc.reference.tools.scenes import load_scene, shared_scene_path, shared_scenes_dir

    scenes = {spec: load_scene(spec).boxes for spec in BUILTINS}
    folder = shared_scenes_dir()
    for name in SHARED:
        if folder is not None and (folder / f"{name}.npy").exists():
            scenes[name] = load_scene(shared_scene_path(name)).boxes
        else:
            print(f"{name}: not in the shared scenes, left out", file=sys.stderr)
    out = {}
    for spec, boxes in scenes.items():
        boxes = np.ascontiguousarray(boxes, dtype=np.float32)
        for r in ((1, 2, 14, 100) if len(boxes) < 100_000 else (14, 25)):
            for ties in ("robust", "paper"):
                for leaves in ("1", "adaptive", "4"):
                    for tile in ((256, 7) if len(boxes) < 100_000 and r == 14 else (256,)):
                        o = native.build_native(boxes, Config(radius=r, ties=ties, leaves=leaves), search_tile=tile)
                        out[f"{spec} r={r} {ties} {leaves} tile={tile}"] = [tree_digest(o.bvh), tree_digest(o.binary),
                                                                            o.iterations]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", type=Path)
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE.json", "AFTER.json"))
    args = parser.parse_args()
    if args.compare:
        before, after = (json.loads(p.read_text()) for p in args.compare)
        if sorted(before) != sorted(after):
            sys.exit(f"the two files hold different configurations ({len(before)} and {len(after)})")
        differ = [k for k in sorted(before) if before[k] != after[k]]
        if differ:
            sys.exit(f"{len(differ)} of {len(before)} configurations differ; the first: {differ[0]}: "
                     f"{before[differ[0]]} -> {after[differ[0]]}")
        print(f"all {len(before)} configurations identical")
        return
    if args.out is None:
        parser.error("give OUT.json or --compare")
    result = digests()
    args.out.write_text(json.dumps(result, indent=0, sort_keys=True) + "\n")
    print(f"{len(result)} configurations -> {args.out}")


if __name__ == "__main__":
    main()
