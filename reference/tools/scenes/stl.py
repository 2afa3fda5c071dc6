"""STL, binary and ASCII: the three vertices of each facet, nothing else (normals and attribute
bytes are not used by a BVH; an ASCII normal is checked to be three numbers, never used).

Binary: an 80-byte header, a little-endian uint32 triangle count, then 50 bytes per triangle. The
count is checked against the file size and PLOC_MAX_PRIMITIVES before anything is allocated, and
a file whose size matches its count exactly is binary even when its header starts with 'solid'
(many exporters write that).
ASCII: the grammar, checked on every line (not only when something else fails):

    solid [name]
      facet normal ni nj nk
        outer loop
          vertex x y z      (exactly three)
        endloop
      endfacet
    endsolid [name]

keywords in any case, one statement per line, several solids in one file allowed. A facet of 2 or
4 vertices, a missing `endloop`, a coordinate that is not a finite float32 or a file that ends
inside a solid is an error naming its line.
"""

from __future__ import annotations

import struct
from array import array
from pathlib import Path

import numpy as np

from ploc.reference.io.limits import MAX_PRIMITIVES
from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.scenes.mesh import to_float32
from ploc.reference.tools.scenes.text import bounded_lines, coordinate

HEADER_BYTES, TRIANGLE_BYTES = 84, 50
TRIANGLE = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])


def read_stl(file: Path, source: str) -> np.ndarray:
    """float32 (T, 3, 3) triangles of a binary or ASCII STL file."""
    size = file.stat().st_size
    with open(file, "rb") as handle:
        head = handle.read(HEADER_BYTES)
        count = struct.unpack_from("<I", head, 80)[0] if len(head) == HEADER_BYTES else None
        expected = None if count is None else HEADER_BYTES + TRIANGLE_BYTES * count
        if size == expected:
            MAX_PRIMITIVES.check(count, source, "STL triangle count", SceneError)
            if count == 0:
                raise SceneError(f"{source}: no triangles (the binary STL header counts 0)")
            data = np.fromfile(handle, dtype=TRIANGLE, count=count)
            return to_float32(data["vertices"], source)
        if head.lstrip().lower().startswith(b"solid"):
            handle.seek(0)
            return _read_ascii(handle, source)
    if count is None:
        raise SceneError(f"{source}: not an STL file: {size} bytes, shorter than the "
                         f"{HEADER_BYTES}-byte binary header, and not ASCII ('solid ...')")
    declared = f"the header declares {count} triangles ({expected} bytes)"
    if size < expected:
        raise SceneError(f"{source}: truncated binary STL: {declared} but the file has {size} bytes")
    raise SceneError(f"{source}: binary STL has {size - expected} bytes of trailing data: "
                     f"{declared} but the file has {size} bytes")


# What each state of the ASCII grammar expects next, and the state it leads to.
OUTSIDE, SOLID, FACET, LOOP, END_FACET = range(5)
EXPECTED = {OUTSIDE: "solid", SOLID: "facet normal or endsolid", FACET: "outer loop",
            LOOP: "vertex or endloop", END_FACET: "endfacet"}


def _read_ascii(handle, source: str) -> np.ndarray:
    limit = MAX_PRIMITIVES.value
    coords = array("d")
    state, vertices, facets, number = OUTSIDE, 0, 0, 0

    def fail(text: str):
        raise SceneError(f"{source}: line {number}: {text}")

    for number, line in bounded_lines(handle, source):
        words = line.split()
        if not words:
            continue
        keyword = words[0].lower()
        if state == OUTSIDE:
            if keyword != b"solid":
                fail(f"expected 'solid', found {_shown(words[0])}")
            state = SOLID
        elif state == SOLID:
            if keyword == b"endsolid":
                state = OUTSIDE
            elif keyword == b"facet":
                if len(words) != 5 or words[1].lower() != b"normal":
                    fail("expected 'facet normal ni nj nk'")
                for token in words[2:]:
                    try:
                        float(token)  # never used (normals are not read), but it must be a number
                    except ValueError:
                        fail(f"normal component {_shown(token)} is not a number")
                facets += 1
                if facets > limit:
                    MAX_PRIMITIVES.check(facets, source, "STL facet count", SceneError)
                state = FACET
            else:
                fail(f"expected 'facet normal' or 'endsolid', found {_shown(words[0])}")
        elif state == FACET:
            if keyword != b"outer" or len(words) != 2 or words[1].lower() != b"loop":
                fail(f"expected 'outer loop', found {_shown(line.strip())}")
            state, vertices = LOOP, 0
        elif state == LOOP:
            if keyword == b"vertex":
                if vertices == 3:
                    fail("facet has more than 3 vertices")
                if len(words) != 4:
                    fail(f"vertex has {len(words) - 1} values, needs 3")
                for token in words[1:]:
                    value, problem = coordinate(token)
                    if problem:
                        fail(f"vertex coordinate {problem}")
                    coords.append(value)
                vertices += 1
            elif keyword == b"endloop":
                if vertices != 3:
                    fail(f"facet has {vertices} vertices, expected 3")
                state = END_FACET
            else:
                fail(f"expected 'vertex' or 'endloop', found {_shown(words[0])}")
        elif state == END_FACET:
            if keyword != b"endfacet":
                fail(f"expected 'endfacet', found {_shown(words[0])}")
            state = SOLID
    if state != OUTSIDE:
        raise SceneError(f"{source}: line {number}: the file ends inside a solid "
                         f"(expected {EXPECTED[state]!r}; truncated)")
    if facets == 0:
        raise SceneError(f"{source}: no triangles (the ASCII STL has no facets)")
    return to_float32(np.frombuffer(coords, dtype=np.float64).reshape(-1, 3, 3), source)


def _shown(token: bytes) -> str:
    text = token.decode("latin-1")
    return repr(text if len(text) <= 40 else text[:40] + "...")
