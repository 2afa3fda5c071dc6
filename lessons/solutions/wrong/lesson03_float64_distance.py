"""Wrong on purpose (lesson 3): the distances computed in float64 (Python floats), then rounded to float32."""

import numpy as np


def nearest_neighbour(i: int, boxes: list, radius: int, ties: str, tie_key):
    def area(a, b):
        lo = [min(float(a[k]), float(b[k])) for k in range(3)]
        hi = [max(float(a[k]), float(b[k])) for k in range(3, 6)]
        dx, dy, dz = (hi[k] - lo[k] for k in range(3))
        return 2.0 * ((dx * dy + dy * dz) + dz * dx)

    best_j, best_key = -1, None
    for j in range(max(0, i - radius), min(len(boxes), i + radius + 1)):
        if j == i:
            continue
        key = (area(boxes[i], boxes[j]), tie_key(i, j, ties))
        if best_key is None or key < best_key:
            best_j, best_key = j, key
    return best_j, np.float32(best_key[0])
