"""Lesson 6: the GPU versions, modelled in numpy.

A model of the GPU nearest-neighbour search: thread blocks of B clusters, each loading its
clusters plus r on either side into "shared memory", every thread evaluating the distances to
the r clusters on its right once and reporting each to BOTH clusters of the pair with an
atomicMin on a packed 64-bit key (distance bits, tie code). The model is checked against the
reference's trace on every iteration. Then: why node ids come from a prefix scan and not from an
atomic counter. Run it with `ploc lesson run 6`.
"""

from __future__ import annotations

import numpy as np

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.spec.bvh import Bvh
from ploc.reference.spec.geometry import frame_scale
from ploc.reference.spec.vectorized import union_area

BLOCK = 64


# --8<-- [start:keys]
def pack(distance: np.ndarray, code: np.ndarray) -> np.ndarray:
    """(float32 bits << 32) | tie code: for d >= 0 the bits order like the floats."""
    return (distance.astype(np.float32).view(np.uint32).astype(np.uint64) << np.uint64(32)) | code
# --8<-- [end:keys]


# The tie rule as a code, and its decoding: lesson 7's exercise, so lesson 7's solution shows it.
# --8<-- [start:tie_codes]
def tie_codes(i: np.ndarray, j: np.ndarray, ties: str) -> np.ndarray:
    """The tie rule as a number, smaller wins: robust 2|j - i| + (0 on i's preferred side, else 1),
    paper j (the codes of gpu/cuda/include/ploc/block/window.h)."""
    if ties == "paper":
        return j.astype(np.uint64)
    preferred = (j > i) == (i % 2 == 0)
    return (2 * np.abs(j - i) + np.where(preferred, 0, 1)).astype(np.uint64)


def unpack(key: np.ndarray, i: np.ndarray, ties: str) -> tuple[np.ndarray, np.ndarray]:
    """The winning key back to (nearest neighbour slot, distance): the code names j relative to i."""
    code = (key & np.uint64(0xFFFFFFFF)).astype(np.int64)
    if ties == "paper":
        j = code
    else:
        offset, preferred = code >> 1, code % 2 == 0
        ahead = (i % 2 == 0) == preferred
        j = np.where(ahead, i + offset, i - offset)
    return j, (key >> np.uint64(32)).astype(np.uint32).view(np.float32)
# --8<-- [end:tie_codes]


# --8<-- [start:block_search]
def gpu_search(lo: np.ndarray, hi: np.ndarray, radius: int, ties: str, block: int = BLOCK):
    """Nearest neighbours of every cluster, one thread block of `block` clusters at a time."""
    c = len(lo)
    nn, dist = np.empty(c, np.int64), np.empty(c, np.float32)
    for start in range(0, c, block):                      # each iteration: one thread block
        end = min(start + block, c)
        a, b = max(0, start - radius), min(c, end + radius)
        s_lo, s_hi = lo[a:b], hi[a:b]                     # shared memory: block + 2r boxes
        best = np.full(b - a, np.iinfo(np.uint64).max, np.uint64)  # shared memory: one key each
        threads = np.arange(end - a)                      # one thread per slot a .. end-1
        for o in range(1, radius + 1):                    # each thread: its r right neighbours
            t = threads[threads + o < b - a]
            d = union_area(s_lo[t], s_hi[t], s_lo[t + o], s_hi[t + o])   # one evaluation per pair
            gi, gj = t + a, t + o + a                     # global slots of the pair
            np.minimum.at(best, t, pack(d, tie_codes(gi, gj, ties)))      # atomicMin for i
            np.minimum.at(best, t + o, pack(d, tie_codes(gj, gi, ties)))  # and for i + o
        own = np.arange(start, end)                       # write back only the block's own slots
        nn[own], dist[own] = unpack(best[own - a], own, ties)
    return nn, dist
# --8<-- [end:block_search]


def check_against_trace(spec: str, radius: int, ties: str) -> int:
    """Run the model on every iteration's cluster array; returns the iterations checked."""
    trace = build(load_scene(spec), Config(radius=radius, ties=ties), impl="vectorized", record=True).trace
    s = frame_scale(int(trace.arrays["frame/exponent"][0]))
    r = min(radius, trace.primitives - 1)
    for k in range(trace.iterations):
        it = trace.iteration(k)
        lo, hi = trace.arrays["nodes/lo"][it["clusters"]] * s, trace.arrays["nodes/hi"][it["clusters"]] * s
        nn, dist = gpu_search(lo, hi, r, ties)
        assert np.array_equal(nn, it["nn"]), f"{spec} iteration {k}: nn differs"
        assert np.array_equal(dist.view(np.uint32), it["distance"].view(np.uint32)), f"{spec} iteration {k}"
    return trace.iterations


# --8<-- [start:determinism]
def node_ids_by_atomic_counter(trace, rng) -> str:
    """Renumber each iteration's new nodes in a random thread order, as `atomicAdd(&next, 1)` would
    on a GPU, and return the digest of the resulting tree: the same tree shape, other arrays."""
    n = trace.primitives
    rename = np.arange(2 * n - 1)
    for k in range(trace.iterations):
        ids = np.sort(trace.iteration(k)["new_node"][trace.iteration(k)["new_node"] >= 0])
        rename[ids] = rng.permutation(ids)               # whichever thread got there first
    left, right = trace.arrays["nodes/left"], trace.arrays["nodes/right"]
    m = 2 * n - 1
    new_left, new_right = np.full(m, -1, np.int32), np.full(m, -1, np.int32)
    lo, hi = np.empty_like(trace.arrays["nodes/lo"]), np.empty_like(trace.arrays["nodes/hi"])
    for v in range(m):
        u = rename[v]
        lo[u], hi[u] = trace.arrays["nodes/lo"][v], trace.arrays["nodes/hi"][v]
        if left[v] >= 0:
            new_left[u], new_right[u] = rename[left[v]], rename[right[v]]
    first = np.where(new_left < 0, np.arange(m) - (n - 1), -1)
    return Bvh(lo=lo, hi=hi, left=new_left, right=new_right, first=first,
               count=(new_left < 0).astype(np.int32), prims=trace.arrays["sort/order"]).digest()
# --8<-- [end:determinism]


def main() -> None:
    for spec, radius, ties in (("builtin:teaching", 3, "robust"), ("builtin:city", 14, "robust"),
                               ("builtin:copies:n=200", 8, "robust"), ("builtin:random:n=3000", 14, "paper")):
        k = check_against_trace(spec, radius, ties)
        print(f"{spec} (r = {radius}, {ties}): the block model with packed keys and atomicMin gives the "
              f"reference's nn and distance on all {k} iterations")
    r = 14
    print(f"shared memory per block of {BLOCK} clusters at r = {r}: {(BLOCK + 2 * r) * 24} bytes of boxes "
          f"+ {(BLOCK + 2 * r) * 8} bytes of keys; each pair's distance is evaluated once")
    trace = build(load_scene("builtin:city"), Config(), impl="vectorized", record=True).trace
    scan = trace.meta["digest"]
    atomics = {node_ids_by_atomic_counter(trace, np.random.default_rng(seed)) for seed in range(3)}
    print(f"node ids by prefix scan: digest {scan[:12]} on every run; by an atomic counter, three runs give "
          f"{len(atomics)} different digests: {', '.join(d[:12] for d in sorted(atomics))}")


if __name__ == "__main__":
    main()
