"""Hostile inputs of the geometry-only readers and the last one-line errors: each reader attacked
with what a general mesh library got wrong (textures opened, FIFOs read, modes and accessors
ignored, lines unchecked), what costs memory before a limit applies, values at the integer and
float edges, names and URIs reaching outside, a file one reader accepts and another refuses, and
the option values and trace contents that ended in "internal error".
"""

from __future__ import annotations

import base64
import json
import os
import struct
from pathlib import Path

import numpy as np

from ploc.reference.tools.stress.hostile import encoders
from ploc.reference.tools.stress.hostile.encoders import TRIANGLES, obj_text, ply_ascii, ply_header, stl_ascii, stl_binary
from tests.hostile.harness import Case, rewrite_archive

BUILD = ("--impl", "vectorized", "--json", "--no-metrics")
VALID = ('"valid": true',)


def _scene(name: str, data: bytes | str, extra: tuple = ()):
    def setup(folder: Path) -> list[str]:
        path = folder / name
        path.write_bytes(data.encode() if isinstance(data, str) else data)
        return ["build", str(path), *BUILD, *extra]
    return setup


def _bad(id_: str, reader: str, name: str, data, words, **kw) -> Case:
    return Case(id_, reader, _scene(name, data), words=tuple(words), **kw)


def _good(id_: str, reader: str, name: str, data, primitives: int, **kw) -> Case:
    return Case(id_, reader, _scene(name, data), code=0, words=(*VALID, f'"leaf_count": {primitives},'), **kw)


# ---------------------------------------------------------------------------------------------
# OBJ


def _obj_with(line: str) -> str:
    return obj_text() + line + "\n"


def _continued(lines: int, per_line: int = 50) -> str:
    """One face continued over `lines` lines of `per_line` corners each (100 bytes a line): joining
    them by repeated concatenation would copy the statement once per line, quadratic in its size."""
    line = " 1 2" * (per_line // 2)
    return "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3" + f"{line} \\\n" * lines + "1 2 3\n"


OBJ = [
    _bad("obj-index-30-digits", "scene:obj", "big.obj", _obj_with("f 1 2 " + "9" * 30), ("line 14", "out of range")),
    _bad("obj-index-2-63", "scene:obj", "big.obj", _obj_with(f"f 1 2 {2**63}"), ("line 14", "out of range")),
    _bad("obj-index-minus-2-63", "scene:obj", "neg.obj", _obj_with(f"f 1 2 -{2**63}"), ("line 14", "before the first")),
    _bad("obj-face-line-20mb", "scene:obj", "long.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf" + " 1 2 3" * 3_500_000 + "\n",
         ("line 4", "longer than the limit", "PLOC_MAX_LINE_BYTES"), max_mb=8),
    _bad("obj-vertex-limit", "scene:obj", "verts.obj", "v 1 2 3\n" * 1_000_000 + "f 1 2 3\n",
         ("vertex count 1001", "PLOC_MAX_VERTICES"), env={"PLOC_MAX_VERTICES": "1000"}, max_mb=8),
    _good("obj-continuation-1000-lines", "scene:obj", "cont.obj", _continued(1000), 50_004),
    _bad("obj-continuation-past-the-limit", "scene:obj", "cont.obj", _continued(12_000, 100),
         ("line 4", "longer than the limit"), max_mb=16, max_seconds=5),
    _good("obj-mtllib-never-opened", "scene:obj", "m.obj", "mtllib /dev/zero\nusemtl x\n" + obj_text(), 3),
    _good("obj-float32-max", "scene:obj", "max.obj", obj_text().replace("v 1 0 0", "v 3.4028234e38 0 0", 1), 3),
    _bad("obj-beyond-float32", "scene:obj", "over.obj", obj_text().replace("v 1 0 0", "v 3.5e38 0 0", 1),
         ("line 3", "overflows float32")),
    _good("obj-subnormal", "scene:obj", "sub.obj", obj_text().replace("v 1 0 0", "v 1e-45 0 0", 1), 3),
    _bad("obj-ply-renamed", "scene:obj", "model.obj", ply_ascii(), ("no triangles",)),
]


# ---------------------------------------------------------------------------------------------
# PLY


def _ply_mixed_binary() -> bytes:
    """4 vertices, a triangle and a quad (a valid PLY of faces of two sizes)."""
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], "<f4")
    faces = struct.pack("<B3i", 3, 0, 1, 2) + struct.pack("<B4i", 4, 0, 1, 2, 3)
    return ply_header("binary_little_endian", 4, 2).encode() + v.tobytes() + faces


