"""The approximation error of the Morton window: how often PLOC's nearest neighbour, searched
among the 2r clusters around i in Morton order, is not the exact nearest neighbour among all
current clusters.

Read off a trace (any PLOC execution records the same one): in iteration k, slot i's windowed
choice has distance trace.distance[i]; the exact nearest neighbour's distance is the minimum of
d(i, j) = SA(box_i ∪ box_j) over every other cluster j, with the same float32 formula
(vectorized.union_area) on the same boxes. A search is in error when the windowed distance is
strictly larger: a different j at the same distance is an exact nearest neighbour too.

Large scenes are sampled: up to `samples` slots per iteration, drawn with a fixed seed (every
slot when the iteration has fewer). The overall rate weights each iteration's sampled rate by
its cluster count, so it estimates the fraction of all searches of the run.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.geometry import frame_scale
from ploc.reference.spec.trace import Trace
from ploc.reference.spec.vectorized import union_area

CHUNK_PAIRS = 4_000_000  # (sample, cluster) pairs evaluated per numpy step


def window_error(trace: Trace, samples: int = 256, seed: int = 0) -> dict:
    s = frame_scale(int(trace.arrays["frame/exponent"][0]))
    node_lo, node_hi = trace.arrays["nodes/lo"], trace.arrays["nodes/hi"]
    rng = np.random.default_rng(seed)
    rows, searches, weighted = [], 0, 0.0
    for k in range(trace.iterations):
        it = trace.iteration(k)
        c = len(it["clusters"])
        lo, hi = node_lo[it["clusters"]] * s, node_hi[it["clusters"]] * s
        picked = np.arange(c) if c <= samples else np.sort(rng.choice(c, samples, replace=False))
        exact = np.empty(len(picked), np.float32)
        step = max(1, CHUNK_PAIRS // c)
        for a in range(0, len(picked), step):
            part = picked[a:a + step]
            d = union_area(lo[part][:, None], hi[part][:, None], lo[None], hi[None])
            d[np.arange(len(part)), part] = np.inf  # j != i
            exact[a:a + step] = d.min(axis=1)
        errors = int(np.count_nonzero(it["distance"][picked] > exact))
        rows.append({"iteration": k, "clusters": c, "sampled": int(len(picked)), "errors": errors,
                     "rate": errors / len(picked)})
        searches += c
        weighted += c * errors / len(picked)
    return {"samples_per_iteration": samples, "seed": seed, "searches": searches,
            "overall": weighted / searches if searches else 0.0, "iterations": rows}
