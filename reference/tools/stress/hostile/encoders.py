"""Valid seed files in every supported format, written byte by byte (not by an exporter), so the
hostile cases and the fuzzers do not change with a library version; and the encoders the cases
use to write a format with one thing wrong."""

from __future__ import annotations

import base64
import io
import json
import math
import struct
from typing import Callable

import numpy as np

TRIANGLES = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                      [[0, 0, 1], [1, 0, 1], [0, 1, 1]],
                      [[1, 1, 0], [2, 1, 0], [1, 2, 0.5]]], np.float32)


# ---------------------------------------------------------------------------------------------
# Valid seed files, one per format


def npy_bytes(array: np.ndarray, fortran: bool = False) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, np.asfortranarray(array) if fortran else array, allow_pickle=False)
    return buffer.getvalue()


def obj_text(triangles=TRIANGLES, vertex=None) -> str:
    vertex = vertex or (lambda i, v: f"v {v[0]:.6g} {v[1]:.6g} {v[2]:.6g}")
    flat = triangles.reshape(-1, 3)
    lines = ["# PLOC Lab stress seed", *(vertex(i, v) for i, v in enumerate(flat))]
    lines += [f"f {3 * t + 1} {3 * t + 2} {3 * t + 3}" for t in range(len(triangles))]
    return "\n".join(lines) + "\n"


def ply_header(fmt: str, vertices: int, faces: int) -> str:
    return (f"ply\nformat {fmt} 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n")


def ply_ascii(triangles=TRIANGLES) -> str:
    flat = triangles.reshape(-1, 3)
    rows = [f"{v[0]:.6g} {v[1]:.6g} {v[2]:.6g}" for v in flat]
    rows += [f"3 {3 * t} {3 * t + 1} {3 * t + 2}" for t in range(len(triangles))]
    return ply_header("ascii", len(flat), len(triangles)) + "\n".join(rows) + "\n"


def ply_binary(triangles=TRIANGLES) -> bytes:
    flat = np.asarray(triangles, "<f4").reshape(-1, 3)
    faces = b"".join(struct.pack("<B3i", 3, 3 * t, 3 * t + 1, 3 * t + 2) for t in range(len(triangles)))
    return ply_header("binary_little_endian", len(flat), len(triangles)).encode() + flat.tobytes() + faces


def stl_ascii(triangles=TRIANGLES) -> str:
    lines = ["solid seed"]
    for t in np.asarray(triangles, np.float64):
        lines += ["facet normal 0 0 1", " outer loop", *(f"  vertex {v[0]:.6g} {v[1]:.6g} {v[2]:.6g}" for v in t),
                  " endloop", "endfacet"]
    return "\n".join(lines + ["endsolid seed"]) + "\n"


def stl_binary(triangles=TRIANGLES, count: int | None = None) -> bytes:
    body = b"".join(struct.pack("<3f", 0, 0, 1) + np.asarray(t, "<f4").tobytes() + b"\0\0" for t in triangles)
    return b"PLOC Lab stress seed".ljust(80, b" ") + struct.pack("<I", len(triangles) if count is None else count) + body


def gltf_document(triangles=TRIANGLES, count: int | None = None, uri: str | None = None) -> tuple[dict, bytes]:
    """A glTF 2.0 document with one indexed triangle mesh, and its binary buffer."""
    flat = np.asarray(triangles, "<f4").reshape(-1, 3)
    indices = np.arange(len(flat), dtype="<u4")
    data = flat.tobytes() + indices.tobytes()
    buffer = {"byteLength": len(data)} if uri is None else {"byteLength": len(data), "uri": uri}
    document = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "buffers": [buffer],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": flat.nbytes},
                        {"buffer": 0, "byteOffset": flat.nbytes, "byteLength": indices.nbytes}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(flat) if count is None else count,
                       "type": "VEC3", "min": flat.min(0).tolist() if np.isfinite(flat).all() else [0, 0, 0],
                       "max": flat.max(0).tolist() if np.isfinite(flat).all() else [1, 1, 1]},
                      {"bufferView": 1, "componentType": 5125, "count": len(indices), "type": "SCALAR"}],
    }
    return document, data


def glb_bytes(triangles=TRIANGLES, count: int | None = None, length: int | None = None) -> bytes:
    document, data = gltf_document(triangles, count)
    text = json.dumps(document, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    data += b"\0" * (-len(data) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(data), b"BIN\0") + data
    total = 12 + len(chunks)
    return b"glTF" + struct.pack("<II", 2, total if length is None else length) + chunks


def gltf_text(triangles=TRIANGLES) -> str:
    document, data = gltf_document(triangles)
    document["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    return json.dumps(document)


def _gltf_edit(edit, count: int | None = None, triangles=TRIANGLES) -> bytes:
    """A .gltf with an embedded buffer, its document changed by `edit` (which edits in place)."""
    document, data = gltf_document(triangles, count)
    document["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    if edit is not None:
        edit(document)
    return json.dumps(document).encode()


def _glb_edit(edit, count: int | None = None) -> bytes:
    document, data = gltf_document(TRIANGLES, count)
    edit(document)
    text = json.dumps(document, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    data += b"\0" * (-len(data) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(data), b"BIN\0") + data
    return b"glTF" + struct.pack("<II", 2, 12 + len(chunks)) + chunks


def with_nan(value: float = math.nan, where: tuple = (1, 2, 1)) -> np.ndarray:
    t = TRIANGLES.copy()
    t[where] = value
    return t


SEEDS: dict[str, Callable[[], bytes]] = {
    "seed.obj": lambda: obj_text().encode(),
    "seed-ascii.ply": lambda: ply_ascii().encode(),
    "seed-binary.ply": ply_binary,
    "seed-ascii.stl": lambda: stl_ascii().encode(),
    "seed-binary.stl": stl_binary,
    "seed.glb": glb_bytes,
    "seed.gltf": lambda: gltf_text().encode(),
    "seed.npy": lambda: npy_bytes(TRIANGLES),
    "seed-boxes.npy": lambda: npy_bytes(np.stack([TRIANGLES.min(1), TRIANGLES.max(1)], 1)),
}


