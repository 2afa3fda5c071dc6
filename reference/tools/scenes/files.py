"""Scene files: .npy primitive arrays, OBJ (obj.py), and PLY, STL and glTF/GLB meshes through trimesh.

`read_scene_file` turns a file into a float32 (N, 3, 3) or (N, 2, 3) array; the `Scene`
constructor then validates it (spec/scene.py). This module's job is the part validation cannot
do: say WHERE in the file the problem is. Bad input never gives a traceback or a hang:
- only regular files are opened (a FIFO or a device would block or stream forever);
- headers that claim more data than the file holds (.npy, binary STL and PLY, GLB, and a lower
  bound for ASCII PLY) are checked against the file size before anything is allocated, so a
  hostile count fails fast; then the declared counts against PLOC_MAX_PRIMITIVES, and header
  sizes against PLOC_MAX_HEADER_BYTES (archive.py declares the limits);
- a glTF document is checked before trimesh reads it (gltf.py: accessors inside their buffers,
  a node forest of bounded depth, bounded instancing);
- any exception from numpy or trimesh becomes one SceneError naming the file and the parser's
  message;
- OBJ is read by our own reader (obj.py says why), which names the line of any problem; for
  ASCII PLY and STL a small line scanner runs when trimesh fails or the result is bad, and
  reports the first bad line (`model.obj: line 12: vertex coordinate 'nan' is
  not finite`); binary formats name the primitive index instead;
- float64 coordinates that overflow float32 are an error naming the primitive (or the line), never
  a silent infinity.
"""

from __future__ import annotations

import math
import os
import struct
import tokenize
import warnings
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from ploc.reference.io.limits import MAX_HEADER_BYTES, MAX_PRIMITIVES, NPY_MAX_HEADER_BYTES

from ploc.reference.io.files import regular_input
from ploc.reference.spec.errors import SceneError
from ploc.reference.spec.scene import AXES, check_layout, first_nonfinite

MESH_TYPES = {".obj": "obj", ".ply": "ply", ".stl": "stl", ".glb": "glb", ".gltf": "gltf"}
SUPPORTED_EXTENSIONS = tuple(sorted([".npy", *MESH_TYPES]))
FORMAT_NAMES = {"obj": "OBJ", "ply": "PLY", "stl": "STL", "glb": "GLB", "gltf": "glTF"}


def read_scene_file(path: str | os.PathLike) -> np.ndarray:
    """Read a scene file into a float32 primitive array (not yet validated: Scene does that)."""
    source = os.fspath(path)
    file = Path(source)
    if source == "":
        raise SceneError("'': empty scene name (give builtin:NAME, shared:NAME or a file)")
    if not file.exists():
        hint = " (built-in scenes are written builtin:NAME)" if ":" in source else ""
        raise SceneError(f"{source}: file not found{hint}")
    regular_input(file, SceneError, "scene file")
    extension = file.suffix.lower()
    if extension != ".npy" and extension not in MESH_TYPES:
        supported = ", ".join(SUPPORTED_EXTENSIONS)
        raise SceneError(f"{source}: unsupported file type {extension or '(none)'!r}; "
                         f"supported: {supported}")
    try:
        if file.stat().st_size == 0:
            raise SceneError(f"{source}: empty file")
        if extension == ".npy":
            return _read_npy(file, source)
        return _read_mesh(file, source, MESH_TYPES[extension])
    except OSError as error:
        raise SceneError(f"{source}: cannot read file ({error.strerror or error})") from error


# ---------------------------------------------------------------------------------------------
# .npy


def _read_npy_header(handle, source: str) -> tuple[np.dtype, tuple[int, ...]]:
    fmt = np.lib.format
    try:
        version = fmt.read_magic(handle)
    except ValueError as error:
        raise SceneError(f"{source}: not a .npy file (bad magic bytes)") from error
    readers = {(1, 0): fmt.read_array_header_1_0, (2, 0): fmt.read_array_header_2_0}
    if version not in readers:
        raise SceneError(f"{source}: unsupported .npy format version {version[0]}.{version[1]}")
    try:
        shape, _fortran_order, dtype = readers[version](handle, max_header_size=NPY_MAX_HEADER_BYTES)
    except (ValueError, SyntaxError, tokenize.TokenError, MemoryError, RecursionError) as error:
        raise SceneError(f"{source}: corrupt .npy header ({error})") from error
    return dtype, tuple(shape)


def _read_npy(file: Path, source: str) -> np.ndarray:
    with open(file, "rb") as handle:
        dtype, shape = _read_npy_header(handle, source)
        data_start = handle.tell()
    # Check dtype and shape from the header, before reading (or allocating) any data.
    check_layout(dtype, shape, source)
    needed = data_start + math.prod(shape) * dtype.itemsize
    size = file.stat().st_size
    if size < needed:
        raise SceneError(f"{source}: truncated .npy file: the header declares shape {shape} "
                         f"({needed} bytes) but the file has {size} bytes")
    MAX_PRIMITIVES.check(shape[0], source, "primitive count", SceneError)
    try:
        return np.load(file, allow_pickle=False)
    except (ValueError, EOFError) as error:
        raise SceneError(f"{source}: cannot read .npy file ({error})") from error


