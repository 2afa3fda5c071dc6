"""Shared fixtures and strict mode.

PLOC_STRICT=1 (set by .ci/run) turns every skip into a failure, except for tests marked `gpu`
(they need a CUDA GPU, which CI does not have): a missing dependency or a missing shared scene
must not pass silently there.
"""

from __future__ import annotations

import functools
import os

import numpy as np
import pytest

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.tools.scenes import shared_scenes_dir

STRICT = os.environ.get("PLOC_STRICT") == "1"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if STRICT and report.skipped and item.get_closest_marker("gpu") is None:
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"strict mode (PLOC_STRICT=1): this test may not skip: {reason}"


def shared_scene(name: str):
    """A scene from ../shared/scenes, or a skip that says why (a fresh machine has no ../shared)."""
    folder = shared_scenes_dir()
    if folder is None or not (folder / f"{name}.npy").exists():
        pytest.skip(f"shared scene {name}.npy not found (looked in ../shared/scenes and $PLOC_SHARED_SCENES)")
    return load_scene(f"shared:{name}")


@functools.lru_cache(maxsize=None)
def scene(spec: str):
    """Load once per worker: `shared:NAME` is a scene from ../shared/scenes, else a builtin or a path."""
    return shared_scene(spec[len("shared:"):]) if spec.startswith("shared:") else load_scene(spec)


@functools.lru_cache(maxsize=256)
def cached_build(spec: str, impl: str, radius: int, ties: str, leaves: str, record: bool = True):
    """Builds are deterministic, so tests that need the same one share it within a worker."""
    return build(scene(spec), Config(radius=radius, ties=ties, leaves=leaves), impl=impl, record=record)


def execution_params(include_sequential: bool = True) -> list:
    """The registered PLOC executions as pytest params; GPU ones carry the `gpu` mark, so strict
    mode lets them skip where no CUDA device exists, and only them."""
    from ploc.reference.tools import executions

    params = []
    for name in executions.names():
        if name == "sequential" and not include_sequential:
            continue
        marks = [pytest.mark.gpu] if executions.get(name).needs_gpu else []
        params.append(pytest.param(name, marks=marks, id=name))
    return params


def require_execution(name: str) -> None:
    """Skip (with the probe's reason) when an execution cannot run here."""
    from ploc.reference.tools import executions

    reason = executions.get(name).unavailable()
    if reason:
        pytest.skip(f"{name} unavailable: {reason}")


@pytest.fixture
def rng():
    return np.random.default_rng(20181)
