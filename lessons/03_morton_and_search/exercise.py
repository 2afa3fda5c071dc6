"""Exercise of lesson 3: the nearest-neighbour search in the window of radius r.

Write `nearest_neighbour(i, boxes, radius, ties)`: among the clusters j of the window
i - radius .. i + radius (j != i, and only slots that exist: 0 .. len(boxes) - 1), return the j
with the smallest distance d(i, j) = SA(box_i ∪ box_j), and that distance. At equal distances the
tie rule decides: the smaller `tie_key(i, j, ties)` wins.

`boxes[j]` is cluster j's box in the normalised frame, a tuple of six float32 numbers
(lx, ly, lz, hx, hy, hz). Use the reference's helpers, so your distances are bit-identical:

    distance(a, b)        SA of the union of boxes a and b (float32)
    tie_key(i, j, ties)   a tuple; smaller wins

Copy this file, fill in the body, then check it inside the reference pipeline:

    cp lessons/03_morton_and_search/exercise.py my_search.py
    ploc lesson check 3 my_search.py
"""

from ploc.reference.spec.sequential import distance, tie_key  # noqa: F401 (for you to use)


def nearest_neighbour(i: int, boxes: list, radius: int, ties: str):
    raise NotImplementedError("return (j, distance) of cluster i's nearest neighbour in its window")