# ---------------------------------------------------------------------------------------------
# Meshes through trimesh


def _read_mesh(file: Path, source: str, file_type: str) -> np.ndarray:
    if file_type == "obj":  # our own reader: obj.py says why
        from ploc.reference.tools.scenes.obj import read_obj

        return read_obj(file, source).astype(np.float32)
    is_text = _check_header(file, source, file_type)
    fmt = FORMAT_NAMES[file_type]
    try:
        vertices, faces = _trimesh_load(file, file_type)
        triangles = vertices[faces]
    except Exception as error:  # any parser failure is the user's file, not our bug
        detail = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
        problem = f"cannot parse {fmt} file ({detail})"
        raise _diagnose(file, source, file_type, is_text, problem) from error
    if len(triangles) == 0:
        raise _diagnose(file, source, file_type, is_text, "no triangles (empty, or points only)")
    declared = _declared_faces(file, source, file_type)
    if len(triangles) < declared:
        # trimesh silently drops faces it cannot read (a cut last line, missing rows): a lost
        # primitive must never pass, so the scanner names the line, or the counts are reported.
        problem = f"{declared} faces declared but only {len(triangles)} triangles read (truncated or malformed)"
        raise _diagnose(file, source, file_type, is_text, problem)
    where = first_nonfinite(triangles)
    if where is not None:
        raise _diagnose(file, source, file_type, is_text, where)
    return _to_float32(triangles, file, source, file_type, is_text)


def _declared_faces(file: Path, source: str, file_type: str) -> int:
    """A lower bound on the triangles a mesh file must yield (each face gives at least one)."""
    if file_type == "ply":
        _fmt, elements, _ = _read_ply_header(file, source)
        return next((max(count, 0) for name, count, _ in elements if name == "face"), 0)
    return 0


def _trimesh_load(file: Path, file_type: str) -> tuple[np.ndarray, np.ndarray]:
    import trimesh  # imported here: .npy and built-in scenes do not pay for it

    # trimesh computes normals on load, which warns on NaN input; the scan reports it instead.
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        # process=False keeps vertices unmerged and in file order; force="mesh" concatenates a
        # glTF scene's meshes with their node transforms applied and triangulates polygons.
        mesh = trimesh.load(str(file), file_type=file_type, force="mesh", process=False)
    vertices = np.asarray(getattr(mesh, "vertices", np.empty((0, 3))), dtype=np.float64)
    faces = np.asarray(getattr(mesh, "faces", np.empty((0, 3))), dtype=np.int64)
    if faces.size == 0:
        faces = np.empty((0, 3), dtype=np.int64)
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"faces have shape {faces.shape}, expected (N, 3)")
    if len(faces) and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise IndexError("a face index is out of range")
    return vertices, faces


def _to_float32(triangles: np.ndarray, file: Path, source: str, file_type: str,
                is_text: bool) -> np.ndarray:
    """Convert float64 triangles to float32; a finite value too large for float32 is an error."""
    with np.errstate(over="ignore"):
        result = triangles.astype(np.float32)
    overflow = np.isinf(result)
    if overflow.any():
        i, vertex, axis = np.unravel_index(int(np.argmax(overflow.reshape(-1))), overflow.shape)
        value = float(triangles[i, vertex, axis])
        where = f"primitive {i}, vertex {vertex}, {AXES[axis]} = {value!r} overflows float32"
        raise _diagnose(file, source, file_type, is_text, where)
    return result


def _diagnose(file: Path, source: str, file_type: str, is_text: bool, fallback: str) -> SceneError:
    """The error to raise: the scanner's first bad line for a text format, else `fallback`."""
    if is_text:
        try:
            problem = TEXT_SCANNERS[file_type](file)
        except (OSError, UnicodeError, MemoryError):
            problem = None
        if problem is not None:
            return SceneError(f"{source}: {problem}")
    return SceneError(f"{source}: {fallback}")


# ---------------------------------------------------------------------------------------------
# Header checks: hostile counts fail here, quickly, before trimesh allocates anything.


def _check_header(file: Path, source: str, file_type: str) -> bool:
    """Check a binary header against the file size; return whether the file is a text format."""
    if file_type == "stl":
        return _check_stl(file, source)
    if file_type == "ply":
        return _check_ply(file, source)
    if file_type in ("glb", "gltf"):
        from ploc.reference.tools.scenes import gltf

        (gltf.check_glb if file_type == "glb" else gltf.check_gltf)(file, source)
    return False


