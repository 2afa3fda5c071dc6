"""Lesson 7: numerical robustness and the tie rules.

Shows a surface area overflowing float32 and a tiny one underflowing, and how the normalised
frame (one power-of-two scale per scene) avoids both without changing a single decision: the same
scene scaled by 2^100 or 2^-100 builds the same tree. Then measures the two tie rules on copies of
one triangle, where every distance is equal. Run it with `ploc lesson run 7`.
"""

from __future__ import annotations

import functools

import numpy as np

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.spec.validate import validate
from ploc.reference.spec.geometry import F32, frame_exponent, surface_area


# --8<-- [start:overflow]
def raw_areas() -> dict[str, float]:
    """SA in float32 of a huge box and of a tiny one, in input coordinates and in the frame."""
    out = {}
    for name, extent in (("huge, extent 3e38", 3e38), ("tiny, extent 1e-30", 1e-30)):
        lo, hi = np.zeros(3, np.float32), np.full(3, extent, np.float32)
        with np.errstate(over="ignore", under="ignore"):
            raw = surface_area(lo, hi)
        e = frame_exponent(np.stack([lo, hi])[None])
        s = F32(np.ldexp(1.0, -e))
        out[name] = (float(raw), e, float(surface_area(lo * s, hi * s)))
    return out
# --8<-- [end:overflow]


# --8<-- [start:scaled]
def same_tree_when_scaled(spec: str, exponents=(-100, -20, 20, 100)) -> list[tuple[int, bool, bool]]:
    """Scale a scene by 2^e: every decision is the same, so the tree's topology is identical."""
    base_scene = load_scene(spec)
    base = build(base_scene, Config(leaves="adaptive"), impl="vectorized").bvh
    rows = []
    for e in exponents:
        primitives = base_scene.primitives * F32(np.ldexp(1.0, e))   # exact: a power of two
        bvh = build(primitives, Config(leaves="adaptive"), impl="vectorized").bvh
        topology = all(np.array_equal(getattr(bvh, a), getattr(base, a))
                       for a in ("left", "right", "first", "count", "prims"))
        boxes_scaled = np.array_equal(bvh.lo, base.lo * F32(np.ldexp(1.0, e)))
        rows.append((e, topology, boxes_scaled))
    return rows
# --8<-- [end:scaled]


def extreme_scene() -> bool:
    """Triangles spread over ±1.5e38, where the root's SA overflows float32: still a valid tree."""
    primitives = load_scene("builtin:random:n=500").primitives * F32(3e38) - F32(1.5e38)
    result = build(primitives, Config(leaves="adaptive"), impl="vectorized")
    boxes = np.stack([primitives.min(axis=1), primitives.max(axis=1)], axis=1)
    return validate(result.bvh, boxes).valid and np.isfinite(result.sah_cost())


# --8<-- [start:ties]
@functools.cache  # the docs build plots the same numbers this lesson prints
def iterations_per_rule(sizes=(8, 64, 512, 4096)) -> list[tuple[int, int, int]]:
    """Copies of one triangle: every distance is equal, so only the tie rule decides."""
    rows = []
    for n in sizes:
        scene = load_scene(f"builtin:copies:n={n}")
        paper = build(scene, Config(ties="paper", radius=4), impl="vectorized").iterations
        robust = build(scene, Config(ties="robust", radius=4), impl="vectorized").iterations
        rows.append((n, paper, robust))
    return rows


def first_iteration(n: int, ties: str) -> np.ndarray:
    trace = build(load_scene(f"builtin:copies:n={n}"), Config(ties=ties, radius=4), impl="vectorized",
                  record=True).trace
    return trace.iteration(0)["nn"]
# --8<-- [end:ties]


def main() -> None:
    for name, (raw, e, framed) in raw_areas().items():
        print(f"{name}: SA in float32 = {raw:g}; in the frame (scale 2^{-e}) = {framed:g}")
    for e, topology, boxes in same_tree_when_scaled("builtin:city"):
        print(f"builtin:city scaled by 2^{e}: same topology {topology}, boxes exactly scaled {boxes}")
    print(f"builtin:random:n=500 stretched to ±1.5e38: valid tree with a finite SAH cost: {extreme_scene()}")
    print("copies of one triangle, r = 4: iterations per tie rule")
    print(f"  {'n':>6s} {'paper':>7s} {'robust':>7s} {'log2 n':>7s}")
    for n, paper, robust in iterations_per_rule():
        print(f"  {n:6d} {paper:7d} {robust:7d} {np.log2(n):7.0f}")
    for ties in ("paper", "robust"):
        print(f"  iteration 0 of 8 copies, {ties:6s}: nn = {first_iteration(8, ties).tolist()}")
    stepper = {ties: build(load_scene("builtin:copies:n=12"), Config(ties=ties, radius=2), impl="vectorized").iterations
               for ties in ("paper", "robust")}
    print(f"  the steppers' 12 copies, r = 2: paper {stepper['paper']} iterations, robust {stepper['robust']}")


if __name__ == "__main__":
    main()
