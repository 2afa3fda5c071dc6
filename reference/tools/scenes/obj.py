"""The OBJ reader: positions and faces of a Wavefront OBJ file, every problem named by its line.

Why our own reader (general mesh libraries lose the first vertex after a UTF-8 byte-order mark,
read nothing from tab-separated files, refuse inline `# comments` and accept what the format
forbids, `f 0 1 2` and negative indices before any vertex, as other triangles): this one follows
the format itself:

- a UTF-8 byte-order mark is skipped; lines end with LF or CRLF; a line ending in `\\` continues
  on the next; `#` starts a comment anywhere on a line; tokens are separated by spaces or tabs;
- `v x y z [w]` (and `v x y z r g b`, the common colour extension) gives a position from its
  first three numbers; fewer than three, a non-number, NaN, infinity or a value beyond float32 is
  an error naming the line;
- `f a b c ...` takes indices `i`, `i/t`, `i//n` or `i/t/n`: positive indices count from 1 over
  the whole file, negative ones back from the last vertex read so far; 0, an index past the
  vertices, or a negative one reaching before the first vertex is an error naming the line;
  polygons are cut into a fan (a, b, c), (a, c, d), ... in file order;
- every other statement (vt, vn, g, o, s, usemtl, mtllib, l, p, ...) does not change positions
  and is skipped; no other file (a material library, a texture) is ever opened.
Bytes are parsed as bytes, so a non-UTF-8 comment is harmless and a non-ASCII byte in a number
is "not a number". The file is read as a stream, one statement at a time, each within
PLOC_MAX_LINE_BYTES (a continued statement counts all its lines, joined once, so continuations
cost linear time); vertices count against PLOC_MAX_VERTICES and triangles against
PLOC_MAX_PRIMITIVES as they are read, so a huge file fails at the limit, not at the memory it
would take. Indices and coordinates are kept in compact arrays.
"""

from __future__ import annotations

from array import array
from pathlib import Path

import numpy as np

from ploc.reference.io.limits import MAX_LINE_BYTES, MAX_PRIMITIVES, MAX_VERTICES
from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.scenes.text import FLOAT32_MAX, coordinate, integer, too_long

BOM = b"\xef\xbb\xbf"


def read_obj(file: Path, source: str) -> np.ndarray:
    """(T, 3, 3) float64 triangles of an OBJ file; SceneError `source: line N: ...` on bad input.

    One statement at a time, in plain Python: measured on 300,000 triangles it is as fast as a
    general mesh library's OBJ loader, and a whole-file regex-and-numpy fast path was only 15%
    faster, too little to justify a second reader of the same grammar.
    """
    primitive_limit, vertex_limit = MAX_PRIMITIVES.value, MAX_VERTICES.value
    coords = array("d")
    corners = array("q")       # 0-based vertex indices, 3 per triangle
    forward = []               # (line, largest index) of faces naming vertices not read yet
    seen = triangles = 0

    def fail(number: int, text: str):
        raise SceneError(f"{source}: line {number}: {text}")

    with open(file, "rb") as handle:
        for number, statement, words in _statements(handle, source):
            keyword = words[0]
            if keyword == b"v":
                if len(words) < 4:
                    fail(number, f"vertex has {len(words) - 1} values, needs 3")
                try:
                    x, y, z = float(words[1]), float(words[2]), float(words[3])
                    usable = abs(x) <= FLOAT32_MAX and abs(y) <= FLOAT32_MAX and abs(z) <= FLOAT32_MAX
                except ValueError:
                    usable = False
                if not usable or b"_" in statement:
                    for token in words[1:4]:
                        problem = coordinate(token)[1]
                        if problem:
                            fail(number, f"vertex coordinate {problem}")
                coords.extend((x, y, z))
                seen += 1
                if seen > vertex_limit:
                    MAX_VERTICES.check(seen, source, "OBJ vertex count", SceneError)
            elif keyword == b"f":
                count = len(words) - 1
                if count < 3:
                    fail(number, f"face has {count} vertices, needs at least 3")
                triangles += count - 2
                if triangles > primitive_limit:  # before the indices are parsed or kept
                    MAX_PRIMITIVES.check(triangles, source, "triangle count", SceneError)
                try:  # the common case, plain positive indices; anything else takes the careful path
                    indices = [int(token) - 1 for token in words[1:]]
                    plain = b"_" not in statement and min(indices) >= 0 and max(indices) < vertex_limit
                except ValueError:
                    plain = False
                if not plain:
                    indices = [_face_index(token, number, seen, vertex_limit, fail) for token in words[1:]]
                largest = max(indices)
                if largest >= seen:
                    forward.append((number, largest + 1))
                first = indices[0]
                for b, c in zip(indices[1:-1], indices[2:]):
                    corners.extend((first, b, c))
    for number, largest in forward:
        if largest > seen:
            fail(number, f"face index {largest} is out of range ({seen} vertices)")
    if not corners:
        raise SceneError(f"{source}: no triangles (empty, or points only)")
    vertices = np.frombuffer(coords, dtype=np.float64).reshape(-1, 3)
    faces = np.frombuffer(corners, dtype=np.int64).reshape(-1, 3)
    return vertices[faces]