STL_HEADER_BYTES, STL_TRIANGLE_BYTES = 84, 50


def _check_stl(file: Path, source: str) -> bool:
    size = file.stat().st_size
    with open(file, "rb") as handle:
        head = handle.read(STL_HEADER_BYTES)
    count = struct.unpack_from("<I", head, 80)[0] if len(head) == STL_HEADER_BYTES else None
    expected = None if count is None else STL_HEADER_BYTES + STL_TRIANGLE_BYTES * count
    # Same rule as trimesh: a size matching the header means binary, even if it starts 'solid'.
    if size == expected:
        MAX_PRIMITIVES.check(count, source, "STL triangle count", SceneError)
        return False
    if head.lstrip().lower().startswith(b"solid"):
        MAX_PRIMITIVES.check(_count_word(file, b"endloop"), source, "STL facet count", SceneError)
        return True
    if count is None:
        raise SceneError(f"{source}: not an STL file: {size} bytes, shorter than the "
                         f"{STL_HEADER_BYTES}-byte binary header, and not ASCII ('solid ...')")
    declared = f"the header declares {count} triangles ({expected} bytes)"
    if size < expected:
        raise SceneError(f"{source}: truncated binary STL: {declared} "
                         f"but the file has {size} bytes")
    raise SceneError(f"{source}: binary STL has {size - expected} bytes of trailing data: "
                     f"{declared} but the file has {size} bytes")


def _count_word(file: Path, word: bytes, chunk: int = 1 << 24) -> int:
    """Case-insensitive occurrences of `word` in a file, read in chunks (memory stays one chunk)."""
    count, tail = 0, b""
    with open(file, "rb") as handle:
        while block := handle.read(chunk):
            text = tail + block.lower()
            count += text.count(word)
            # Carry the last len(word) - 1 bytes: too short to hold the word, long enough to
            # complete one split across two chunks.
            tail = text[-(len(word) - 1):]
    return count


PLY_SCALAR_BYTES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
    "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}


PlyElement = tuple[str, int, list[list[str]]]  # (name, count, [property tokens])


def _read_ply_header(file: Path, source: str) -> tuple[str, list[PlyElement], int]:
    """(format, elements, header length in bytes)."""
    limit = MAX_HEADER_BYTES.value
    with open(file, "rb") as handle:
        head = handle.read(limit)
        longer = bool(handle.read(1))
    if not head.startswith(b"ply"):
        raise SceneError(f"{source}: not a PLY file (it does not start with 'ply')")
    end = head.find(b"end_header")
    if end < 0 and longer:
        raise SceneError(f"{source}: PLY header has no 'end_header' within the limit of {limit} bytes "
                         f"(set ${MAX_HEADER_BYTES.name} to allow more)")
    if end < 0:
        raise SceneError(f"{source}: PLY header has no 'end_header' line")
    newline = head.find(b"\n", end)
    header_bytes = len(head) if newline < 0 else newline + 1
    fmt, elements = "", []
    for line in head[:end].decode("ascii", errors="replace").splitlines():
        words = line.split()
        if words[:1] == ["format"] and len(words) > 1:
            fmt = words[1]
        elif words[:1] == ["element"] and len(words) == 3:
            try:
                elements.append((words[1], int(words[2]), []))
            except ValueError:
                raise SceneError(f"{source}: PLY element {words[1]!r} has a bad count "
                                 f"{words[2]!r}") from None
        elif words[:1] == ["property"] and elements:
            elements[-1][2].append(words[1:])
    return fmt, elements, header_bytes


