"""Exercise of lesson 5: the collapse decision.

Write `collapse_decision(area, n, cost_left, cost_right, c_t, c_i, max_leaf)` for one interior
node of the binary tree, visited bottom-up:

    area                  SA of the node's box (normalised frame), float32
    n                     primitives below it, as a float32
    cost_left, cost_right C of its two children (already decided), float32
    c_t, c_i              the SAH constants as float32 (3 and 2 by default)
    max_leaf              None in adaptive mode, else the fixed maximum leaf size (an int)

Return (cost_leaf, cost_interior, collapsible):

    cost_leaf      the cost of making this subtree one leaf: c_I · SA · n
    cost_interior  the cost of keeping the node: c_T · SA + C(left) + C(right)
    collapsible    adaptive mode: whether the leaf is strictly cheaper (cost_leaf < cost_interior;
                   at an exact tie the node is kept); fixed mode: whether n <= max_leaf, whatever
                   the costs (return them anyway)

Every argument is a numpy float32, and the trace compares costs bit for bit: evaluate the sums
and products left to right, in the order written above.

    cp lessons/lesson05_subtree_collapsing/exercise.py my_collapse.py
    ploc lesson check 5 my_collapse.py
"""


def collapse_decision(area, n, cost_left, cost_right, c_t, c_i, max_leaf):
    raise NotImplementedError("return (cost_leaf, cost_interior, collapsible)")
