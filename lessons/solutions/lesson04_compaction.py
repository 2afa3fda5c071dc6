"""Worked solution of lesson 4: the compaction."""


def compaction(clusters: list[int], nn: list[int], new_node: list[int]):
    next_position = [-1] * len(clusters)
    next_clusters = []
    for i in range(len(clusters)):
        # The upper slot of a mutual pair is emptied: its cluster now lives in the lower slot's node.
        emptied = nn[nn[i]] == i and i > nn[i]
        if emptied:
            continue
        # An exclusive prefix scan over the kept slots: the count of kept slots before i.
        next_position[i] = len(next_clusters)
        next_clusters.append(new_node[i] if new_node[i] >= 0 else clusters[i])
    return next_position, next_clusters
