"""Tests for scene input: built-in scenes, file loaders, and validation at the boundary.

Error tests assert on WHERE the message points (the file name, the line, the primitive index),
not only that an error was raised: the message is the feature.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.scenes import (
    DEFAULT_SCENE,
    Scene,
    builtin_names,
    check_primitives,
    describe_builtins,
    load_scene,
    shared_scene_paths,
    shared_scenes_dir,
)

EXPECTED_KIND = {
    "airplane": "triangles", "ant": "triangles", "city": "triangles", "copies": "triangles",
    "nut": "triangles", "random": "triangles", "room": "triangles", "teaching": "boxes",
}


def scene_error(spec, *fragments: str) -> str:
    """Load `spec`, expect a SceneError starting with the source, containing every fragment."""
    with pytest.raises(SceneError) as caught:
        load_scene(spec)
    message = str(caught.value)
    assert message.startswith(f"{spec}: "), message
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    return message


def write_npy(tmp_path: Path, array: np.ndarray, name: str = "scene.npy") -> Path:
    path = tmp_path / name
    np.save(path, array)
    return path


def write_text(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def sample_mesh() -> trimesh.Trimesh:
    """A small asymmetric mesh: a subdivided icosphere, stretched and moved off the origin."""
    mesh = trimesh.creation.icosphere(subdivisions=1)
    mesh.apply_transform(np.diag([1.5, 0.75, 0.5, 1.0]))
    mesh.apply_translation([0.25, -3.0, 7.0])
    return mesh


# ---------------------------------------------------------------------------------------------
# Built-in scenes


def test_builtin_table_is_complete():
    assert builtin_names() == sorted(EXPECTED_KIND)
    described = describe_builtins()
    assert [name for name, _ in described] == builtin_names()
    for _, description in described:
        assert description and "\n" not in description


@pytest.mark.parametrize("name", sorted(EXPECTED_KIND))
def test_builtin_loads_validates_and_is_deterministic(name):
    scene = load_scene(f"builtin:{name}")
    again = load_scene(f"builtin:{name}")
    assert scene.name == f"builtin:{name}"
    assert scene.kind == EXPECTED_KIND[name]
    assert scene.primitives.dtype == np.float32 and scene.primitives.flags.c_contiguous
    assert scene.primitives.tobytes() == again.primitives.tobytes()
    assert np.array_equal(check_primitives(scene.primitives, name), scene.primitives)
    assert len(scene) == scene.primitives.shape[0] > 0
    check_boxes(scene)


def check_boxes(scene: Scene) -> None:
    boxes = scene.boxes
    assert boxes.shape == (len(scene), 2, 3) and boxes.dtype == np.float32
    assert (boxes[:, 0] <= boxes[:, 1]).all()
    if scene.kind == "triangles":
        # Exact: float32 min/max of the vertices, each vertex inside, each bound attained.
        assert (boxes[:, :1] <= scene.primitives).all() and (scene.primitives <= boxes[:, 1:]).all()
        assert np.array_equal(boxes[:, 0], scene.primitives.min(axis=1))
        assert np.array_equal(boxes[:, 1], scene.primitives.max(axis=1))
    else:
        assert boxes is scene.primitives


def test_builtin_sizes_match_their_documentation():
    assert 30 <= len(load_scene("builtin:teaching")) <= 50
    assert 2000 <= len(load_scene(DEFAULT_SCENE)) <= 5000
    assert 1000 <= len(load_scene("builtin:room")) <= 10000
    assert len(load_scene("builtin:random")) == 1000
    # city:n=4: a ground of 2 x 2 quads of 2 triangles (8) and 4 x 4 buildings, each a box of
    # 6 faces of 2 triangles (12 each): 8 + 12 * 16.
    assert len(load_scene("builtin:city:n=4")) == 8 + 12 * 16
    assert len(load_scene("builtin:random:n=10")) == 10
    teaching = load_scene("builtin:teaching").primitives
    assert (teaching[:, 1, 2] - teaching[:, 0, 2] < 0.5).all()  # thin in z


def test_builtin_parameters_change_the_scene():
    base = load_scene("builtin:random:n=50").primitives
    assert not np.array_equal(base, load_scene("builtin:random:n=50,seed=1").primitives)
    assert np.array_equal(base, load_scene("builtin:random: n=50 , seed=0").primitives)
    assert (load_scene("builtin:random:n=50").primitives >= 0).all()
    assert (load_scene("builtin:random:n=50").primitives <= 1).all()
    copies = load_scene("builtin:copies:n=5").primitives
    assert len(copies) == 5 and (copies == copies[0]).all()


@pytest.mark.parametrize("spec, fragments", [
    ("builtin:nope", ["unknown built-in scene 'nope'", "city", "teaching"]),
    ("builtin:city:m=3", ["unknown parameter 'm'", "valid: n, seed"]),
    ("builtin:city:n=abc", ["n='abc' is not an integer"]),
    ("builtin:city:n=0", ["n=0 is out of range"]),
    ("builtin:city:n=8,n=9", ["'n' given twice"]),
    ("builtin:city:n", ["'n' needs a value"]),
    ("builtin:room:seed=1", ["unknown parameter 'seed'", "valid: none"]),
    ("builtin:random:seed=-1", ["seed=-1 is out of range"]),
])
def test_builtin_bad_spec_is_named(spec, fragments):
    scene_error(spec, *fragments)


def test_default_scene_is_a_city():
    assert DEFAULT_SCENE == "builtin:city"
    assert load_scene(DEFAULT_SCENE).kind == "triangles"


# ---------------------------------------------------------------------------------------------
# Mesh files round-trip through trimesh


@pytest.mark.parametrize("name, options", [
    ("mesh.obj", {}),
    ("ascii.ply", {"encoding": "ascii"}),
    ("binary.ply", {"encoding": "binary"}),
    ("ascii.stl", {"file_type": "stl_ascii"}),
    ("binary.stl", {}),
    ("mesh.glb", {}),
    ("mesh.gltf", {}),  # JSON with external .bin buffers beside it
])
def test_mesh_format_round_trips(tmp_path, name, options):
    mesh = sample_mesh()
    path = tmp_path / name
    mesh.export(path, **options)
    scene = load_scene(path)
    expected = mesh.vertices[mesh.faces].astype(np.float32)
    assert scene.name == str(path) and scene.kind == "triangles"
    assert len(scene) == len(mesh.faces)
    np.testing.assert_allclose(scene.primitives, expected, rtol=1e-6, atol=1e-6)
    check_boxes(scene)


def test_gltf_scene_applies_node_transforms(tmp_path):
    box = trimesh.creation.box()
    scene = trimesh.Scene()
    scene.add_geometry(box, transform=trimesh.transformations.translation_matrix([10, 0, 0]))
    scene.add_geometry(box, transform=trimesh.transformations.translation_matrix([-10, 0, 0]))
    path = tmp_path / "two_boxes.glb"
    scene.export(path)
    loaded = load_scene(path)
    assert len(loaded) == 24
    assert np.array_equal(loaded.boxes[:, 0].min(axis=0), [-10.5, -0.5, -0.5])
    assert np.array_equal(loaded.boxes[:, 1].max(axis=0), [10.5, 0.5, 0.5])


def test_obj_quads_are_triangulated(tmp_path):
    path = write_text(tmp_path, "quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    assert len(load_scene(path)) == 2


def test_obj_negative_indices(tmp_path):
    path = write_text(tmp_path, "negative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n")
    assert np.array_equal(load_scene(path).primitives[0], [[0, 0, 0], [1, 0, 0], [0, 1, 0]])


# ---------------------------------------------------------------------------------------------
# .npy files


def test_npy_triangles_and_boxes_load(tmp_path):
    triangles = np.random.default_rng(1).uniform(-1, 1, (20, 3, 3)).astype(np.float32)
    scene = load_scene(write_npy(tmp_path, triangles, "triangles.npy"))
    assert scene.kind == "triangles" and np.array_equal(scene.primitives, triangles)
    boxes = np.stack([triangles.min(axis=1), triangles.max(axis=1)], axis=1)
    scene = load_scene(write_npy(tmp_path, boxes, "boxes.npy"))
    assert scene.kind == "boxes" and np.array_equal(scene.boxes, boxes)


def test_npy_big_endian_float32_is_accepted(tmp_path):
    triangles = np.arange(27, dtype=">f4").reshape(3, 3, 3)
    scene = load_scene(write_npy(tmp_path, triangles))
    assert scene.primitives.dtype == np.dtype("=f4")
    assert np.array_equal(scene.primitives, triangles)


def poisoned(value: float, index: tuple[int, int, int], shape=(30, 3, 3)) -> np.ndarray:
    array = np.ones(shape, dtype=np.float32)
    if shape[1] == 2:
        array[:, 0] = 0.0
    array[index] = value
    return array


@pytest.mark.parametrize("array, fragments", [
    (np.ones((4, 3, 3)), ["dtype float64, expected float32"]),
    (np.ones((4, 3, 3), dtype=np.int32), ["dtype int32"]),
    (np.ones((5, 4, 3), dtype=np.float32), ["shape (5, 4, 3)"]),
    (np.ones((9, 3), dtype=np.float32), ["shape (9, 3)"]),
    (np.ones((0, 3, 3), dtype=np.float32), ["no primitives"]),
    (poisoned(np.nan, (17, 2, 1)), ["primitive 17, vertex 2, y is nan"]),
    (poisoned(np.inf, (3, 0, 2)), ["primitive 3, vertex 0, z is inf"]),
    (poisoned(-np.inf, (29, 1, 0)), ["primitive 29, vertex 1, x is -inf"]),
    (poisoned(np.nan, (2, 1, 0), shape=(6, 2, 3)), ["primitive 2, hi, x is nan"]),
    (poisoned(-1.0, (4, 1, 1), shape=(6, 2, 3)), ["primitive 4, lo.y = 0.0 > hi.y = -1.0"]),
])
def test_npy_bad_content_names_the_primitive(tmp_path, array, fragments):
    scene_error(write_npy(tmp_path, array, "bad.npy"), *fragments)


def test_first_bad_primitive_is_reported(tmp_path):
    array = poisoned(np.nan, (20, 0, 0))
    array[7, 2, 2] = np.inf
    scene_error(write_npy(tmp_path, array), "primitive 7, vertex 2, z is inf")


def test_npy_damaged_files(tmp_path):
    good = write_npy(tmp_path, np.zeros((10, 3, 3), dtype=np.float32))
    truncated = tmp_path / "truncated.npy"
    truncated.write_bytes(good.read_bytes()[:-20])
    scene_error(truncated, "truncated .npy file", "(10, 3, 3)")
    garbage = tmp_path / "garbage.npy"
    garbage.write_bytes(b"this is not a numpy file at all")
    scene_error(garbage, "not a .npy file")
    pickled = tmp_path / "object.npy"
    np.save(pickled, np.array([1, "a", None], dtype=object), allow_pickle=True)
    scene_error(pickled, "dtype object")


def test_npy_header_claiming_a_huge_array_fails_fast(tmp_path):
    path = tmp_path / "huge.npy"
    with open(path, "wb") as handle:
        header = {"descr": "<f4", "fortran_order": False, "shape": (10**9, 3, 3)}
        np.lib.format.write_array_header_1_0(handle, header)
        handle.write(b"\0" * 100)
    start = time.perf_counter()
    scene_error(path, "truncated .npy file", "(1000000000, 3, 3)")
    assert time.perf_counter() - start < 1.0


def test_missing_file_and_unknown_extension(tmp_path):
    scene_error(tmp_path / "absent.obj", "file not found")
    scene_error(write_text(tmp_path, "scene.xyz", "1 2 3\n"), "unsupported file type '.xyz'",
                ".npy", ".obj", ".ply", ".stl", ".glb")
    scene_error(tmp_path, "is a directory")


# ---------------------------------------------------------------------------------------------
# Text formats name the first bad line


@pytest.mark.parametrize("text, line, fragment", [
    ("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n", 3, "vertex coordinate 'nan' is not finite"),
    ("# c\nv 0 0 0\nv 1 0 0\nv 0 1 inf\nf 1 2 3\n", 4, "vertex coordinate 'inf' is not finite"),
    ("v 0 0 0\nv 1 0 0\nv 0 abc 0\nf 1 2 3\n", 3, "vertex coordinate 'abc' is not a number"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\n", 5, "face index 9 is out of range (3 vertices)"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", 4, "face index 'x' is not an integer"),
    ("v 0 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n", 2, "vertex coordinate '1e300' overflows float32"),
], ids=["nan", "inf-after-comment", "unparsable", "index-out-of-range", "bad-index", "overflow"])
def test_obj_reports_the_bad_line(tmp_path, text, line, fragment):
    scene_error(write_text(tmp_path, "model.obj", text), f"line {line}: {fragment}")


ASCII_STL = """solid test
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 1 0 0
vertex 0 1 0
endloop
endfacet
facet normal 0 0 1
outer loop
vertex 0 0 1
vertex 1 {value} 1
vertex 0 1 1
endloop
endfacet
endsolid test
"""


@pytest.mark.parametrize("value, fragment", [
    ("inf", "vertex coordinate 'inf' is not finite"),
    ("nan", "vertex coordinate 'nan' is not finite"),
    ("zz", "vertex coordinate 'zz' is not a number"),
])
def test_ascii_stl_reports_the_bad_line(tmp_path, value, fragment):
    path = write_text(tmp_path, "model.stl", ASCII_STL.format(value=value))
    scene_error(path, f"line 12: {fragment}")


def ascii_ply(vertices: list[str], faces: list[str], vertex_count=None) -> str:
    header = ["ply", "format ascii 1.0", f"element vertex {vertex_count or len(vertices)}",
              "property float x", "property float y", "property float z",
              f"element face {len(faces)}", "property list uchar int vertex_indices",
              "end_header"]
    return "\n".join(header + vertices + faces) + "\n"


@pytest.mark.parametrize("text, fragment", [
    (ascii_ply(["0 0 0", "1 nan 0", "0 1 0"], ["3 0 1 2"]),
     "line 11: vertex coordinate 'nan' is not finite"),
    (ascii_ply(["0 0 0", "1 0 0", "0 1 0"], ["3 0 1 7"]),
     "line 13: face index 7 is out of range (3 vertices)"),
    (ascii_ply(["0 0 0", "1 0 0", "0 1 0"], ["3 0 1 2"], vertex_count=10**9),
     "line 13: the file ends after 4 of the 1000000000 'vertex' rows"),
], ids=["nan", "index-out-of-range", "truncated"])
def test_ascii_ply_reports_the_bad_line(tmp_path, text, fragment):
    scene_error(write_text(tmp_path, "model.ply", text), fragment)


# ---------------------------------------------------------------------------------------------
# Binary formats name the primitive; hostile headers fail fast


def binary_stl(triangles: np.ndarray, claimed: int | None = None) -> bytes:
    count = len(triangles) if claimed is None else claimed
    body = b"".join(struct.pack("<12fH", *([0.0] * 3), *tri.reshape(-1), 0) for tri in triangles)
    return b"\0" * 80 + struct.pack("<I", count) + body


def test_binary_stl_nan_names_the_primitive(tmp_path):
    triangles = np.tile(np.eye(3, dtype=np.float32), (5, 1, 1))
    triangles[3, 1, 2] = np.nan
    path = tmp_path / "model.stl"
    path.write_bytes(binary_stl(triangles))
    scene_error(path, "primitive 3, vertex 1, z is nan")


def test_binary_stl_claiming_a_billion_triangles_fails_fast(tmp_path):
    path = tmp_path / "hostile.stl"
    path.write_bytes(binary_stl(np.zeros((2, 3, 3), dtype=np.float32), claimed=10**9))
    start = time.perf_counter()
    scene_error(path, "truncated binary STL", "1000000000 triangles")
    assert time.perf_counter() - start < 1.0


def test_binary_stl_with_trailing_bytes_is_named(tmp_path):
    path = tmp_path / "padded.stl"
    path.write_bytes(binary_stl(np.zeros((2, 3, 3), dtype=np.float32)) + b"\0" * 7)
    scene_error(path, "7 bytes of trailing data", "2 triangles (184 bytes)")


def test_binary_ply_claiming_huge_counts_fails_fast(tmp_path):
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\n"
              "property float x\nproperty float y\nproperty float z\nelement face 1000000000\n"
              "property list uchar int vertex_indices\nend_header\n")
    path = tmp_path / "hostile.ply"
    path.write_bytes(header.encode() + b"\0" * 100)
    start = time.perf_counter()
    scene_error(path, "truncated binary PLY", "1000000000 vertex")
    assert time.perf_counter() - start < 1.0


def test_float64_overflow_in_binary_ply_names_the_primitive(tmp_path):
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype="<f8")
    vertices[3, 1] = 1e300
    faces = [(0, 1, 2), (0, 1, 3)]
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex 4\n"
              "property double x\nproperty double y\nproperty double z\nelement face 2\n"
              "property list uchar int vertex_indices\nend_header\n")
    body = vertices.tobytes() + b"".join(struct.pack("<B3i", 3, *face) for face in faces)
    path = tmp_path / "doubles.ply"
    path.write_bytes(header.encode() + body)
    scene_error(path, "primitive 1, vertex 2, y = 1e+300 overflows float32")


def test_points_only_file_has_no_triangles(tmp_path):
    path = write_text(tmp_path, "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    scene_error(path, "no triangles")


@pytest.mark.parametrize("extension", [".obj", ".ply", ".stl", ".glb", ".gltf", ".npy"])
def test_garbage_and_empty_files_give_a_scene_error(tmp_path, extension):
    garbage = tmp_path / f"garbage{extension}"
    garbage.write_bytes(np.random.default_rng(7).bytes(2000))
    message = scene_error(garbage)
    assert "Traceback" not in message and "\n" not in message
    empty = tmp_path / f"empty{extension}"
    empty.write_bytes(b"")
    scene_error(empty, "empty file")


# ---------------------------------------------------------------------------------------------
# check_primitives: canonical output, input untouched


def test_negative_zero_is_canonicalised_and_input_untouched():
    array = np.array([[[-0.0, 1.0, -0.0], [0.0, -0.0, 2.0], [-0.0, -0.0, -0.0]]], dtype=np.float32)
    before = array.copy()
    result = check_primitives(array, "test")
    assert not np.signbit(result).any()
    assert np.array_equal(result, before)
    assert array.tobytes() == before.tobytes() and np.signbit(array).sum() == 6
    assert not np.shares_memory(result, array)


def test_check_primitives_returns_a_fresh_c_contiguous_array():
    base = np.random.default_rng(3).uniform(size=(10, 3, 3)).astype(np.float32)
    strided = base[::2]
    result = check_primitives(strided, "test")
    assert result.flags.c_contiguous and np.array_equal(result, strided)
    assert not np.shares_memory(check_primitives(base, "test"), base)


def test_scene_validates_and_is_read_only():
    with pytest.raises(SceneError, match="^made up: dtype float64"):
        Scene("made up", np.zeros((2, 3, 3)))
    scene = Scene("made up", np.array([[[-0.0, 0, 0], [1, 0, 0], [0, 1, 0]]], dtype=np.float32))
    assert not np.signbit(scene.primitives).any()
    with pytest.raises(ValueError):
        scene.primitives[0, 0, 0] = 5.0
    assert repr(scene) == "Scene('made up', 1 triangles)"


finite_float32 = st.floats(width=32, allow_nan=False, allow_infinity=False)


# Whole triangles drawn directly (1 .. 10 of them, 9 values each): no draw is thrown away.
triangle_values = st.integers(1, 10).flatmap(lambda n: st.lists(finite_float32, min_size=9 * n, max_size=9 * n))


@settings(max_examples=60, deadline=None)
@given(values=triangle_values,
       poison=st.sampled_from([np.nan, np.inf, -np.inf]), position=st.integers(0, 10**6))
def test_check_primitives_agrees_with_a_brute_force_oracle(values, poison, position):
    array = np.array(values, dtype=np.float32).reshape(-1, 3, 3)
    result = check_primitives(array, "prop")
    assert np.array_equal(result, array) and not np.signbit(result[result == 0]).any()
    flat = array.reshape(-1).copy()
    flat[position % flat.size] = poison
    index = position % flat.size
    i, vertex, axis = index // 9, (index // 3) % 3, index % 3
    with pytest.raises(SceneError) as caught:
        check_primitives(flat.reshape(-1, 3, 3), "prop")
    assert str(caught.value) == f"prop: primitive {i}, vertex {vertex}, {'xyz'[axis]} is {poison}"


# ---------------------------------------------------------------------------------------------
# Shared scenes


def test_shared_scenes_dir_follows_the_environment(tmp_path, monkeypatch):
    (tmp_path / "b.npy").write_bytes(b"")
    (tmp_path / "a.npy").write_bytes(b"")
    (tmp_path / "notes.md").write_text("x")
    monkeypatch.setenv("PLOC_SHARED_SCENES", str(tmp_path))
    assert shared_scenes_dir() == tmp_path
    assert shared_scene_paths() == [tmp_path / "a.npy", tmp_path / "b.npy"]
    monkeypatch.setenv("PLOC_SHARED_SCENES", str(tmp_path / "absent"))
    assert shared_scenes_dir() is None and shared_scene_paths() == []


def test_shared_teapot_loads():
    folder = shared_scenes_dir()
    if folder is None:
        pytest.skip("no shared scenes folder (set PLOC_SHARED_SCENES or provide ../shared/scenes)")
    teapot = folder / "teapot.npy"
    if not teapot.exists():
        pytest.skip(f"{teapot} is absent from the shared scenes folder")
    scene = load_scene(teapot)
    assert scene.kind == "triangles" and len(scene) == 6320
    check_boxes(scene)


def test_no_scene_file_is_read_through_a_general_mesh_library(tmp_path):
    """Each format has its own strict reader: loading one of every kind imports no trimesh."""
    import subprocess
    import sys

    from ploc.reference.tools.stress import hostile

    for name, make in hostile.SEEDS.items():
        (tmp_path / name).write_bytes(make())
    script = ("import sys\nfrom ploc.reference.tools.scenes import load_scene\n"
              f"for name in {sorted(hostile.SEEDS)!r}:\n    load_scene({str(tmp_path)!r} + '/' + name)\n"
              "print('trimesh' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
