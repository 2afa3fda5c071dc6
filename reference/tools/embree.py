"""Embree (Intel's ray tracing kernels) as the external anchor, through the library that the
`embreex` wheel ships, called with ctypes (Embree 4 C API; embreex's own Python API offers neither
build qualities nor robust intersection).

Three uses, each documented where it is defined:
- `EmbreeScene`: a triangle scene committed at build quality low, medium or high
  (RTC_BUILD_QUALITY_*: Morton, binned SAH, binned SAH with spatial splits). `commit_seconds` is
  Embree's own build time: its BVH8/BVH4 with SIMD leaves, on every core unless `threads` says
  otherwise. `intersect` returns closest hits with RTC_SCENE_FLAG_ROBUST (watertight), the hits
  our traversal is checked against.
- `embree_bvh`: Embree's builder (rtcBuildBVH) writing a binary tree through callbacks, turned
  into the canonical BVH so its SAH and ray costs are measured like ours. Low is Embree's Morton
  builder, medium its binned SAH. High is not offered here: without a split callback Embree builds
  the medium tree, and with one it splits primitive references, which the canonical BVH (each
  primitive in exactly one leaf) does not allow.
- `unavailable()`: None when the library loads, else why not (the bench and tests report it).
"""

from __future__ import annotations

import ctypes
import itertools
import time
from functools import lru_cache
from pathlib import Path

import numpy as np

QUALITIES = {"low": 0, "medium": 1, "high": 2}       # RTCBuildQuality
RTC_GEOMETRY_TYPE_TRIANGLE = 0
RTC_BUFFER_TYPE_INDEX, RTC_BUFFER_TYPE_VERTEX = 0, 1
RTC_FORMAT_UINT3, RTC_FORMAT_FLOAT3 = 0x5003, 0x9003
RTC_SCENE_FLAG_ROBUST = 1 << 2
RTC_INVALID_GEOMETRY_ID = 0xFFFFFFFF
RAYHIT_STRIDE = 96   # sizeof(RTCRayHit) is 80, or 96 with instance arrays; 96 fits both
TFAR, PRIM_ID, GEOM_ID = 32, 68, 72  # byte offsets in RTCRayHit


@lru_cache(maxsize=1)
def library_path() -> Path:
    import embreex

    libs = Path(embreex.__file__).resolve().parent.parent / "embreex.libs"
    found = sorted(libs.glob("libembree4*.so*"))
    if not found:
        raise ImportError(f"embreex is installed but ships no libembree4 in {libs}")
    return found[0]


@lru_cache(maxsize=1)
def lib() -> ctypes.CDLL:
    L = ctypes.CDLL(str(library_path()))
    vp, u, i, sz = ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_size_t
    for name, res, args in (
        ("rtcNewDevice", vp, [ctypes.c_char_p]), ("rtcReleaseDevice", None, [vp]),
        ("rtcGetDeviceError", i, [vp]), ("rtcNewScene", vp, [vp]), ("rtcReleaseScene", None, [vp]),
        ("rtcSetSceneBuildQuality", None, [vp, i]), ("rtcSetSceneFlags", None, [vp, i]),
        ("rtcNewGeometry", vp, [vp, i]), ("rtcSetGeometryBuildQuality", None, [vp, i]),
        ("rtcSetNewGeometryBuffer", vp, [vp, i, u, i, sz, sz]), ("rtcCommitGeometry", None, [vp]),
        ("rtcAttachGeometry", u, [vp, vp]), ("rtcReleaseGeometry", None, [vp]),
        ("rtcCommitScene", None, [vp]), ("rtcIntersect1", None, [vp, vp, vp]),
        ("rtcNewBVH", vp, [vp]), ("rtcBuildBVH", vp, [vp]), ("rtcReleaseBVH", None, [vp]),
    ):
        f = getattr(L, name)
        f.restype, f.argtypes = res, args
    return L


def unavailable() -> str | None:
    try:
        lib()
    except (ImportError, OSError) as e:
        return f"Embree (embreex) is not usable here: {e}"
    return None


