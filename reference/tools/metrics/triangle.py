"""The watertight ray/triangle test (Woop, Benthin and Wald, "Watertight Ray/Triangle
Intersection", JCGT 2013), vectorized over (ray, triangle) pairs, in float32.

Per ray (`shear`): kz is the axis of the largest |direction| component, kx and ky the next two
(swapped when d[kz] < 0, which keeps the winding); the shear maps the ray to the +z axis. Per
pair: the vertices relative to the origin are sheared onto the xy plane, where the scaled
barycentrics U, V, W are 2D edge functions. A hit needs U, V, W of one sign (zero included, so
an edge shared by two triangles is hit by at least one of them: no ray slips through a closed
mesh), and det = U + V + W != 0. As the paper prescribes, an edge function that rounds to exactly
0 is recomputed in float64, where the products of float32 values are exact. t = T / det.
Degenerate (zero-area) triangles have det = 0 and are never hit.
"""

from __future__ import annotations

import numpy as np

F32 = np.float32


def shear(directions: np.ndarray):
    """Per-ray constants: (kx, ky, kz) axis indices and (Sx, Sy, Sz) float32."""
    d = np.asarray(directions, F32)
    kz = np.argmax(np.abs(d), axis=1)
    kx = (kz + 1) % 3
    ky = (kx + 1) % 3
    dz = np.take_along_axis(d, kz[:, None], axis=1)[:, 0]
    flip = dz < 0
    kx, ky = np.where(flip, ky, kx), np.where(flip, kx, ky)
    dx = np.take_along_axis(d, kx[:, None], axis=1)[:, 0]
    dy = np.take_along_axis(d, ky[:, None], axis=1)[:, 0]
    return np.stack([kx, ky, kz], axis=1), np.stack([dx / dz, dy / dz, F32(1.0) / dz], axis=1).astype(F32)


def intersect(triangles: np.ndarray, origins: np.ndarray, axes: np.ndarray, s: np.ndarray) -> np.ndarray:
    """t of each (ray, triangle) pair, inf where the ray misses (or hits behind its origin).
    All inputs are per pair: triangles (K, 3, 3), origins (K, 3), axes (K, 3) and s (K, 3)."""
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        return _intersect(triangles, origins, axes, s)


def _intersect(triangles, origins, axes, s):
    rel = triangles - origins[:, None, :]                                # A, B, C = v - origin
    k = np.broadcast_to(axes[:, None, :], rel.shape)
    p = np.take_along_axis(rel, k, axis=2)                               # (K, 3 vertices, [kx, ky, kz])
    sx, sy, sz = s[:, 0:1], s[:, 1:2], s[:, 2:3]
    x = p[:, :, 0] - sx * p[:, :, 2]
    y = p[:, :, 1] - sy * p[:, :, 2]
    (ax, bx, cx), (ay, by, cy) = x.T, y.T
    u = cx * by - cy * bx
    v = ax * cy - ay * cx
    w = bx * ay - by * ax
    t = _distance(u, v, w, sz * p[:, :, 2])
    exact = (u == 0) | (v == 0) | (w == 0)
    if exact.any():  # the paper's fallback: edge functions in double precision, exact products
        e = np.flatnonzero(exact)
        X, Y = x[e].astype(np.float64), y[e].astype(np.float64)
        u64 = X[:, 2] * Y[:, 1] - Y[:, 2] * X[:, 1]
        v64 = X[:, 0] * Y[:, 2] - Y[:, 0] * X[:, 2]
        w64 = X[:, 1] * Y[:, 0] - Y[:, 1] * X[:, 0]
        t[e] = _distance(u64, v64, w64, (sz[e] * p[e, :, 2]).astype(np.float64))
    return t


def _distance(u, v, w, z) -> np.ndarray:
    """t from the edge functions and the sheared z of the vertices; inf for a miss."""
    inside = ~(((u < 0) | (v < 0) | (w < 0)) & ((u > 0) | (v > 0) | (w > 0)))
    det = u + v + w
    t_scaled = u * z[:, 0] + v * z[:, 1] + w * z[:, 2]
    ok = inside & (det != 0)
    t = (t_scaled[ok] / det[ok]).astype(F32)
    out = np.full(len(u), F32(np.inf), F32)
    out[np.flatnonzero(ok)[t >= 0]] = t[t >= 0]
    return out
