"""Checks of a glTF 2.0 document from its JSON alone, before any buffer is read or decoded.

What the JSON claims must fit the file: a hostile document asks for far more than it holds (an
accessor without a bufferView would be count x 12 bytes of zeros, a 521-byte file can ask for
gigabytes), nests nodes deep or in cycles, or instances one mesh many times. So:

- the document is a JSON object within MAX_JSON_BYTES and MAX_NESTING_DEPTH;
- `extensionsRequired` names only extensions this reader implements (KHR_mesh_quantization) or
  ones that change only how a surface looks (materials, textures, lights), never its positions;
- every accessor has a `count` that is a non-negative integer within PLOC_MAX_VERTICES and its
  data in a bufferView (or sparse values; an accessor of only zeros is refused), with its
  elements (at the view's byteStride) inside that bufferView, and every bufferView inside its
  buffer, and every embedded buffer no longer than the bytes the file holds (the GLB binary chunk,
  or a base64 data URI);
- the node hierarchy is a forest (child indices in range, one parent each, no cycle), no deeper
  than MAX_NESTING_DEPTH;
- the triangles the scenes instance (each mesh's triangles once per node that shows it) stay
  within MAX_PRIMITIVES.
Each error names the file and the accessor, view, buffer, node or extension.
"""

from __future__ import annotations

from ploc.reference.io.files import json_kind
from ploc.reference.io.limits import MAX_NESTING_DEPTH, MAX_PRIMITIVES, MAX_VERTICES
from ploc.reference.spec.errors import SceneError

COMPONENT_BYTES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
TYPE_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
IMPLEMENTED = {"KHR_mesh_quantization"}
# Extensions that change only the look of a surface: a reader of positions implements them by
# not reading what they change.
APPEARANCE_PREFIXES = ("KHR_materials_", "KHR_texture_", "EXT_texture_", "KHR_lights_", "EXT_lights_")


def check_document(document, source: str, glb_binary: int | None = None) -> None:
    if not isinstance(document, dict):
        raise SceneError(f"{source}: a glTF document is a JSON object, not {json_kind(document)}")
    _check_extensions(document, source)
    buffers, views = list_of(document, "buffers", source), list_of(document, "bufferViews", source)
    accessors, meshes = list_of(document, "accessors", source), list_of(document, "meshes", source)
    nodes, scenes = list_of(document, "nodes", source), list_of(document, "scenes", source)
    for i, buffer in enumerate(buffers):
        length = integer(buffer, "byteLength", f"buffer {i}", source)
        uri = buffer.get("uri")
        if uri is None:
            room = glb_binary if (i == 0 and glb_binary is not None) else 0
        elif not isinstance(uri, str):
            raise SceneError(f"{source}: glTF buffer {i} 'uri' is {json_kind(uri)}, not a string")
        elif uri.startswith("data:"):
            room = (len(uri) - uri.find(",") - 1) * 3 // 4
        else:
            continue  # an external file: its size is checked when it is opened
        if length > room:
            raise SceneError(f"{source}: glTF buffer {i} declares {length} bytes but the file holds {room}")
    for i, view in enumerate(views):
        b = index(view, "buffer", buffers, f"bufferView {i}", source)
        if b is None:
            raise SceneError(f"{source}: glTF bufferView {i} names no buffer")
        end = integer(view, "byteOffset", f"bufferView {i}", source, 0) + integer(view, "byteLength", f"bufferView {i}", source)
        if end > buffers[b]["byteLength"]:
            raise SceneError(f"{source}: glTF bufferView {i} ends at byte {end}, past buffer {b} "
                             f"({buffers[b]['byteLength']} bytes)")
        if "byteStride" in view:
            stride = integer(view, "byteStride", f"bufferView {i}", source)
            if not 4 <= stride <= 252 or stride % 4:
                raise SceneError(f"{source}: glTF bufferView {i} 'byteStride' is {stride}, not a multiple of 4 "
                                 f"from 4 to 252")
    for i, accessor in enumerate(accessors):
        _check_accessor(accessor, i, views, source)
    triangles = [_mesh_triangles(mesh, k, accessors, source) for k, mesh in enumerate(meshes)]
    _check_nodes(nodes, scenes, meshes, triangles, source)


