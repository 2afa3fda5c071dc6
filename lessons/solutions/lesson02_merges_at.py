"""Worked solution of lesson 2: the merge rule."""


def merges_at(i: int, nn: list[int]) -> bool:
    # A mutual pair: i's nearest neighbour has i as its own nearest neighbour. Both slots of the
    # pair see this; only the lower one creates the node, so each pair merges exactly once.
    j = nn[i]
    return nn[j] == i and i < j
