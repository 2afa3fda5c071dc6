"""Lesson 2: agglomerative clustering (Walter et al. 2008) and why mutual pairs may merge at once.

Runs the exact greedy algorithm (merge the globally closest pair of clusters, repeat) with the
distance d(A, B) = SA(A ∪ B), and PLOC with a window as wide as the array (r = n - 1), and shows
they build the same hierarchy: the same clusters, merged in a different order, in far fewer
rounds. Then it shows the property behind it, and a distance that lacks it. Run it with
`ploc lesson run 2`.
"""

from __future__ import annotations

import numpy as np

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.spec.geometry import frame_exponent, frame_scale, surface_area


# --8<-- [start:greedy]
def greedy_clustering(boxes: np.ndarray) -> list[frozenset]:
    """Exact agglomerative clustering: n - 1 times, merge the two clusters whose union box has the
    smallest surface area. Returns the clusters made, as sets of primitive indices, in order."""
    s = frame_scale(frame_exponent(boxes))             # the same normalised frame as PLOC
    lo, hi = list(boxes[:, 0] * s), list(boxes[:, 1] * s)
    members = [frozenset([p]) for p in range(len(boxes))]
    made = []
    while len(members) > 1:
        L, H = np.array(lo), np.array(hi)
        d = surface_area(np.minimum(L[:, None], L[None]), np.maximum(H[:, None], H[None]))
        np.fill_diagonal(d, np.inf)
        a, b = sorted(np.unravel_index(np.argmin(d), d.shape))
        lo[a], hi[a] = np.minimum(lo[a], lo[b]), np.maximum(hi[a], hi[b])
        members[a] = members[a] | members[b]
        made.append(members[a])
        del lo[b], hi[b], members[b]
    return made
# --8<-- [end:greedy]


def ploc_clusters(trace) -> tuple[list[frozenset], list[int]]:
    """Every interior node of a PLOC trace as its set of primitives, and the merges per iteration."""
    n = trace.primitives
    left, right = trace.arrays["nodes/left"], trace.arrays["nodes/right"]
    order = trace.arrays["sort/order"]
    below = {n - 1 + i: frozenset([int(p)]) for i, p in enumerate(order)}
    for v in range(n - 2, -1, -1):                    # children have larger ids: bottom-up
        below[v] = below[int(left[v])] | below[int(right[v])]
    merges = [int(np.count_nonzero(trace.iteration(k)["new_node"] >= 0)) for k in range(trace.iterations)]
    return [below[v] for v in range(n - 1)], merges


# --8<-- [start:monotone]
def union_never_shrinks(rng, trials: int = 10000) -> bool:
    """d(A ∪ B, C) >= d(A, C) for SA of the union: a merge never brings another cluster closer."""
    lo = rng.random((trials, 3, 3), dtype=np.float32)
    hi = lo + rng.random((trials, 3, 3), dtype=np.float32)
    a, b, c = (slice(None), 0), (slice(None), 1), (slice(None), 2)
    ab_lo, ab_hi = np.minimum(lo[a], lo[b]), np.maximum(hi[a], hi[b])
    d_ab_c = surface_area(np.minimum(ab_lo, lo[c]), np.maximum(ab_hi, hi[c]))
    d_a_c = surface_area(np.minimum(lo[a], lo[c]), np.maximum(hi[a], hi[c]))
    return bool(np.all(d_ab_c >= d_a_c))


def centroid_distance_can_shrink() -> tuple[float, float]:
    """With the distance between centroids, a merge CAN bring a third cluster closer."""
    a, b, c = np.array([0.0, 0.0]), np.array([2.0, 0.0]), np.array([1.0, 1.8])
    before = min(np.linalg.norm(a - c), np.linalg.norm(b - c))   # 2.06 > d(a, b) = 2: a, b mutual
    after = np.linalg.norm((a + b) / 2 - c)                       # 1.8: closer than either was
    return float(before), float(after)
# --8<-- [end:monotone]


def main() -> None:
    for spec in ("builtin:teaching", "builtin:random:n=200"):
        scene = load_scene(spec)
        n = len(scene)
        greedy = greedy_clustering(primitive_boxes(scene.primitives))
        trace = build(scene, Config(radius=n - 1), impl="vectorized", record=True).trace
        ploc, merges = ploc_clusters(trace)
        same = set(greedy) == set(ploc)
        print(f"{spec}: {n} primitives")
        print(f"  greedy agglomerative clustering: {len(greedy)} merges, one at a time")
        print(f"  PLOC with r = n - 1:             {sum(merges)} merges in {trace.iterations} iterations, "
              f"per iteration {merges}")
        print(f"  the same {len(greedy)} clusters: {same}")
        assert same
    print(f"SA of the union never shrinks when a cluster grows (10,000 random triples): "
          f"{union_never_shrinks(np.random.default_rng(2))}")
    before, after = centroid_distance_can_shrink()
    print(f"centroid distance: C is {before:.2f} from the nearer of A and B, but {after:.2f} from A ∪ B")


if __name__ == "__main__":
    main()