def _statements(handle, source: str):
    """(first line number, statement, tokens) of each non-empty statement, comments and continuations applied."""
    limit = MAX_LINE_BYTES.value
    parts, length, start, number = [], 0, 0, 0
    readline = handle.readline
    while line := readline(limit + 2):  # text.bounded_lines, inlined: this loop is the reader's time
        number += 1
        line = line.rstrip(b"\r\n") if line.endswith(b"\n") else line
        if len(line) > limit:
            raise too_long(source, number, limit)
        if number == 1 and line.startswith(BOM):
            line = line[len(BOM):]
        continued = line.endswith(b"\\")
        if continued or parts:
            if not parts:
                start = number
            piece = line[:-1] if continued else line
            length += len(piece) + 1
            if length > limit:  # a continued statement is one line for the limit
                raise too_long(source, start, limit)
            parts.append(piece)
            if continued:
                continue
            line, parts, length = b" ".join(parts), [], 0
        else:
            start = number
        statement = line.split(b"#", 1)[0]
        words = statement.split()
        if words:
            yield start, statement, words
    if parts:
        statement = b" ".join(parts).split(b"#", 1)[0]
        words = statement.split()
        if words:
            yield start, statement, words


def _face_index(token: bytes, number: int, seen: int, vertex_limit: int, fail) -> int:
    """The 0-based vertex index of a face corner i, i/t, i//n or i/t/n (t and n checked for syntax)."""
    head, slash, rest = token.partition(b"/")
    index = integer(head)
    if index is None or slash:
        parts = token.split(b"/")
        text = token.decode("latin-1")
        if len(parts) > 3 or not parts[0]:
            fail(number, f"face vertex {text!r} is not i, i/t, i//n or i/t/n")
        for k, part in enumerate(parts):
            if not part and k == 1 and len(parts) == 3:
                continue  # i//n: no texture coordinate
            value = integer(part)
            if value is None:
                digits = part.lstrip(b"+-")
                if digits.isdigit():  # an integer too long for any file within the limits
                    fail(number, f"face index {part.decode('latin-1')!r} is out of range "
                                 f"(at most {vertex_limit} vertices: ${MAX_VERTICES.name})")
                fail(number, f"face index {part.decode('latin-1')!r} is not an integer")
            if value == 0:
                fail(number, f"face index 0 in {text!r}: OBJ indices start at 1 (negative ones count back)")
        index = int(parts[0])
    if index > 0:
        if index > vertex_limit:
            fail(number, f"face index {index} is out of range (at most {vertex_limit} vertices: "
                         f"${MAX_VERTICES.name})")
        return index - 1
    if index == 0:
        fail(number, f"face index 0 in {token.decode('latin-1')!r}: OBJ indices start at 1 (negative ones count back)")
    if -index > seen:
        fail(number, f"face index {index} reaches before the first vertex ({seen} vertices read so far)")
    return seen + index
