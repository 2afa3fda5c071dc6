"""Worked solution of lesson 3: the nearest-neighbour search in the window of radius r."""

from ploc.lessons.helpers import distance


def nearest_neighbour(i: int, boxes: list, radius: int, ties: str, tie_key):
    best_j, best_key = -1, None
    # The window is clamped to the array: at the ends there are fewer than 2r candidates.
    for j in range(max(0, i - radius), min(len(boxes), i + radius + 1)):
        if j == i:
            continue
        # Compare (distance, tie key) as one tuple: the distance decides, the tie rule breaks ties.
        key = (distance(boxes[i], boxes[j]), tie_key(i, j, ties))
        if best_key is None or key < best_key:
            best_j, best_key = j, key
    return best_j, best_key[0]
