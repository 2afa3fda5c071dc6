"""Hostile scene files: each gives its clear SceneError (naming the file and what is wrong) fast,
never a crash or a hang, and `ploc build --out` on it exits 2 and leaves no file behind."""

from __future__ import annotations

import numpy as np
import pytest

from ploc.reference.cli.main import main
from ploc.reference.tools.stress.hostile import FILES, check_file


@pytest.mark.parametrize("case", FILES, ids=[case.name for case in FILES])
def test_hostile_file(case, tmp_path):
    outcome = check_file(case, tmp_path, cli=main)
    assert outcome.ok, f"{case.name} ({case.what}): {outcome.message}"
    assert not outcome.output_left


def test_a_failed_write_leaves_no_partial_file(tmp_path, monkeypatch, capsys):
    """The BVH and the trace are written through a temporary file: a failure mid-write removes it."""
    scene = tmp_path / "scene.npy"
    np.save(scene, np.random.default_rng(0).random((50, 3, 3), dtype=np.float32))
    calls = []

    def fail_after_first(fp, array, *args, **kwargs):
        calls.append(1)
        if len(calls) > 2:
            raise OSError(28, "No space left on device (simulated)")
        return original(fp, array, *args, **kwargs)

    original = np.lib.format.write_array
    monkeypatch.setattr(np.lib.format, "write_array", fail_after_first)
    code = main(["build", str(scene), "--impl", "vectorized", "--out", str(tmp_path / "out.bvh"), "--json"])
    assert code == 2 and "simulated" in capsys.readouterr().err, "one line naming the failure, no traceback"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.npy"], "a partial or temporary file was left"


def test_output_into_a_missing_folder_is_created_whole(tmp_path, capsys):
    scene = tmp_path / "scene.npy"
    np.save(scene, np.random.default_rng(1).random((20, 3, 3), dtype=np.float32))
    out = tmp_path / "new" / "folder" / "out.bvh"
    assert main(["build", str(scene), "--impl", "vectorized", "--out", str(out), "--json"]) == 0
    assert [p.name for p in out.parent.iterdir()] == ["out.bvh"]
