"""Exercise of lesson 4: the compaction.

Write `compaction(clusters, nn, new_node)`, the last step of a PLOC iteration. After the merges:

    clusters[i]   the node id in slot i at the start of the iteration
    nn[i]         slot i's nearest neighbour (a slot index)
    new_node[i]   the node id slot i created by merging with nn[i], or -1

Return two lists:

    next_position  for every slot, its position in the next (shorter) cluster array, or -1 when the
                   slot is emptied (it is the upper slot of a mutual pair: its cluster has merged
                   into the lower slot's new node)
    next_clusters  the next cluster array: in slot order, each kept slot's new node if it created
                   one, else its cluster

Order is preserved (this is what keeps the clusters in Morton order). Copy this file, fill in the
body, then check it inside the reference pipeline:

    cp lessons/lesson04_the_ploc_loop/exercise.py my_compaction.py
    ploc lesson check 4 my_compaction.py
"""


def compaction(clusters: list[int], nn: list[int], new_node: list[int]):
    raise NotImplementedError("return (next_position, next_clusters)")
