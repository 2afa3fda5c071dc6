"""Refitting animated scenes (reference/tools/refit.py): exact boxes on the old topology, the
refit-or-rebuild decision per frame, the frame loaders, and `ploc build` on an animation."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ploc.reference import Config
from ploc.reference import build
from ploc.reference.spec.validate import validate
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.cli.main import main
from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.refit import build_animation, deformed, interior_levels, load_animation, refit
from tests.conftest import scene


@pytest.mark.parametrize("leaves", ["1", "adaptive", "4"])
@pytest.mark.parametrize("spec", ["builtin:room", "builtin:copies:n=50", "shared:teapot"])
def test_refit_on_the_same_frame_is_the_same_tree(spec, leaves):
    s = scene(spec)
    result = build(s, Config(leaves=leaves), impl="vectorized")
    assert refit(result.bvh, s.boxes).digest() == result.digest


@pytest.mark.parametrize("kind", ["wave", "twist", "explode"])
def test_refit_keeps_the_topology_with_exact_boxes(kind):
    animation = deformed(scene("shared:teapot").primitives, kind, 4)
    tree = build(animation.frame(0), Config(leaves="adaptive"), impl="vectorized").bvh
    boxes = primitive_boxes(animation.frame(3))
    moved = refit(tree, boxes)
    verdict = validate(moved, boxes)  # tight: every box is the exact union of what it holds
    assert verdict.valid, verdict
    for name in ("left", "right", "first", "count", "prims"):
        assert np.array_equal(getattr(moved, name), getattr(tree, name))
    assert not np.array_equal(moved.lo, tree.lo)


def test_refit_of_a_deep_tree():
    """The paper tie rule on copies builds a chain N deep: levels are walked one numpy step each."""
    s = scene("builtin:copies:n=2000")
    tree = build(s, Config(ties="paper", radius=1), impl="vectorized").bvh
    assert len(interior_levels(tree)) > 1000
    shifted = s.boxes + np.float32(1.0)
    assert validate(refit(tree, shifted), shifted).valid


def test_refit_rejects_another_primitive_count():
    s = scene("builtin:room")
    tree = build(s, Config(), impl="vectorized").bvh
    with pytest.raises(SceneError, match="primitives"):
        refit(tree, s.boxes[:-1])


def test_threshold_decides_refit_or_rebuild():
    animation = deformed(scene("shared:teapot").primitives, "twist", 6)
    config = Config(leaves="adaptive")
    always = build_animation(animation, config, "vectorized", threshold=math.inf, check=True)
    assert [r.action for r in always] == ["build"] + ["refit"] * 5 and all(r.valid for r in always)
    strict = build_animation(animation, config, "vectorized", threshold=0.0, check=True)
    for r in strict[1:]:
        assert r.growth <= 1.0 if r.action == "refit" else r.refit_growth > 1.0, r
    for r in strict:  # a rebuilt frame is exactly the build of that frame
        if r.action == "build":
            assert r.bvh.digest() == build(animation.frame(r.frame), config, impl="vectorized").digest
    assert sum(r.action == "build" for r in strict) > 1, "the twist must outgrow a zero threshold"
    with pytest.raises(SceneError, match="threshold"):
        build_animation(animation, config, "vectorized", threshold=-1)


def test_deformations_are_deterministic_and_start_at_the_input():
    base = scene("builtin:room").primitives
    for kind in ("wave", "twist", "explode"):
        a, b = deformed(base, kind, 5), deformed(base, kind, 5)
        assert np.array_equal(a.frame(0), base)
        assert np.array_equal(a.frame(4), b.frame(4)) and not np.array_equal(a.frame(4), base)
    with pytest.raises(SceneError, match="deformation"):
        deformed(base, "melt", 3)


def _frames(k=4, n=100):
    rng = np.random.default_rng(0)
    base = rng.random((n, 3, 3), dtype=np.float32)
    return np.stack([base + np.float32(0.01 * i) for i in range(k)])


def test_animation_from_a_folder_and_from_one_array(tmp_path):
    frames = _frames()
    folder = tmp_path / "frames"
    folder.mkdir()
    for i, frame in enumerate(frames):
        np.save(folder / f"f{i:03d}.npy", frame)
    np.save(tmp_path / "all.npy", frames)
    for spec in (folder, tmp_path / "all.npy"):
        animation = load_animation(spec)
        assert len(animation) == 4 and np.array_equal(animation.frame(2), frames[2])


def test_bad_animations_name_the_frame(tmp_path):
    frames = _frames()
    frames[2, 5, 1, 0] = np.nan
    np.save(tmp_path / "nan.npy", frames)
    with pytest.raises(SceneError, match="frame 2: primitive 5"):
        build_animation(load_animation(tmp_path / "nan.npy"), Config(), "vectorized")
    folder = tmp_path / "mixed"
    folder.mkdir()
    np.save(folder / "a.npy", _frames(1, 10)[0])
    np.save(folder / "b.npy", _frames(1, 11)[0])
    with pytest.raises(SceneError, match="but frame 0 has"):
        build_animation(load_animation(folder), Config(), "vectorized")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(SceneError, match="found none"):
        load_animation(empty)
    (tmp_path / "short.npy").write_bytes(np.lib.format.magic(1, 0) + b"garbage")
    with pytest.raises(SceneError):
        load_animation(tmp_path / "short.npy")


def test_cli_builds_an_animation(tmp_path, capsys):
    np.save(tmp_path / "anim.npy", _frames())
    assert main(["build", str(tmp_path / "anim.npy"), "--impl", "vectorized", "--refit-threshold", "0.5", "--json",
                 "--out", str(tmp_path / "out")]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["valid"] and len(report["frames"]) == 4 and report["frames"][0]["action"] == "build"
    assert report["builds"] + report["refits"] == 4
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [f"frame_{k:04d}.bvh" for k in range(4)]
    assert main(["build", "builtin:room", "--frames", "3", "--deform", "twist", "--impl", "vectorized"]) == 0
    out = capsys.readouterr().out
    assert "refit" in out or "build" in out