def _check_extensions(document: dict, source: str) -> None:
    required = document.get("extensionsRequired", [])
    if not isinstance(required, list) or not all(isinstance(name, str) for name in required):
        raise SceneError(f"{source}: glTF 'extensionsRequired' is not a list of names")
    for name in required:
        if name not in IMPLEMENTED and not name.startswith(APPEARANCE_PREFIXES):
            raise SceneError(f"{source}: the glTF file requires extension {name!r}, which this reader does not "
                             f"implement (it reads {', '.join(sorted(IMPLEMENTED))} and ignores appearance-only ones)")


def element_bytes(accessor: dict, i: int, source: str) -> tuple[int, int]:
    """(bytes of one component, components of one element) of an accessor, checked."""
    component, kind = accessor.get("componentType"), accessor.get("type")
    if component not in COMPONENT_BYTES:
        raise SceneError(f"{source}: glTF accessor {i} 'componentType' is {component!r}, not one of "
                         f"{sorted(COMPONENT_BYTES)}")
    if kind not in TYPE_COMPONENTS:
        raise SceneError(f"{source}: glTF accessor {i} 'type' is {kind!r}, not one of {sorted(TYPE_COMPONENTS)}")
    return COMPONENT_BYTES[component], TYPE_COMPONENTS[kind]


def _check_accessor(accessor: dict, i: int, views: list, source: str) -> None:
    count = integer(accessor, "count", f"accessor {i}", source)
    size, components = element_bytes(accessor, i, source)
    v = index(accessor, "bufferView", views, f"accessor {i}", source)
    offset = integer(accessor, "byteOffset", f"accessor {i}", source, 0)
    if "sparse" in accessor:
        _check_sparse(accessor["sparse"], i, count, size * components, views, source)
    elif v is None:
        raise SceneError(f"{source}: glTF accessor {i} has no bufferView and no sparse values "
                         f"(its {count} elements would all be zero)")
    MAX_VERTICES.check(count, source, f"glTF accessor {i} count", SceneError)
    if v is None or count == 0:
        return
    stride = views[v].get("byteStride", size * components)
    need = offset + stride * (count - 1) + size * components
    if offset % size:
        raise SceneError(f"{source}: glTF accessor {i} 'byteOffset' {offset} is not a multiple of its "
                         f"component size {size}")
    if need > views[v]["byteLength"]:
        raise SceneError(f"{source}: glTF accessor {i} needs {need} bytes ({count} x {size * components}) "
                         f"but bufferView {v} holds {views[v]['byteLength']}")


def _check_sparse(sparse, i: int, count: int, element: int, views: list, source: str) -> None:
    where = f"accessor {i} sparse"
    if not isinstance(sparse, dict) or not isinstance(sparse.get("indices"), dict) \
            or not isinstance(sparse.get("values"), dict):
        raise SceneError(f"{source}: glTF {where} is not an object with 'indices' and 'values'")
    n = integer(sparse, "count", where, source)
    if not 1 <= n <= count:
        raise SceneError(f"{source}: glTF {where} 'count' is {n}, not from 1 to the accessor's {count}")
    indices, values = sparse["indices"], sparse["values"]
    if indices.get("componentType") not in (5121, 5123, 5125):
        raise SceneError(f"{source}: glTF {where} indices 'componentType' is {indices.get('componentType')!r}, "
                         f"not an unsigned integer type (5121, 5123, 5125)")
    for part, size in ((indices, COMPONENT_BYTES[indices["componentType"]]), (values, element)):
        name = "indices" if part is indices else "values"
        v = index(part, "bufferView", views, f"{where} {name}", source)
        if v is None:
            raise SceneError(f"{source}: glTF {where} {name} names no bufferView")
        need = integer(part, "byteOffset", f"{where} {name}", source, 0) + n * size
        if need > views[v]["byteLength"]:
            raise SceneError(f"{source}: glTF {where} {name} need {need} bytes but bufferView {v} holds "
                             f"{views[v]['byteLength']}")


