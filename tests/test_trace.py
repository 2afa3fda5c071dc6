"""The trace format: it round-trips, it is what the executions did, and comparisons name the
first divergence."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from ploc.reference import Config, Trace, TraceError, load_scene
from ploc.reference import build
from ploc.reference.spec.compare import compare_traces
from ploc.reference.io import load_trace, save_trace


@pytest.fixture(scope="module")
def trace():
    return build(load_scene("builtin:room"), Config(leaves="adaptive"), impl="vectorized", record=True).trace


def test_round_trip(tmp_path, trace):
    path = save_trace(trace, tmp_path / "room.trace")
    again = load_trace(path)
    assert compare_traces(trace, again) is None
    assert again.meta["digest"] == trace.bvh().digest()
    assert set(again.arrays) == set(trace.arrays)
    assert path.stat().st_mode & 0o400 and path.stat().st_mode & 0o040, "a normal file mode, not mkstemp's 0600"


def test_readable_without_python_specific_formats(tmp_path, trace):
    """The file is a plain zip: meta.json plus .npy arrays (no pickles, no floats as text)."""
    path = save_trace(trace, tmp_path / "room.trace")
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        meta = json.loads(z.read("meta.json"))
    assert meta["format"] == "ploc-trace" and meta["version"] == 1
    assert names == {"meta.json"} | {f"{name}.npy" for name in meta["arrays"]}
    assert not any(isinstance(v, float) for v in meta.values() if not isinstance(v, dict))


def test_iterations_are_consistent(trace):
    """Each iteration's compaction produces the next iteration's cluster array."""
    for k in range(trace.iterations - 1):
        it, nxt = trace.iteration(k), trace.iteration(k + 1)
        kept = it["next_position"] >= 0
        survivors = np.where(it["new_node"] >= 0, it["new_node"], it["clusters"])[kept]
        assert np.array_equal(nxt["clusters"][it["next_position"][kept]], survivors)
    assert trace.cluster_counts()[0] == trace.primitives


def test_compare_names_first_divergence(trace):
    broken = Trace(dict(trace.meta), {k: v.copy() for k, v in trace.arrays.items()})
    k = 3
    off = int(broken.arrays["iterations/offsets"][k])
    nn = broken.arrays["iterations/nn"]
    nn[off + 5] = nn[off + 5] + 1
    d = compare_traces(trace, broken)
    assert d is not None
    assert (d.step, d.iteration, d.index, d.field) == ("nearest_neighbours", 3, 5, "nn")
    assert "iteration 3" in str(d) and "cluster 5" in str(d)


def test_compare_different_configs():
    scene = load_scene("builtin:teaching")
    a = build(scene, Config(radius=1), impl="vectorized", record=True).trace
    b = build(scene, Config(radius=2), impl="vectorized", record=True).trace
    d = compare_traces(a, b)
    assert d.step == "input" and d.field == "config"


def test_truncated_and_corrupt_files(tmp_path, trace):
    path = save_trace(trace, tmp_path / "room.trace")
    data = path.read_bytes()
    (tmp_path / "cut.trace").write_bytes(data[: len(data) // 2])
    with pytest.raises(TraceError, match="cut.trace"):
        load_trace(tmp_path / "cut.trace")
    (tmp_path / "junk.trace").write_bytes(b"not a zip at all")
    with pytest.raises(TraceError, match="junk.trace"):
        load_trace(tmp_path / "junk.trace")
    with pytest.raises(TraceError, match="not found"):
        load_trace(tmp_path / "missing.trace")


def test_newer_version_is_refused(tmp_path, trace):
    newer = Trace(dict(trace.meta, version=2), trace.arrays)
    path = save_trace(newer, tmp_path / "v2.trace")
    with pytest.raises(TraceError, match="version 2 is newer"):
        load_trace(path)


def test_failed_write_leaves_no_file(tmp_path, trace):
    bad = Trace(trace.meta, dict(trace.arrays, broken=np.array([object()])))
    with pytest.raises(ValueError):
        save_trace(bad, tmp_path / "half.trace")
    assert list(tmp_path.iterdir()) == []
