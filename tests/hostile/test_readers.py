"""The readers themselves, below the CLI: nothing lost from valid files, limits declared and
documented, and an archive read back exactly as written."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from ploc.reference.io import archive, files, limits
from ploc.reference.spec.errors import SceneError, TraceError
from ploc.reference.tools.scenes import load_scene
from ploc.reference.tools.stress import hostile

DOCS = Path(__file__).resolve().parents[2] / "docs" / "limits.md"
VALID_OBJ = [f for f in hostile.FILES if f.name.endswith(".obj") and f.expect is None]


@pytest.mark.parametrize("case", VALID_OBJ, ids=[f.name for f in VALID_OBJ])
def test_valid_obj_forms_lose_nothing(case, tmp_path):
    """A BOM, comments, tabs, CRLF, slashes, negative indices, continuations: the same three triangles."""
    scene = load_scene(str(hostile.write_case(case, tmp_path)))
    assert np.array_equal(scene.primitives, hostile.TRIANGLES), case.what


def test_polygons_are_fans_in_file_order(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    t = load_scene(str(path)).primitives
    assert t.tolist() == [[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]]]


def test_every_limit_is_documented_and_named_in_errors():
    text = DOCS.read_text()
    for limit in limits.LIMITS:
        assert f"`{limit.name}`" in text, f"{limit.name} is not in {DOCS.name}"
        assert limit.name in limits.__doc__
        with pytest.raises(TraceError, match=re.escape(f"${limit.name}")):
            limit.check(limit.value + 1, "x", "amount")


def test_a_limit_is_read_from_the_environment_each_time(monkeypatch):
    monkeypatch.setenv("PLOC_MAX_PRIMITIVES", "2e3")
    assert limits.MAX_PRIMITIVES.value == 2000
    monkeypatch.setenv("PLOC_MAX_PRIMITIVES", "5")
    with pytest.raises(SceneError, match="limit of 5 primitives"):
        load_scene("builtin:teaching")


def test_an_archive_reads_back_exactly(tmp_path):
    arrays = {"a/b": np.arange(7, dtype="<i4"), "c": np.zeros((0, 3), "<f4"), "d": np.array([1.5, -0.0], "<f8")}
    archive.write_archive(tmp_path / "x.zip", {"format": "f", "version": 1}, arrays)
    meta, back = archive.read_archive(tmp_path / "x.zip", "f", 1)
    assert meta["format"] == "f" and set(back) == set(arrays)
    for name, a in arrays.items():
        assert back[name].dtype == a.dtype and back[name].shape == a.shape and back[name].tobytes() == a.tobytes()


def test_the_temporary_name_fits_any_legal_name(tmp_path):
    for length in (5, 200, 243, 254, 255):
        target = tmp_path / ("n" * (length - 4) + ".bin")
        with files.atomic_path(target) as tmp:
            assert len(tmp.name.encode()) <= 255 and tmp.suffix == ".bin"
            tmp.write_bytes(b"x")
        assert target.read_bytes() == b"x"
    assert sorted(len(p.name) for p in tmp_path.iterdir()) == [5, 200, 243, 254, 255]
