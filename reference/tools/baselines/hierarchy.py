"""The LBVH hierarchy the later builders start from, and two passes over any binary tree.

HLBVH, ATRBVH, AAC and H-PLOC all begin where LBVH does: the primitives sorted by PLOC's own
Morton codes with the (code, index) key, and the binary radix tree of Karras' Algorithm 4 over
the sorted keys (lbvh.radix_tree). `radix_hierarchy` returns that tree with the sorted
position range [first, last] of every node, which is what the builders read: HLBVH cuts it at
cluster boundaries, AAC stops its top-down partition at small ranges, H-PLOC walks it bottom-up.

Node ids are Karras': interior node i is id i (root 0), the leaf of sorted position k is id
n-1+k. `levels` and `heights` work on any (left, right) arrays with -1 for leaves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ploc.reference.spec.geometry import frame_exponent, frame_scale
from ploc.reference.spec.vectorized import morton_codes
from ploc.reference.tools.baselines.lbvh import radix_tree


@dataclass
class RadixHierarchy:
    order: np.ndarray     # (n,) primitive at each sorted position
    codes: np.ndarray     # (n,) uint64 Morton codes in sorted order
    left: np.ndarray      # (2n-1,) child ids, -1 for a leaf
    right: np.ndarray
    first: np.ndarray     # (2n-1,) first and last sorted position under each node
    last: np.ndarray
    frame_lo: np.ndarray  # (n, 3) primitive boxes in the normalised frame (input order)
    frame_hi: np.ndarray

    @property
    def n(self) -> int:
        return len(self.order)

    @property
    def size(self) -> np.ndarray:
        return self.last - self.first + 1


def radix_hierarchy(boxes: np.ndarray, config) -> RadixHierarchy:
    """The sorted primitives and Karras' radix tree over them (n >= 2)."""
    n = len(boxes)
    s = frame_scale(frame_exponent(boxes))
    frame_lo, frame_hi = boxes[:, 0] * s, boxes[:, 1] * s
    _, codes = morton_codes(frame_lo, frame_hi, config)
    order = np.lexsort((np.arange(n), codes))
    sorted_codes = codes[order]
    left_int, right_int = radix_tree(sorted_codes)
    m = 2 * n - 1
    left, right = np.full(m, -1, np.int64), np.full(m, -1, np.int64)
    left[: n - 1], right[: n - 1] = left_int, right_int
    first, last = np.empty(m, np.int64), np.empty(m, np.int64)
    first[n - 1:] = last[n - 1:] = np.arange(n)
    for level in reversed(levels(left, right, 0)):  # children's ranges are known before their parent's
        inner = level[left[level] >= 0]
        first[inner], last[inner] = first[left[inner]], last[right[inner]]
    return RadixHierarchy(order, sorted_codes, left, right, first, last, frame_lo, frame_hi)


def levels(left: np.ndarray, right: np.ndarray, root: int) -> list[np.ndarray]:
    """Breadth-first levels from `root` (left child before right within a level)."""
    out, frontier = [], np.array([root], np.int64)
    while frontier.size:
        out.append(frontier)
        inner = frontier[left[frontier] >= 0]
        frontier = np.stack([left[inner], right[inner]], axis=1).reshape(-1)
    return out


def heights(left: np.ndarray, right: np.ndarray, root: int) -> np.ndarray:
    """Height of every node reachable from `root` (leaves 0); -1 for unreachable ids."""
    h = np.full(len(left), -1, np.int64)
    for level in reversed(levels(left, right, root)):
        inner = left[level] >= 0
        h[level[~inner]] = 0
        v = level[inner]
        h[v] = 1 + np.maximum(h[left[v]], h[right[v]])
    return h


def height_order(h: np.ndarray, nodes: np.ndarray) -> list[np.ndarray]:
    """`nodes` grouped by height, lowest first, ascending ids within a group: a bottom-up
    schedule in which every node comes after all nodes below it."""
    nodes = nodes[np.lexsort((nodes, h[nodes]))]
    if not nodes.size:
        return []
    cuts = np.flatnonzero(np.diff(h[nodes])) + 1
    return np.split(nodes, cuts)
