"""Checks of a glTF 2.0 document before trimesh reads it: what the JSON claims must fit the file.

trimesh trusts the document: an accessor without a bufferView makes it allocate count x 24 bytes
of zeros (a 521-byte file can ask for gigabytes), a chain of nested nodes takes it super-quadratic
time, a cycle of child links never ends, and nodes that instance a mesh many times multiply its
triangles. So, checked here from the JSON alone, before any buffer is decoded:

- the document is a JSON object within MAX_JSON_BYTES and MAX_NESTING_DEPTH (archive.py);
- every accessor has a `count` that is a non-negative integer and its data in a bufferView
  (or sparse values; an accessor of only zeros is refused), with count x element size inside
  that bufferView, and every bufferView inside its buffer, and every buffer no longer than the
  bytes the file can hold (the GLB binary chunk, or a base64 data URI);
- the node hierarchy is a forest (child indices in range, one parent each, no cycle), no deeper
  than MAX_NESTING_DEPTH;
- the triangles the scenes instance (each mesh's triangles once per node that shows it) stay
  within MAX_PRIMITIVES.
Each error names the file and the accessor, view, buffer or node.
"""

from __future__ import annotations

import struct
from pathlib import Path

from ploc.reference.io.limits import MAX_JSON_BYTES, MAX_NESTING_DEPTH, MAX_PRIMITIVES

from ploc.reference.io.files import json_kind, parse_json
from ploc.reference.spec.errors import SceneError

COMPONENT_BYTES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
TYPE_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


def check_glb(file: Path, source: str) -> None:
    """The GLB header, its JSON chunk and the document it holds."""
    size = file.stat().st_size
    with open(file, "rb") as handle:
        head = handle.read(20)
        if len(head) < 12 or head[:4] != b"glTF":
            raise SceneError(f"{source}: not a GLB file (it does not start with 'glTF')")
        declared = struct.unpack_from("<I", head, 8)[0]
        if declared > size:
            raise SceneError(f"{source}: truncated GLB: the header declares {declared} bytes "
                             f"but the file has {size} bytes")
        if len(head) < 20:
            raise SceneError(f"{source}: truncated GLB: no JSON chunk")
        length, kind = struct.unpack_from("<I4s", head, 12)
        if kind != b"JSON":
            raise SceneError(f"{source}: GLB's first chunk is {kind!r}, not JSON")
        if 20 + length > size:
            raise SceneError(f"{source}: truncated GLB: the JSON chunk declares {length} bytes "
                             f"but the file has {size - 20} after the headers")
        MAX_JSON_BYTES.check(length, source, "GLB JSON chunk size", SceneError)
        text = handle.read(length)
        binary = 0
        chunk = handle.read(8)
        if len(chunk) == 8:
            binary = min(struct.unpack_from("<I", chunk)[0], max(size - 28 - length, 0))
    document = parse_json(text.rstrip(b" \0"), f"{source}: JSON chunk", SceneError)
    check_document(document, source, glb_binary=binary)


def check_gltf(file: Path, source: str) -> None:
    """A .gltf: JSON (not a binary file named .gltf) holding a document that fits its buffers."""
    with open(file, "rb") as handle:
        head = handle.read(4096).lstrip(b"\xef\xbb\xbf \t\r\n")
    # trimesh reports a non-JSON .gltf as a missing 'model.gltf', which would only confuse.
    if not head.startswith((b"{", b"[")):
        raise SceneError(f"{source}: not a glTF file (.gltf is JSON; binary glTF is .glb)")
    MAX_JSON_BYTES.check(file.stat().st_size, source, "glTF JSON size", SceneError)
    check_document(parse_json(file.read_bytes(), source, SceneError), source)


def _list(document: dict, key: str, source: str) -> list:
    value = document.get(key, [])
    if not isinstance(value, list):
        raise SceneError(f"{source}: glTF '{key}' is not a list")
    for i, item in enumerate(value):
        if not isinstance(item, dict):
            raise SceneError(f"{source}: glTF {key}[{i}] is not an object")
    return value


def _int(item: dict, key: str, where: str, source: str, default=None) -> int:
    value = item.get(key, default)
    if type(value) is not int or value < 0:
        raise SceneError(f"{source}: glTF {where} '{key}' is {value!r}, not a non-negative integer")
    return value


def _index(item: dict, key: str, items: list, where: str, source: str) -> int | None:
    if key not in item:
        return None
    value = item[key]
    if type(value) is not int or not 0 <= value < len(items):
        raise SceneError(f"{source}: glTF {where} '{key}' is {value!r}, not one of the {len(items)} entries")
    return value


