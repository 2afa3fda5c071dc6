"""The OBJ reader against an independent model of the format: hypothesis writes valid files in
every form the format allows (tabs, runs of spaces, CRLF, a BOM, comments, `\\` continuations,
`i`, `i/t`, `i//n`, `i/t/n`, positive and negative indices, polygons) and the reader must give
exactly the triangles the model expects (a fan per polygon, in file order); then one forbidden
edit (index 0, a negative index reaching before vertex 1, an index past the end, a two-value
vertex) must be refused naming the line it is on."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.scenes.obj import read_obj

coordinate = st.floats(-1e6, 1e6, allow_nan=False, width=32)


@st.composite
def obj_files(draw):
    sep = draw(st.sampled_from([" ", "\t", "  ", " \t "]))
    newline = draw(st.sampled_from(["\n", "\r\n"]))
    lines, vertices, expected = [], [], []
    for _ in range(draw(st.integers(1, 12))):
        if not vertices or draw(st.booleans()):
            v = [draw(coordinate) for _ in range(3)]
            vertices.append(v)
            extra = draw(st.sampled_from(["", f"{sep}1", f"{sep}0.5{sep}0.5{sep}0.5"]))  # w, or a colour
            lines.append(sep.join(["v", *map(repr, v)]) + extra)
            continue
        corners = draw(st.lists(st.integers(0, len(vertices) - 1), min_size=3, max_size=5))
        words = []
        for c in corners:
            index = str(c + 1) if draw(st.booleans()) else str(c - len(vertices))  # positive, or back from the last
            words.append(draw(st.sampled_from([index, f"{index}/1", f"{index}//2", f"{index}/3/4"])))
        line = sep.join(["f", *words])
        if draw(st.booleans()):
            line += f"{sep}# a comment, f 0 0 0"
        if len(words) > 3 and draw(st.booleans()):
            cut = len(sep.join(["f", *words[:2]]) + sep)  # where the third corner starts
            line = line[:cut] + "\\" + newline + line[cut:]
        lines.append(line)
        expected += [[vertices[corners[0]], vertices[b], vertices[c]] for b, c in zip(corners[1:-1], corners[2:])]
    if not expected:
        lines.append(sep.join(["f", "1", "1", "1"]))
        expected.append([vertices[0]] * 3)
    lines.insert(0, draw(st.sampled_from(["# made by hypothesis", "o thing", "mtllib x.mtl", "vt 0 0", "vn 0 0 1"])))
    text = newline.join(lines) + draw(st.sampled_from(["", newline]))
    bom = draw(st.booleans())
    return (b"\xef\xbb\xbf" if bom else b"") + text.encode(), np.array(expected, np.float64), lines, newline


@settings(max_examples=150, deadline=None)
@given(obj_files())
def test_valid_files_read_exactly(tmp_path_factory, case):
    data, expected, _, _ = case
    path = tmp_path_factory.mktemp("obj") / "scene.obj"
    path.write_bytes(data)
    assert np.array_equal(read_obj(path, "scene.obj"), expected)


FORBIDDEN = [
    ("f 0 1 1", "index 0"),
    ("f 1 1 -99", "before the first vertex"),
    ("f 1 1 99", "out of range"),
    ("v 1 2", "2 values"),
    ("f 1 1", "2 vertices"),
    ("v 1 2 nan", "not finite"),
]


@settings(max_examples=60, deadline=None)
@given(obj_files(), st.sampled_from(FORBIDDEN), st.data())
def test_forbidden_statements_are_refused_at_their_line(tmp_path_factory, case, forbidden, data):
    raw, _, lines, newline = case
    statement, words = forbidden
    # Insert after the first vertex, before any continuation can merge it with its neighbours.
    position = data.draw(st.integers(1, len(lines)), label="position")
    while position < len(lines) and lines[position - 1].endswith("\\" + newline):
        position += 1
    edited = lines[:position] + [statement] + lines[position:]
    body = newline.join(edited).encode()
    path = tmp_path_factory.mktemp("obj") / "bad.obj"
    path.write_bytes(body)
    physical = newline.join(edited[:position]).count("\n") + 2  # the inserted statement's line number
    with pytest.raises(SceneError) as error:
        read_obj(path, "bad.obj")
    message = str(error.value)
    if statement.startswith("f 1 1 99"):
        assert words in message  # ranges of positive indices are checked once every vertex is read
    else:
        assert f"line {physical}:" in message and words in message, message
