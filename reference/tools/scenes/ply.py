"""PLY, ASCII and binary, through plyfile: vertex positions and face indices, nothing else.

plyfile reads the format strictly (a row with too few or too many values, an integer written
`1.9`, a value outside its type, a file that ends early: each is an error with its element and
row), never opens another file (`comment TextureFile x.png` is a comment) and lets every
exception through. Around it, checked here:

- before plyfile: the header (ASCII, within PLOC_MAX_HEADER_BYTES, ends with `end_header`), the
  counts it declares against the file size (a lower bound on the body) and against
  PLOC_MAX_VERTICES and PLOC_MAX_PRIMITIVES, so a hostile count fails before any allocation;
- while plyfile reads an ASCII body: every line within PLOC_MAX_LINE_BYTES;
- after: faces of 3 or more corners (polygons become fans, so a file mixing triangles and quads
  is read), every index in range, every position a BVH uses finite and within float32.
ASCII problems are named by their line, binary ones by element and row (or primitive).
A binary face list of constant length 3 is memory-mapped (plyfile checks every row's length);
anything else is read row by row, which is slower but exact.
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np

from ploc.reference.io.limits import MAX_HEADER_BYTES, MAX_LINE_BYTES, MAX_PRIMITIVES, MAX_VERTICES
from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.scenes.mesh import fan, gather
from ploc.reference.tools.scenes.text import FLOAT32_MAX
from ploc.reference.tools.scenes.text import bounded_lines, coordinate, too_long

SCALAR_BYTES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
    "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}
INDEX_NAMES = ("vertex_indices", "vertex_index")

PlyElement = tuple[str, int, list[list[str]]]  # (name, count, [property tokens])


def read_ply_header(file: Path, source: str) -> tuple[str, list[PlyElement], int, int]:
    """(format, elements, header length in bytes, header lines), checked within MAX_HEADER_BYTES."""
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
    try:
        text = head[:header_bytes].decode("ascii")
    except UnicodeDecodeError as error:
        raise SceneError(f"{source}: PLY header is not ASCII (byte {error.start})") from None
    fmt, elements = "", []
    lines = text.splitlines()
    for line in lines:
        words = line.split()
        if words[:1] == ["format"] and len(words) > 1:
            fmt = words[1]
        elif words[:1] == ["element"] and len(words) == 3:
            if not words[2].isdigit():
                raise SceneError(f"{source}: PLY element {words[1]!r} has a bad count {words[2]!r}")
            elements.append((words[1], int(words[2]), []))
        elif words[:1] == ["property"] and elements:
            elements[-1][2].append(words[1:])
    return fmt, elements, header_bytes, len(lines)


def check_ply_header(file: Path, source: str) -> tuple[str, list[PlyElement], int]:
    """The header's counts against the file size and the limits; (format, elements, header lines)."""
    fmt, elements, header_bytes, header_lines = read_ply_header(file, source)
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise SceneError(f"{source}: PLY format {fmt!r} is not ascii, binary_little_endian or binary_big_endian")
    ascii_body = fmt == "ascii"
    # A lower bound on the body: every scalar, and each list's length field (lists may be empty);
    # in ASCII each value takes at least two bytes (a digit and a separator).
    # A face's index list has at least 3 entries (fewer is refused later), so it counts 3 here.
    needed = header_bytes
    for name, count, properties in elements:
        row = 0
        for words in properties:
            is_list = words[:1] == ["list"] and len(words) > 3
            type_name = words[1] if is_list else (words[0] if words else "")
            entries = 3 if is_list and name == "face" and words[3] in INDEX_NAMES else 0
            if ascii_body:  # 2 entries, not 3: a face of two is then named by its line, not "truncated"
                row += 2 * (1 + min(entries, 2))
            else:
                row += SCALAR_BYTES.get(type_name, 1) + entries * SCALAR_BYTES.get(words[2] if is_list else "", 1)
        needed += count * row
    if ascii_body and needed > header_bytes:
        needed -= 1  # the last value needs no separator after it
    size = file.stat().st_size
    if size < needed:
        if ascii_body:  # name the line where the rows run out
            raise SceneError(f"{source}: {_rows_run_out(file, source, elements, header_lines)}")
        counts = ", ".join(f"{count} {name}" for name, count, _ in elements)
        kind = "ASCII" if ascii_body else "binary"
        raise SceneError(f"{source}: truncated {kind} PLY: the header declares {counts}, "
                         f"at least {needed} bytes, but the file has {size} bytes")
    for name, count, _ in elements:
        if name == "face":
            MAX_PRIMITIVES.check(count, source, "PLY face count", SceneError)
        elif name == "vertex":
            MAX_VERTICES.check(count, source, "PLY vertex count", SceneError)
    return fmt, elements, header_lines