def check_document(document, source: str, glb_binary: int | None = None) -> None:
    if not isinstance(document, dict):
        raise SceneError(f"{source}: a glTF document is a JSON object, not {json_kind(document)}")
    buffers, views = _list(document, "buffers", source), _list(document, "bufferViews", source)
    accessors, meshes = _list(document, "accessors", source), _list(document, "meshes", source)
    nodes, scenes = _list(document, "nodes", source), _list(document, "scenes", source)
    for i, buffer in enumerate(buffers):
        length = _int(buffer, "byteLength", f"buffer {i}", source)
        uri = buffer.get("uri")
        if uri is None:
            room = glb_binary if (i == 0 and glb_binary is not None) else 0
        elif isinstance(uri, str) and uri.startswith("data:"):
            room = (len(uri) - uri.find(",") - 1) * 3 // 4
        else:
            continue  # an external file: trimesh reads (or fails to find) it with its real size
        if length > room:
            raise SceneError(f"{source}: glTF buffer {i} declares {length} bytes but the file holds {room}")
    for i, view in enumerate(views):
        b = _index(view, "buffer", buffers, f"bufferView {i}", source)
        if b is None:
            raise SceneError(f"{source}: glTF bufferView {i} names no buffer")
        end = _int(view, "byteOffset", f"bufferView {i}", source, 0) + _int(view, "byteLength", f"bufferView {i}", source)
        if end > buffers[b]["byteLength"]:
            raise SceneError(f"{source}: glTF bufferView {i} ends at byte {end}, past buffer {b} "
                             f"({buffers[b]['byteLength']} bytes)")
    for i, accessor in enumerate(accessors):
        count = _int(accessor, "count", f"accessor {i}", source)
        element = COMPONENT_BYTES.get(accessor.get("componentType"), 4) * TYPE_COMPONENTS.get(accessor.get("type"), 1)
        v = _index(accessor, "bufferView", views, f"accessor {i}", source)
        if v is None:
            if "sparse" not in accessor:
                raise SceneError(f"{source}: glTF accessor {i} has no bufferView and no sparse values "
                                 f"(its {count} elements would all be zero)")
            sparse = accessor["sparse"]
            if not isinstance(sparse, dict) or _int(sparse, "count", f"accessor {i} sparse", source) > count:
                raise SceneError(f"{source}: glTF accessor {i} has a bad sparse block")
            MAX_PRIMITIVES.check(count // 3, source, f"accessor {i} count / 3", SceneError)
            continue
        need = _int(accessor, "byteOffset", f"accessor {i}", source, 0) + count * element
        if need > views[v]["byteLength"]:
            raise SceneError(f"{source}: glTF accessor {i} needs {need} bytes ({count} x {element}) "
                             f"but bufferView {v} holds {views[v]['byteLength']}")
    triangles = [_mesh_triangles(mesh, k, accessors, source) for k, mesh in enumerate(meshes)]
    _check_nodes(nodes, scenes, meshes, triangles, source)


def _mesh_triangles(mesh: dict, k: int, accessors: list, source: str) -> int:
    primitives = mesh.get("primitives", [])
    if not isinstance(primitives, list):
        raise SceneError(f"{source}: glTF mesh {k} 'primitives' is not a list")
    total = 0
    for p, primitive in enumerate(primitives):
        if not isinstance(primitive, dict) or not isinstance(primitive.get("attributes", {}), dict):
            raise SceneError(f"{source}: glTF mesh {k} primitive {p} is not an object with attributes")
        where = f"mesh {k} primitive {p}"
        i = _index(primitive, "indices", accessors, where, source)
        position = _index(primitive["attributes"], "POSITION", accessors, where, source)
        counted = i if i is not None else position
        if counted is not None:  # mode 4 (the default) is a triangle list; strips and fans give fewer than count
            count = accessors[counted]["count"]
            total += count // 3 if primitive.get("mode", 4) == 4 else count
    return total


def _check_nodes(nodes: list, scenes: list, meshes: list, triangles: list[int], source: str) -> None:
    parent = [-1] * len(nodes)
    for i, node in enumerate(nodes):
        _index(node, "mesh", meshes, f"node {i}", source)
        children = node.get("children", [])
        if not isinstance(children, list):
            raise SceneError(f"{source}: glTF node {i} 'children' is not a list")
        for child in children:
            if type(child) is not int or not 0 <= child < len(nodes):
                raise SceneError(f"{source}: glTF node {i} has child {child!r}, not one of the {len(nodes)} nodes")
            if parent[child] != -1 or child == i:
                raise SceneError(f"{source}: glTF node {child} has two parents or is its own child "
                                 f"(nodes {parent[child]} and {i}); node links must form a tree")
            parent[child] = i
    # One parent each: a cycle is a closed loop of parents, found by walking up from every node.
    limit = MAX_NESTING_DEPTH.value
    depth = [0] * len(nodes)
    for i in range(len(nodes)):
        chain, j = [], i
        while j != -1 and depth[j] == 0:
            chain.append(j)
            if len(chain) > len(nodes):
                raise SceneError(f"{source}: glTF node {i} is in a cycle of child links")
            j = parent[j]
        base = depth[j] if j != -1 else 0
        for offset, k in enumerate(reversed(chain), start=1):
            depth[k] = base + offset
        if depth[i] > limit:
            raise SceneError(f"{source}: glTF node {i} is nested {depth[i]} levels deep, above the limit of "
                             f"{limit} levels (set ${MAX_NESTING_DEPTH.name} to allow more)")
    shown = sum(triangles[node["mesh"]] for node in nodes if "mesh" in node) * max(len(scenes), 1)
    MAX_PRIMITIVES.check(max(shown, sum(triangles)), source, "triangles the glTF scenes instance", SceneError)
