"""Lesson 10: the builders PLOC descends from and those that followed it, run side by side.

Walter et al. 2008's locally-ordered clustering, written here as the paper describes it (a heap of
each cluster's nearest neighbour; brute force in place of their kd-tree, fine for a few hundred
primitives), against the registered builders: exact agglomerative clustering (the same greedy
tree), the LBVH, PLOC at two radii, the full sweep, and, when the registry has them, approximate
agglomerative clustering ("aac-fast", "aac-hq", Gu et al. 2013) and H-PLOC ("hploc"). A builder
not registered in this checkout is named as absent, never an error. `ploc lesson run 10`.
"""

from __future__ import annotations

import heapq
import time

import numpy as np

from ploc.reference import Config, build, load_scene
from ploc.reference.tools import executions

SCENE = "builtin:random:n=200"  # the heap with brute-force search is O(n^2) per step: small on purpose
COMPARE_SCENE = "builtin:airplane"  # lesson 9's scene: the builders side by side where rays were traced
C_T, C_I = 3.0, 2.0


# --8<-- [start:walter]
def locally_ordered(boxes: np.ndarray) -> tuple[float, int]:
    """Walter et al. 2008: pop the globally closest pair from a heap of nearest neighbours, merge
    it, find the new cluster's nearest neighbour, push it. One merge per pop: n - 1 steps, each
    depending on the last. Returns (binary SAH cost, merge steps)."""
    lo, hi = [b[0].astype(np.float64) for b in boxes], [b[1].astype(np.float64) for b in boxes]
    area = lambda a, b: 2 * ((b - a)[0] * (b - a)[1] + (b - a)[1] * (b - a)[2] + (b - a)[2] * (b - a)[0])  # noqa: E731
    alive = set(range(len(boxes)))
    leaf_sum = sum(area(lo[i], hi[i]) for i in alive)
    interior_sum = 0.0

    def nearest(i):
        return min(((area(np.minimum(lo[i], lo[j]), np.maximum(hi[i], hi[j])), j) for j in alive if j != i),
                   default=(np.inf, -1))

    heap = [(*nearest(i), i) for i in alive]
    heapq.heapify(heap)
    steps = 0
    while len(alive) > 1:
        d, j, i = heapq.heappop(heap)
        if i not in alive:
            continue                      # merged already: a stale entry
        if j not in alive:                # its neighbour merged: find a new one, push it back
            heapq.heappush(heap, (*nearest(i), i))
            continue
        k = len(lo)                       # merge i and j into a new cluster k
        lo.append(np.minimum(lo[i], lo[j]))
        hi.append(np.maximum(hi[i], hi[j]))
        alive -= {i, j}
        interior_sum += d
        steps += 1
        if alive:
            heapq.heappush(heap, (*nearest(k), k))
        alive.add(k)
    root = len(lo) - 1
    return (C_T * interior_sum + C_I * leaf_sum) / area(lo[root], hi[root]), steps
# --8<-- [end:walter]


BUILDERS = (("exact (Walter et al. 2008's greedy, all pairs)", "exact", Config()),
            ("LBVH (Karras 2012)", "lbvh", Config()),
            ("AAC fast (Gu et al. 2013)", "aac-fast", Config()),
            ("AAC HQ (Gu et al. 2013)", "aac-hq", Config()),
            ("PLOC r = 1", "vectorized", Config(radius=1)),
            ("PLOC r = 14 (PLOC++'s default too)", "vectorized", Config(radius=14)),
            ("H-PLOC (Benthin et al. 2024)", "hploc", Config()),
            ("full sweep SAH (top down)", "sweep", Config()))


# --8<-- [start:compare]
def compare(spec: str = COMPARE_SCENE) -> list[dict]:
    """Every builder this checkout registers, on one scene: SAH, iterations and time."""
    scene = load_scene(spec)
    rows = []
    for label, impl, config in BUILDERS:
        if impl not in executions.REGISTRY:
            rows.append({"builder": label, "absent": f"not registered here (`{impl}`)"})
            continue
        start = time.perf_counter()
        result = build(scene, config, impl=impl)
        rows.append({"builder": label, "sah": result.sah_cost(), "seconds": time.perf_counter() - start,
                     "iterations": result.iterations if impl in ("vectorized", "hploc") else None})
    return rows
# --8<-- [end:compare]


def main() -> None:
    scene = load_scene(SCENE)
    heap, steps = locally_ordered(scene.boxes)
    exact = build(scene, Config(), impl="exact").sah_cost()
    print(f"{SCENE}: the heap of Walter et al. (code above) in {steps} steps, SAH {heap:.4f}; the exact "
          f"greedy builder, SAH {exact:.4f} (the same greedy tree)")
    rows = compare()
    print(f"{COMPARE_SCENE}: binary trees, SAH with c_T = 3, c_I = 2")
    print(f"  {'builder':58s} {'SAH':>7s} {'steps':>6s} {'time':>9s}")
    for r in rows:
        if "absent" in r:
            print(f"  {r['builder']:58s} {r['absent']}")
            continue
        steps = "-" if r.get("iterations") in (None, 0) else str(r["iterations"])
        print(f"  {r['builder']:58s} {r['sah']:7.2f} {steps:>6s} {r['seconds'] * 1e3:7.1f}ms")


if __name__ == "__main__":
    main()
