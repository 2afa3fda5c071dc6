"""Fixed, seeded ray sets: what the ray-cast cost and the Embree agreement are measured on.

- Camera rays: pinhole cameras on a sphere around the scene (the four directions of a regular
  tetrahedron, so no "up" axis is assumed), 2.5 bounding-sphere radii from the centre, a 48°
  field of view; one ray through each pixel centre, or `spp` jittered rays per pixel.
- Random rays: origins uniform in the scene box, directions uniform on the sphere: rays from
  inside the scene, as secondary rays are.
Everything is float32 and depends only on the scene box, the sizes and the seed, so every
builder of a scene is measured on the same rays. Directions are unit length.
"""

from __future__ import annotations

import numpy as np

CAMERA_DIRECTIONS = np.array([[1, 1, 1], [-1, -1, 1], [-1, 1, -1], [1, -1, -1]], np.float64) / np.sqrt(3.0)
DISTANCE = 2.5
TAN_HALF_FOV = np.tan(np.radians(24.0))

# Named sizes: (camera image width, random rays). The bench uses "bench", the tests "test".
SIZES = {"test": (16, 1024), "quick": (32, 4096), "bench": (64, 16384)}


# The cameras stand 2.5 bounding-sphere radii from the centre and the traversal works in float32:
# past this magnitude an eye, a ray parameter or a slab distance overflows, and every "hit" would
# be an overflow artefact. Such a scene gets no ray metrics, with this reason, instead of numbers.
FLOAT32_SAFE = 1e36


def unsuitable(triangles: np.ndarray) -> str | None:
    """Why the standard ray set cannot measure this scene in float32, or None."""
    lo, hi = scene_box(triangles)
    reach = float(np.max(np.abs(np.concatenate([lo, hi])))) + DISTANCE * float(np.linalg.norm(hi - lo))
    if reach > FLOAT32_SAFE:
        return (f"the scene reaches {reach:.3g}: float32 rays from cameras at {DISTANCE} radii would overflow "
                f"(beyond {FLOAT32_SAFE:.0e})")
    return None


def scene_box(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pts = np.asarray(triangles, np.float64).reshape(-1, 3)
    return pts.min(axis=0), pts.max(axis=0)


def camera_rays(lo, hi, width: int, cameras: int = 4, spp: int = 1, seed: int = 0):
    """(origins, directions) of `cameras` pinhole cameras of width x width pixels."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    centre = (lo + hi) * 0.5
    radius = max(np.linalg.norm(hi - lo) * 0.5, 1e-30)
    rng = np.random.default_rng(seed)
    origins, directions = [], []
    for k in range(cameras):
        view = CAMERA_DIRECTIONS[k % len(CAMERA_DIRECTIONS)]
        eye = centre + DISTANCE * radius * view
        forward = -view
        helper = np.eye(3)[np.argmin(np.abs(forward))]  # the world axis least aligned with the view
        right = np.cross(forward, helper)
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        j, i = np.meshgrid(np.arange(width), np.arange(width), indexing="ij")
        i, j = np.repeat(i.reshape(-1), spp), np.repeat(j.reshape(-1), spp)
        jitter = rng.random((len(i), 2)) if spp > 1 else np.full((len(i), 2), 0.5)
        u = ((i + jitter[:, 0]) / width * 2 - 1) * TAN_HALF_FOV
        v = ((j + jitter[:, 1]) / width * 2 - 1) * TAN_HALF_FOV
        d = forward + u[:, None] * right + v[:, None] * up
        directions.append(d / np.linalg.norm(d, axis=1, keepdims=True))
        origins.append(np.broadcast_to(eye, d.shape))
    return np.concatenate(origins).astype(np.float32), np.concatenate(directions).astype(np.float32)


def random_rays(lo, hi, count: int, seed: int = 0):
    """(origins, directions): origins uniform in the box, directions uniform on the sphere."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    rng = np.random.default_rng(seed + 1)
    origins = lo + rng.random((count, 3)) * (hi - lo)
    d = rng.standard_normal((count, 3))
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    return origins.astype(np.float32), d.astype(np.float32)


def ray_set(triangles: np.ndarray, size: str = "bench", seed: int = 2018):
    """The standard ray set of a scene: 4 cameras' primary rays, then the random rays."""
    width, count = SIZES[size]
    lo, hi = scene_box(triangles)
    co, cd = camera_rays(lo, hi, width, seed=seed)
    ro, rd = random_rays(lo, hi, count, seed=seed)
    return np.concatenate([co, ro]), np.concatenate([cd, rd])
