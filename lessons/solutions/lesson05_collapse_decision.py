"""Worked solution of lesson 5: the collapse decision."""


def collapse_decision(area, n, cost_left, cost_right, c_t, c_i, max_leaf):
    # float32 throughout (every argument is a numpy float32), in the reference's evaluation order:
    # a different grouping rounds differently and the costs would differ in the last bit.
    cost_leaf = (c_i * area) * n
    cost_interior = ((c_t * area) + cost_left) + cost_right
    if max_leaf is not None:  # fixed mode: every subtree of at most max_leaf primitives
        return cost_leaf, cost_interior, n <= max_leaf
    return cost_leaf, cost_interior, cost_leaf < cost_interior
