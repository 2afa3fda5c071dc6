"""What the capstone gives: the geometry of PLOC, in float32 and in the specification's order of
operations, and the log the learner's loop reports to. Everything the loop decides is the
learner's: the sort, the search with its tie rules, the merges and their node ids, the compaction.

Boxes are tuples (lx, ly, lz, hx, hy, hz) of float32 scalars in the normalised frame.
"""

from __future__ import annotations

import numpy as np

from ploc.lessons.helpers import Box, distance, union  # noqa: F401 (the capstone's geometry, re-exported)
from ploc.reference.spec import morton
from ploc.reference.spec.geometry import centroid as _centroid


def centroid(box: Box) -> tuple:
    """The box's centre (lo * 0.5 + hi * 0.5 per axis, float32)."""
    return tuple(_centroid(box[a], box[a + 3]) for a in range(3))


def morton_frame(frame_boxes: list[Box], config) -> morton.MortonFrame:
    """The Morton code layout for these boxes: bits per axis and the quantisation of the centroids'
    bounds (the specification's choice for config.morton_bits, morton_axes and morton_extended)."""
    centroids = [centroid(b) for b in frame_boxes]
    lo = np.array([min(c[a] for c in centroids) for a in range(3)], np.float32)
    hi = np.array([max(c[a] for c in centroids) for a in range(3)], np.float32)
    box_lo = np.array([min(b[a] for b in frame_boxes) for a in range(3)], np.float32)
    box_hi = np.array([max(b[a + 3] for b in frame_boxes) for a in range(3)], np.float32)
    return morton.frame_for(config, lo, hi, box_lo, box_hi)


def morton_code(frame: morton.MortonFrame, box: Box) -> int:
    """The Morton code of a box's centroid in `frame` (lesson 3: quantise, then interleave the bits)."""
    return morton.code(frame, centroid(box), box)


class Log:
    """What the loop reports, in order: `morton` once, then per iteration `merge` for each new node
    and `iteration` with the iteration's arrays. The checker turns it into a trace."""

    def __init__(self) -> None:
        self.frame = None
        self.codes: list[int] = []
        self.order: list[int] = []
        self.children: dict[int, tuple[int, int]] = {}
        self.rows: list[tuple] = []

    def morton(self, frame, codes, order) -> None:
        """The frame morton_frame gave, every primitive's code, and the sorted primitive indices."""
        self.frame, self.codes, self.order = frame, [int(c) for c in codes], [int(p) for p in order]

    def merge(self, node: int, left: int, right: int) -> None:
        """Interior node `node` was made with children `left` and `right` (node ids)."""
        self.children[int(node)] = (int(left), int(right))

    def iteration(self, clusters, nn, distance, new_node, next_position) -> None:
        """One iteration: the cluster array it started from (node ids), nn(i), d(i, nn(i)), the new
        node made at slot i (-1 if none) and slot i's position in the next array (-1 if emptied)."""
        self.rows.append(tuple(list(a) for a in (clusters, nn, distance, new_node, next_position)))
