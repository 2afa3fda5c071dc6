"""Exercise of lesson 2: the merge rule.

Write `merges_at(i, nn)`: True when slot i creates a new node in this iteration. `nn` is the list
of every slot's nearest neighbour (a slot index). Two clusters merge when each is the other's
nearest neighbour (a mutual pair: nn[nn[i]] == i); of the two slots, the lower one creates the
node (i < nn[i]) and the upper one is emptied, so that every pair merges once. A slot whose
nearest neighbour did not choose it back creates nothing.

Copy this file, fill in the body, then check it inside the reference pipeline:

    cp lessons/lesson02_agglomerative_clustering/exercise.py my_merge.py
    ploc lesson check 2 my_merge.py
"""


def merges_at(i: int, nn: list[int]) -> bool:
    raise NotImplementedError("return whether slot i creates the node of a mutual pair")