def _ply_rows(vertices: list[str], faces: list[str], header_extra: str = "", index_type: str = "int") -> str:
    header = ply_header("ascii", len(vertices), len(faces)).replace("format ascii 1.0\n", f"format ascii 1.0\n{header_extra}")
    return header.replace("list uchar int", f"list uchar {index_type}") + "\n".join(vertices + faces) + "\n"


SQUARE = ["0 0 0", "1 0 0", "1 1 0", "0 1 0"]
PLY = [
    _good("ply-texturefile-comment", "scene:ply", "scan.ply",
          ply_ascii().replace("format ascii 1.0\n", "format ascii 1.0\ncomment TextureFile missing.png\n"), 3),
    _good("ply-texturefile-comment-binary", "scene:ply", "scan.ply", encoders.ply_binary().replace(
        b"format binary_little_endian 1.0\n", b"format binary_little_endian 1.0\ncomment TextureFile /dev/zero\n"), 3),
    _good("ply-binary-triangles-and-quads", "scene:ply", "mixed.ply", _ply_mixed_binary(), 3),
    _good("ply-ascii-triangles-and-quads", "scene:ply", "mixed.ply", _ply_rows(SQUARE, ["3 0 1 2", "4 0 1 2 3"]), 3),
    _bad("ply-index-1.9", "scene:ply", "frac.ply", _ply_rows(SQUARE, ["3 0 1.9 2"]), ("line 14", "malformed")),
    _bad("ply-face-of-two", "scene:ply", "two.ply", _ply_rows(SQUARE, ["2 0 1"]), ("line 14", "at least 3")),
    _bad("ply-uchar-300", "scene:ply", "u.ply", _ply_rows(SQUARE, ["3 0 1 2"], index_type="uchar").replace("3 0 1 2", "3 0 1 300"),
         ("line 14", "malformed")),
    _bad("ply-float-indices", "scene:ply", "f.ply", _ply_rows(SQUARE, ["3 0 1 2"], index_type="float"), ("not integers",)),
    _bad("ply-extra-value", "scene:ply", "x.ply", _ply_rows(SQUARE, ["3 0 1 2 7"]), ("line 14", "end-of-line")),
    _bad("ply-row-2mb", "scene:ply", "long.ply", _ply_rows(["0 0 0" + " 1" * 1_100_000, *SQUARE[1:]], ["3 0 1 2"]),
         ("line 10", "longer than the limit"), max_mb=16),
    _bad("ply-vertex-limit", "scene:ply", "v.ply", ply_ascii(), ("PLY vertex count 9", "PLOC_MAX_VERTICES"),
         env={"PLOC_MAX_VERTICES": "5"}),
    _bad("ply-count-2-64", "scene:ply", "c.ply", ply_ascii().replace("element face 3", f"element face {2**64}"),
         ("truncated",)),
    _bad("ply-points-only", "scene:ply", "p.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
         "property float y\nproperty float z\nend_header\n0 0 0\n", ("no 'face' element",)),
    _bad("ply-stl-renamed", "scene:ply", "model.ply", stl_ascii(), ("not a PLY file",)),
    _good("ply-no-final-newline", "scene:ply", "n.ply", _ply_rows(SQUARE[:3], ["3 0 1 2"]).rstrip("\n"), 1),
    _good("obj-no-final-newline", "scene:obj", "n.obj", obj_text().rstrip("\n"), 3),
    _good("stl-no-final-newline", "scene:stl", "n.stl", stl_ascii().rstrip("\n"), 3),
]


# ---------------------------------------------------------------------------------------------
# STL


def _stl_edit(old: str, new: str, count: int = 1) -> str:
    return stl_ascii().replace(old, new, count)


