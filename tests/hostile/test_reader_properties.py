"""Properties of the geometry readers, drawn by hypothesis: every format gives back exactly the
triangles written, the readers agree with each other, polygons, strips and fans are triangulated
as the formats define, sparse and quantized glTF accessors decode per the specification, and a
malformed ASCII STL facet is always an error naming its line."""

from __future__ import annotations

import base64
import json
import struct
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.scenes import load_scene
from ploc.reference.tools.stress.hostile import encoders

SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
COORD = st.floats(allow_nan=False, allow_infinity=False, width=32)  # every finite float32: subnormals to the largest
SOUPS = arrays(np.float32, st.tuples(st.integers(1, 12), st.just(3), st.just(3)), elements=COORD)


def _text(v) -> str:
    return repr(float(v))  # the float64 of a float32, exactly: reading it back and rounding is exact


def _obj(t: np.ndarray) -> bytes:
    flat = t.reshape(-1, 3)
    lines = [f"v {_text(x)} {_text(y)} {_text(z)}" for x, y, z in flat]
    lines += [f"f {3 * k + 1} {3 * k + 2} {3 * k + 3}" for k in range(len(t))]
    return ("\n".join(lines) + "\n").encode()


def _ply_ascii(t: np.ndarray) -> bytes:
    flat = t.reshape(-1, 3)
    rows = [" ".join(_text(c) for c in v) for v in flat] + [f"3 {3 * k} {3 * k + 1} {3 * k + 2}" for k in range(len(t))]
    return (encoders.ply_header("ascii", len(flat), len(t)) + "\n".join(rows) + "\n").encode()


def _stl_ascii(t: np.ndarray) -> bytes:
    lines = ["solid p"]
    for tri in t:
        lines += ["facet normal 0 0 1", "outer loop", *(f"vertex {' '.join(_text(c) for c in v)}" for v in tri),
                  "endloop", "endfacet"]
    return ("\n".join(lines + ["endsolid p"]) + "\n").encode()


WRITERS = {"t.obj": _obj, "a.ply": _ply_ascii, "b.ply": encoders.ply_binary, "a.stl": _stl_ascii,
           "b.stl": encoders.stl_binary, "t.glb": encoders.glb_bytes, "t.gltf": lambda t: encoders.gltf_text(t).encode()}


def _load(name: str, data: bytes) -> np.ndarray:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_bytes(data)
        return load_scene(str(path)).primitives


@SETTINGS
@given(SOUPS)
def test_every_format_gives_back_exactly_what_was_written(triangles):
    expected = triangles + np.float32(0)  # a scene holds no negative zeros
    for name, write in WRITERS.items():
        got = _load(name, write(triangles))
        assert got.tobytes() == expected.tobytes(), name


def _fan(polygon):
    return [(polygon[0], polygon[k], polygon[k + 1]) for k in range(1, len(polygon) - 1)]


POLYGONS = st.integers(3, 9).flatmap(lambda n: st.tuples(
    arrays(np.float32, (n, 3), elements=st.floats(-100, 100, width=32)),
    st.lists(st.lists(st.integers(0, n - 1), min_size=3, max_size=7), min_size=1, max_size=6)))


@SETTINGS
@given(POLYGONS)
def test_polygons_are_the_same_fans_in_obj_and_ply(case):
    vertices, faces = case
    expected = vertices[np.array([c for f in faces for c in _fan(f)])] + np.float32(0)
    obj = "".join(f"v {' '.join(_text(c) for c in v)}\n" for v in vertices) + "".join(
        "f " + " ".join(str(i + 1) for i in f) + "\n" for f in faces)
    body = b"".join(struct.pack(f"<B{len(f)}i", len(f), *f) for f in faces)
    binary = encoders.ply_header("binary_little_endian", len(vertices), len(faces)).encode() + vertices.astype("<f4").tobytes() + body
    rows = [" ".join(_text(c) for c in v) for v in vertices] + [" ".join(map(str, [len(f), *f])) for f in faces]
    ascii_ply = (encoders.ply_header("ascii", len(vertices), len(faces)) + "\n".join(rows) + "\n").encode()
    for name, data in (("p.obj", obj.encode()), ("b.ply", binary), ("a.ply", ascii_ply)):
        assert _load(name, data).tobytes() == expected.tobytes(), name


def _gltf(positions: np.ndarray, indices: np.ndarray | None, mode: int, accessor_edit=None, extra: bytes = b"") -> bytes:
    data = positions.astype("<f4").tobytes()
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": len(data)}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3"}]
    primitive = {"attributes": {"POSITION": 0}, "mode": mode}
    if indices is not None:
        raw = indices.astype("<u4").tobytes()
        views.append({"buffer": 0, "byteOffset": len(data), "byteLength": len(raw)})
        accessors.append({"bufferView": 1, "componentType": 5125, "count": len(indices), "type": "SCALAR"})
        primitive["indices"] = 1
        data += raw
    document = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [primitive]}], "bufferViews": views, "accessors": accessors}
    if accessor_edit is not None:
        data = accessor_edit(document, data)
    document["buffers"] = [{"byteLength": len(data), "uri": "data:application/octet-stream;base64,"
                            + base64.b64encode(data).decode()}]
    return json.dumps(document).encode()


