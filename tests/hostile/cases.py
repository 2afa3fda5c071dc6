"""The hostile inputs, generated on the fly: every reader, every output option, every limit.

Each `Case` (harness.py) writes its input into a fresh folder and names the `ploc` command to run
on it. The groups follow the readers and boundaries of archive.py: scene files (the hostile files
of ploc.reference.tools.stress.hostile, through `ploc build`), procedural parameters, trace and BVH
archives (the zip container, then each format's schema), bench JSON, lesson files, the writing
boundary (every output option) and option combinations. `BASE` holds the valid files the archive
cases edit; test_cases.py fills it once per session.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ploc.reference.tools.stress import hostile
from tests.hostile.harness import Case, npy, patch_sizes, read_members, rewrite_archive

BASE = SimpleNamespace(trace=None, bvh=None, scene=None, trace_object=None)
LIMIT_WORDS = ("exceeds the limit",)


def _p(folder: Path, name: str) -> str:
    return str(folder / name)


# ---------------------------------------------------------------------------------------------
# Scene files: the stress suite's hostile files, each through `ploc build FILE --out OUT`


def _scene_case(file: hostile.HostileFile) -> Case:
    def setup(folder: Path) -> list[str]:
        path = hostile.write_case(file, folder)
        return ["build", str(path), "--impl", "vectorized", "--out", _p(folder, "out.bvh"), "--json", "--no-metrics"]

    reader = {".npy": "npy", ".obj": "obj", ".ply": "ply", ".stl": "stl", ".glb": "gltf", ".gltf": "gltf"}
    folder_case = file.expect == ("is a directory",)  # make() gives None: a folder of that name
    kind = "paths" if folder_case or file.name.endswith(".xyz") else reader[Path(file.name).suffix]
    valid = file.expect is None
    return Case(f"scene-{file.name}", f"scene:{kind}", setup, code=0 if valid else 2,
                # a folder given to `ploc build` is an animation's folder of frames
                words=() if valid else ("folder",) if folder_case else tuple(file.expect),
                outputs=("out.bvh",) if valid else (),
                max_mb=96 if "huge-header" in file.name or "instanced" in file.name else 64)


SCENE_FILES = [_scene_case(f) for f in hostile.FILES]


def _fifo(folder: Path, name: str) -> str:
    path = folder / name
    os.mkfifo(path)
    return str(path)


SCENE_PATHS = [
    Case("scene-fifo", "scene:paths", lambda f: ["build", _fifo(f, "pipe.obj")], words=("not a regular file",)),
    Case("scene-empty-name", "scene:paths", lambda f: ["build", ""], words=("empty scene name",)),
    Case("scene-blank-name", "scene:paths", lambda f: ["build", "   "], words=("empty scene name",)),
    Case("scene-missing", "scene:paths", lambda f: ["build", _p(f, "none.obj")], words=("file not found",)),
    Case("scene-non-utf8-name", "scene:paths", lambda f: ["build", os.fsdecode(bytes(f / "caf") + b"\xe9.obj")],
         words=("file not found",)),
    Case("scene-shared-dotdot", "scene:paths", lambda f: ["build", "shared:../../etc/passwd"], words=("no folders",)),
    Case("scene-shared-absolute", "scene:paths", lambda f: ["build", "shared:/etc/passwd"], words=("no folders",)),
    Case("scene-shared-hidden", "scene:paths", lambda f: ["build", "shared:.secret"], words=("no folders",)),
    Case("scene-name-too-long", "scene:paths", lambda f: ["build", str(f / ("x" * 300 + ".obj"))], words=("x" * 20,)),
    Case("scene-path-too-long", "scene:paths", lambda f: ["build", str(f) + "/d" * 3000 + ".obj"], words=("/d/d",)),
    Case("scene-symlink-loop", "scene:paths", lambda f: ((f / "loop.obj").symlink_to(f / "loop.obj"),
                                                        ["build", _p(f, "loop.obj")])[1], words=("loop.obj",)),
    Case("output-path-too-long", "output", lambda f: ["build", "builtin:teaching", "--out", str(f) + "/d" * 3000 + ".bvh"],
         words=("/d/d",)),
    Case("scene-animation-folder-empty", "scene:paths",
         lambda f: (f / "frames").mkdir() or ["build", _p(f, "frames")], words=("needs .npy frames",)),
]


# ---------------------------------------------------------------------------------------------
# Procedural parameters and their limits


def _frames_npy(folder: Path, frames: int) -> str:
    path = folder / "anim.npy"
    np.save(path, np.tile(hostile.TRIANGLES[:1], (frames, 1, 1, 1)).reshape(frames, 1, 3, 3))
    return str(path)


PROCEDURAL = [
    Case("copies-paper-ties", "procedural", lambda f: ["build", "builtin:copies:n=100000", "--ties", "paper"],
         words=("100000 identical primitives", "PLOC_MAX_PAPER_TIES"), max_mb=96),
    Case("copies-paper-ties-ten-million", "procedural", lambda f: ["build", "builtin:copies:n=10000000", "--ties", "paper"],
         words=("10000000 identical",), max_mb=8, max_seconds=5),
    Case("paper-ties-file", "procedural", lambda f: (np.save(f / "dups.npy", np.repeat(hostile.TRIANGLES[:1], 5000, axis=0)),
                                                     ["build", _p(f, "dups.npy"), "--ties", "paper"])[1],
         words=("5000 identical", "PLOC_MAX_PAPER_TIES")),
    Case("paper-ties-trace", "procedural", lambda f: ["trace", "builtin:copies:n=5000", "--ties", "paper", "-o",
                                                      _p(f, "t.trace")], words=("5000 identical",)),
    Case("copies-paper-ties-lowered", "procedural", lambda f: ["build", "builtin:copies:n=300", "--ties", "paper"],
         words=("300 identical", "limit is 100"), env={"PLOC_MAX_PAPER_TIES": "100"}),
    Case("copies-paper-ties-within", "procedural", lambda f: ["build", "builtin:copies:n=300", "--ties", "paper", "--impl",
                                                            "vectorized", "--json", "--no-metrics"],
         code=0, words=('"iterations": 299',)),
    Case("copies-robust-many", "procedural", lambda f: ["build", "builtin:copies:n=20000", "--json", "--no-metrics",
                                                      "--impl", "vectorized"], code=0, words=('"valid": true',),
         max_mb=160, max_seconds=20),
    Case("city-too-large", "procedural", lambda f: ["build", "builtin:city:n=5000"], words=("out of range",)),
    Case("random-not-int", "procedural", lambda f: ["build", "builtin:random:n=1e9"], words=("not an integer",)),
    Case("random-negative", "procedural", lambda f: ["build", "builtin:random:n=-5"], words=("out of range",)),
    Case("unknown-builtin", "procedural", lambda f: ["build", "builtin:nothing"], words=("unknown built-in",)),
    Case("unknown-parameter", "procedural", lambda f: ["build", "builtin:city:m=3"], words=("unknown parameter",)),
    Case("parameter-twice", "procedural", lambda f: ["build", "builtin:city:n=3,n=4"], words=("given twice",)),
    Case("primitives-limit", "procedural", lambda f: ["build", "builtin:city"], words=("3080", "PLOC_MAX_PRIMITIVES"),
         env={"PLOC_MAX_PRIMITIVES": "1000"}),
    Case("limit-not-a-number", "procedural", lambda f: ["build", "builtin:city"], words=("PLOC_MAX_PRIMITIVES",),
         env={"PLOC_MAX_PRIMITIVES": "lots"}),
    Case("limit-zero", "procedural", lambda f: ["build", "builtin:city"], words=("PLOC_MAX_PRIMITIVES",),
         env={"PLOC_MAX_PRIMITIVES": "0"}),
    Case("frames-huge", "procedural", lambda f: ["build", "builtin:city", "--frames", "1000000000"],
         words=("1000000000", "PLOC_MAX_FRAMES")),
    Case("frames-zero", "procedural", lambda f: ["build", "builtin:city", "--frames", "0"], words=("at least 1",)),
    Case("frames-negative", "procedural", lambda f: ["build", "builtin:city", "--frames", "-4"], words=("at least 1",)),
    Case("frames-times-primitives", "procedural", lambda f: ["build", "builtin:city", "--frames", "400"],
         words=("over all frames", "PLOC_MAX_PRIMITIVES"), env={"PLOC_MAX_PRIMITIVES": "100000"}),
    Case("animation-file-frames", "procedural", lambda f: ["build", _frames_npy(f, 30)], words=("30", "PLOC_MAX_FRAMES"),
         env={"PLOC_MAX_FRAMES": "20"}),
    Case("leaves-above-int32", "procedural", lambda f: ["build", "builtin:city", "--leaves", "3000000000"],
         words=("--leaves", "2147483647")),
    Case("radius-above-int32", "procedural", lambda f: ["build", "builtin:city", "--radius", "3000000000"],
         words=("--radius", "2147483647")),
    Case("radius-zero", "procedural", lambda f: ["build", "builtin:city", "--radius", "0"], words=("radius",)),
    Case("leaves-word", "procedural", lambda f: ["build", "builtin:city", "--leaves", "many"], words=("leaves",)),
]


# ---------------------------------------------------------------------------------------------
# Archives: the zip container (through `ploc compare BAD GOOD` and `ploc check BAD SCENE`)


def _compare(edit, name="bad.trace"):
    def setup(folder: Path) -> list[str]:
        path = folder / name
        edit(path)
        return ["compare", str(path), str(BASE.trace)]
    return setup


def _check_bvh(edit, name="bad.bvh"):
    def setup(folder: Path) -> list[str]:
        path = folder / name
        edit(path)
        return ["check", str(path), str(BASE.scene)]
    return setup


def _meta(value):
    return lambda path: rewrite_archive(BASE.trace, path, meta=lambda m: json.dumps(value).encode())


def _raw_zip(path: Path, members: dict[str, bytes], compression=zipfile.ZIP_DEFLATED) -> None:
    with zipfile.ZipFile(path, "w", compression=compression) as z:
        for name, data in members.items():
            z.writestr(name, data)


def _lying_meta(path: Path) -> None:
    """A 20 MB meta.json whose headers claim 100 bytes: bounded by the claim, then a CRC error."""
    _raw_zip(path, {"meta.json": b"{" + b" " * (20 << 20) + b"}"})
    patch_sizes(path, "meta.json", 100)


def _claims_huge_meta(path: Path) -> None:
    _raw_zip(path, {"meta.json": b"{}"})
    patch_sizes(path, "meta.json", 0xFFFFFFFF)


def _bad_crc(path: Path) -> None:
    rewrite_archive(BASE.trace, path, compression=zipfile.ZIP_STORED)
    data = bytearray(path.read_bytes())
    i = data.find(b"\x93NUMPY")  # inside the first array member's stored bytes
    data[i + 200] ^= 0xFF
    path.write_bytes(bytes(data))


def _member_header_lies(path: Path, shape: tuple, data: bytes, listed_shape=None) -> None:
    header = npy(np.zeros(0, "<i4")).replace(b"(0,)", repr(shape).encode())
    listed = list(listed_shape or shape)
    rewrite_archive(BASE.trace, path, meta=lambda m: m["arrays"].update({"sort/order": ["<i4", listed]}),
                    members={"sort/order.npy": header + data})


def _many_members(path: Path, count: int) -> None:
    members = {"meta.json": json.dumps({"format": "ploc-trace", "version": 1, "arrays": {}}).encode()}
    members.update({f"m{i}.npy": b"" for i in range(count)})
    _raw_zip(path, members, zipfile.ZIP_STORED)


def _duplicate(path: Path) -> None:
    rewrite_archive(BASE.trace, path)
    with zipfile.ZipFile(path, "a") as z, __import__("warnings").catch_warnings():
        __import__("warnings").simplefilter("ignore")
        z.writestr("sort/order.npy", read_members(BASE.trace)["sort/order.npy"])


def _edit_meta(change):
    def edit(path):
        rewrite_archive(BASE.trace, path, meta=change)
    return edit


def _bzip2(path: Path) -> None:
    rewrite_archive(BASE.trace, path, compression=zipfile.ZIP_BZIP2)


def _truncated(path: Path) -> None:
    data = BASE.trace.read_bytes()
    path.write_bytes(data[: len(data) // 2])


CONTAINER = [
    Case("meta-list", "archive", _compare(_meta([])), words=("meta.json is a list",)),
    Case("meta-null", "archive", _compare(_meta(None)), words=("meta.json is null",)),
    Case("meta-string", "archive", _compare(_meta("ploc")), words=("meta.json is a string",)),
    Case("meta-number", "archive", _compare(_meta(7)), words=("meta.json is a number",)),
    Case("meta-deep-100000", "archive", _compare(lambda p: _raw_zip(p, {"meta.json": b"[" * 100000 + b"]" * 100000})),
         words=("nesting depth",)),
    Case("meta-deep-300", "archive", _compare(_meta({"x": json.loads("[" * 300 + "]" * 300)})),
         words=("nesting depth", "PLOC_MAX_NESTING_DEPTH")),
    Case("meta-bomb", "archive", _compare(lambda p: _raw_zip(p, {"meta.json": b"{" + b" " * (48 << 20) + b"}"})),
         words=("meta.json size", "PLOC_MAX_META_BYTES")),
    Case("meta-bomb-lying-size", "archive", _compare(_lying_meta), words=("corrupt",)),
    Case("meta-claims-4gb", "archive", _compare(_claims_huge_meta), words=("meta.json size 4294967295",)),
    Case("meta-not-json", "archive", _compare(lambda p: _raw_zip(p, {"meta.json": b"{nope"})), words=("not valid JSON",)),
    Case("meta-not-utf8", "archive", _compare(lambda p: _raw_zip(p, {"meta.json": b'{"a": "\xff"}'})), words=("not UTF-8",)),
    Case("meta-missing", "archive", _compare(lambda p: _raw_zip(p, {"x.npy": b""})), words=("no meta.json",)),
    Case("bad-crc", "archive", _compare(_bad_crc), words=("corrupt", "CRC")),
    Case("member-claims-1e11-rows", "archive", _compare(lambda p: _member_header_lies(p, (10**11,), b"\0" * 64)),
         words=("declared array bytes", "PLOC_MAX_INFLATED_BYTES")),
    Case("member-header-disagrees", "archive", _compare(lambda p: _member_header_lies(p, (5,), b"\0" * 20, (6,))),
         words=("the .npy header says",)),
    Case("member-longer", "archive", _compare(lambda p: _member_header_lies(p, (5,), b"\0" * 24)), words=("sort/order.npy",)),
    Case("member-shorter", "archive", _compare(lambda p: _member_header_lies(p, (5,), b"\0" * 12)), words=("sort/order.npy",)),
    Case("members-200", "archive", _compare(lambda p: _many_members(p, 200)), words=("member count 201", "PLOC_MAX_ARCHIVE_MEMBERS")),
    Case("members-200-allowed", "archive", _compare(lambda p: _many_members(p, 200)), words=("not declared",),
         env={"PLOC_MAX_ARCHIVE_MEMBERS": "1000"}),
    Case("member-duplicate", "archive", _compare(_duplicate), words=("appears twice",)),
    Case("member-undeclared", "archive", _compare(lambda p: rewrite_archive(BASE.trace, p, members={"extra.npy": b"x"})),
         words=("extra.npy", "not declared")),
    Case("member-missing", "archive", _compare(lambda p: rewrite_archive(BASE.trace, p, members={"sort/order.npy": None})),
         words=("sort/order.npy", "missing")),
    Case("dtype-object", "archive", _compare(_edit_meta(lambda m: m["arrays"].update({"sort/order": ["|O", [5]]}))),
         words=("'|O'",)),
    Case("dtype-big-endian", "archive", _compare(lambda p: rewrite_archive(
        BASE.trace, p, arrays={"sort/order": BASE.trace_object.arrays["sort/order"].astype(">i4")})), words=("'>i4'",)),
    Case("shape-negative", "archive", _compare(_edit_meta(lambda m: m["arrays"].update({"sort/order": ["<i4", [-5]]}))),
         words=("bad shape",)),
    Case("shape-boolean", "archive", _compare(_edit_meta(lambda m: m["arrays"].update({"sort/order": ["<i4", [True]]}))),
         words=("bad shape",)),
    Case("shape-float", "archive", _compare(_edit_meta(lambda m: m["arrays"].update({"sort/order": ["<i4", [5.0]]}))),
         words=("bad shape",)),
    Case("arrays-not-object", "archive", _compare(_edit_meta(lambda m: m.update(arrays=[]))), words=("'arrays' is not an object",)),
    Case("arrays-entry-bad", "archive", _compare(_edit_meta(lambda m: m["arrays"].update({"sort/order": "<i4"}))),
         words=("not [dtype, shape]",)),
    Case("version-boolean", "archive", _compare(_edit_meta(lambda m: m.update(version=True))), words=("version True",)),
    Case("version-string", "archive", _compare(_edit_meta(lambda m: m.update(version="1"))), words=("version '1'",)),
    Case("version-zero", "archive", _compare(_edit_meta(lambda m: m.update(version=0))), words=("version 0",)),
    Case("version-newer", "archive", _compare(_edit_meta(lambda m: m.update(version=99))), words=("newer",)),
    Case("format-other", "archive", _compare(_edit_meta(lambda m: m.update(format="ploc-bvh"))), words=("not a ploc-trace file",)),
    Case("compression-bzip2", "archive", _compare(_bzip2), words=("compression method 12",)),
    Case("not-a-zip", "archive", _compare(lambda p: p.write_bytes(b"PLOC" * 100)), words=("not a zip",)),
    Case("empty-file", "archive", _compare(lambda p: p.write_bytes(b"")), words=("not a zip",)),
    Case("truncated-zip", "archive", _compare(_truncated), words=("bad.trace",)),
    Case("trace-fifo", "archive", lambda f: ["compare", _fifo(f, "pipe.trace"), str(BASE.trace)], words=("not a regular file",)),
    Case("trace-directory", "archive", lambda f: (f / "d.trace").mkdir() or ["compare", _p(f, "d.trace"), str(BASE.trace)],
         words=("is a directory",)),
    Case("trace-missing", "archive", lambda f: ["compare", _p(f, "none.trace"), str(BASE.trace)], words=("file not found",)),
    Case("debug-fifo", "archive", lambda f: ["debug", _fifo(f, "pipe.trace"), "--check", "--no-build"],
         words=("not a regular file",)),
    Case("debug-second-missing", "archive", lambda f: ["debug", str(BASE.trace), _p(f, "none.trace"), "--check"],
         words=("file not found",)),
    Case("trace-empty-name", "archive", lambda f: ["compare", "", str(BASE.trace)], words=("empty",)),
]


# ---------------------------------------------------------------------------------------------
# The trace schema (through compare, and the cyclic trace through every command that reads traces)


def _arrays(**changes):
    def edit(path):
        rewrite_archive(BASE.trace, path, arrays={k.replace("__", "/"): v for k, v in changes.items()})
    return edit


def _with(name, change):
    """The base trace with array `name` replaced by change(copy)."""
    def edit(path):
        a = BASE.trace_object.arrays[name].copy()
        a = change(a)
        rewrite_archive(BASE.trace, path, arrays={name: a})
    return edit


def _set(index, value):
    def change(a):
        a[index] = value
        return a
    return change


def _cyclic(path: Path) -> None:
    _with("nodes/left", _set(3, 1))(path)


def _cyclic_for(command):
    def setup(folder: Path) -> list[str]:
        path = folder / "cyclic.trace"
        _cyclic(path)
        out = {"render": ["render", str(path), "-o", _p(folder, "x.png")],
               "view": ["view", str(path), "--save", _p(folder, "x.png")],
               "animate": ["animate", str(path), "-o", _p(folder, "x.gif")],
               "rerun": ["rerun", str(path), "-o", _p(folder, "x.rrd")],
               "compare": ["compare", str(BASE.trace), str(path)]}
        return out[command]
    return setup


TRACE_SCHEMA = [
    *[Case(f"cyclic-trace-{c}", "trace", _cyclic_for(c), words=("nodes/left", "node 3", "cycle"), max_mb=256, max_seconds=30)
      for c in ("compare", "render", "view", "animate", "rerun")],
    Case("trace-lacks-array", "trace", _compare(_arrays(sort__order=None)), words=("lacks array sort/order",)),
    Case("trace-child-out-of-range", "trace", _compare(_with("nodes/right", _set(0, 10**6))), words=("nodes/right", "node 0")),
    Case("trace-child-negative", "trace", _compare(_with("nodes/right", _set(0, -7))), words=("exactly one child",)),
    Case("trace-two-parents", "trace", _compare(_with("nodes/right", lambda a: _set(0, a[1])(a) if a[1] > 0 else a)),
         words=("parents",)),
    Case("trace-int64-children", "trace", _compare(_with("nodes/left", lambda a: np.where(a > 0, a.astype("<i8") + 2**31, a))),
         words=("nodes/left", "<i8")),
    Case("trace-short-boxes", "trace", _compare(_with("nodes/lo", lambda a: a[:-1])), words=("nodes/lo",)),
    Case("trace-codes-2d", "trace", _compare(_with("morton/codes", lambda a: a.reshape(-1, 1))), words=("morton/codes",)),
    Case("trace-complex-boxes", "trace", _compare(_with("nodes/hi", lambda a: a.astype("<c8"))), words=("'<c8'",)),
    Case("trace-offsets-start", "trace", _compare(_with("iterations/offsets", _set(0, 1))), words=("iterations/offsets",)),
    Case("trace-offsets-short", "trace", _compare(_with("iterations/offsets", lambda a: a[:-1])), words=("iterations/offsets",)),
    Case("trace-nn-out-of-range", "trace", _compare(_with("iterations/nn", _set(0, 10**6))), words=("iterations/nn", "entry 0")),
    Case("trace-next-out-of-range", "trace", _compare(_with("iterations/next_position", _set(-1, 5))),
         words=("iterations/next_position",)),
    Case("trace-new-node-out-of-range", "trace", _compare(_with("iterations/new_node", _set(0, -9))),
         words=("iterations/new_node",)),
    Case("trace-order-not-permutation", "trace", _compare(_with("sort/order", _set(0, 1))), words=("not a permutation",)),
    Case("trace-collapse-partial", "trace", _compare(_arrays(collapse__cost=None)), words=("collapse/cost",)),
    Case("trace-collapse-state", "trace", _compare(_with("collapse/state", _set(0, 9))), words=("collapse/state",)),
    Case("trace-bvh-leaf-range", "trace", _compare(_with("bvh/count", lambda a: _set(int(np.flatnonzero(a)[0]), 10**6)(a))),
         words=("bvh/first/count", "outside")),
    Case("trace-bvh-prims-range", "trace", _compare(_with("bvh/prims", _set(0, 10**6))), words=("bvh/prims",)),
    Case("trace-scene-shape", "trace", _compare(_with("scene/triangles", lambda a: a[:-1])), words=("scene/triangles",)),
    Case("trace-meta-primitives-string", "trace", _compare(_edit_meta(lambda m: m.update(primitives="50"))),
         words=("'primitives'",)),
    Case("trace-meta-primitives-bool", "trace", _compare(_edit_meta(lambda m: m.update(primitives=True))),
         words=("'primitives'",)),
    Case("trace-meta-primitives-wrong", "trace", _compare(_edit_meta(lambda m: m.update(primitives=51))),
         words=("morton/codes",)),
    Case("trace-meta-iterations-wrong", "trace", _compare(_edit_meta(lambda m: m.update(iterations=m["iterations"] + 1))),
         words=("iterations/offsets",)),
    Case("trace-meta-no-config", "trace", _compare(_edit_meta(lambda m: m.pop("config") and None)), words=("'config'",)),
    Case("trace-meta-config-unknown", "trace", _compare(_edit_meta(lambda m: m["config"].update(speed=9))),
         words=("config", "speed")),
    Case("trace-meta-config-radius", "trace", _compare(_edit_meta(lambda m: m["config"].update(radius=-1))),
         words=("config", "radius")),
    Case("trace-meta-digest-number", "trace", _compare(_edit_meta(lambda m: m.update(digest=5))), words=("'digest'",)),
    Case("trace-is-a-bvh", "trace", lambda f: ["compare", str(BASE.bvh), str(BASE.trace)], words=("not a ploc-trace file",)),
]


def _differs(name, change):
    def setup(folder: Path) -> list[str]:
        path = folder / "other.trace"
        _with(name, change)(path)
        return ["compare", str(BASE.trace), str(path)]
    return setup


COMPARE = [
    Case("compare-identical", "compare", lambda f: ["compare", str(BASE.trace), str(BASE.trace)], code=0, words=("identical",)),
    Case("compare-last-distance", "compare", _differs("iterations/distance", lambda a: _set(-1, a[-1] * 2 + 1)(a)),
         code=1, words=("iterations/distance",)),
    Case("compare-leaf-box", "compare", _differs("nodes/hi", lambda a: _set(-1, a[-1] + 1)(a)), code=1, words=("nodes/hi",)),
    Case("compare-bvh-prims", "compare", _differs("bvh/prims", lambda a: a[::-1].copy()), code=1, words=("bvh/prims",)),
    Case("compare-scene", "compare", _differs("scene/triangles", lambda a: a + 1), code=1, words=("scene/triangles",)),
    Case("compare-digest", "compare", lambda f: (_edit_meta(lambda m: m.update(digest="0" * 64))(f / "d.trace"),
                                                  ["compare", str(BASE.trace), _p(f, "d.trace")])[1],
         code=1, words=("digest",)),
]


# ---------------------------------------------------------------------------------------------
# BVH files (through `ploc check BVH SCENE`)


def _bvh_with(name, change):
    def edit(path):
        members = read_members(BASE.bvh)
        a = np.lib.format.read_array(__import__("io").BytesIO(members[f"{name}.npy"]))
        rewrite_archive(BASE.bvh, path, arrays={name: change(a.copy())})
    return edit


BVH = [
    Case("bvh-valid", "bvh", lambda f: ["check", str(BASE.bvh), str(BASE.scene)], code=0, words=("valid",)),
    Case("bvh-int64-children", "bvh", _check_bvh(_bvh_with("left", lambda a: np.where(a > 0, a.astype("<i8") + 2**31, a))),
         words=("left", "<i8")),
    Case("bvh-complex-boxes", "bvh", _check_bvh(_bvh_with("lo", lambda a: a.astype("<c8"))), words=("'<c8'",)),
    Case("bvh-version-boolean", "bvh", _check_bvh(lambda p: rewrite_archive(BASE.bvh, p, meta=lambda m: m.update(version=True))),
         words=("version True",)),
    Case("bvh-short-right", "bvh", _check_bvh(_bvh_with("right", lambda a: a[:-1])), words=("right", "shape")),
    Case("bvh-cyclic", "bvh", _check_bvh(_bvh_with("left", _set(1, 1))), words=("left", "node 1")),
    Case("bvh-prims-range", "bvh", _check_bvh(_bvh_with("prims", _set(0, -3))), words=("prims", "entry 0")),
    Case("bvh-leaf-range", "bvh", _check_bvh(_bvh_with("count", lambda a: _set(int(np.flatnonzero(a)[0]), 2**31 - 1)(a))),
         words=("first/count", "outside")),
    Case("bvh-lacks-array", "bvh", _check_bvh(lambda p: rewrite_archive(BASE.bvh, p, arrays={"count": None})),
         words=("lacks arrays count",)),
    Case("bvh-wrong-scene", "bvh", lambda f: ["check", str(BASE.bvh), "builtin:random:n=50,seed=9"], code=1, words=("invalid",)),
    Case("bvh-is-a-trace", "bvh", lambda f: ["check", str(BASE.trace), str(BASE.scene)], words=("not a ploc-bvh file",)),
]


# ---------------------------------------------------------------------------------------------
# Bench JSON and lesson files


def _bench(text: bytes):
    def setup(folder: Path) -> list[str]:
        path = folder / "bench.json"
        path.write_bytes(text)
        return ["bench", "--from-json", str(path), "--no-plots", "--out", _p(folder, "bench-out")]
    return setup


def _bench_doc(results) -> bytes:
    return json.dumps({"format": "ploc-bench", "version": 1, "machine": {}, "unavailable": {}, "settings": {},
                       "results": results}).encode()


BENCH = [
    Case("bench-list", "bench-json", _bench(b"[]"), words=("not a list",)),
    Case("bench-empty-object", "bench-json", _bench(b"{}"), words=("not a ploc-bench",)),
    Case("bench-not-json", "bench-json", _bench(b"{,"), words=("not valid JSON",)),
    Case("bench-deep", "bench-json", _bench(b"[" * 50000 + b"]" * 50000), words=("nesting depth",)),
    Case("bench-version-bool", "bench-json", _bench(json.dumps({"format": "ploc-bench", "version": True}).encode()),
         words=("not a ploc-bench",)),
    Case("bench-results-object", "bench-json", _bench(_bench_doc({})), words=("'results' is not a list",)),
    Case("bench-row-no-scene", "bench-json", _bench(_bench_doc([{"method": "m", "key": "k", "family": "ploc"}])),
         words=("results[0]", "'scene'")),
    Case("bench-row-family", "bench-json", _bench(_bench_doc([{"scene": "s", "method": "m", "key": "k", "family": "x"}])),
         words=("results[0] family",)),
    Case("bench-row-sah-string", "bench-json", _bench(_bench_doc(
        [{"scene": "s", "method": "m", "key": "k", "family": "ploc", "leaves": "1", "sah_cost": "low"}])),
        words=("'sah_cost'",)),
    Case("bench-too-large", "bench-json", _bench(_bench_doc([])), words=("PLOC_MAX_JSON_BYTES",),
         env={"PLOC_MAX_JSON_BYTES": "10"}),
    Case("bench-fifo", "bench-json", lambda f: ["bench", "--from-json", _fifo(f, "b.json"), "--no-plots"],
         words=("not a regular file",)),
]


def _lesson(data: bytes | None, extra=()):
    def setup(folder: Path) -> list[str]:
        path = folder / "mine.py"
        if data is None:
            os.mkfifo(path)
        else:
            path.write_bytes(data)
        return ["lesson", "check", "3", str(path), *[a.replace("{f}", str(folder)) for a in extra]]
    return setup


LESSON = [
    Case("lesson-fifo", "lesson", _lesson(None), words=("not a regular file",)),
    Case("lesson-directory", "lesson", lambda f: (f / "d.py").mkdir() or ["lesson", "check", "3", _p(f, "d.py")],
         words=("is a directory",)),
    Case("lesson-missing", "lesson", lambda f: ["lesson", "check", "3", _p(f, "none.py")], words=("file not found",)),
    Case("lesson-not-utf8", "lesson", _lesson(b"x = '\xff\xfe'\n"), words=("not UTF-8",)),
    Case("lesson-too-large", "lesson", _lesson(b"#" * 100), words=("PLOC_MAX_SOURCE_BYTES",), env={"PLOC_MAX_SOURCE_BYTES": "10"}),
    Case("lesson-save-trace-devnull", "lesson", _lesson(b"pass\n", ["--save-trace", "/dev/null"]), words=("/dev/null",)),
    Case("lesson-figure-folder", "lesson", _lesson(b"pass\n", ["--figure", "{f}"]), words=("is a directory",)),
]


# ---------------------------------------------------------------------------------------------
# The writing boundary: every output option onto what it must never replace


def _symlink_devnull(folder: Path) -> str:
    link = folder / "null.bvh"
    link.symlink_to("/dev/null")
    return str(link)


def _scene_file(folder: Path) -> str:
    path = folder / "scene.npy"
    np.save(path, hostile.TRIANGLES)
    return str(path)


def _long_name(folder: Path, length: int) -> str:
    return str(folder / ("b" * (length - 4) + ".bvh"))


OUTPUT_TARGETS = {
    "empty": (lambda f: "", "empty"),
    "folder": (lambda f: str(f), "is a directory"),
    "slash": (lambda f: str(f / "new") + "/", "names a folder"),
    "fifo": (lambda f: _fifo(f, "out.fifo"), "not a regular file"),
    "devnull": (lambda f: "/dev/null", "/dev/null"),
    "symlink-devnull": (_symlink_devnull, "not a regular file"),
}
OUTPUT_OPTIONS = {  # (argv before the output, option): outputs of a build, a trace, the visualizers and tools
    "build-out": (lambda f: ["build", "builtin:teaching", "--out"], "--out"),
    "build-trace": (lambda f: ["build", "builtin:teaching", "--trace"], "--trace"),
    "trace-output": (lambda f: ["trace", "builtin:teaching", "--output"], "--output"),
    "view-save": (lambda f: ["view", str(BASE.trace), "--save"], "--save"),
    "animate-output": (lambda f: ["animate", str(BASE.trace), "--output"], "--output"),
    "render-output": (lambda f: ["render", str(BASE.trace), "--output"], "--output"),
    "rerun-output": (lambda f: ["rerun", str(BASE.trace), "--output"], "--output"),
    "stress-output": (lambda f: ["stress", "--no-files", "--case", "nothing-matches", "--output"], "--output"),
    "bench-markdown": (lambda f: ["bench", "--from-json", "x.json", "--markdown"], "--markdown"),
}


def _output_case(option: str, target: str) -> Case:
    before, _ = OUTPUT_OPTIONS[option]
    make, words = OUTPUT_TARGETS[target]
    return Case(f"output-{option}-{target}", "output", lambda f: [*before(f), make(f)], words=(words,), max_mb=96)


OUTPUTS = [
    *[_output_case(option, target) for option in OUTPUT_OPTIONS for target in OUTPUT_TARGETS],
    Case("output-is-input", "output", lambda f: (lambda s: ["build", s, "--out", s])(_scene_file(f)),
         words=("input of this command",)),
    Case("output-is-input-hardlink", "output", lambda f: (lambda s: (os.link(s, f / "same.npy"),
                                                                   ["build", s, "--out", _p(f, "same.npy")])[1])(_scene_file(f)),
         words=("input of this command",)),
    Case("output-is-compared-trace", "output", lambda f: ["view", str(BASE.trace), "--save", str(BASE.trace)],
         words=("input of this command",)),
    Case("output-twice", "output", lambda f: ["build", "builtin:teaching", "--out", _p(f, "a"), "--trace", _p(f, "a")],
         words=("both --out and --trace",)),
    Case("output-254-bytes", "output", lambda f: ["build", "builtin:teaching", "--out", _long_name(f, 254), "--json",
                                                  "--no-metrics"], code=0, outputs=("b" * 250 + ".bvh",)),
    Case("output-255-bytes", "output", lambda f: ["trace", "builtin:teaching", "-o", _long_name(f, 255), "--json"],
         code=0, outputs=("b" * 251 + ".bvh",)),
    Case("output-256-bytes", "output", lambda f: ["build", "builtin:teaching", "--out", _long_name(f, 256)],
         words=("File name too long",)),
    Case("output-under-a-file", "output", lambda f: ["build", "builtin:teaching", "--out", _scene_file(f) + "/x.bvh"],
         words=("scene.npy",), outputs=()),
    Case("output-animation-onto-file", "output", lambda f: ["build", "builtin:teaching", "--frames", "2", "--out",
                                                            _scene_file(f)], words=("names a folder",)),
]


# ---------------------------------------------------------------------------------------------
# Option combinations that must be refused rather than half-done


OPTIONS = [
    Case("trace-with-frames", "options", lambda f: ["build", "builtin:teaching", "--frames", "2", "--trace", _p(f, "t.trace")],
         words=("--trace", "animation")),
    Case("explain-with-frames", "options", lambda f: ["build", "builtin:teaching", "--frames", "2", "--explain"],
         words=("--explain", "animation")),
    Case("metrics-with-frames", "options", lambda f: ["build", "builtin:teaching", "--frames", "2", "--metrics"],
         words=("--metrics", "animation")),
    Case("deform-without-frames", "options", lambda f: ["build", "builtin:teaching", "--deform", "twist"],
         words=("--deform", "--frames")),
    Case("threshold-without-frames", "options", lambda f: ["build", "builtin:teaching", "--refit-threshold", "0.5"],
         words=("--refit-threshold",)),
    Case("deform-with-animation-file", "options", lambda f: ["build", _frames_npy(f, 3), "--deform", "wave"],
         words=("--deform",)),
    Case("explain-with-json", "options", lambda f: ["build", "builtin:teaching", "--explain", "--json"],
         words=("--explain", "'plan'")),
    Case("metrics-and-no-metrics", "options", lambda f: ["build", "builtin:teaching", "--metrics", "--no-metrics"],
         words=("contradict",)),
    Case("trace-empty-scene", "options", lambda f: ["trace", "", "-o", _p(f, "t.trace")], words=("empty scene name",)),
    Case("impl-unknown", "options", lambda f: ["build", "builtin:teaching", "--impl", "quantum"], argparse=True,
         words=("--impl",)),
    Case("morton-bits-31", "options", lambda f: ["build", "builtin:teaching", "--morton", "31"], argparse=True,
         words=("--morton",)),
    Case("frames-not-int", "options", lambda f: ["build", "builtin:teaching", "--frames", "two"], argparse=True,
         words=("--frames",)),
    Case("bench-repeats-zero", "options", lambda f: ["bench", "--repeats", "0"], words=("--repeats",)),
    Case("bench-radii-bad", "options", lambda f: ["bench", "--radii", "4,x"], words=("--radii",)),
    Case("animate-dpi-zero", "options", lambda f: ["animate", str(BASE.trace), "-o", _p(f, "a.gif"), "--dpi", "0"],
         words=("--dpi",)),
    Case("animate-dpi-huge", "options", lambda f: ["animate", str(BASE.trace), "-o", _p(f, "a.gif"), "--dpi", "100000"],
         words=("--dpi",)),
    Case("animate-fps-zero", "options", lambda f: ["animate", str(BASE.trace), "-o", _p(f, "a.gif"), "--fps", "0"],
         words=("--fps",), max_mb=128, max_seconds=20),
    Case("view-step-past-the-end", "options", lambda f: ["view", str(BASE.trace), "--save", _p(f, "v.png"), "--step", "99999"],
         words=("--step 99999", "out of range"), max_mb=128, max_seconds=20),
    Case("render-iteration-past-the-end", "options", lambda f: ["render", str(BASE.trace), "-o", _p(f, "r.png"),
                                                                "--iteration", "99999"], words=("iteration 99999",),
         max_mb=128, max_seconds=20),
    Case("render-depth-negative", "options", lambda f: ["render", str(BASE.trace), "-o", _p(f, "r.png"), "--depth", "-1"],
         words=("depth -1",), max_mb=128, max_seconds=20),
    Case("stress-fuzz-negative", "options", lambda f: ["stress", "--fuzz", "-1", "--no-files"], words=("--fuzz",)),
    Case("bench-embree-threads-negative", "options", lambda f: ["bench", "--embree-threads", "-1"], words=("--embree-threads",)),
    Case("animation-with-frames-json", "options", lambda f: ["build", "builtin:teaching", "--frames", "2", "--impl",
                                                             "vectorized", "--json", "--out", _p(f, "frames")],
         code=0, words=('"builds"',), outputs=("frames", "frames/frame_0000.bvh", "frames/frame_0001.bvh")),
]

from tests.hostile import cases_boundary  # noqa: E402  (its cases read BASE, defined above)

CASES = [*SCENE_FILES, *SCENE_PATHS, *PROCEDURAL, *CONTAINER, *TRACE_SCHEMA, *COMPARE, *BVH, *BENCH, *LESSON,
         *OUTPUTS, *OPTIONS, *cases_boundary.CASES]
