"""Fuzzing the scene loaders for a bounded time: mutants of valid seed files in every format,
and plain random bytes under every suffix. Each must load as a scene that builds a valid tree,
or give a SceneError: never another exception, never more than a few seconds."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ploc.reference.tools.scenes import SUPPORTED_EXTENSIONS
from ploc.reference.tools.stress.hostile import EDIT_OPERATIONS, SEEDS, apply_edits, fuzz_outcome

SEED_BYTES = {name: make() for name, make in sorted(SEEDS.items())}
edit = st.tuples(st.sampled_from(EDIT_OPERATIONS), st.floats(0, 1, exclude_max=True), st.binary(min_size=1, max_size=8))
FUZZ = settings(max_examples=1200, deadline=5000, suppress_health_check=[HealthCheck.too_slow], derandomize=True)


@FUZZ
@given(st.sampled_from(sorted(SEED_BYTES)), st.lists(edit, min_size=1, max_size=4))
def test_mutated_seed_files(name, edits):
    with tempfile.TemporaryDirectory() as folder:
        _, problem = fuzz_outcome(name, apply_edits(SEED_BYTES[name], edits), Path(folder))
    assert problem is None, problem


@settings(max_examples=600, deadline=5000, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(st.sampled_from(SUPPORTED_EXTENSIONS), st.binary(max_size=300))
def test_random_bytes(suffix, data):
    with tempfile.TemporaryDirectory() as folder:
        _, problem = fuzz_outcome(f"random{suffix}", data, Path(folder))
    assert problem is None, problem


def test_every_seed_file_loads():
    with tempfile.TemporaryDirectory() as folder:
        for name, data in SEED_BYTES.items():
            loaded, problem = fuzz_outcome(name, data, Path(folder))
            assert loaded and problem is None, f"{name}: {problem}"
