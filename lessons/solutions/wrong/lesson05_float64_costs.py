"""Wrong on purpose (lesson 5): the right formulas in the right order, but in float64, rounded to float32 at the end."""

import numpy as np


def collapse_decision(area, n, cost_left, cost_right, c_t, c_i, max_leaf):
    leaf = (float(c_i) * float(area)) * float(n)
    interior = ((float(c_t) * float(area)) + float(cost_left)) + float(cost_right)
    if max_leaf is not None:
        return np.float32(leaf), np.float32(interior), n <= max_leaf
    return np.float32(leaf), np.float32(interior), leaf < interior
