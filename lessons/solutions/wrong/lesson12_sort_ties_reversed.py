"""A deliberately wrong capstone (primitives with equal codes sorted by descending index)."""

from __future__ import annotations

from ploc.lessons.lesson12_capstone.given import distance, morton_code, morton_frame, union


def tie_code(i: int, j: int, ties: str) -> int:
    """Smaller wins at equal distance: the paper's rule takes the lowest slot, the robust one the
    nearest offset, and at equal offsets the side slot i prefers (even slots i + 1, odd ones i - 1)."""
    if ties == "paper":
        return j
    preferred = (j > i) == (i % 2 == 0)
    return 2 * abs(j - i) + (0 if preferred else 1)


def nearest(i: int, boxes: list, radius: int, ties: str) -> tuple[int, object]:
    best = None
    for j in range(max(0, i - radius), min(len(boxes), i + radius + 1)):
        if j != i:
            key = (distance(boxes[i], boxes[j]), tie_code(i, j, ties), j)
            best = key if best is None or key[:2] < best[:2] else best
    return best[2], best[0]


def ploc_loop(frame_boxes, config, log) -> None:
    n = len(frame_boxes)
    frame = morton_frame(frame_boxes, config)
    codes = [morton_code(frame, b) for b in frame_boxes]
    order = sorted(range(n), key=lambda p: (codes[p], -p))
    log.morton(frame, codes, order)

    box = {n - 1 + p: frame_boxes[prim] for p, prim in enumerate(order)}
    clusters = [n - 1 + p for p in range(n)]
    next_free = n - 1  # interior ids still unassigned: 0 .. next_free - 1
    k = 0
    while len(clusters) > 1:
        boxes = [box[c] for c in clusters]
        found = [nearest(i, boxes, config.radius_at(k), config.ties) for i in range(len(clusters))]
        nn, dist = [j for j, _ in found], [d for _, d in found]
        merging = [nn[nn[i]] == i and i < nn[i] for i in range(len(clusters))]
        first = next_free - sum(merging)  # this iteration's ids, in slot order
        new_node = [-1] * len(clusters)
        made = 0  # the exclusive prefix scan of the merge flags
        for i in range(len(clusters)):
            if merging[i]:
                node = first + made
                made += 1
                a, b = clusters[i], clusters[nn[i]]
                box[node] = union(box[a], box[b])
                log.merge(node, a, b)
                new_node[i] = node
        next_free = first
        kept = [not (nn[nn[i]] == i and i > nn[i]) for i in range(len(clusters))]
        next_position, following = [], []
        for i in range(len(clusters)):
            next_position.append(len(following) if kept[i] else -1)
            if kept[i]:
                following.append(new_node[i] if merging[i] else clusters[i])
        log.iteration(clusters, nn, dist, new_node, next_position)
        clusters = following
        k += 1
