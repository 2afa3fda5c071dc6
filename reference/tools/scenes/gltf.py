"""glTF 2.0 (.gltf JSON and .glb binary): the triangles of the default scene, nothing else.

Read with the json module and numpy, by this module and its two helpers: gltf_document.py checks
what the JSON claims before anything is read, gltf_buffers.py reads buffers (never an image:
materials, textures and images are not read at all) and decodes accessors. Here:

- the GLB container: the header's length and each chunk's length against the file, the JSON
  chunk within MAX_JSON_BYTES, the binary chunk read once;
- the scene: `scene` (else the first of `scenes`; with none, every root node; with no nodes,
  every mesh), its node trees walked with each node's transform (`matrix`, or translation,
  rotation and scale) applied to the positions in float64, then rounded once to float32;
- each primitive: TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN made triangles in the order the
  specification gives (a strip's odd triangles with their last two corners swapped, a fan's
  triangles (v[i+1], v[i+2], v[0])); points and lines are refused by name; morph targets applied
  with the node's (else the mesh's) weights;
- a UTF-8 byte-order mark before the JSON is allowed.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np

from ploc.reference.io.files import parse_json
from ploc.reference.io.limits import MAX_JSON_BYTES, MAX_PRIMITIVES
from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.scenes import gltf_buffers
from ploc.reference.tools.scenes.gltf_document import check_document, primitive_mode
from ploc.reference.tools.scenes.mesh import to_float32


def read_glb(file: Path, source: str) -> np.ndarray:
    size = file.stat().st_size
    with open(file, "rb") as handle:
        head = handle.read(20)
        if len(head) < 12 or head[:4] != b"glTF":
            raise SceneError(f"{source}: not a GLB file (it does not start with 'glTF')")
        version, declared = struct.unpack_from("<II", head, 4)
        if version != 2:
            raise SceneError(f"{source}: GLB version {version}; this reader reads glTF 2.0")
        if declared > size:
            raise SceneError(f"{source}: truncated GLB: the header declares {declared} bytes "
                             f"but the file has {size} bytes")
        if len(head) < 20:
            raise SceneError(f"{source}: truncated GLB: no JSON chunk")
        length, kind = struct.unpack_from("<I4s", head, 12)
        if kind != b"JSON":
            raise SceneError(f"{source}: GLB's first chunk is {kind!r}, not JSON")
        if 20 + length > declared:
            raise SceneError(f"{source}: truncated GLB: the JSON chunk declares {length} bytes "
                             f"but the file has {declared - 20} after the headers")
        MAX_JSON_BYTES.check(length, source, "GLB JSON chunk size", SceneError)
        text = handle.read(length)
        binary = None
        chunk = handle.read(8)
        if len(chunk) == 8:
            binary_length, binary_kind = struct.unpack_from("<I4s", chunk)
            if binary_kind == b"BIN\0":
                if 28 + length + binary_length > declared:
                    raise SceneError(f"{source}: truncated GLB: the binary chunk declares {binary_length} bytes "
                                     f"but the file has {max(declared - 28 - length, 0)} after the JSON")
                binary = handle.read(binary_length)
    document = parse_json(text.rstrip(b" \0"), f"{source}: JSON chunk", SceneError)
    check_document(document, source, glb_binary=len(binary) if binary is not None else 0)
    return read_document(document, source, file.parent, binary)


def read_gltf(file: Path, source: str) -> np.ndarray:
    with open(file, "rb") as handle:
        head = handle.read(4096).lstrip(b"\xef\xbb\xbf \t\r\n")
    if not head.startswith((b"{", b"[")):
        raise SceneError(f"{source}: not a glTF file (.gltf is JSON; binary glTF is .glb)")
    MAX_JSON_BYTES.check(file.stat().st_size, source, "glTF JSON size", SceneError)
    document = parse_json(file.read_bytes(), source, SceneError)
    check_document(document, source)
    return read_document(document, source, file.parent, None)


def read_document(document: dict, source: str, folder: Path, glb_binary: bytes | None) -> np.ndarray:
    """float32 (T, 3, 3) triangles of the default scene of a checked document."""
    buffers = gltf_buffers.Buffers(document, source, folder, glb_binary)
    meshes = document.get("meshes", [])
    pieces, total = [], 0
    for mesh_index, matrix, weights in _shown_meshes(document, source):
        for p, primitive in enumerate(meshes[mesh_index].get("primitives", [])):
            where = f"mesh {mesh_index} primitive {p}"
            triangles = _primitive(document, buffers, primitive, mesh_index, weights, where, source)
            total += len(triangles)
            MAX_PRIMITIVES.check(total, source, "triangle count", SceneError)
            if matrix is not None:
                triangles = triangles @ matrix[:3, :3].T + matrix[:3, 3]
            pieces.append(triangles)
    if not pieces or total == 0:
        raise SceneError(f"{source}: no triangles (the glTF scene shows no mesh)")
    return to_float32(np.concatenate(pieces).reshape(-1, 3, 3), source)


def _primitive(document, buffers, primitive: dict, mesh_index: int, weights, where: str, source: str) -> np.ndarray:
    mode = primitive_mode(primitive, where, source)
    attributes = primitive.get("attributes", {})
    if "POSITION" not in attributes:
        raise SceneError(f"{source}: glTF {where} has no POSITION attribute")
    points = gltf_buffers.positions(document, buffers, attributes["POSITION"], where, source)
    targets = primitive.get("targets", [])
    if targets:
        points = _morphed(document, buffers, points, targets, mesh_index, weights, where, source)
    if "indices" in primitive:
        order = gltf_buffers.indices(document, buffers, primitive["indices"], len(points), where, source)
    else:
        order = np.arange(len(points), dtype=np.int64)
    if mode == 4:
        if len(order) % 3:
            raise SceneError(f"{source}: glTF {where} has {len(order)} indices, not a multiple of 3 (TRIANGLES)")
        corners = order.reshape(-1, 3)
    elif mode == 5:  # strip: triangle i is (v[i], v[i+1], v[i+2]), odd i with its last two swapped
        corners = np.stack([order[:-2], order[1:-1], order[2:]], axis=1) if len(order) >= 3 else np.empty((0, 3), np.int64)
        corners[1::2, 1:] = corners[1::2, 2:0:-1].copy()
    else:  # fan: triangle i is (v[i+1], v[i+2], v[0])
        corners = np.stack([order[1:-1], order[2:], np.full(max(len(order) - 2, 0), order[0] if len(order) else 0)],
                           axis=1) if len(order) >= 3 else np.empty((0, 3), np.int64)
    return points[corners]


def _morphed(document, buffers, points, targets, mesh_index: int, weights, where: str, source: str) -> np.ndarray:
    if not isinstance(targets, list):
        raise SceneError(f"{source}: glTF {where} 'targets' is not a list")
    mesh = document["meshes"][mesh_index]
    weights = weights if weights is not None else mesh.get("weights", [0.0] * len(targets))
    if not isinstance(weights, list) or len(weights) != len(targets) or not all(_finite(w) for w in weights):
        raise SceneError(f"{source}: glTF {where} has {len(targets)} morph targets but weights {weights!r}")
    accessors = document.get("accessors", [])
    for k, (target, weight) in enumerate(zip(targets, weights)):
        if not isinstance(target, dict):
            raise SceneError(f"{source}: glTF {where} target {k} is not an object")
        if weight == 0 or "POSITION" not in target:
            continue
        a = target["POSITION"]
        if type(a) is not int or not 0 <= a < len(accessors):
            raise SceneError(f"{source}: glTF {where} target {k} POSITION is {a!r}, not an accessor")
        delta = gltf_buffers.positions(document, buffers, a, f"{where} target {k}", source)
        if delta.shape != points.shape:
            raise SceneError(f"{source}: glTF {where} target {k} has {len(delta)} positions, not {len(points)}")
        points = points + weight * delta
    return points


def _finite(value) -> bool:
    return type(value) in (int, float) and math.isfinite(value)


def _shown_meshes(document: dict, source: str):
    """(mesh index, world matrix or None for the identity, node weights) of each mesh the scene shows."""
    nodes, scenes = document.get("nodes", []), document.get("scenes", [])
    if "scene" in document:
        s = document["scene"]
        if type(s) is not int or not 0 <= s < len(scenes):
            raise SceneError(f"{source}: glTF 'scene' is {s!r}, not one of the {len(scenes)} scenes")
        roots = scenes[s].get("nodes", [])
    elif scenes:
        roots = scenes[0].get("nodes", [])
    elif nodes:
        children = {c for node in nodes for c in node.get("children", [])}
        roots = [i for i in range(len(nodes)) if i not in children]
    else:
        for k in range(len(document.get("meshes", []))):
            yield k, None, None
        return
    stack = [(r, None) for r in reversed(roots)]
    while stack:  # depth first, children in order (the node checks bound the depth and forbid cycles)
        i, parent = stack.pop()
        node = nodes[i]
        local = _local_matrix(node, i, source)
        world = local if parent is None else (parent if local is None else parent @ local)
        if "mesh" in node:
            yield node["mesh"], world, node.get("weights")
        stack.extend((c, world) for c in reversed(node.get("children", [])))


def _local_matrix(node: dict, i: int, source: str) -> np.ndarray | None:
    """The node's transform as a float64 4x4 matrix; None for the identity."""
    def numbers(key: str, n: int, default):
        value = node.get(key, default)
        if not isinstance(value, list) or len(value) != n or not all(_finite(v) for v in value):
            raise SceneError(f"{source}: glTF node {i} '{key}' is not {n} finite numbers")
        return value

    if "matrix" in node:
        m = np.array(numbers("matrix", 16, None), np.float64).reshape(4, 4).T  # stored column-major
        return None if np.array_equal(m, np.eye(4)) else m
    t = numbers("translation", 3, [0, 0, 0])
    x, y, z, w = numbers("rotation", 4, [0, 0, 0, 1])
    s = numbers("scale", 3, [1, 1, 1])
    if t == [0, 0, 0] and [x, y, z, w] == [0, 0, 0, 1] and s == [1, 1, 1]:
        return None
    rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = rotation * np.array(s, np.float64)
    m[:3, 3] = t
    return m
