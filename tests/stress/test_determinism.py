"""Determinism: the same digest on every run, in every execution, and for the native build at
every thread count (1, 2, 4 OpenMP threads, each in a fresh process, since OpenMP reads
OMP_NUM_THREADS once at start-up; the native module offers no thread setting of its own)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.tools import executions
from tests.conftest import execution_params, require_execution, scene

SCENES = ["builtin:copies:n=100", "builtin:nut", "builtin:teaching"]
CONFIGS = [Config(), Config(leaves="adaptive", ties="paper"), Config(morton_bits=63, leaves="4")]


@pytest.fixture(scope="module")
def reference_digests():
    return {(spec, i): build(scene(spec), config, impl="vectorized").digest
            for spec in SCENES for i, config in enumerate(CONFIGS)}


@pytest.mark.parametrize("impl", execution_params())
@pytest.mark.parametrize("spec", SCENES)
def test_same_digest_every_run_and_execution(impl, spec, reference_digests):
    require_execution(impl)
    for i, config in enumerate(CONFIGS):
        digests = {build(scene(spec), config, impl=impl).digest for _ in range(2)}
        assert digests == {reference_digests[(spec, i)]}, f"{impl} on {spec} with {config}: {digests}"


CHILD = """
import json, sys
from ploc.reference import Config, load_scene
from ploc.reference import build
out = {}
for spec in sys.argv[1:]:
    for leaves in ("1", "adaptive"):
        out[f"{spec} {leaves}"] = build(load_scene(spec), Config(leaves=leaves), impl="native").digest
print(json.dumps(out))
"""


def test_native_same_digest_for_1_2_4_threads():
    if "native" not in executions.REGISTRY:
        pytest.skip("the native execution is not registered (gpu/cuda); this test needs it")
    require_execution("native")
    specs = ["builtin:room", "builtin:random:n=20000", "builtin:copies:n=2000"]
    runs = {}
    for threads in (1, 2, 4):
        env = dict(os.environ, OMP_NUM_THREADS=str(threads), OMP_DYNAMIC="false")
        done = subprocess.run([sys.executable, "-c", CHILD, *specs], env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        runs[threads] = json.loads(done.stdout.strip().splitlines()[-1])
    expected = {f"{spec} {leaves}": build(load_scene(spec), Config(leaves=leaves), impl="vectorized").digest
                for spec in specs for leaves in ("1", "adaptive")}
    for threads, digests in runs.items():
        assert digests == expected, f"{threads} threads: {digests} != vectorized {expected}"