def list_of(document: dict, key: str, source: str) -> list:
    value = document.get(key, [])
    if not isinstance(value, list):
        raise SceneError(f"{source}: glTF '{key}' is not a list")
    for i, item in enumerate(value):
        if not isinstance(item, dict):
            raise SceneError(f"{source}: glTF {key}[{i}] is not an object")
    return value


def integer(item: dict, key: str, where: str, source: str, default=None) -> int:
    value = item.get(key, default)
    if type(value) is not int or value < 0:
        raise SceneError(f"{source}: glTF {where} '{key}' is {value!r}, not a non-negative integer")
    return value


def index(item: dict, key: str, items: list, where: str, source: str) -> int | None:
    if key not in item:
        return None
    value = item[key]
    if type(value) is not int or not 0 <= value < len(items):
        raise SceneError(f"{source}: glTF {where} '{key}' is {value!r}, not one of the {len(items)} entries")
    return value


# Triangles a primitive's mode makes of n indices (or vertices); None: a mode of no triangles.
MODE_NAMES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP", 4: "TRIANGLES",
              5: "TRIANGLE_STRIP", 6: "TRIANGLE_FAN"}
TRIANGLES_OF = {4: lambda n: n // 3, 5: lambda n: max(n - 2, 0), 6: lambda n: max(n - 2, 0)}


def primitive_mode(primitive: dict, where: str, source: str) -> int:
    mode = primitive.get("mode", 4)
    if type(mode) is not int or mode not in MODE_NAMES:
        raise SceneError(f"{source}: glTF {where} 'mode' is {mode!r}, not a primitive mode (0 to 6)")
    if mode not in TRIANGLES_OF:
        raise SceneError(f"{source}: glTF {where} has mode {mode} ({MODE_NAMES[mode]}), which makes no "
                         f"triangles; a BVH is built over TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN only")
    return mode


def _mesh_triangles(mesh: dict, k: int, accessors: list, source: str) -> int:
    primitives = mesh.get("primitives", [])
    if not isinstance(primitives, list):
        raise SceneError(f"{source}: glTF mesh {k} 'primitives' is not a list")
    total = 0
    for p, primitive in enumerate(primitives):
        if not isinstance(primitive, dict) or not isinstance(primitive.get("attributes", {}), dict):
            raise SceneError(f"{source}: glTF mesh {k} primitive {p} is not an object with attributes")
        where = f"mesh {k} primitive {p}"
        mode = primitive_mode(primitive, where, source)
        i = index(primitive, "indices", accessors, where, source)
        position = index(primitive["attributes"], "POSITION", accessors, where, source)
        counted = i if i is not None else position
        if counted is not None:
            total += TRIANGLES_OF[mode](accessors[counted]["count"])
    return total


def _check_nodes(nodes: list, scenes: list, meshes: list, triangles: list[int], source: str) -> None:
    parent = [-1] * len(nodes)
    for i, node in enumerate(nodes):
        index(node, "mesh", meshes, f"node {i}", source)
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
    for s, scene in enumerate(scenes):
        roots = scene.get("nodes", [])
        if not isinstance(roots, list) or any(type(r) is not int or not 0 <= r < len(nodes) for r in roots):
            raise SceneError(f"{source}: glTF scene {s} 'nodes' is not a list of node indices")
        if any(parent[r] != -1 for r in roots):
            raise SceneError(f"{source}: glTF scene {s} lists a node that has a parent; scene nodes are roots")
    shown = sum(triangles[node["mesh"]] for node in nodes if "mesh" in node)
    MAX_PRIMITIVES.check(max(shown, sum(triangles)), source, "triangles the glTF scenes instance", SceneError)
