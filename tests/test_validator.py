"""The validator catches each broken invariant (so that passing it means something)."""

from __future__ import annotations

import numpy as np
import pytest

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.spec.validate import validate
from ploc.reference.spec.bvh import Bvh


@pytest.fixture(scope="module")
def built():
    scene = load_scene("builtin:random:n=300")
    return scene, build(scene, Config(leaves="adaptive"), impl="vectorized").bvh


def broken(bvh: Bvh, **changes) -> Bvh:
    arrays = {k: v.copy() for k, v in bvh.arrays().items()}
    for name, edit in changes.items():
        edit(arrays[name])
    return Bvh.from_arrays(arrays)


def test_valid_tree_passes(built):
    scene, bvh = built
    assert validate(bvh, scene.boxes).valid


@pytest.mark.parametrize("what, edit, message", [
    ("shrunk box", {"hi": lambda a: a.__setitem__((0, 0), a[0, 0] - 1)}, "contain"),
    ("loose box", {"lo": lambda a: a.__setitem__((0, 1), a[0, 1] - 1)}, "exact union"),
    ("duplicate primitive", {"prims": lambda a: a.__setitem__(1, a[0])}, "permutation"),
    ("child points at root", {"left": lambda a: a.__setitem__(0, 0)}, "root"),
    ("shared child", {"right": lambda a: a.__setitem__(0, a[1] if a[1] > 0 else 5)}, "parent"),
    ("range gap", {"first": lambda a: a.__setitem__(np.flatnonzero(a >= 0)[-1], a.max() + 1)}, "tile"),
])
def test_broken_invariants_are_named(built, what, edit, message):
    scene, bvh = built
    verdict = validate(broken(bvh, **edit), scene.boxes)
    assert not verdict.valid, what
    assert any(message in e for e in verdict.errors), f"{what}: {verdict.errors}"


def test_wrong_primitive_count(built):
    scene, bvh = built
    assert not validate(bvh, scene.boxes[:-1]).valid