class Device:
    """An Embree device; `threads` = 0 uses every core."""

    def __init__(self, threads: int = 0):
        config = f"threads={threads}".encode() if threads else None
        self.handle = lib().rtcNewDevice(config)
        if not self.handle:
            raise RuntimeError("rtcNewDevice failed")

    def check(self, what: str) -> None:
        code = lib().rtcGetDeviceError(self.handle)
        if code:
            raise RuntimeError(f"Embree error {code} in {what}")

    def close(self) -> None:
        if self.handle:
            lib().rtcReleaseDevice(self.handle)
            self.handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class EmbreeScene:
    """One triangle geometry (one Embree primitive per input triangle, primID = its index)."""

    def __init__(self, device: Device, triangles: np.ndarray, quality: str = "medium", robust: bool = True):
        L = lib()
        self.device = device
        tris = np.ascontiguousarray(triangles, np.float32).reshape(-1, 3, 3)
        n = len(tris)
        self.scene = L.rtcNewScene(device.handle)
        L.rtcSetSceneBuildQuality(self.scene, QUALITIES[quality])
        L.rtcSetSceneFlags(self.scene, RTC_SCENE_FLAG_ROBUST if robust else 0)
        geom = L.rtcNewGeometry(device.handle, RTC_GEOMETRY_TYPE_TRIANGLE)
        L.rtcSetGeometryBuildQuality(geom, QUALITIES[quality])
        # Embree's own buffers are padded for its SIMD loads; copy the vertices and indices in.
        vertices = L.rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 3 * n)
        ctypes.memmove(vertices, tris.ctypes.data, tris.nbytes)
        indices = np.arange(3 * n, dtype=np.uint32)
        index_buffer = L.rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, n)
        ctypes.memmove(index_buffer, indices.ctypes.data, indices.nbytes)
        L.rtcCommitGeometry(geom)
        L.rtcAttachGeometry(self.scene, geom)
        L.rtcReleaseGeometry(geom)
        device.check("scene set-up")
        start = time.perf_counter()
        L.rtcCommitScene(self.scene)
        self.commit_seconds = time.perf_counter() - start
        device.check("rtcCommitScene")

    def intersect(self, origins: np.ndarray, directions: np.ndarray, t_max: float = np.inf) -> dict:
        """Closest hits: t (inf on a miss) and primitive (-1 on a miss), one rtcIntersect1 per ray."""
        r = len(origins)
        raw = np.zeros(r * RAYHIT_STRIDE + 64, np.uint8)
        base = (-raw.ctypes.data) % 64  # Embree wants 16-byte aligned rays
        buf = raw[base:base + r * RAYHIT_STRIDE].reshape(r, RAYHIT_STRIDE)
        f = buf.view(np.float32)  # (r, 24) floats
        f[:, 0:3] = origins
        f[:, 3] = 0.0                       # tnear
        f[:, 4:7] = directions
        f[:, 8] = np.float32(t_max)         # tfar
        u = buf.view(np.uint32)
        u[:, 9] = 0xFFFFFFFF                # mask
        u[:, GEOM_ID // 4] = RTC_INVALID_GEOMETRY_ID
        intersect1, scene, address = lib().rtcIntersect1, self.scene, buf.ctypes.data
        for k in range(r):
            intersect1(scene, address + k * RAYHIT_STRIDE, None)
        self.device.check("rtcIntersect1")
        hit = u[:, GEOM_ID // 4] != RTC_INVALID_GEOMETRY_ID
        return {"t": np.where(hit, f[:, TFAR // 4], np.float32(np.inf)).astype(np.float32),
                "prim": np.where(hit, u[:, PRIM_ID // 4].astype(np.int64), -1).astype(np.int32)}

    def close(self) -> None:
        if self.scene:
            lib().rtcReleaseScene(self.scene)
            self.scene = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def build_seconds(triangles: np.ndarray, quality: str, threads: int = 0) -> float:
    """Embree's own build time for these triangles at `quality` (the scene commit only)."""
    with Device(threads) as device, EmbreeScene(device, triangles, quality, robust=False) as scene:
        return scene.commit_seconds


def closest_hits(triangles: np.ndarray, origins: np.ndarray, directions: np.ndarray, t_max: float = np.inf) -> dict:
    """Embree's robust closest hits for a ray set (the accuracy anchor of our traversal)."""
    with Device() as device, EmbreeScene(device, triangles, "medium", robust=True) as scene:
        return scene.intersect(np.asarray(origins, np.float32), np.asarray(directions, np.float32), t_max)


# rtcBuildBVH: Embree's builder writing our tree through callbacks.

class RTCBuildPrimitive(ctypes.Structure):
    _fields_ = [("lower_x", ctypes.c_float), ("lower_y", ctypes.c_float), ("lower_z", ctypes.c_float),
                ("geomID", ctypes.c_uint), ("upper_x", ctypes.c_float), ("upper_y", ctypes.c_float),
                ("upper_z", ctypes.c_float), ("primID", ctypes.c_uint)]


CREATE_NODE = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p)
SET_CHILDREN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.POINTER(ctypes.c_void_p), ctypes.c_uint, ctypes.c_void_p)
SET_BOUNDS = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p)
CREATE_LEAF = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(RTCBuildPrimitive), ctypes.c_size_t,
                               ctypes.c_void_p)


class RTCBuildArguments(ctypes.Structure):
    _fields_ = [("byteSize", ctypes.c_size_t), ("buildQuality", ctypes.c_int), ("buildFlags", ctypes.c_int),
                ("maxBranchingFactor", ctypes.c_uint), ("maxDepth", ctypes.c_uint), ("sahBlockSize", ctypes.c_uint),
                ("minLeafSize", ctypes.c_uint), ("maxLeafSize", ctypes.c_uint), ("traversalCost", ctypes.c_float),
                ("intersectionCost", ctypes.c_float), ("bvh", ctypes.c_void_p), ("primitives", ctypes.c_void_p),
                ("primitiveCount", ctypes.c_size_t), ("primitiveArrayCapacity", ctypes.c_size_t),
                ("createNode", CREATE_NODE), ("setNodeChildren", SET_CHILDREN), ("setNodeBounds", SET_BOUNDS),
                ("createLeaf", CREATE_LEAF), ("splitPrimitive", ctypes.c_void_p), ("buildProgress", ctypes.c_void_p),
                ("userPtr", ctypes.c_void_p)]


def embree_bvh(boxes: np.ndarray, quality: str = "medium", max_leaf: int = 8, c_t: float = 3.0, c_i: float = 2.0):
    """Embree's binary BVH over the boxes (leaves of up to `max_leaf` primitives, Embree's own SAH
    termination with c_T, c_I), as a canonical Bvh with exact boxes. One thread: the callbacks run
    Python, so this is for the tree's quality, never for timing."""
    from ploc.reference.tools.baselines.tree import canonical_leaves

    if quality not in ("low", "medium"):
        raise ValueError("embree_bvh builds 'low' (Morton) or 'medium' (binned SAH) trees; see the module note on high")
    n = len(boxes)
    prims = (RTCBuildPrimitive * n)()
    view = np.ctypeslib.as_array(ctypes.cast(prims, ctypes.POINTER(ctypes.c_float)), shape=(n, 8))
    view[:, 0:3], view[:, 4:7] = boxes[:, 0], boxes[:, 1]
    ids = view.view(np.uint32)
    ids[:, 3], ids[:, 7] = 0, np.arange(n, dtype=np.uint32)
    children: dict[int, list[int]] = {}
    leaves: dict[int, list[int]] = {}
    # Embree may call back from several threads at once (its task scheduler is per process, so a
    # one-thread device does not make it serial): ids come from a counter whose next() is atomic.
    ids = itertools.count(1)  # 0 would read as a null pointer

    def create_node(_allocator, _count, _user):
        return next(ids)

    def set_children(node, kids, count, _user):
        children[node] = [kids[k] for k in range(count)]

    def create_leaf(_allocator, primitives, count, _user):
        node = next(ids)
        leaves[node] = [primitives[k].primID for k in range(count)]
        return node

    callbacks = (CREATE_NODE(create_node), SET_CHILDREN(set_children), SET_BOUNDS(lambda *a: None),
                 CREATE_LEAF(create_leaf))
    with Device(threads=1) as device:
        handle = lib().rtcNewBVH(device.handle)
        args = RTCBuildArguments(
            byteSize=ctypes.sizeof(RTCBuildArguments), buildQuality=QUALITIES[quality], buildFlags=0,
            maxBranchingFactor=2, maxDepth=1024, sahBlockSize=1, minLeafSize=1, maxLeafSize=max_leaf,
            traversalCost=c_t, intersectionCost=c_i, bvh=handle, primitives=ctypes.cast(prims, ctypes.c_void_p),
            primitiveCount=n, primitiveArrayCapacity=n, createNode=callbacks[0], setNodeChildren=callbacks[1],
            setNodeBounds=callbacks[2], createLeaf=callbacks[3], splitPrimitive=None, buildProgress=None, userPtr=None)
        root = lib().rtcBuildBVH(ctypes.byref(args))
        device.check("rtcBuildBVH")
        lib().rtcReleaseBVH(handle)
    return canonical_leaves(children, leaves, root, boxes)
