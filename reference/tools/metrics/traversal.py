"""Closest-hit ray traversal of the canonical BVH in numpy, and the ray-cast cost it measures.

    trace_rays(bvh, triangles (N,3,3) f32, origins (R,3) f32, directions (R,3) f32, t_max=inf)
        -> dict(t=(R,) f32 inf on a miss, prim=(R,) i32 -1 on a miss,
                node_visits=(R,) i32, prim_tests=(R,) i32)

The native build implements the same API in C++ (`gpu.cuda.native.trace_rays`); `backend()`
picks it when it is registered and built, else this one.

The traversal is the classic ordered stack traversal (as in Aila and Laine 2009): a node is
*visited* when it is popped while its entry distance is still below the closest hit so far; an
interior visit tests both children's boxes and pushes those hit, the farther first, so the
nearer is visited next; a leaf visit tests its primitives with the watertight test
(triangle.py). node_visits counts visits (the root included), prim_tests the ray/triangle tests.
Equal distances keep the hit found first, so the primitive reported at a shared edge depends on
the tree; the distance does not.

Vectorized as a wavefront: every live ray pops one stack entry per round, so each round is one
batch of numpy operations over the rays still traversing. Box tests are slab tests in float64
on boxes padded by 2^-18 of the scene's magnitude: the float32 triangle test may accept a ray
that grazes an edge of the triangle (and so of its box) by a rounding error, and the padded box
must not reject it first. The padding only ever adds visits, never changes a hit.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.bvh import Bvh
from ploc.reference.tools.metrics.triangle import intersect, shear

PAD = 2.0 ** -18
FAR = 1e300  # stands in for 1/0: keeps (lo - o) * inv free of 0 * inf


def trace_rays(bvh: Bvh, triangles: np.ndarray, origins: np.ndarray, directions: np.ndarray,
               t_max: float = np.inf) -> dict:
    tris = np.ascontiguousarray(triangles, np.float32)
    o32 = np.ascontiguousarray(origins, np.float32)
    d32 = np.ascontiguousarray(directions, np.float32)
    r = len(o32)
    axes, s = shear(d32)
    o = o32.astype(np.float64)
    d = d32.astype(np.float64)
    with np.errstate(divide="ignore"):
        inv = np.where(d == 0, FAR, 1.0 / np.where(d == 0, 1.0, d))
    pad = PAD * float(max(np.abs(bvh.lo[0]).max(), np.abs(bvh.hi[0]).max(), np.finfo(np.float32).tiny))
    lo, hi = bvh.lo.astype(np.float64) - pad, bvh.hi.astype(np.float64) + pad
    left, right, first, count, prims = bvh.left, bvh.right, bvh.first, bvh.count, bvh.prims

    t_best = np.full(r, np.float32(t_max), np.float32)
    prim = np.full(r, -1, np.int32)
    visits = np.zeros(r, np.int32)
    tests = np.zeros(r, np.int32)
    depth = bvh.depth() + 2
    stack_node = np.zeros((r, depth), np.int32)
    stack_t = np.zeros((r, depth), np.float64)
    sp = np.zeros(r, np.int64)

    def slab(rays, nodes):
        """Entry distance of each (ray, node) box and whether it is hit before the closest hit."""
        with np.errstate(over="ignore", invalid="ignore"):
            t0 = (lo[nodes] - o[rays]) * inv[rays]
            t1 = (hi[nodes] - o[rays]) * inv[rays]
        near = np.maximum(np.minimum(t0, t1).max(axis=1), 0.0)
        far = np.maximum(t0, t1).min(axis=1)
        return near, (near <= far) & (near <= t_best[rays])

    live = np.arange(r)
    near, hit = slab(live, np.zeros(r, np.int64))
    live = live[hit]
    stack_node[live, 0], stack_t[live, 0], sp[live] = 0, near[hit], 1
    while live.size:
        sp[live] -= 1
        node = stack_node[live, sp[live]]
        still = stack_t[live, sp[live]] <= t_best[live]
        rays, node = live[still], node[still]
        visits[rays] += 1
        leaf = left[node] < 0

        # Interior visits: test both children, push the farther first so the nearer pops next.
        ir, inode = rays[~leaf], node[~leaf]
        if ir.size:
            lc, rc = left[inode], right[inode]
            tl, hl = slab(ir, lc)
            tr, hr = slab(ir, rc)
            left_first = tl <= tr
            near_c = np.where(left_first, lc, rc)
            far_c = np.where(left_first, rc, lc)
            near_t = np.where(left_first, tl, tr)
            far_t = np.where(left_first, tr, tl)
            both = hl & hr
            b = ir[both]
            stack_node[b, sp[b]], stack_t[b, sp[b]] = far_c[both], far_t[both]
            stack_node[b, sp[b] + 1], stack_t[b, sp[b] + 1] = near_c[both], near_t[both]
            sp[b] += 2
            one = hl ^ hr
            o1 = ir[one]
            stack_node[o1, sp[o1]] = np.where(hl, lc, rc)[one]
            stack_t[o1, sp[o1]] = np.where(hl, tl, tr)[one]
            sp[o1] += 1

        # Leaf visits: every (ray, primitive) pair of the leaf at once.
        lr, lnode = rays[leaf], node[leaf]
        if lr.size:
            n_prims = count[lnode]
            tests[lr] += n_prims
            pair_ray = np.repeat(lr, n_prims)
            offsets = np.arange(n_prims.sum()) - np.repeat(np.cumsum(n_prims) - n_prims, n_prims)
            pair_prim = prims[np.repeat(first[lnode], n_prims) + offsets]
            t = intersect(tris[pair_prim], o32[pair_ray], axes[pair_ray], s[pair_ray])
            closer = t < t_best[pair_ray]
            if closer.any():
                pr, pp, pt = pair_ray[closer], pair_prim[closer], t[closer]
                order = np.lexsort((pt, pr))  # per ray the smallest t, the first tested on ties
                pr, pp, pt = pr[order], pp[order], pt[order]
                head = np.concatenate([[True], pr[1:] != pr[:-1]])
                t_best[pr[head]], prim[pr[head]] = pt[head], pp[head]
        live = live[sp[live] > 0]
    return {"t": np.where(prim >= 0, t_best, np.float32(np.inf)).astype(np.float32), "prim": prim,
            "node_visits": visits, "prim_tests": tests}


def ray_cost(hits: dict) -> dict:
    """Mean node visits and primitive tests per ray, and how many rays hit."""
    return {"rays": int(len(hits["t"])), "hit_rays": int(np.count_nonzero(hits["prim"] >= 0)),
            "node_visits": float(np.mean(hits["node_visits"])), "prim_tests": float(np.mean(hits["prim_tests"]))}


def backend():
    """(name, trace_rays) of the fastest traversal here: the native one when it is registered and
    built (same API, same counts), else this numpy one."""
    from ploc.reference.tools import executions

    native = executions.REGISTRY.get("native")
    if native is not None and native.unavailable() is None:
        try:
            rays = native.load_rays()
        except (ImportError, AttributeError):
            rays = None
        if rays is not None:
            return "native", rays
    return "numpy", trace_rays