STL = [
    _bad("stl-facet-of-four", "scene:stl", "four.stl", _stl_edit("  vertex 0 1 0\n", "  vertex 0 1 0\n  vertex 5 5 5\n"),
         ("line 7", "more than 3 vertices")),
    _bad("stl-facet-of-two", "scene:stl", "two.stl", _stl_edit("  vertex 0 1 0\n", ""), ("line 6", "2 vertices")),
    _bad("stl-missing-endloop", "scene:stl", "noloop.stl", _stl_edit(" endloop\n", ""), ("line 7", "expected 'vertex' or 'endloop'")),
    _bad("stl-missing-endsolid", "scene:stl", "open.stl", stl_ascii().replace("endsolid seed\n", ""), ("ends inside a solid",)),
    _bad("stl-normal-not-a-number", "scene:stl", "n.stl", _stl_edit("facet normal 0 0 1", "facet normal 0 zero 1"),
         ("line 2", "normal component")),
    _good("stl-binary-header-says-solid", "scene:stl", "solid.stl", b"solid but binary" + stl_binary()[16:], 3),
    _good("stl-two-solids", "scene:stl", "two.stl", stl_ascii() + stl_ascii(), 6),
    _good("stl-uppercase-keywords", "scene:stl", "up.stl", stl_ascii().upper().replace("SEED", "seed"), 3),
    _bad("stl-glb-renamed", "scene:stl", "model.stl", encoders.glb_bytes(), ("binary STL",)),
]


# ---------------------------------------------------------------------------------------------
# glTF and GLB


def _gltf_files(edit=None, buffer_name: str | None = "mesh.bin", uri: str | None = None, extra_files=None,
                triangles=TRIANGLES):
    """A .gltf whose buffer is the file `buffer_name` (named by `uri`, default the name itself)."""
    def setup(folder: Path) -> list[str]:
        document, data = encoders.gltf_document(triangles)
        if buffer_name is not None:
            (folder / buffer_name).write_bytes(data)
        document["buffers"][0]["uri"] = uri if uri is not None else buffer_name
        if edit is not None:
            edit(document, data)
        for name, make in (extra_files or {}).items():
            make(folder / name)
        path = folder / "scene.gltf"
        path.write_text(json.dumps(document))
        return ["build", str(path), *BUILD]
    return setup


def _embedded(edit) -> bytes:
    document, data = encoders.gltf_document(TRIANGLES)
    document["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    edit(document, data)
    return json.dumps(document).encode()


def _mode(mode: int):
    def edit(d, data):
        d["meshes"][0]["primitives"][0]["mode"] = mode
    return edit


def _strip_or_fan(mode: int):
    """9 vertices as a strip or fan without indices: 7 triangles."""
    def edit(d, data):
        prim = d["meshes"][0]["primitives"][0]
        prim["mode"] = mode
        prim.pop("indices")
    return edit


def _sparse(d, data):
    # Accessor 2: positions of accessor 0 with vertex 4 replaced through a sparse block.
    extra = struct.pack("<I", 4) + struct.pack("<3f", 7, 8, 9)
    uri = d["buffers"][0]["uri"]
    payload = base64.b64decode(uri.split(",", 1)[1]) + extra
    d["buffers"][0] = {"byteLength": len(payload), "uri": "data:application/octet-stream;base64," + base64.b64encode(payload).decode()}
    d["bufferViews"] += [{"buffer": 0, "byteOffset": len(data), "byteLength": 4},
                         {"buffer": 0, "byteOffset": len(data) + 4, "byteLength": 12}]
    d["accessors"].append({**d["accessors"][0], "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5125},
                                                            "values": {"bufferView": 3}}})
    d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 2


def _quantized(d, data):
    # Positions as normalized unsigned shorts (KHR_mesh_quantization): 9 vertices, 6 bytes each.
    q = np.round(TRIANGLES.reshape(-1, 3) / 2 * 65535).astype("<u2").tobytes()
    uri = d["buffers"][0]["uri"]
    payload = base64.b64decode(uri.split(",", 1)[1]) + q
    d["buffers"][0] = {"byteLength": len(payload), "uri": "data:application/octet-stream;base64," + base64.b64encode(payload).decode()}
    d["bufferViews"].append({"buffer": 0, "byteOffset": len(data), "byteLength": len(q)})
    d["accessors"][0] = {"bufferView": 2, "componentType": 5123, "normalized": True, "count": 9, "type": "VEC3"}
    d["extensionsUsed"] = d["extensionsRequired"] = ["KHR_mesh_quantization"]


