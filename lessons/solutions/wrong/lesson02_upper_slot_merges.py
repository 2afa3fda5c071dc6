"""Wrong on purpose (lesson 2): the upper slot of each mutual pair creates the node."""


def merges_at(i: int, nn: list[int]) -> bool:
    return nn[nn[i]] == i and i > nn[i]
