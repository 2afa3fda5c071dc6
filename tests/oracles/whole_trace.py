"""Whole-trace comparison, array by array and bit for bit, naming the first divergence.

Written apart from ploc.reference.spec.compare (which walks the steps it knows): here every
array either trace holds is compared, so an array added to the format is covered the day it is
written, and a missing array is a divergence too. Floats are compared by their bits, so -0.0
against +0.0 is a difference. The first divergence is the earliest in pipeline order (frame,
Morton codes, sort, the node boxes, iteration by iteration, the collapse, the BVH); per-iteration
arrays are reported by iteration and slot.
"""

from __future__ import annotations

import numpy as np

ORDER = ("frame/", "morton/", "sort/", "iterations/offsets", "iterations/", "nodes/", "collapse/", "bvh/", "scene/")
META = ("config", "primitives", "iterations", "digest")


def _rank(name: str) -> int:
    return next((i for i, prefix in enumerate(ORDER) if name.startswith(prefix)), len(ORDER))


def _first_index(a: np.ndarray, b: np.ndarray) -> int | None:
    if a.dtype != b.dtype or a.shape[1:] != b.shape[1:]:
        return 0
    n = min(len(a), len(b))
    if n == 0:
        return None if len(a) == len(b) else 0
    x = np.ascontiguousarray(a[:n]).view(np.uint8).reshape(n, -1)
    y = np.ascontiguousarray(b[:n]).view(np.uint8).reshape(n, -1)
    hits = np.flatnonzero((x != y).any(axis=1))
    if hits.size:
        return int(hits[0])
    return None if len(a) == len(b) else n


def first_divergence(a, b) -> str | None:
    """None when traces a and b hold the same run bit for bit; else where they first differ."""
    for key in META:
        if a.meta.get(key) != b.meta.get(key):
            return f"meta {key}: {a.meta.get(key)!r} against {b.meta.get(key)!r}"
    names = sorted(set(a.arrays) | set(b.arrays), key=lambda n: (_rank(n), n))
    found = []
    for name in names:
        if name not in a.arrays or name not in b.arrays:
            return f"{name}: present in only one trace"
        x, y = np.asarray(a.arrays[name]), np.asarray(b.arrays[name])
        i = _first_index(x, y)
        if i is None:
            continue
        where = f"index {i}"
        if name.startswith("iterations/") and name != "iterations/offsets":
            offsets = np.asarray(a.arrays["iterations/offsets"])
            k = int(np.searchsorted(offsets, i, side="right") - 1)
            where = f"iteration {k}, slot {i - int(offsets[k])}"
            found.append(((_rank(name), k, i), name, where, x, y, i))
            continue
        found.append(((_rank(name), -1, i), name, where, x, y, i))
        if not name.startswith("iterations/"):
            break  # arrays before the iterations: the first one in pipeline order is the cause
    if not found:
        return None
    _, name, where, x, y, i = min(found, key=lambda f: f[0])
    show = lambda v, i: v[i].tolist() if i < len(v) else "<missing>"  # noqa: E731
    return f"{name}, {where}: {show(x, i)!r} ({x.dtype}, {x.shape}) against {show(y, i)!r} ({y.dtype}, {y.shape})"