def _rows_run_out(file: Path, source: str, elements: list[PlyElement], header_lines: int) -> str:
    """'line N: the file ends after k of the C 'name' rows ...' for an ASCII body too short for its header."""
    with open(file, "rb") as handle:
        rows = sum(1 for number, line in bounded_lines(handle, source) if number > header_lines and line.strip())
    last, seen = header_lines, 0
    for name, count, _ in elements:
        if rows - seen < count:
            return (f"line {header_lines + rows}: the file ends after {rows - seen} of the {count} {name!r} rows "
                    f"the header declares (truncated)")
        seen += count
    return f"line {last + rows}: the file ends early (truncated)"


def _line(file: Path, source: str, wanted: int) -> list[bytes]:
    """The tokens of line `wanted` of a text file (to quote a value as the file writes it)."""
    with open(file, "rb") as handle:
        for number, line in bounded_lines(handle, source):
            if number == wanted:
                return line.split()
    return []


class _BoundedText(io.TextIOWrapper):
    """An ASCII body as plyfile reads it (line by line), each line within MAX_LINE_BYTES."""

    def readline(self, size=-1):
        line = super().readline(self.limit + 2)
        self.lines += 1
        if len(line.rstrip("\r\n")) > self.limit:
            raise too_long(self.source, self.lines, self.limit)
        return line


def read_ply(file: Path, source: str) -> np.ndarray:
    """float32 (T, 3, 3) triangles of a PLY file."""
    import plyfile  # imported here: the other formats do not pay for it

    fmt, elements, header_lines = check_ply_header(file, source)
    names = [name for name, _, _ in elements]
    if "vertex" not in names:
        raise SceneError(f"{source}: PLY has no 'vertex' element")
    if "face" not in names:
        raise SceneError(f"{source}: PLY has no 'face' element (points only: no triangles)")
    first_line = {}  # the line of each element's first row in an ASCII body
    line = header_lines + 1
    for name, count, _ in elements:
        first_line[name] = line
        line += count

    def where(element: str, row: int) -> str:
        return f"line {first_line[element] + row}" if fmt == "ascii" else f"{element} {row}"

    # numpy warns when an ASCII value overflows float32 (it becomes inf); the check below names it.
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        try:
            data = _read(plyfile, file, source, fmt, header_lines, elements)
        except plyfile.PlyElementParseError as error:
            if error.message == "early end-of-file" and error.element is not None and fmt == "ascii":
                raise SceneError(f"{source}: line {first_line[error.element.name] + error.row - 1}: the file ends "
                                 f"after {error.row} of the {error.element.count} {error.element.name!r} rows the "
                                 f"header declares (truncated)") from None
            row = f"{where(error.element.name, error.row)}: " if error.element is not None and error.row is not None else ""
            prop = f"property {error.prop.name!r}: " if error.prop is not None else ""
            raise SceneError(f"{source}: {row}{prop}{error.message}") from None
        except SceneError:
            raise
        except UnicodeDecodeError as error:
            raise SceneError(f"{source}: PLY body is not ASCII text (byte {error.start} of a line)") from None
        except Exception as error:  # plyfile's header errors and numpy's conversions: the file's fault
            raise SceneError(f"{source}: cannot parse PLY file ({type(error).__name__}: {error})") from None
    vertex, face = data["vertex"], data["face"]
    for axis in "xyz":
        if axis not in vertex.data.dtype.names:
            raise SceneError(f"{source}: PLY vertex element has no property {axis!r}")
    positions = np.stack([vertex.data[axis].astype(np.float64) for axis in "xyz"], axis=1)
    faces = _triangles(face, source, where, len(positions))
    bad = ~(np.abs(positions[faces]) <= FLOAT32_MAX).all(axis=2)  # NaN fails the comparison too
    if bad.any() and fmt == "ascii":  # name the vertex's line and quote the value as written
        t, corner = np.unravel_index(int(np.argmax(bad.reshape(-1))), bad.shape)
        number = first_line["vertex"] + int(faces[t, corner])
        tokens = _line(file, source, number)
        columns = [k for k, p in enumerate(vertex.properties) if p.name in ("x", "y", "z")]
        problems = [coordinate(tokens[k])[1] for k in columns if k < len(tokens)]
        problem = next((p for p in problems if p), "is not finite")
        raise SceneError(f"{source}: line {number}: vertex coordinate {problem} (used by primitive {t})")
    return gather(positions, faces, source)


