"""Hostile scene files: every way a file can lie, and the mutations the loader fuzzers apply.

Each `HostileFile` is a file's name and bytes, plus what loading it must give: a SceneError whose
message names the file and contains the expected words, or (for files that only look odd, such
as a non-UTF-8 comment) a valid scene. `check_file` loads it under a time limit and then runs
`ploc build FILE --out OUT.bvh` on it, which must exit 2 for a bad file and leave neither OUT.bvh
nor a temporary file behind. The seed files are small valid scenes in every supported format,
written byte by byte here (not by an exporter), so the cases do not change with a library
version; `apply_edits` turns a seed into a mutant for the fuzzers (tests/stress/test_fuzz.py
draws the edits with hypothesis, `ploc stress --fuzz` with a seeded generator).
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import logging
import math
import struct
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

LOAD_BUDGET_SECONDS = 5.0  # a hostile header must fail fast, never allocate or parse its claim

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


# ---------------------------------------------------------------------------------------------
# Hostile files


@dataclass(frozen=True)
class HostileFile:
    name: str                       # the file name (its suffix picks the loader)
    what: str
    make: Callable[[], bytes | None]  # None: create a directory of that name instead of a file
    expect: tuple[str, ...] | None  # words the SceneError must hold; None: the file is valid


def _cut(text: str, marker: str) -> bytes:
    """The text up to and including the first `marker`: a file that stops mid-element."""
    return text[: text.index(marker) + len(marker)].encode()


FILES: tuple[HostileFile, ...] = (
    # .npy
    HostileFile("truncated-data.npy", "header fine, data cut short", lambda: npy_bytes(TRIANGLES)[:-7], ("truncated",)),
    HostileFile("truncated-header.npy", "cut inside the header", lambda: npy_bytes(TRIANGLES)[:30], ("header",)),
    HostileFile("garbage.npy", "random bytes", lambda: bytes(np.random.default_rng(1).integers(0, 256, 400, np.uint8)),
                ("not a .npy file",)),
    HostileFile("huge-shape.npy", "header claims 10^11 triangles",
                lambda: npy_bytes(TRIANGLES).replace(b"(3, 3, 3)", b"(100000000000, 3, 3)"), ("truncated",)),
    HostileFile("float64.npy", "float64 data", lambda: npy_bytes(TRIANGLES.astype(np.float64)), ("dtype float64",)),
    HostileFile("pickled-objects.npy", "an object array (would need pickle)",
                lambda: b"\x93NUMPY\x01\x00v\x00" + b"{'descr': '|O', 'fortran_order': False, 'shape': (3, 3, 3), }".ljust(117)
                + b"\n" + b"\x80\x04" + b"\0" * 64, ("dtype object",)),
    HostileFile("wrong-shape.npy", "(N, 4, 3)", lambda: npy_bytes(np.zeros((2, 4, 3), np.float32)), ("shape",)),
    HostileFile("no-primitives.npy", "(0, 3, 3)", lambda: npy_bytes(np.zeros((0, 3, 3), np.float32)), ("no primitives",)),
    HostileFile("nan.npy", "a NaN coordinate", lambda: npy_bytes(with_nan()), ("primitive 1", "nan")),
    HostileFile("inf.npy", "an infinite coordinate", lambda: npy_bytes(with_nan(-math.inf)), ("primitive 1", "inf")),
    HostileFile("inverted-box.npy", "a box with lo > hi",
                lambda: npy_bytes(np.array([[[0, 0, 0], [1, 1, 1]], [[2, 0, 0], [1, 1, 1]]], np.float32)), ("lo.x",)),
    HostileFile("big-endian.npy", "valid big-endian float32", lambda: npy_bytes(TRIANGLES.astype(">f4")), None),
    HostileFile("fortran-order.npy", "valid Fortran-ordered array", lambda: npy_bytes(TRIANGLES, fortran=True), None),
    HostileFile("empty.npy", "zero bytes", lambda: b"", ("empty file",)),
    # OBJ
    HostileFile("truncated.obj", "stops inside a face line", lambda: _cut(obj_text(), "f 4 5"), ("line", "face")),
    HostileFile("garbage.obj", "random bytes", lambda: bytes(np.random.default_rng(2).integers(0, 256, 400, np.uint8)), ()),
    HostileFile("nan.obj", "v nan", lambda: obj_text(vertex=lambda i, v: "v nan 0 0" if i == 4 else f"v {v[0]} {v[1]} {v[2]}").encode(),
                ("line 6", "not finite")),
    HostileFile("inf.obj", "v 0 inf 0", lambda: obj_text(vertex=lambda i, v: "v 0 inf 0" if i == 0 else f"v {v[0]} {v[1]} {v[2]}").encode(),
                ("line 2", "not finite")),
    HostileFile("overflow.obj", "a coordinate beyond float32", lambda: obj_text(
        vertex=lambda i, v: "v 1e39 0 0" if i == 2 else f"v {v[0]} {v[1]} {v[2]}").encode(), ("line 4", "overflows float32")),
    HostileFile("bad-index.obj", "a face index past the last vertex", lambda: obj_text().replace("f 7 8 9", "f 7 8 99").encode(),
                ("out of range",)),
    HostileFile("non-utf8-number.obj", "bytes 0xff 0xfe inside a coordinate",
                lambda: obj_text().encode().replace(b"v 1 0 0", b"v 1\xff\xfe 0 0", 1), ("line 3", "not a number")),
    HostileFile("non-utf8-comment.obj", "a Latin-1 comment in a valid file (valid)",
                lambda: b"# caf\xe9 cr\xe8me\n" + obj_text().encode(), None),
    HostileFile("no-faces.obj", "vertices only", lambda: b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", ("no triangles",)),
    HostileFile("empty.obj", "zero bytes", lambda: b"", ("empty file",)),
    # PLY
    HostileFile("truncated-ascii.ply", "the body stops early", lambda: _cut(ply_ascii(), "3 0 1 2"), ("truncated",)),
    HostileFile("huge-count-ascii.ply", "header claims 10^12 vertices",
                lambda: ply_ascii().replace("element vertex 9", "element vertex 1000000000000").encode(), ("truncated",)),
    HostileFile("nan-ascii.ply", "a nan coordinate", lambda: ply_ascii(with_nan()).encode(), ("line", "not finite")),
    HostileFile("truncated-binary.ply", "the body stops early", lambda: ply_binary()[:-5], ("truncated",)),
    HostileFile("huge-count-binary.ply", "header claims 10^12 vertices",
                lambda: ply_binary().replace(b"element vertex 9", b"element vertex 1000000000000"), ("truncated binary PLY",)),
    HostileFile("nan-binary.ply", "a NaN coordinate", lambda: ply_binary(with_nan()), ("primitive 1", "nan")),
    HostileFile("inf-binary.ply", "an infinite coordinate", lambda: ply_binary(with_nan(math.inf)), ("primitive 1", "inf")),
    HostileFile("no-end-header.ply", "the header never ends", lambda: ply_ascii().replace("end_header", "end").encode(),
                ("end_header",)),
    HostileFile("bad-count.ply", "element vertex abc", lambda: ply_ascii().replace("vertex 9", "vertex abc").encode(),
                ("bad count",)),
    HostileFile("non-utf8-header.ply", "0xff bytes in the header",
                lambda: ply_binary().replace(b"property float y", b"property \xff\xfe y"), ()),
    # STL
    HostileFile("truncated-binary.stl", "fewer triangles than the header counts", lambda: stl_binary()[:-20],
                ("truncated binary STL",)),
    HostileFile("huge-count-binary.stl", "header claims 2^32 - 1 triangles", lambda: stl_binary(count=2**32 - 1),
                ("truncated binary STL", "4294967295")),
    HostileFile("trailing-binary.stl", "bytes after the last triangle", lambda: stl_binary() + b"\0" * 7, ("trailing data",)),
    HostileFile("nan-binary.stl", "a NaN coordinate", lambda: stl_binary(with_nan()), ("primitive 1", "nan")),
    HostileFile("short.stl", "shorter than the binary header, not ASCII", lambda: b"\x00\x01binary?", ("not an STL file",)),
    HostileFile("nan-ascii.stl", "vertex nan", lambda: stl_ascii(with_nan()).encode(), ("line", "not finite")),
    HostileFile("truncated-ascii.stl", "stops inside a facet", lambda: _cut(stl_ascii(), "vertex 1 0 1"), ()),
    # glTF and GLB
    HostileFile("truncated.glb", "cut in the binary chunk", lambda: glb_bytes()[:-9], ("truncated GLB",)),
    HostileFile("huge-length.glb", "header claims 2 GB", lambda: glb_bytes(length=2**31), ("truncated GLB",)),
    HostileFile("garbage.glb", "random bytes", lambda: bytes(np.random.default_rng(3).integers(0, 256, 400, np.uint8)),
                ("not a GLB file",)),
    HostileFile("nan.glb", "a NaN vertex", lambda: glb_bytes(with_nan()), ("primitive 1", "nan")),
    HostileFile("huge-accessor.glb", "an accessor claims 10^9 vertices in a 100-byte buffer",
                lambda: glb_bytes(count=10**9), ()),
    HostileFile("non-utf8-json.glb", "0xff bytes in the JSON chunk's attribute name",
                lambda: glb_bytes().replace(b'"POSITION"', b'"POSI\xff\xfeON"'), ()),
    HostileFile("not-json.gltf", "a .gltf that is not JSON", lambda: b"\x00\x01 binary", ("not a glTF file",)),
    HostileFile("truncated.gltf", "JSON cut in half", lambda: gltf_text().encode()[:150], ()),
    HostileFile("missing-buffer.gltf", "its buffer file does not exist",
                lambda: json.dumps(gltf_document(uri="missing.bin")[0]).encode(), ()),
    HostileFile("nan.gltf", "a NaN vertex in the embedded buffer", lambda: gltf_text(with_nan()).encode(),
                ("primitive 1", "nan")),
    # OBJ forms the format allows (each must give all three triangles) and forbids (named by line)
    HostileFile("bom.obj", "a UTF-8 byte-order mark before the first vertex (valid)",
                lambda: b"\xef\xbb\xbf" + obj_text().encode(), None),
    HostileFile("inline-comments.obj", "comments after values (valid)",
                lambda: obj_text().replace("\nf ", " # a comment\nf ").encode(), None),
    HostileFile("tabs.obj", "tabs between tokens (valid)", lambda: obj_text().replace(" ", "\t").encode(), None),
    HostileFile("crlf.obj", "CRLF line ends (valid)", lambda: obj_text().replace("\n", "\r\n").encode(), None),
    HostileFile("slashes.obj", "v/vt/vn and v//vn face corners (valid)", lambda: (
        obj_text().replace("f 1 2 3", "f 1/1/1 2/1/1 3/1/1").replace("f 4 5 6", "f 4//1 5//1 6//1")
        + "vt 0 0\nvn 0 0 1\n").encode(), None),
    HostileFile("negative.obj", "relative (negative) indices after their vertices (valid)", lambda: "".join(
        f"v {v[0]:.6g} {v[1]:.6g} {v[2]:.6g}\n" + ("f -3 -2 -1\n" if i % 3 == 2 else "")
        for i, v in enumerate(TRIANGLES.reshape(-1, 3))).encode(), None),
    HostileFile("continuation.obj", "a line continued with a backslash (valid)",
                lambda: obj_text().replace("f 1 2 3", "f 1 2 \\\n3").encode(), None),
    HostileFile("zero-index.obj", "f 0 1 2 (OBJ indices start at 1)", lambda: obj_text().replace("f 1 2 3", "f 0 1 2").encode(),
                ("line 11", "index 0")),
    HostileFile("negative-first.obj", "a negative index before any vertex", lambda: ("f -1 -2 -3\n" + obj_text()).encode(),
                ("line 1", "before the first vertex")),
    HostileFile("two-coordinates.obj", "a vertex with two coordinates", lambda: obj_text(
        vertex=lambda i, v: "v 1 2" if i == 3 else f"v {v[0]} {v[1]} {v[2]}").encode(), ("line 5", "2 values, needs 3")),
    HostileFile("two-corners.obj", "a face with two vertices", lambda: obj_text().replace("f 1 2 3", "f 1 2").encode(),
                ("line 11", "2 vertices")),
    HostileFile("four-slashes.obj", "a face corner 1/2/3/4", lambda: obj_text().replace("f 1 2 3", "f 1/2/3/4 2 3").encode(),
                ("line 11", "1/2/3/4")),
    HostileFile("underscore.obj", "1_000 (Python reads it, OBJ does not)", lambda: obj_text().replace("f 1 2 3", "f 1_0 2 3").encode(),
                ("line 11", "1_0")),
    HostileFile("hex-float.obj", "a hexadecimal float", lambda: obj_text(
        vertex=lambda i, v: "v 0x1p3 0 0" if i == 0 else f"v {v[0]} {v[1]} {v[2]}").encode(), ("line 2", "not a number")),
    # Headers and documents over their limits
    HostileFile("huge-header.ply", "a header comment over 1 MB (PLOC_MAX_HEADER_BYTES)",
                lambda: ply_ascii().replace("format ascii 1.0\n", "format ascii 1.0\ncomment " + "x" * (1 << 20) + "\n").encode(),
                ("end_header", "PLOC_MAX_HEADER_BYTES")),
    HostileFile("huge-header.npy", "a .npy header over numpy's 10000 bytes",
                lambda: b"\x93NUMPY\x01\x00" + (20000).to_bytes(2, "little") + b" " * 20000, ("header",)),
    HostileFile("no-bufferview.gltf", "an accessor of 10^9 vertices with no data (would be zeros)",
                lambda: _gltf_edit(lambda d: d["accessors"][0].pop("bufferView") and None, count=10**9),
                ("accessor 0", "no bufferView")),
    HostileFile("no-bufferview.glb", "the same in a GLB", lambda: _glb_edit(lambda d: d["accessors"][0].pop("bufferView") and None,
                                                                             count=10**9), ("accessor 0", "no bufferView")),
    HostileFile("accessor-past-view.gltf", "an accessor larger than its bufferView", lambda: _gltf_edit(None, count=10**6),
                ("accessor 0", "bufferView 0")),
    HostileFile("node-chain.gltf", "3000 nested nodes (MAX_NESTING_DEPTH)", lambda: _gltf_edit(
        lambda d: d.update(nodes=[{"children": [i + 1]} for i in range(2999)] + [{"mesh": 0}])), ("nested", "PLOC_MAX_NESTING_DEPTH")),
    HostileFile("node-cycle.gltf", "child links that form a cycle", lambda: _gltf_edit(
        lambda d: d.update(nodes=[{"mesh": 0, "children": [1]}, {"children": [2]}, {"children": [1]}])), ("node",)),
    HostileFile("node-self.gltf", "a node that is its own child", lambda: _gltf_edit(
        lambda d: d.update(nodes=[{"mesh": 0, "children": [0]}])), ("node 0",)),
    HostileFile("child-out-of-range.gltf", "a child index past the nodes", lambda: _gltf_edit(
        lambda d: d.update(nodes=[{"mesh": 0, "children": [7]}])), ("node 0", "child 7")),
    HostileFile("instanced.gltf", "20000 nodes instancing one mesh (PLOC_MAX_PRIMITIVES)", lambda: _gltf_edit(
        lambda d: d.update(nodes=[{"mesh": 0} for _ in range(20000)], scenes=[{"nodes": list(range(20000))}]),
        triangles=np.tile(TRIANGLES, (1000, 1, 1))), ("PLOC_MAX_PRIMITIVES",)),
    HostileFile("buffer-past-file.glb", "a buffer longer than the binary chunk", lambda: _glb_edit(
        lambda d: d["buffers"][0].update(byteLength=10**9)), ("buffer 0",)),
    HostileFile("broken-json.gltf", "JSON that does not parse", lambda: b'{"asset": {"version": "2.0"}, "nodes": [', ("not valid JSON",)),
    HostileFile("deep-json.gltf", "JSON nested 100000 deep", lambda: b'{"a":' + b"[" * 100000 + b"]" * 100000 + b"}",
                ("nesting depth",)),
    HostileFile("list.gltf", "a JSON list, not a document", lambda: b"[1, 2, 3]", ("JSON object",)),
    HostileFile("count-string.gltf", "an accessor count that is a string", lambda: _gltf_edit(
        lambda d: d["accessors"][0].update(count="9")), ("accessor 0", "count")),
    # Paths
    HostileFile("folder.obj", "a directory named like a scene", lambda: None, ("is a directory",)),
    HostileFile("scene.xyz", "an unsupported extension", lambda: b"1 2 3\n", ("unsupported file type",)),
)


# ---------------------------------------------------------------------------------------------
# Checking a file: the loader, then the command line


@dataclass
class FileOutcome:
    name: str
    ok: bool
    message: str         # the SceneError's message, or what went wrong
    seconds: float
    output_left: bool    # did `ploc build --out` leave a file (or a temporary) behind?

    def to_json(self) -> dict:
        return dict(self.__dict__)


def write_case(case: HostileFile, folder: Path) -> Path:
    path = folder / case.name
    data = case.make()
    if data is None:
        path.mkdir(exist_ok=True)
    else:
        path.write_bytes(data)
    return path


def check_file(case: HostileFile, folder: Path | None = None, cli: Callable[[list[str]], int] | None = None) -> FileOutcome:
    """Load `case` and run `ploc build` on it through `cli` (the CLI's `main`, which the tools
    layer may not import itself); ok when both behave as the case expects."""
    with contextlib.ExitStack() as stack:
        if folder is None:
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="ploc-hostile-")))
        path = write_case(case, folder)
        ok, message, seconds = _load(path, case.expect)
        if cli is None:
            return FileOutcome(case.name, ok, message, seconds, False)
        code, left = _cli_build(path, folder, cli)
        expected_code = 0 if case.expect is None else 2
        if code != expected_code:
            ok, message = False, f"ploc build exited {code}, expected {expected_code}: {message}"
        if left != (case.expect is None):
            ok = False
            message = ("ploc build left output behind for a bad file" if left else "ploc build wrote no BVH") + f": {message}"
        return FileOutcome(case.name, ok, message, seconds, left and case.expect is not None)


def _load(path: Path, expect) -> tuple[bool, str, float]:
    from ploc.reference.spec.errors import SceneError
    from ploc.reference.tools.scenes import load_scene

    start = time.perf_counter()
    try:
        scene = load_scene(str(path))
    except SceneError as error:
        seconds = time.perf_counter() - start
        text = str(error)
        if expect is None:
            return False, f"a valid file was rejected: {text}", seconds
        missing = [word for word in (str(path), *expect) if word not in text]
        if missing:
            return False, f"the error lacks {missing}: {text}", seconds
        if seconds > LOAD_BUDGET_SECONDS:
            return False, f"took {seconds:.1f} s to reject: {text}", seconds
        return True, text, seconds
    except Exception as error:  # anything but a SceneError is a crash of the loader
        return False, f"crashed: {type(error).__name__}: {error}", time.perf_counter() - start
    seconds = time.perf_counter() - start
    if expect is not None:
        return False, f"loaded {len(scene)} primitives, expected an error with {list(expect)}", seconds
    return True, f"loaded {len(scene)} {scene.kind}", seconds


def _cli_build(path: Path, folder: Path, main: Callable[[list[str]], int]) -> tuple[int, bool]:
    """Exit code of `ploc build PATH --out OUT.bvh --json`, and whether any output is left."""
    out = folder / f"{path.name}.out.bvh"
    before = set(folder.iterdir())
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            code = main(["build", str(path), "--impl", "vectorized", "--out", str(out), "--json", "--no-metrics"])
        except SystemExit as exit_:
            code = exit_.code if isinstance(exit_.code, int) else 1
    created = set(folder.iterdir()) - before
    for leftover in created:
        leftover.unlink()
    return code, bool(created)


# ---------------------------------------------------------------------------------------------
# Mutations for fuzzing: (operation, position in [0, 1), payload) edits applied in order


EDIT_OPERATIONS = ("flip", "delete", "insert", "repeat", "truncate")


def apply_edits(data: bytes, edits: list[tuple[str, float, bytes]]) -> bytes:
    """Apply byte-level edits: flip one byte, delete or insert a run, repeat a slice, truncate."""
    out = bytearray(data)
    for operation, where, payload in edits:
        i = min(int(where * len(out)), max(len(out) - 1, 0))
        if operation == "flip" and out:
            out[i] ^= payload[0] if payload else 0xFF
        elif operation == "delete":
            del out[i:i + max(len(payload), 1)]
        elif operation == "insert":
            out[i:i] = payload
        elif operation == "repeat":
            out[i:i] = bytes(out[i:i + 1 + len(payload) * 4]) * 3
        elif operation == "truncate":
            del out[i:]
    return bytes(out)


def fuzz_outcome(name: str, data: bytes, folder: Path) -> tuple[bool, str | None]:
    """(loaded, problem): problem is None when a mutant of seed `name` either loads and builds a
    valid tree or gives a SceneError; otherwise it says what went wrong."""
    from ploc.reference.tools.build import build
    from ploc.reference.spec.errors import SceneError
    from ploc.reference.tools.scenes import load_scene
    from ploc.reference.spec.validate import validate

    path = folder / f"mutant{Path(name).suffix}"
    path.write_bytes(data)
    start = time.perf_counter()
    try:
        scene = load_scene(str(path))
    except SceneError:
        scene = None
    except Exception as error:
        return False, f"{name} mutant crashed the loader: {type(error).__name__}: {error}"
    if time.perf_counter() - start > LOAD_BUDGET_SECONDS:
        return scene is not None, f"{name} mutant took {time.perf_counter() - start:.1f} s to load"
    if scene is not None:
        result = build(scene, impl="vectorized")
        verdict = validate(result.bvh, scene.boxes)
        if not verdict.valid:
            return True, f"{name} mutant loaded but built an invalid tree: {verdict}"
    return scene is not None, None


@contextlib.contextmanager
def quiet_trimesh():
    """trimesh logs a traceback for some files it then loads anyway; mutants make thousands."""
    logger = logging.getLogger("trimesh")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def fuzz(seconds: float, seed: int = 0) -> dict:
    """Mutate the seed files for `seconds`; returns counts and the distinct problems found."""
    rng = np.random.default_rng(seed)
    names = sorted(SEEDS)
    seeds = {name: SEEDS[name]() for name in names}
    counts = {"mutants": 0, "loaded": 0, "problems": [], "seconds": seconds, "seed": seed}
    deadline = time.perf_counter() + seconds
    with tempfile.TemporaryDirectory(prefix="ploc-fuzz-") as tmp, quiet_trimesh():
        while time.perf_counter() < deadline:
            name = names[rng.integers(len(names))]
            edits = [(EDIT_OPERATIONS[rng.integers(len(EDIT_OPERATIONS) - 1 if rng.random() < 0.9 else len(EDIT_OPERATIONS))],
                      float(rng.random()), bytes(rng.integers(0, 256, rng.integers(1, 9), np.uint8)))
                     for _ in range(rng.integers(1, 5))]
            loaded, problem = fuzz_outcome(name, apply_edits(seeds[name], edits), Path(tmp))
            counts["mutants"] += 1
            counts["loaded"] += loaded
            if problem and problem not in counts["problems"]:
                counts["problems"].append(problem)
    return counts
