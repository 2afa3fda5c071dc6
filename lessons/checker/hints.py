"""A divergence in words: the first difference as a sentence, and the facts around it that help.

The facts every step shares live here (the reference's window of a diverging search, the mutual
pair of a diverging merge, the merge flags behind a shifted node id); what a particular exercise's
mistakes look like is that exercise's own `hints` (its checks.py).
"""

from __future__ import annotations

import numpy as np

from ploc.lessons.checker.probes import f32
from ploc.reference.spec.compare import Divergence
from ploc.reference.spec.geometry import frame_scale
from ploc.reference.spec.sequential import distance, tie_key
from ploc.reference.spec.trace import Trace

FLOAT_FIELDS = ("distance", "cost_leaf", "cost_interior", "cost", "area")


def first(d: Divergence) -> str:
    where = ", ".join(x for x in (f"iteration {d.iteration}" if d.iteration is not None else "",
                                  f"step {d.step}", f"{d.what} {d.index}" if d.index is not None else "") if x)
    return f"first differing {d.what}: {where}: {d.field} is {value(d.field, d.a)} in the reference, " \
           f"{value(d.field, d.b)} in yours"


def value(name: str, v) -> str:
    """float32 fields with their bits, so a last-bit difference is visible."""
    if isinstance(v, float) and name in FLOAT_FIELDS:
        return f32(np.float32(v)).replace(" (float, not float32)", "")
    return repr(v)


def shared(d: Divergence, reference: Trace, config, mine: Trace | None = None) -> list[str]:
    hints = []
    if d.field in FLOAT_FIELDS and close(d.a, d.b):
        hints.append("the values agree to about 7 digits but not bit for bit: every operation must be a float32 "
                     "operation, in the order the rule gives")
    if d.step == "nearest_neighbours" and d.iteration is not None and d.index is not None:
        hints += window(reference, d.iteration, d.index, config)
    if d.step == "mutual_merges" and d.iteration is not None and d.index is not None and d.field != "merging":
        nn = reference.iteration(d.iteration)["nn"]
        i = d.index
        hints.append(f"in the reference, nn({i}) = {nn[i]} and nn({nn[i]}) = {nn[nn[i]]}")
    return hints


def merge_flags(d: Divergence, reference: Trace, mine: Trace | None) -> Divergence:
    """A node id that differs only because an earlier or later merge flag differs (ids come from a
    scan over the flags, so one wrong flag shifts every id) is reported at the flag that differs."""
    if mine is None or d.field != "new_node" or d.iteration is None or d.iteration >= mine.iterations:
        return d
    a, b = reference.iteration(d.iteration)["new_node"] >= 0, mine.iteration(d.iteration)["new_node"] >= 0
    n = min(len(a), len(b))
    wrong = np.flatnonzero(a[:n] != b[:n])
    if not wrong.size:
        return d
    i = int(wrong[0])
    return Divergence("mutual_merges", "merging", i, d.iteration, bool(a[i]), bool(b[i]), "cluster",
                      "iterations/new_node", d.element)


def flag_note(d: Divergence, original: Divergence) -> list[str]:
    if d is original:
        return []
    return [f"slot {d.index} {'creates a node' if d.b else 'creates no node'} in yours, "
            f"{'one' if d.a else 'none'} in the reference; the node ids of other slots (first: slot {original.index}, "
            f"{original.a} in the reference, {original.b} in yours) differ only because ids are counted over the "
            "merging slots in order"]


def window(reference: Trace, k: int, i: int, config) -> list[str]:
    """The reference's view of cluster i's search: its window's candidates by distance."""
    it = reference.iteration(k)
    s = frame_scale(int(reference.arrays["frame/exponent"][0]))
    lo, hi = reference.arrays["nodes/lo"][it["clusters"]] * s, reference.arrays["nodes/hi"][it["clusters"]] * s
    r = min(config.radius_at(k), max(len(lo) - 1, 1))
    window = [j for j in range(max(0, i - r), min(len(lo), i + r + 1)) if j != i]
    box = lambda j: (*lo[j], *hi[j])  # noqa: E731
    ranked = sorted(window, key=lambda j: (distance(box(i), box(j)), tie_key(i, j, config.ties)))
    shown = ", ".join(f"{j}: {float(distance(box(i), box(j))):.6g}" for j in ranked[:6])
    return [f"the window of cluster {i} at iteration {k} is slots {window[0]} .. {window[-1]} "
            f"(r = {r}, {len(it['clusters'])} clusters); nearest first: {shown}"]


def close(a, b) -> bool:
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        return False
    return a != b and abs(a - b) <= 1e-5 * max(abs(a), abs(b))