def _images(d, data):
    d["images"] = [{"uri": "texture.png"}, {"uri": "/dev/zero"}, {"uri": "../../etc/passwd"}]
    d["textures"] = [{"source": 0}, {"source": 1}]
    d["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    d["meshes"][0]["primitives"][0]["material"] = 0


def _symlink_out(path: Path) -> None:
    path.symlink_to("/etc/hostname")


GLTF = [
    Case("gltf-percent-encoded-uri", "scene:gltf", _gltf_files(buffer_name="my mesh.bin", uri="my%20mesh.bin"),
         code=0, words=VALID),
    Case("gltf-dotdot-uri", "scene:gltf", _gltf_files(buffer_name=None, uri="../secret.bin"),
         words=("scene.gltf", "buffer 0 URI '../secret.bin'", "outside the scene's folder")),
    Case("gltf-encoded-dotdot-uri", "scene:gltf", _gltf_files(buffer_name=None, uri="%2e%2e/secret.bin"),
         words=("outside the scene's folder",)),
    Case("gltf-absolute-uri", "scene:gltf", _gltf_files(buffer_name=None, uri="/dev/zero"), words=("not a relative file name",)),
    Case("gltf-file-url", "scene:gltf", _gltf_files(buffer_name=None, uri="file:///dev/zero"), words=("not a URL",)),
    Case("gltf-http-url", "scene:gltf", _gltf_files(buffer_name=None, uri="http://example.invalid/m.bin"), words=("not a URL",)),
    Case("gltf-fifo-buffer", "scene:gltf", _gltf_files(buffer_name=None, uri="pipe.bin",
                                                       extra_files={"pipe.bin": lambda p: os.mkfifo(p)}),
         words=("pipe.bin", "not a regular file"), max_seconds=5),
    Case("gltf-symlink-leading-out", "scene:gltf", _gltf_files(buffer_name=None, uri="link.bin",
                                                               extra_files={"link.bin": _symlink_out}),
         words=("outside the scene's folder",)),
    Case("gltf-buffer-file-short", "scene:gltf", _gltf_files(edit=lambda d, data: d["buffers"][0].update(byteLength=10**6)),
         words=("has", "the document declares 1000000")),
    Case("gltf-images-never-opened", "scene:gltf", _gltf_files(edit=_images, extra_files={"texture.png": lambda p: os.mkfifo(p)}),
         code=0, words=VALID, max_seconds=5),
    _good("gltf-triangle-strip", "scene:gltf", "strip.gltf", _embedded(_strip_or_fan(5)), 7),
    _good("gltf-triangle-fan", "scene:gltf", "fan.gltf", _embedded(_strip_or_fan(6)), 7),
    _bad("gltf-points", "scene:gltf", "p.gltf", _embedded(_mode(0)), ("mesh 0 primitive 0", "mode 0 (POINTS)")),
    _bad("gltf-lines", "scene:gltf", "l.gltf", _embedded(_mode(1)), ("mode 1 (LINES)",)),
    _bad("gltf-mode-7", "scene:gltf", "m.gltf", _embedded(_mode(7)), ("'mode' is 7",)),
    _good("gltf-sparse-accessor", "scene:gltf", "sparse.gltf", _embedded(_sparse), 3),
    _good("gltf-quantized-positions", "scene:gltf", "q.gltf", _embedded(_quantized), 3),
    _bad("gltf-requires-draco", "scene:gltf", "draco.gltf",
         _embedded(lambda d, data: d.update(extensionsRequired=["KHR_draco_mesh_compression"])), ("'KHR_draco_mesh_compression'",)),
    _bad("gltf-requires-instancing", "scene:gltf", "inst.gltf",
         _embedded(lambda d, data: d.update(extensionsRequired=["EXT_mesh_gpu_instancing"])), ("EXT_mesh_gpu_instancing",)),
    _good("gltf-requires-materials-only", "scene:gltf", "mat.gltf",
          _embedded(lambda d, data: d.update(extensionsRequired=["KHR_materials_unlit"])), 3),
    _good("gltf-utf8-bom", "scene:gltf", "bom.gltf", b"\xef\xbb\xbf" + encoders.gltf_text().encode(), 3),
    _bad("gltf-bad-base64", "scene:gltf", "b64.gltf", _embedded(lambda d, data: d["buffers"][0].update(
        uri=d["buffers"][0]["uri"][:-8] + "!!!!" + d["buffers"][0]["uri"][-4:])), ("invalid base64",)),
    _bad("gltf-data-uri-not-base64", "scene:gltf", "d.gltf", _embedded(lambda d, data: d["buffers"][0].update(
        uri="data:application/octet-stream," + "0" * d["buffers"][0]["byteLength"] * 2)), ("base64",)),
    _bad("gltf-component-type-unknown", "scene:gltf", "c.gltf",
         _embedded(lambda d, data: d["accessors"][0].update(componentType=5124)), ("accessor 0", "componentType")),
    _bad("gltf-count-2-53", "scene:gltf", "n.gltf", _embedded(lambda d, data: d["accessors"][0].update(count=2**53)),
         ("accessor 0",)),
    _bad("gltf-offset-negative", "scene:gltf", "o.gltf", _embedded(lambda d, data: d["accessors"][0].update(byteOffset=-4)),
         ("accessor 0", "byteOffset")),
    _bad("gltf-index-past-vertices", "scene:gltf", "i.gltf", _embedded(lambda d, data: d["accessors"][0].update(count=8)),
         ("past its 8 vertices",)),
    _bad("gltf-matrix-nan", "scene:gltf", "t.gltf", _embedded(lambda d, data: d["nodes"][0].update(matrix=[float("nan")] * 16)),
         ("node 0", "matrix")),
    _bad("gltf-scale-overflows", "scene:gltf", "s.gltf", _embedded(lambda d, data: d["nodes"][0].update(scale=[1e39, 1e39, 1e39])),
         ("overflows float32",)),
    _bad("gltf-glb-renamed", "scene:gltf", "model.gltf", encoders.glb_bytes(), ("not a glTF file",)),
    Case("gltf-output-onto-its-buffer", "output", lambda f: _gltf_files()(f)[:2] + ["--out", str(f / "mesh.bin")],
         words=("mesh.bin", "is an input of this command"), outputs=("mesh.bin", "scene.gltf")),
]


# ---------------------------------------------------------------------------------------------
# .npy headers, animations, procedural animation, --ties paper


def _npy(shape_text: bytes, cut: int = 0) -> bytes:
    data = encoders.npy_bytes(np.zeros((2, 3, 3, 3), np.float32))
    data = data.replace(b"(2, 3, 3, 3)", shape_text.ljust(len(b"(2, 3, 3, 3)")) if len(shape_text) <= 12 else shape_text)
    return data[:-cut] if cut else data


def _line_of_boxes(n: int, pairs: bool = False) -> bytes:
    c = np.zeros((n, 3), np.float32)
    c[:, 0] = (np.arange(n) // 2 * 10 + np.arange(n) % 2 * 1.5) if pairs else np.arange(n) * 2
    return encoders.npy_bytes(np.stack([c, c + 1], 1))


def _grid(side: int) -> bytes:
    x, y = np.meshgrid(np.arange(side), np.arange(side))
    c = np.zeros((side * side, 3), np.float32)
    c[:, 0], c[:, 1] = x.reshape(-1) * 2, y.reshape(-1) * 2
    return encoders.npy_bytes(np.stack([c, c + 1], 1))


FRAMES = [
    _bad("npy-truncated-animation", "scene:npy", "anim.npy", _npy(b"(2, 3, 3, 3)", cut=10), ("truncated",)),
    _bad("npy-2-62-rows", "scene:npy", "rows.npy", _npy(f"({2**62}, 3, 3)".encode()), ("truncated",)),
    _bad("npy-2-62-frames", "scene:npy", "frames.npy", _npy(f"({2**62}, 3, 3, 3)".encode()), ("truncated",)),
    Case("teaching-three-frames", "procedural", lambda f: ["build", "builtin:teaching", "--frames", "3", *BUILD],
         code=0, words=('"builds"',)),
    Case("teaching-three-frames-twist", "procedural", lambda f: ["build", "builtin:teaching", "--frames", "3", "--deform",
                                                                 "twist", *BUILD], code=0, words=('"builds"',)),
    Case("paper-ties-evenly-spaced-line", "procedural", _scene("line.npy", _line_of_boxes(5000), ("--ties", "paper")),
         words=("chain", "PLOC_MAX_PAPER_TIES")),
    Case("paper-ties-pairs-evenly-spaced", "procedural", _scene("pairs.npy", _line_of_boxes(10000, pairs=True),
                                                                ("--ties", "paper")), words=("at iteration 1", "chain")),
    Case("paper-ties-line-trace", "procedural", lambda f: (Path(f / "line.npy").write_bytes(_line_of_boxes(5000)),
                                                           ["trace", str(f / "line.npy"), "--ties", "paper", "-o", str(f / "t.trace")])[1],
         words=("chain",)),
    Case("paper-ties-grid-builds", "procedural", _scene("grid.npy", _grid(100), ("--ties", "paper")), code=0, words=VALID),
]


# ---------------------------------------------------------------------------------------------
# Traces in `ploc view`, bench rows, --case, --cluster


def _trace_edit(arrays=None, meta=None):
    def setup(folder: Path) -> list[str]:
        from tests.hostile.cases import BASE

        target = rewrite_archive(BASE.trace, folder / "bad.trace", arrays=arrays() if arrays else None, meta=meta)
        return ["view", str(target), "--save", str(folder / "v.png")]
    return setup


def _nan_nodes():
    from tests.hostile.cases import BASE

    lo = BASE.trace_object.arrays["nodes/lo"].copy()
    lo[3, 1] = np.nan
    return {"nodes/lo": lo}


def _view(*extra, command: str = "view"):
    def setup(folder: Path) -> list[str]:
        from tests.hostile.cases import BASE

        output = ["--save", str(folder / "v.png")] if command == "view" else ["-o", str(folder / "a.gif")]
        return [command, str(BASE.trace), *output, *extra]
    return setup


def _bench_row(row: dict):
    def setup(folder: Path) -> list[str]:
        path = folder / "bench.json"
        path.write_text(json.dumps({"format": "ploc-bench", "version": 1, "machine": {}, "unavailable": {},
                                    "settings": {}, "results": [row]}))
        return ["bench", "--from-json", str(path), "--no-plots", "--out", str(folder / "out")]
    return setup


ROW = {"scene": "s", "method": "m", "key": "k", "family": "ploc", "leaves": "1", "sah_cost": 1.0}
VALUES = [
    Case("view-nan-boxes", "trace", _trace_edit(arrays=_nan_nodes), words=("nodes/lo[3, 1]", "nan", "finite")),
    Case("view-radius-1e30", "trace", _trace_edit(meta=lambda d: d["config"].update(radius=1e30)), words=("radius",)),
    Case("view-cluster-past-the-end", "options", _view("--cluster", "999"), words=("--cluster 999", "out of range")),
    Case("view-cluster-negative", "options", _view("--cluster", "-1"), words=("--cluster -1", "out of range")),
    Case("view-cluster-past-the-step", "options", _view("--cluster", "40", "--step", "mutual_merges:5"),
         words=("--cluster 40", "at step mutual_merges:5")),
    Case("view-primitive-past-the-end", "options", _view("--primitive", "50"), words=("--primitive 50",)),
    Case("animate-cluster-past-the-end", "options", _view("--cluster", "50", command="animate"),
         words=("--cluster 50", "out of range")),
    Case("stress-case-typo", "options", lambda f: ["stress", "--no-files", "--case", "all_identicl"],
         words=("'all_identicl'", "names no stress case", "all_identical")),
    Case("bench-row-incomplete", "bench-json", _bench_row(ROW), words=("results[0] cannot be shown",)),
    Case("bench-row-ray-cost-foreign", "bench-json", _bench_row({**ROW, "ray_cost": {"a": 1}}), words=("results[0]",)),
]

CASES = [*OBJ, *PLY, *STL, *GLTF, *FRAMES, *VALUES]
