"""Lesson 3: Morton codes and the windowed nearest-neighbour search.

Computes one Morton code by hand with the reference's own functions, shows that sorting by code
keeps nearby primitives nearby, then MEASURES how the search radius r trades quality (SAH cost)
for time on real meshes, by running the vectorized reference once per radius. Run it with
`ploc lesson run 3`.
"""

from __future__ import annotations

import functools

import numpy as np

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.spec import morton
from ploc.reference.spec.geometry import centroid, frame_exponent, frame_scale

RADII = (1, 2, 4, 8, 14, 25, 50, 100)
SCENES = ("builtin:airplane", "builtin:room")


# --8<-- [start:one_code]
def one_code(scene_spec: str, primitive: int) -> None:
    """Quantise one centroid in the centroid bounds and interleave its bits, as the reference does."""
    boxes = load_scene(scene_spec).boxes
    s = frame_scale(frame_exponent(boxes))
    c = centroid(boxes[:, 0] * s, boxes[:, 1] * s)          # every centroid, normalised frame
    frame = morton.make_frame(c.min(axis=0), c.max(axis=0), 30)
    k = morton.bits_per_axis(30)                            # 10 bits per axis
    q = [morton.quantise(c[primitive, a], frame.lo[a], frame.scale[a], k) for a in range(3)]
    code = morton.interleave(*q, k)
    print(f"  primitive {primitive}: cells x={q[0]:010b} y={q[1]:010b} z={q[2]:010b} (scale z = {frame.scale[2]:g})")
    print(f"  interleaved x-first: {code:030b} = {code}")
    assert code == int(morton.codes_array(c, frame, 30)[primitive])  # the vectorized form agrees
# --8<-- [end:one_code]


def locality(scene_spec: str) -> tuple[float, float]:
    """Median distance between consecutive centroids, as a fraction of the scene's diagonal:
    in a shuffled order, and in Morton order (the sort does not care how the input came)."""
    scene = load_scene(scene_spec)
    order = build(scene, Config(), impl="vectorized", record=True).trace.arrays["sort/order"]
    c = (scene.boxes[:, 0] + scene.boxes[:, 1]) * 0.5
    diagonal = float(np.linalg.norm(c.max(axis=0) - c.min(axis=0)))
    step = lambda x: float(np.median(np.linalg.norm(np.diff(x, axis=0), axis=1))) / diagonal  # noqa: E731
    return step(c[np.random.default_rng(0).permutation(len(c))]), step(c[order])


# --8<-- [start:measure]
def distance_evaluations(cluster_counts, radius: int) -> int:
    """Pairs (i, i+o), 1 <= o <= r, each evaluated once per iteration (the vectorized twin's work)."""
    total = 0
    for c in cluster_counts:
        reach = min(radius, c - 1)
        total += reach * c - reach * (reach + 1) // 2
    return total


@functools.cache  # the docs build plots the same rows this lesson prints
def measure(scene_spec: str, radii=RADII, repeats: int = 3) -> list[dict]:
    """Build once per radius: SAH cost, iterations, work, and the best build time of `repeats`."""
    scene = load_scene(scene_spec)
    rows = []
    for r in radii:
        traced = build(scene, Config(radius=r), impl="vectorized", record=True)
        seconds = min(build(scene, Config(radius=r), impl="vectorized").build_seconds for _ in range(repeats))
        adaptive = build(scene, Config(radius=r, leaves="adaptive"), impl="vectorized")
        rows.append(dict(radius=r, iterations=traced.iterations, sah=traced.sah_cost(),
                         sah_adaptive=adaptive.sah_cost(), seconds=seconds,
                         evaluations=distance_evaluations(traced.trace.cluster_counts(), r)))
    return rows
# --8<-- [end:measure]


def print_table(scene_spec: str, rows: list[dict]) -> None:
    base = next(row for row in rows if row["radius"] == 14)
    print(f"{scene_spec}, {len(load_scene(scene_spec))} triangles (vectorized reference, best of 3 runs)")
    print(f"  {'r':>4s} {'iterations':>10s} {'SAH binary':>11s} {'SAH adaptive':>13s} "
          f"{'distance evals':>15s} {'time':>9s} {'time / r=14':>12s}")
    for row in rows:
        print(f"  {row['radius']:4d} {row['iterations']:10d} {row['sah']:11.2f} {row['sah_adaptive']:13.2f} "
              f"{row['evaluations']:15,d} {row['seconds'] * 1e3:7.1f}ms {row['seconds'] / base['seconds']:12.2f}")


def main() -> None:
    print("One Morton code, builtin:teaching (a flat scene: z has zero extent, so its scale is 0):")
    one_code("builtin:teaching", 7)
    shuffled, sorted_ = locality("builtin:airplane")
    print(f"builtin:airplane: consecutive centroids lie {shuffled:.2%} of the scene's diagonal apart (median) "
          f"in a shuffled order, {sorted_:.2%} in Morton order")
    for spec in SCENES:
        print_table(spec, measure(spec))


if __name__ == "__main__":
    main()
