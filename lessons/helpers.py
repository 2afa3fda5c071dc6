"""The geometry the exercises may use: float32 boxes, their union, and the distance between them.

These are the formulas of lesson 1 (a box's surface area) and lesson 3 (the distance of two
clusters is the surface area of their union), in float32, so a learner's values are bit-identical
to the specification's (tests/test_lessons.py holds them equal to ploc.reference.spec's). They
decide nothing: no tie rule, merge rule or cost lives here, so importing this file gives away no
exercise's answer.
"""

from __future__ import annotations

import numpy as np

F32 = np.float32
TWO = F32(2.0)

Box = tuple  # (lx, ly, lz, hx, hy, hz): six numpy float32 numbers, in the normalised frame


def union(a: Box, b: Box) -> Box:
    """The smallest box holding both (at equal coordinates b's is kept, so a signed zero is too)."""
    lo = tuple(a[k] if a[k] < b[k] else b[k] for k in range(3))
    hi = tuple(a[k] if a[k] > b[k] else b[k] for k in range(3, 6))
    return lo + hi


def surface_area(b: Box) -> np.float32:
    """SA = 2·((dx·dy + dy·dz) + dz·dx), every operation in float32 (lesson 1)."""
    dx, dy, dz = b[3] - b[0], b[4] - b[1], b[5] - b[2]
    return TWO * ((dx * dy + dy * dz) + dz * dx)


def distance(a: Box, b: Box) -> np.float32:
    """d(a, b) = SA(a ∪ b): how large the cluster made of a and b would be (lesson 3)."""
    return surface_area(union(a, b))
