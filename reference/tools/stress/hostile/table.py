"""The table of hostile scene files: every way a file can lie, and what loading it must give."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ploc.reference.tools.stress.hostile.encoders import (
    TRIANGLES, _gltf_edit, _glb_edit, glb_bytes, gltf_document, gltf_text, npy_bytes, obj_text, ply_ascii, ply_binary,
    stl_ascii, stl_binary, with_nan)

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


