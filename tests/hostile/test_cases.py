"""Every hostile input of cases.py through the CLI, in this process: the exit code, the first line of
the message, peak memory, time, and nothing left behind (harness.check asserts them all)."""

from __future__ import annotations

import importlib
from collections import Counter

import numpy as np
import pytest

from ploc.reference import Config, build, load_scene
from ploc.reference.cli.main import main
from ploc.reference.tools.stress import hostile
from ploc.reference.io import load_trace, save_trace
from tests.hostile.cases import BASE, CASES
from tests.hostile.harness import check

SCENE = "builtin:random:n=50,seed=3"


@pytest.fixture(scope="module", autouse=True)
def base_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile-base")
    scene = load_scene(SCENE)
    BASE.scene = folder / "scene.npy"
    np.save(BASE.scene, scene.primitives)
    BASE.trace = save_trace(build(scene, Config(leaves="adaptive"), impl="vectorized", record=True).trace, folder / "base.trace")
    BASE.trace_object = load_trace(BASE.trace)
    BASE.bvh = folder / "base.bvh"
    assert main(["build", str(BASE.scene), "--impl", "vectorized", "--leaves", "adaptive", "--out", str(BASE.bvh),
                 "--json", "--no-metrics"]) == 0
    # Import what the commands import lazily (trimesh and its loaders, the visualizers) before any
    # case is timed and measured: a first import under tracemalloc on a busy CI core takes seconds.
    for name, make in hostile.SEEDS.items():
        path = folder / name
        path.write_bytes(make())
        load_scene(str(path))
    importlib.import_module("ploc.viz.pyvista3d")
    importlib.import_module("ploc.viz.animate")
    importlib.import_module("ploc.viz.stepper")
    yield


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_case(case, tmp_path):
    check(case, tmp_path)


def test_ids_are_unique_and_every_reader_is_attacked():
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids))
    per_reader = Counter(c.reader for c in CASES)
    for reader in ("scene:npy", "scene:obj", "scene:ply", "scene:stl", "scene:gltf", "scene:paths", "procedural",
                   "archive", "trace", "compare", "bvh", "bench-json", "lesson", "output", "options"):
        assert per_reader[reader] >= 5, f"only {per_reader[reader]} cases for {reader}"
