"""Small scenes made for what the oracles must see: ties, flat axes and the frame's corner cases.

Each function returns (N, 2, 3) float32 boxes and says in its docstring which rule it exercises.
They are deterministic and tiny (at most a few dozen boxes), so every execution, the slow
sequential loops included, builds each in milliseconds.
"""

from __future__ import annotations

import numpy as np

F = np.float32
TINY = F(1e-45)           # the smallest positive subnormal float32, 2^-149
HUGE = F(3.4e38)          # near the largest finite float32 (3.4028235e38)


def random_boxes(seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    c = rng.random((n, 3), dtype=np.float32)
    e = rng.random((n, 3), dtype=np.float32) * F(0.1)
    return np.stack([c - e, c + e], axis=1)


def lattice_boxes(seed: int, n: int) -> np.ndarray:
    """Equal boxes on a small integer lattice: many exactly equal distances, so the tie rule decides."""
    rng = np.random.default_rng(seed)
    c = rng.integers(0, 4, (n, 3)).astype(np.float32)
    return np.stack([c - F(0.25), c + F(0.25)], axis=1)


def flat_boxes(seed: int, n: int) -> np.ndarray:
    """Boxes on the plane z = 0.5: a flat axis (quantisation scale 0, no division by zero)."""
    b = random_boxes(seed, n)
    b[:, :, 2] = F(0.5)
    return b


def frame_corner_boxes() -> np.ndarray:
    """The normalised frame's corner cases (docs/design.md §7) in one scene of 24 boxes.

    x spans +-3.4e38, so E = 126 (clamped: 3.4e38 = 0.999 * 2^128) and s = 2^-126. Then
    - y: one box at y in [-1e-30, -1e-35] scales to [-0.0, -0.0] (|y| * 2^-126 underflows and
      keeps its sign), so its centroid -0.0*0.5 + -0.0*0.5 = -0.0 is the smallest y centroid
      (every other y is > 0): the frame's lower bound must be written as +0.0;
    - z: subnormals (2^-149 .. 2^-140) and their negatives, which all flush to +-0.0 in the frame;
    - the box [1, 2]^3 lands on [2^-126, 2^-125] in the frame, so its centroid's halves
      (1 * 2^-126 * 0.5 = 2^-127) are subnormal;
    - many boxes then have equal frame distances: the tie rule decides.
    """
    rows = []
    for i in range(20):
        x0 = F(-HUGE) if i % 4 == 0 else F((i - 10) * 1e37)
        x1 = F(HUGE) if i % 5 == 0 else F(x0 + F(abs(x0)) * F(0.5) + F(1e36))
        y0 = F(1e30 * (i + 1))
        z0 = TINY * F(1 << (i % 10)) * F(-1 if i % 3 else 1)
        rows.append([[x0, y0, z0], [max(x0, x1), F(y0 * F(2)), F(abs(z0))]])
    rows.append([[F(-1e37), F(-1e-30), -TINY], [F(1e37), F(-1e-35), TINY]])  # y centroid -0.0 in the frame
    rows.append([[F(0.0), F(1e-38), F(0.0)], [F(0.0), F(1e-38), F(0.0)]])    # a point
    rows.append([[F(-HUGE), F(0.0), F(0.0)], [F(HUGE), HUGE, F(0.0)]])       # the whole float range
    rows.append([[F(1.0), F(1.0), F(1.0)], [F(2.0), F(2.0), F(2.0)]])        # subnormal halves in the frame
    return np.array(rows, dtype=np.float32)


def subnormal_boxes() -> np.ndarray:
    """A scene made of subnormals only: max |x| = 2^-140, so E = -126 (clamped) and s = 2^126.

    Scaling by 2^126 makes every value normal and exact (k * 2^-149 * 2^126 = k * 2^-23), so the
    frame loses nothing; signed zeros at the bounds exercise the -0.0 rule from the other side.
    """
    rng = np.random.default_rng(7)
    k = rng.integers(-(2**9), 2**9, (18, 2, 3))
    lo, hi = np.minimum(k[:, 0], k[:, 1]), np.maximum(k[:, 0], k[:, 1])
    b = (np.stack([lo, hi], axis=1) * 2.0**-149).astype(np.float32)
    b[0] = [[F(-0.0), F(-0.0), F(-0.0)], [F(-0.0), F(-0.0), F(-0.0)]]
    return b
