"""Plan benchmark: the measured effect of every skip and choice in the build plan (plan.py).

A skip is right only if the skipped work could not have changed the tree, or would have cost
more time than it saved; a choice left to `auto` is right only if it never makes a worse tree.
Each section measures one decision, side by side in one run (medians of repeats):
- trivial:   N <= 2: time of every execution, and the one `auto` picks;
- crossover: sequential against the other executions for small N (sets SEQUENTIAL_BELOW);
- radius:    radius 10,000 against the clamped radius on N = 50, executions called directly;
- collapse:  the collapse the plan skips (N = 2 adaptive; adaptive on a zero-area scene), its
             time and whether the tree would have changed;
- morton:    30 against 63 bits against auto per scene: crowding, the probe's time, SAH, time;
- axes:      all axes against flat axes left out, on scenes with flat axes: SAH, distinct codes.
`ploc stress --bench plan` prints the tables; docs/benchmarks-stress.md records a run.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from ploc.reference.tools import executions
from ploc.reference.tools.build import build, primitive_boxes
from ploc.reference.spec.config import Config
from ploc.reference.tools.plan import AUTO, make_plan
from ploc.reference.tools.scenes import load_scene, shared_scenes_dir


def _median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _usable(impls=None) -> list[str]:
    names = impls or executions.names()
    return [n for n in names if executions.get(n).unavailable() is None]


def _direct(impl: str, boxes: np.ndarray, config: Config):
    return executions.get(impl).load()(boxes, config, None, None)


def _random_boxes(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    c = rng.random((n, 3))
    h = rng.uniform(0.001, 0.02, (n, 3))
    return np.stack([c - h, c + h], axis=1).astype(np.float32)


def trivial(impls) -> list[dict]:
    rows = []
    for n in (1, 2, 3):
        boxes = _random_boxes(n)
        for leaves in ("1", "adaptive"):
            config = Config(leaves=leaves)
            row = {"primitives": n, "leaves": leaves, "auto": make_plan(boxes, config).impl}
            for impl in impls:
                row[impl] = _median_seconds(lambda: _direct(impl, boxes, config), 50)
            rows.append(row)
    return rows


def crossover(impls) -> list[dict]:
    rows = []
    for n in (4, 8, 16, 24, 32, 48, 64, 128, 256):
        boxes = _random_boxes(n, n)
        row = {"primitives": n, "auto": make_plan(boxes, Config()).impl}
        for impl in impls:
            row[impl] = _median_seconds(lambda: _direct(impl, boxes, Config()), 9 if n > 64 else 21)
        rows.append(row)
    return rows


def radius(impls) -> list[dict]:
    boxes = _random_boxes(50, 7)
    rows = []
    for impl in impls:
        wide, clamped = Config(radius=10_000), Config(radius=49)
        rows.append({"impl": impl, "same_tree": _direct(impl, boxes, wide).bvh.digest() == _direct(impl, boxes, clamped).bvh.digest(),
                     "radius_10000": _median_seconds(lambda: _direct(impl, boxes, wide), 9),
                     "radius_49": _median_seconds(lambda: _direct(impl, boxes, clamped), 9)})
    return rows


def collapse(impls) -> list[dict]:
    """The collapses the plan skips: run them anyway, and time the build with and without."""
    line = np.zeros((200_000, 2, 3), np.float32)
    line[:, :, 0] = np.sort(np.random.default_rng(3).random((200_000, 2)), axis=1)  # boxes on the x axis
    cases = [("N = 2, adaptive", _random_boxes(2), impls, 200),
             ("200,000 boxes on a line, adaptive", line, [i for i in impls if i in ("vectorized", "native")], 3)]
    rows = []
    for label, boxes, names, repeats in cases:
        for impl in names:
            binary, adaptive = Config(), Config(leaves="adaptive")
            same = _direct(impl, boxes, adaptive).bvh.digest() == _direct(impl, boxes, binary).bvh.digest()
            plan = make_plan(boxes, adaptive, impl)
            rows.append({"case": label, "impl": impl, "plan_collapses": plan.collapse, "collapse_changes_tree": not same,
                         "with_collapse": _median_seconds(lambda: _direct(impl, boxes, adaptive), repeats),
                         "skipped": _median_seconds(lambda: _direct(impl, boxes, binary), repeats)})
    return rows


def _outlier_scene(base: np.ndarray) -> np.ndarray:
    """`base` normalised to the unit cube, shuffled, plus one triangle 10^4 away: a tiny object
    whose 30-bit cells hold thousands of primitives each."""
    flat = base.reshape(-1, 3)
    unit = (base - flat.min(0)) / (flat.max(0) - flat.min(0)).max()
    unit = unit[np.random.default_rng(0).permutation(len(unit))]
    far = np.array([[[1e4, 1e4, 1e4], [1e4 + 1, 1e4, 1e4], [1e4, 1e4 + 1, 1e4]]])
    return np.concatenate([unit, far]).astype(np.float32)


def _subtree_sah(bvh, region_hi: float) -> float:
    """SAH of the highest subtree whose box stays below `region_hi` (the small object's),
    normalised by its own root: what a ray that hits the object sees, which the root-normalised
    SAH of the whole tree hides."""
    from ploc.reference.spec.bvh import Bvh, sah_cost

    top = int(np.flatnonzero(np.all(bvh.hi < region_hi, axis=1))[0])  # parents come first: the highest
    nodes, stack = [], [top]
    while stack:
        v = stack.pop()
        nodes.append(v)
        if bvh.left[v] >= 0:
            stack += [int(bvh.left[v]), int(bvh.right[v])]
    nodes = np.array(sorted(nodes))
    remap = np.full(bvh.node_count, -1)
    remap[nodes] = np.arange(len(nodes))
    sub = Bvh(bvh.lo[nodes], bvh.hi[nodes], np.where(bvh.left[nodes] >= 0, remap[bvh.left[nodes]], -1),
              np.where(bvh.right[nodes] >= 0, remap[bvh.right[nodes]], -1), bvh.first[nodes], bvh.count[nodes], bvh.prims)
    return sah_cost(sub)


def morton_scenes() -> dict[str, np.ndarray]:
    scenes = {spec: load_scene(spec).primitives for spec in
              ("builtin:city", "builtin:room", "builtin:airplane", "builtin:nut", "builtin:random:n=100000")}
    if shared_scenes_dir() is not None:
        for name in ("teapot", "bunny", "sponza_dabrovic", "dream_apartment", "dragon_res2", "igea"):
            scenes[f"shared:{name}"] = load_scene(f"shared:{name}").primitives
        scenes["bunny in a 1e4 scene (shuffled)"] = _outlier_scene(scenes["shared:bunny"])
    return scenes


def morton(scenes: dict[str, np.ndarray]) -> list[dict]:
    rows = []
    for name, primitives in scenes.items():
        runs = {bits: build(primitives, Config(morton_bits=bits), impl="vectorized") for bits in (30, 63)}
        chosen = build(primitives, Config(), impl="vectorized", auto=("morton_bits",))
        row = {"scene": name, "primitives": len(primitives), **chosen.plan.measurements,
               "auto_bits": chosen.config.morton_bits,
               "sah_30": runs[30].sah_cost(), "sah_63": runs[63].sah_cost(), "sah_auto": chosen.sah_cost(),
               "seconds_30": runs[30].build_seconds, "seconds_63": runs[63].build_seconds}
        if name.startswith("bunny in"):
            row["object_sah_30"] = _subtree_sah(runs[30].bvh, 2.0)
            row["object_sah_63"] = _subtree_sah(runs[63].bvh, 2.0)
        rows.append(row)
    return rows


def axes_scenes() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(5)
    n = 200_000
    centres = rng.random((n, 1, 3)) * np.array([1.0, 1.0, 0.0])
    floor = (centres + rng.uniform(-1e-3, 1e-3, (n, 3, 3)) * np.array([1.0, 1.0, 0.0])).astype(np.float32)  # in z = 0
    scenes = {"builtin:teaching": load_scene("builtin:teaching").primitives, "random triangles in a plane": floor}
    if shared_scenes_dir() is not None:
        flat = load_scene("shared:bunny").primitives.copy()
        flat[..., 2] = 0.0
        scenes["bunny flattened to z = 0"] = flat
        dragon = load_scene("shared:dragon_res2").primitives.copy()
        dragon[..., 1] = 0.0
        scenes["dragon flattened to y = 0"] = dragon
    return scenes


def axes(scenes: dict[str, np.ndarray]) -> list[dict]:
    rows = []
    for name, primitives in scenes.items():
        for bits in (30, 63):
            runs = {axes_: build(primitives, Config(morton_bits=bits, morton_axes=axes_), impl="vectorized", record=True)
                    for axes_ in ("all", "nonflat")}
            rows.append({"scene": name, "primitives": len(primitives), "bits": bits,
                         "flat_axes": make_plan(primitive_boxes(primitives), Config(), "vectorized", ("morton_axes",)).measurements["flat_axes"],
                         **{f"{k}_{a}": v for a, r in runs.items() for k, v in
                            (("sah", r.sah_cost()), ("seconds", r.build_seconds),
                             ("distinct_codes", int(len(np.unique(r.trace.arrays["morton/codes"])))))}})
    return rows


def run(impls=None, progress: bool = True) -> dict:
    impls = _usable(impls)
    sections = {}
    for name, fn in (("trivial", lambda: trivial(impls)), ("crossover", lambda: crossover(impls)),
                     ("radius", lambda: radius(impls)), ("collapse", lambda: collapse(impls)),
                     ("morton", lambda: morton(morton_scenes())), ("axes", lambda: axes(axes_scenes()))):
        if progress:
            print(f"plan bench: {name} ...", file=sys.stderr, flush=True)
        sections[name] = fn()
    morton_rows = sections["morton"]
    sections["verdicts"] = {
        "auto_morton_never_worse_than_30": all(r["sah_auto"] <= r["sah_30"] for r in morton_rows),
        "auto_morton_worse_on": [r["scene"] for r in morton_rows if r["sah_auto"] > r["sah_30"]],
        "nonflat_never_worse": all(r["sah_nonflat"] <= r["sah_all"] for r in sections["axes"]),
        "nonflat_worse_on": [f"{r['scene']} ({r['bits']} bits)" for r in sections["axes"] if r["sah_nonflat"] > r["sah_all"]],
        "clamp_keeps_tree": all(r["same_tree"] for r in sections["radius"]),
        "skipped_collapses_are_identity": not any(r["collapse_changes_tree"] for r in sections["collapse"]),
    }
    sections["impls"] = impls
    sections["auto"] = AUTO
    return sections


def table(document: dict):
    from rich.console import Group
    from rich.table import Table

    impls = document["impls"]
    tables = []

    def timing_table(title, rows, keys):
        t = Table(title=title)
        for k in keys:
            t.add_column(k, justify="right")
        for impl in impls:
            t.add_column(f"{impl} us", justify="right")
        for row in rows:
            t.add_row(*(str(row[k]) for k in keys), *(f"{row[i] * 1e6:.0f}" for i in impls))
        return t
    tables.append(timing_table("trivial path: time per execution (auto's pick in 'auto')", document["trivial"],
                               ["primitives", "leaves", "auto"]))
    tables.append(timing_table("crossover: small N, r = 14", document["crossover"], ["primitives", "auto"]))
    t = Table(title="radius clamp: r = 10,000 against r = 49 on N = 50 (executions called directly)")
    for k in ("impl", "same tree", "r=10000 us", "r=49 us"):
        t.add_column(k, justify="right")
    for r in document["radius"]:
        t.add_row(r["impl"], str(r["same_tree"]), f"{r['radius_10000'] * 1e6:.0f}", f"{r['radius_49'] * 1e6:.0f}")
    tables.append(t)
    t = Table(title="collapse skips: the build with the collapse the plan skips, and without")
    for k in ("case", "impl", "plan collapses", "tree changes", "with collapse", "skipped", "saved"):
        t.add_column(k, justify="right")
    for r in document["collapse"]:
        t.add_row(r["case"], r["impl"], str(r["plan_collapses"]), str(r["collapse_changes_tree"]),
                  f"{r['with_collapse'] * 1e3:.3f} ms", f"{r['skipped'] * 1e3:.3f} ms",
                  f"{(r['with_collapse'] - r['skipped']) * 1e3:.3f} ms")
    tables.append(t)
    t = Table(title="Morton bits: 30 against 63 against auto (vectorized)")
    for k in ("scene", "N", "crowded", "probe ms", "auto", "SAH 30", "SAH 63", "object SAH 30/63", "s 30", "s 63"):
        t.add_column(k, justify="right")
    for r in document["morton"]:
        obj = f"{r['object_sah_30']:.0f} / {r['object_sah_63']:.0f}" if "object_sah_30" in r else ""
        t.add_row(r["scene"], f"{r['primitives']:,}", f"{r.get('crowded_fraction', 0):.1%}",
                  f"{r.get('crowding_probe_seconds', 0) * 1e3:.1f}", str(r["auto_bits"]), f"{r['sah_30']:.2f}",
                  f"{r['sah_63']:.2f}", obj, f"{r['seconds_30']:.2f}", f"{r['seconds_63']:.2f}")
    tables.append(t)
    t = Table(title="flat axes: all axes against flat axes left out (vectorized)")
    for k in ("scene", "N", "bits", "flat", "SAH all", "SAH nonflat", "codes all", "codes nonflat", "s all", "s nonflat"):
        t.add_column(k, justify="right")
    for r in document["axes"]:
        t.add_row(r["scene"], f"{r['primitives']:,}", str(r["bits"]), "".join(r["flat_axes"]), f"{r['sah_all']:.2f}",
                  f"{r['sah_nonflat']:.2f}", f"{r['distinct_codes_all']:,}", f"{r['distinct_codes_nonflat']:,}",
                  f"{r['seconds_all']:.2f}", f"{r['seconds_nonflat']:.2f}")
    tables.append(t)
    v = Table(title="verdicts")
    v.add_column("check")
    v.add_column("result")
    for k, value in document["verdicts"].items():
        v.add_row(k, str(value))
    tables.append(v)
    return Group(*tables)