STRIPS = st.integers(3, 12).flatmap(lambda n: st.tuples(
    arrays(np.float32, (n, 3), elements=st.floats(-10, 10, width=32)),
    st.lists(st.integers(0, n - 1), min_size=3, max_size=20), st.sampled_from([5, 6])))


@SETTINGS
@given(STRIPS)
def test_strips_and_fans_follow_the_specification(case):
    positions, order, mode = case
    if mode == 5:  # glTF 2.0, 3.7.2.1: p_i = {v_i, v_(i + (1 + i % 2)), v_(i + (2 - i % 2))}
        triangles = [(order[i], order[i + 1 + i % 2], order[i + 2 - i % 2]) for i in range(len(order) - 2)]
    else:  # p_i = {v_(i+1), v_(i+2), v_0}
        triangles = [(order[i + 1], order[i + 2], order[0]) for i in range(len(order) - 2)]
    expected = positions[np.array(triangles)] + np.float32(0)
    assert _load("s.gltf", _gltf(positions, np.array(order), mode)).tobytes() == expected.tobytes()


SPARSE = st.integers(3, 12).flatmap(lambda n: st.tuples(
    arrays(np.float32, (n * 3, 3), elements=st.floats(-10, 10, width=32)),
    st.sets(st.integers(0, n * 3 - 1), min_size=1, max_size=n),
    st.floats(-10, 10, width=32)))


@SETTINGS
@given(SPARSE)
def test_sparse_accessors_substitute_their_values(case):
    positions, rows, value = case
    rows = np.array(sorted(rows), "<u4")
    values = np.full((len(rows), 3), value, "<f4")

    def edit(document, data):
        document["bufferViews"] += [{"buffer": 0, "byteOffset": len(data), "byteLength": rows.nbytes},
                                    {"buffer": 0, "byteOffset": len(data) + rows.nbytes, "byteLength": values.nbytes}]
        document["accessors"][0]["sparse"] = {"count": len(rows), "indices": {"bufferView": 1, "componentType": 5125},
                                              "values": {"bufferView": 2}}
        return data + rows.tobytes() + values.tobytes()
    dense = positions.copy()
    dense[rows] = values
    expected = dense.reshape(-1, 3, 3) + np.float32(0)
    assert _load("s.gltf", _gltf(positions, None, 4, edit)).tobytes() == expected.tobytes()


QUANTIZED = st.tuples(st.integers(1, 8), st.sampled_from([(5120, "<i1"), (5121, "<u1"), (5122, "<i2"), (5123, "<u2")]),
                      st.booleans()).flatmap(lambda a: st.tuples(
                          arrays(np.dtype(a[1][1]), (a[0] * 3, 3)), st.just(a[1][0]), st.just(a[2])))


@SETTINGS
@given(QUANTIZED)
def test_integer_positions_decode_per_khr_mesh_quantization(case):
    values, component, normalized = case
    bits = 8 * values.dtype.itemsize
    c = values.astype(np.float64)
    if normalized:
        c = np.maximum(c / (2 ** (bits - 1) - 1), -1.0) if values.dtype.kind == "i" else c / (2 ** bits - 1)
    raw = values.tobytes() + b"\0" * (-values.nbytes % 4)

    def edit(document, data):
        document["bufferViews"] = [{"buffer": 0, "byteOffset": 0, "byteLength": len(raw)}]
        document["accessors"] = [{"bufferView": 0, "componentType": component, "count": len(values), "type": "VEC3",
                                  "normalized": normalized}]
        document["extensionsRequired"] = document["extensionsUsed"] = ["KHR_mesh_quantization"]
        return raw
    expected = c.astype(np.float32).reshape(-1, 3, 3) + np.float32(0)
    assert _load("q.gltf", _gltf(np.zeros((3, 3), np.float32), None, 4, edit)).tobytes() == expected.tobytes()


@SETTINGS
@given(st.integers(0, 2), st.integers(0, 2), st.sampled_from(["drop", "repeat"]))
def test_a_malformed_stl_facet_is_an_error_naming_its_line(facet, vertex, change):
    lines = _stl_ascii(encoders.TRIANGLES).decode().splitlines()
    at = 1 + facet * 7 + 2 + vertex  # 'solid', then 7 lines a facet: normal, loop, 3 vertices, endloop, endfacet
    assert lines[at].startswith("vertex")
    lines[at:at + 1] = [] if change == "drop" else [lines[at], lines[at]]
    with pytest.raises(SceneError, match=r"line \d+: "):
        _load("m.stl", ("\n".join(lines) + "\n").encode())
