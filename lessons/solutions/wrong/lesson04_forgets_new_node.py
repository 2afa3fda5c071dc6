"""Wrong on purpose (lesson 4): a merging slot keeps its old cluster instead of the new node."""


def compaction(clusters: list[int], nn: list[int], new_node: list[int]):
    next_position, next_clusters = [-1] * len(clusters), []
    for i in range(len(clusters)):
        if nn[nn[i]] == i and i > nn[i]:
            continue
        next_position[i] = len(next_clusters)
        next_clusters.append(clusters[i])
    return next_position, next_clusters
