"""Wrong on purpose (lesson 5): `<=` instead of `<`, so a node at an exact cost tie collapses."""


def collapse_decision(area, n, cost_left, cost_right, c_t, c_i, max_leaf):
    cost_leaf = (c_i * area) * n
    cost_interior = ((c_t * area) + cost_left) + cost_right
    if max_leaf is not None:
        return cost_leaf, cost_interior, n <= max_leaf
    return cost_leaf, cost_interior, cost_leaf <= cost_interior