def _read(plyfile, file: Path, source: str, fmt: str, header_lines: int, elements: list[PlyElement]):
    if fmt == "ascii":
        with open(file, "rb") as raw:
            text = _BoundedText(raw, encoding="ascii", newline="")
            # plyfile reads the header from this stream by characters: readline counts body lines.
            text.limit, text.lines, text.source = MAX_LINE_BYTES.value, header_lines, source
            data = plyfile.PlyData.read(text)
            text.detach()
            return data
    lists = {words[3]: 3 for name, _, properties in elements if name == "face"
             for words in properties if words[:1] == ["list"] and len(words) > 3}
    try:
        return plyfile.PlyData.read(str(file), mmap="c", known_list_len={"face": lists})
    except plyfile.PlyElementParseError as error:
        if error.message != "unexpected list length":
            raise
    return plyfile.PlyData.read(str(file), mmap=False)  # faces of several sizes: row by row


def _triangles(face, source: str, where, vertex_count: int) -> np.ndarray:
    """(T, 3) vertex indices, each in range: each face a fan of its corners."""
    names = face.data.dtype.names
    name = next((n for n in INDEX_NAMES if n in names), None)
    if name is None:
        raise SceneError(f"{source}: PLY face element has no 'vertex_indices' list")
    prop = face.ply_property(name)
    if np.dtype(prop.val_dtype).kind not in "iu":
        raise SceneError(f"{source}: PLY face indices are {prop.val_dtype}, not integers")
    column = face.data[name]
    if column.dtype != object and column.ndim == 2:  # memory-mapped: every row has 3 corners
        faces = np.asarray(column, dtype=np.int64)
        bad = ((faces < 0) | (faces >= vertex_count)).any(axis=1)
        if bad.any():
            r = int(np.argmax(bad))
            index = next(int(i) for i in faces[r] if not 0 <= i < vertex_count)
            raise SceneError(f"{source}: {where('face', r)}: face index {index} is out of range ({vertex_count} vertices)")
        return faces
    rows = []
    for r, corners in enumerate(column):
        corners = np.asarray(corners, dtype=np.int64)
        if len(corners) < 3:
            raise SceneError(f"{source}: {where('face', r)}: a face has {len(corners)} vertices, needs at least 3")
        if len(corners) and (corners.min() < 0 or corners.max() >= vertex_count):
            index = next(int(i) for i in corners if not 0 <= i < vertex_count)
            raise SceneError(f"{source}: {where('face', r)}: face index {index} is out of range ({vertex_count} vertices)")
        rows.append(corners[None] if len(corners) == 3 else fan(corners))
    if not rows:
        raise SceneError(f"{source}: no triangles (the PLY face element is empty)")
    return np.concatenate(rows)
