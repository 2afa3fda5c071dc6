"""Time to image, as the paper reports it: build time plus the time to trace the rays of an image,
at a low and a high sample budget.

The paper renders 8 and 128 samples per pixel with a GPU path tracer; on this machine's numpy
traversal that scales down to a small image: `width` x `width` pixels of the first bench camera,
`spp` jittered primary rays per pixel (32 x 32 pixels with the native traversal, 16 x 16
with numpy, so a run takes minutes either way), and one diffuse bounce per primary hit (a cosine-weighted
direction about the hit triangle's normal, facing the ray), since a path tracer's rays are
mostly incoherent secondary rays. The bounce rays come from Embree's primary hits, so every
method traces exactly the same rays. There is no shading: tracing is what the tree changes.
When the native traversal is built (traversal.backend), it traces instead of numpy.
"""

from __future__ import annotations

import time

import numpy as np

from ploc.reference.tools.metrics.rays import camera_rays, scene_box

BUDGETS = {"low": 8, "high": 128}   # samples per pixel, as in the paper
WIDTH = {"native": 32, "numpy": 16, "quick": 8}  # pixels per side, by traversal (quick: smoke runs)


def image_width(quick: bool) -> int:
    """32 x 32 pixels with the native traversal (8,192 and 131,072 primary rays), 16 x 16 with numpy."""
    from ploc.reference.tools.metrics.traversal import backend

    return WIDTH["quick"] if quick else WIDTH[backend()[0]]


def image_rays(triangles: np.ndarray, width: int, spp: int, primary_hits, seed: int = 7):
    """Primary rays and their bounce rays (given the primary hits: a callable on the rays)."""
    lo, hi = scene_box(triangles)
    origins, directions = camera_rays(lo, hi, width, cameras=1, spp=spp, seed=seed)
    hits = primary_hits(origins, directions)
    hit = np.flatnonzero(hits["prim"] >= 0)
    tri = np.asarray(triangles, np.float64)[hits["prim"][hit]]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    d_in = directions[hit].astype(np.float64)
    normal *= -np.sign(np.sum(normal * d_in, axis=1, keepdims=True) + 1e-300)  # face the incoming ray
    point = origins[hit] + d_in * hits["t"][hit, None].astype(np.float64)
    eps = 1e-4 * float(np.abs(np.concatenate([lo, hi])).max())
    rng = np.random.default_rng(seed + 1)
    u1, u2 = rng.random(len(hit)), rng.random(len(hit))
    helper = np.where(np.abs(normal[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    tangent = np.cross(normal, helper)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    bitangent = np.cross(normal, tangent)
    radius, phi = np.sqrt(u1), 2 * np.pi * u2
    bounce = (tangent * (radius * np.cos(phi))[:, None] + bitangent * (radius * np.sin(phi))[:, None]
              + normal * np.sqrt(1 - u1)[:, None])
    return {"primary": (origins, directions),
            "bounce": ((point + normal * eps).astype(np.float32), bounce.astype(np.float32))}


def trace_seconds(trace, bvh, triangles, rays: dict) -> tuple[float, int]:
    """Seconds to trace the primary and the bounce rays with `trace` (the traversal backend)."""
    total, count = 0.0, 0
    for origins, directions in rays.values():
        start = time.perf_counter()
        trace(bvh, triangles, origins, directions)
        total += time.perf_counter() - start
        count += len(origins)
    return total, count
