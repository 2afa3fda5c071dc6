"""What an execution returns, and the binary tree every PLOC execution builds first."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ploc.reference.spec.bvh import Bvh


@dataclass
class BuildOutput:
    """One execution's result: the final BVH, the binary tree before collapsing, and counts."""

    bvh: Bvh
    binary: Bvh
    iterations: int
    frame_exponent: int
    extra: dict = field(default_factory=dict)  # execution-specific numbers (e.g. per-stage times)


def binary_bvh(lo: np.ndarray, hi: np.ndarray, left: np.ndarray, right: np.ndarray, order: np.ndarray) -> Bvh:
    """The binary PLOC tree in canonical form: the leaf at N-1+i holds the i-th sorted primitive."""
    n = len(order)
    # first: -1 at the N-1 interior nodes, i at leaf N-1+i, as one ramp clipped at -1 (no
    # second array to fill and copy: at 10M primitives this is fresh memory a cold build pays for)
    first = np.arange(-(n - 1), n, dtype=np.int32)
    np.maximum(first, -1, out=first)
    count = np.zeros(2 * n - 1, np.int32)
    count[n - 1:] = 1
    return Bvh(lo=lo, hi=hi, left=left, right=right, first=first, count=count, prims=order)
