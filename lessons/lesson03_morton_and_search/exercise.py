"""Exercise of lesson 3: the nearest-neighbour search in the window of radius r.

Write `nearest_neighbour(i, boxes, radius, ties, tie_key)`: among the clusters j of the window
i - radius .. i + radius (j != i, and only slots that exist: 0 .. len(boxes) - 1), return the j
with the smallest distance d(i, j) = SA(box_i ∪ box_j), and that distance. At equal distances the
tie rule decides: the smaller `tie_key(i, j, ties)` wins (the checker passes the rule in; you will
write it yourself in lesson 7).

`boxes[j]` is cluster j's box in the normalised frame, a tuple of six float32 numbers
(lx, ly, lz, hx, hy, hz). The distance is a float32 number and decides in float32: use the
helper, so your distances are bit-identical to the specification's:

    distance(a, b)        SA of the union of boxes a and b, every operation in float32

Copy this file, fill in the body, then check it inside the reference pipeline:

    cp lessons/lesson03_morton_and_search/exercise.py my_search.py
    ploc lesson check 3 my_search.py
"""

from ploc.lessons.helpers import distance  # noqa: F401 (for you to use)


def nearest_neighbour(i: int, boxes: list, radius: int, ties: str, tie_key):
    raise NotImplementedError("return (j, distance) of cluster i's nearest neighbour in its window")
