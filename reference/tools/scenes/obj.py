"""The OBJ reader: positions and faces of a Wavefront OBJ file, every problem named by its line.

Why not trimesh here (it reads PLY, STL and glTF for us): its OBJ loader (trimesh 4.x) loses the
first vertex of a file that starts with a UTF-8 byte-order mark, reads nothing from a file that
separates tokens with tabs, refuses inline `# comments`, and accepts what the format forbids
(`f 0 1 2`, and negative indices before any vertex) as other triangles. Each of those is a scene
silently different from the file, so this reader follows the format itself:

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
  and is skipped.
Bytes are parsed as bytes, so a non-UTF-8 comment is harmless and a non-ASCII byte in a number
is "not a number". Indices are kept in compact arrays and the primitive limit is checked as
faces are read, so a huge file fails at the limit, not at the memory it would take.
"""

from __future__ import annotations

import io
import math
from array import array
from pathlib import Path

import numpy as np

from ploc.reference.spec.limits import MAX_PRIMITIVES
from ploc.reference.spec.errors import SceneError

BOM = b"\xef\xbb\xbf"
FLOAT32_MAX = float(np.finfo(np.float32).max)


def read_obj(file: Path, source: str) -> np.ndarray:
    """(T, 3, 3) float64 triangles of an OBJ file; SceneError `source: line N: ...` on bad input.

    One statement at a time, in plain Python: measured on 300,000 triangles it takes 1.3 s where
    trimesh takes 1.25 s, and a whole-file regex-and-numpy fast path measured 1.1 s, too little
    to justify a second reader of the same grammar.
    """
    data = file.read_bytes()
    if data.startswith(BOM):
        data = data[len(BOM):]
    limit = MAX_PRIMITIVES.value
    coords = array("d")
    vertex_lines = array("q")
    corners = array("q")       # 0-based vertex indices, 3 per triangle
    positive_lines = []        # (line, largest positive index) of faces using positive indices
    seen = 0

    def fail(number: int, text: str):
        raise SceneError(f"{source}: line {number}: {text}")

    underscores = b"_" in data  # int() and float() take 1_000; OBJ does not
    for number, words in _statements(data):
        keyword = words[0]
        if underscores and keyword in (b"v", b"f"):
            for token in words[1:]:
                if b"_" in token:
                    what = "vertex coordinate" if keyword == b"v" else "face index"
                    fail(number, f"{what} {token.decode('latin-1')!r} is not a number")
        if keyword == b"v":
            if len(words) < 4:
                fail(number, f"vertex has {len(words) - 1} values, needs 3")
            try:
                coords.extend((float(words[1]), float(words[2]), float(words[3])))
            except ValueError:
                for token in words[1:4]:
                    _coordinate(token, number, fail)
            vertex_lines.append(number)
            seen += 1
        elif keyword == b"f":
            if len(words) < 4:
                fail(number, f"face has {len(words) - 1} vertices, needs at least 3")
            try:  # the common case, plain indices; anything else takes the careful path
                indices = [int(token) for token in words[1:]]
            except ValueError:
                indices = [_face_index(token, number, fail) for token in words[1:]]
            largest = max(indices)
            if min(indices) <= 0:
                indices = [_resolve(index, words[1 + k], number, seen, fail) for k, index in enumerate(indices)]
            else:
                indices = [index - 1 for index in indices]
            if largest > seen:
                positive_lines.append((number, largest))
            triangles = len(corners) // 3 + len(indices) - 2
            if triangles > limit:
                MAX_PRIMITIVES.check(triangles, source, "triangle count", SceneError)
            first = indices[0]
            for b, c in zip(indices[1:-1], indices[2:]):
                corners.extend((first, b, c))
    for number, largest in positive_lines:
        if largest > seen:
            fail(number, f"face index {largest} is out of range ({seen} vertices)")
    if not corners:
        raise SceneError(f"{source}: no triangles (empty, or points only)")
    vertices = np.frombuffer(coords, dtype=np.float64).reshape(-1, 3)
    bad = ~(np.abs(vertices) <= FLOAT32_MAX).all(axis=1)  # NaN fails the comparison too
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        number = vertex_lines[i]
        words = next(w for n, w in _statements(data) if n == number)  # the line as written, for the message
        for token in words[1:4]:
            _coordinate(token, number, fail)
    faces = np.frombuffer(corners, dtype=np.int64).reshape(-1, 3)
    return vertices[faces]


def _statements(data: bytes):
    """(first line number, tokens) of each non-empty statement, comments and continuations applied."""
    pending, start = b"", 0
    # Line by line from a stream, never data.split(): a list of every line would cost far more
    # memory than the file.
    for number, line in enumerate(io.BytesIO(data), start=1):
        line = line.rstrip(b"\r\n")
        if line.endswith(b"\\"):
            if not pending:
                start = number
            pending += line[:-1] + b" "
            continue
        if pending:
            line, pending = pending + line, b""
        else:
            start = number
        words = line.split(b"#", 1)[0].split()
        if words:
            yield start, words
    if pending:
        words = pending.split(b"#", 1)[0].split()
        if words:
            yield start, words


def _coordinate(token: bytes, number: int, fail) -> float:
    text = token.decode("latin-1")
    try:
        value = float(token)
    except ValueError:
        fail(number, f"vertex coordinate {text!r} is not a number")
    if not math.isfinite(value):
        fail(number, f"vertex coordinate {text!r} is not finite")
    if abs(value) > FLOAT32_MAX:
        fail(number, f"vertex coordinate {text!r} overflows float32")
    return value


def _face_index(token: bytes, number: int, fail) -> int:
    """The vertex index of a face corner i, i/t, i//n or i/t/n (its t and n checked for syntax)."""
    parts = token.split(b"/")
    text = token.decode("latin-1")
    if len(parts) > 3 or not parts[0]:
        fail(number, f"face vertex {text!r} is not i, i/t, i//n or i/t/n")
    for k, part in enumerate(parts):
        if not part and k == 1 and len(parts) == 3:
            continue  # i//n: no texture coordinate
        try:
            value = int(part)
        except ValueError:
            fail(number, f"face index {part.decode('latin-1')!r} is not an integer")
        if value == 0:
            fail(number, f"face index 0 in {text!r}: OBJ indices start at 1 (negative ones count back)")
    return int(parts[0])


def _resolve(index: int, token: bytes, number: int, seen: int, fail) -> int:
    """A 1-based or negative (relative) index as a 0-based one; 0 and reaching before vertex 1 are errors."""
    if index == 0:
        fail(number, f"face index 0 in {token.decode('latin-1')!r}: OBJ indices start at 1 (negative ones count back)")
    if index < 0:
        if -index > seen:
            fail(number, f"face index {index} reaches before the first vertex ({seen} vertices read so far)")
        return seen + index
    return index - 1
