"""Wrong on purpose (lesson 3): the window stops one slot short on both sides (i-r+1 .. i+r-1)."""

from ploc.lessons.helpers import distance


def nearest_neighbour(i: int, boxes: list, radius: int, ties: str, tie_key):
    best_j, best_key = -1, None
    for j in range(max(0, i - radius + 1), min(len(boxes), i + radius)):
        if j == i:
            continue
        key = (distance(boxes[i], boxes[j]), tie_key(i, j, ties))
        if best_key is None or key < best_key:
            best_j, best_key = j, key
    return best_j, best_key[0]