def _check_ply(file: Path, source: str) -> bool:
    fmt, elements, header_bytes = _read_ply_header(file, source)
    ascii_body = fmt == "ascii"
    # Lower bound on the body: every scalar, and each list's length field (lists may be empty);
    # in ASCII each value takes at least two bytes (a digit and a separator).
    needed = header_bytes
    for _name, count, properties in elements:
        row = 0
        for words in properties:
            type_name = words[1] if words[:1] == ["list"] and len(words) > 1 else (words[0] if words else "")
            row += 2 if ascii_body else PLY_SCALAR_BYTES.get(type_name, 1)
        needed += max(count, 0) * row
    size = file.stat().st_size
    if size < needed:
        problem = scan_ply(file) if ascii_body else None  # names the line where the rows run out
        if problem is not None:
            raise SceneError(f"{source}: {problem}")
        counts = ", ".join(f"{count} {name}" for name, count, _ in elements)
        kind = "ASCII" if ascii_body else "binary"
        raise SceneError(f"{source}: truncated {kind} PLY: the header declares {counts}, "
                         f"at least {needed} bytes, but the file has {size} bytes")
    for name, count, _ in elements:
        if name == "face":
            MAX_PRIMITIVES.check(count, source, "PLY face count", SceneError)
        elif name == "vertex":
            MAX_PRIMITIVES.check(count // 3, source, "PLY vertex count / 3", SceneError)
    return ascii_body


# ---------------------------------------------------------------------------------------------
# Line scanners for text formats: each returns 'line N: what is wrong' or None.


def _lines(file: Path) -> Iterator[tuple[int, list[str]]]:
    with open(file, encoding="utf-8", errors="replace") as handle:
        for number, line in enumerate(handle, start=1):
            yield number, line.split("#", 1)[0].split()


def _coordinate_problem(token: str, what: str) -> str | None:
    try:
        value = float(token)
    except ValueError:
        return f"{what} {token!r} is not a number"
    if not math.isfinite(value):
        return f"{what} {token!r} is not finite"
    with np.errstate(over="ignore"):
        if np.isinf(np.float32(value)):
            return f"{what} {token!r} overflows float32"
    return None


def _coordinates_problem(words: list[str], what: str) -> str | None:
    if len(words) < 3:
        return f"{what} has {len(words)} values, needs 3"
    for token in words[:3]:
        problem = _coordinate_problem(token, f"{what} coordinate")
        if problem is not None:
            return problem
    return None


def scan_stl(file: Path) -> str | None:
    """First bad `vertex` or `facet normal` line of an ASCII STL, or a facet without 3 vertices."""
    in_loop, vertices = False, 0
    for number, words in _lines(file):
        words = [word.lower() for word in words]
        if words[:1] == ["vertex"]:
            vertices += 1
            problem = _coordinates_problem(words[1:], "vertex")
        elif words[:2] == ["facet", "normal"]:
            problem = _normal_problem(words[2:])
        elif words[:2] == ["outer", "loop"]:
            in_loop, vertices, problem = True, 0, None
        elif words[:1] == ["endloop"]:
            wrong = in_loop and vertices != 3
            problem = f"facet has {vertices} vertices, expected 3" if wrong else None
            in_loop = False
        else:
            continue
        if problem is not None:
            return f"line {number}: {problem}"
    return None


def _normal_problem(words: list[str]) -> str | None:
    # Normals are recomputed, so a non-finite one is harmless; an unparsable one breaks trimesh.
    for token in words:
        try:
            float(token)
        except ValueError:
            return f"normal component {token!r} is not a number"
    return None


def scan_ply(file: Path) -> str | None:
    """First bad row of an ASCII PLY body: vertex coordinates, face indices, or a short file."""
    _fmt, elements, _ = _read_ply_header(file, str(file))
    rows = _ply_rows(file)
    vertex_count = next((count for name, count, _ in elements if name == "vertex"), 0)
    last = 0
    for name, count, properties in elements:
        for row in range(count):
            number, words = next(rows, (None, None))
            if number is None:
                return (f"line {last}: the file ends after {row} of the {count} {name!r} rows "
                        f"the header declares (truncated)")
            last = number
            problem = _ply_row_problem(name, properties, words, vertex_count)
            if problem is not None:
                return f"line {number}: {problem}"
    return None


def _ply_rows(file: Path) -> Iterator[tuple[int, list[str]]]:
    """Non-blank lines after end_header, with their line numbers."""
    lines = _lines(file)
    for _, words in lines:
        if words[:1] == ["end_header"]:
            break
    for number, words in lines:
        if words:
            yield number, words


def _ply_row_problem(element: str, properties: list[list[str]], words: list[str],
                     vertex_count: int) -> str | None:
    position = 0
    for prop in properties:
        if prop[:1] == ["list"]:
            if position >= len(words):
                return f"{element} row has too few values"
            count_text, position = words[position], position + 1
            try:
                count = int(count_text)
            except ValueError:
                return f"{element} list length {count_text!r} is not an integer"
            items, position = words[position:position + count], position + count
            if len(items) < count:
                return f"{element} row has too few values"
            if element == "face":
                problem = _ply_face_problem(items, vertex_count)
                if problem is not None:
                    return problem
            continue
        if position >= len(words):
            return f"{element} row has too few values"
        token, position = words[position], position + 1
        name = prop[-1] if prop else ""
        if element == "vertex" and name in ("x", "y", "z"):
            problem = _coordinate_problem(token, "vertex coordinate")
            if problem is not None:
                return problem
    return None


def _ply_face_problem(items: list[str], vertex_count: int) -> str | None:
    if len(items) < 3:
        return f"face has {len(items)} vertices, needs at least 3"
    for token in items:
        try:
            index = int(token)
        except ValueError:
            return f"face index {token!r} is not an integer"
        if not 0 <= index < vertex_count:
            return f"face index {index} is out of range ({vertex_count} vertices)"
    return None


TEXT_SCANNERS: dict[str, Callable[[Path], str | None]] = {
    "stl": scan_stl, "ply": scan_ply,
}
