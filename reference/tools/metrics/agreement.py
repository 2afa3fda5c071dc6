"""Our closest hits against Embree's, ray by ray: the accuracy check of a whole tree.

A ray agrees when
- both hit or both miss;
- the distances agree: |t_ours - t_embree| <= RTOL · max(t, scale), scale being the magnitude
  of the ray origin and the scene (the largest |coordinate|). Both tests round in float32 with
  operands of that magnitude, so their absolute error grows with it: a ray starting next to a
  wall has a tiny t but not a tiny error. Measured worst case on the shared scenes: 2.4e-6;
- the primitives agree, or both primitives are hit by our own watertight test at our distance
  (same tolerance): two primitives at equal t, i.e. a ray through a shared edge or vertex, or
  coincident triangles, where either answer is right.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.tools.metrics.triangle import intersect, shear

RTOL = 1e-5


def agreement(ours: dict, theirs: dict, triangles: np.ndarray, origins: np.ndarray, directions: np.ndarray,
              rtol: float = RTOL) -> dict:
    """Compare two hit dicts (t, prim); returns counts and the first disagreeing rays."""
    origins = np.asarray(origins, np.float32)
    scene_scale = float(np.abs(triangles).max()) if len(triangles) else 0.0
    scale = np.maximum(np.abs(origins).max(axis=1), scene_scale).astype(np.float64)
    hit_a, hit_b = ours["prim"] >= 0, theirs["prim"] >= 0
    both = hit_a & hit_b
    t_a = np.where(both, ours["t"], 0).astype(np.float64)
    t_b = np.where(both, theirs["t"], 0).astype(np.float64)
    error = np.abs(t_a - t_b) / np.maximum(np.maximum(t_a, t_b), scale)
    far = both & (error > rtol)
    other = np.flatnonzero(both & ~far & (ours["prim"] != theirs["prim"]))
    shared = np.zeros(len(origins), bool)
    if other.size:  # both primitives must be hit by our own test at (about) our distance
        axes, s = shear(np.asarray(directions, np.float32)[other])
        tris = np.asarray(triangles, np.float32)
        close = np.ones(len(other), bool)
        for prim in (theirs["prim"][other], ours["prim"][other]):
            t_prim = intersect(tris[prim], origins[other], axes, s).astype(np.float64)
            close &= np.abs(t_prim - t_a[other]) <= rtol * np.maximum(t_a[other], scale[other])
        shared[other[close]] = True
    wrong_prim = both & ~far & (ours["prim"] != theirs["prim"]) & ~shared
    bad = (hit_a != hit_b) | far | wrong_prim
    first = [{"ray": int(k), "ours": [float(ours["t"][k]), int(ours["prim"][k])],
              "embree": [float(theirs["t"][k]), int(theirs["prim"][k])]} for k in np.flatnonzero(bad)[:5]]
    return {"rays": int(len(origins)), "agree": not bad.any(), "hit_miss": int(np.count_nonzero(hit_a != hit_b)),
            "distance": int(np.count_nonzero(far)), "primitive": int(np.count_nonzero(wrong_prim)),
            "shared_edge": int(np.count_nonzero(shared)),
            "max_t_error": float(error[both].max()) if both.any() else 0.0, "first": first}
