"""Shared fixtures and strict mode.

PLOC_STRICT=1 (set by .ci/run) turns every skip into a failure, except for tests marked `gpu`
whose reason is that no usable CUDA device is present (CI has none): a missing dependency, a
missing shared scene or an unbuilt module must not pass silently, in a GPU-marked test either.
A test that compares executions takes them from `runnable_executions`, which in strict mode fails
instead of dropping one that cannot run.

PLOC_EXECUTIONS=a,b (used by tests/mutation/run.py) narrows the parametrized executions to those
named, so a bug planted in the Python builds is judged by the independent oracles alone.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np
import pytest

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.tools.scenes import shared_scenes_dir

STRICT = os.environ.get("PLOC_STRICT") == "1"
# The probe's words for "this machine has no usable GPU" (ploc.gpu.cuda.native.cuda_unavailable).
NO_GPU_REASONS = ("no CUDA device", "CUDA device of compute capability")
ONLY_EXECUTIONS = [n for n in os.environ.get("PLOC_EXECUTIONS", "").split(",") if n]

# `make test` names the debugger it built in $PLOC_DEBUGGER (viz/egui/build.mk); pytest run on its
# own afterwards finds the same build.
_DEBUGGER = Path(__file__).resolve().parents[1] / "viz" / "egui" / "target" / "egui-test" / "ploc-debugger"
if "PLOC_DEBUGGER" not in os.environ and _DEBUGGER.is_file():
    os.environ["PLOC_DEBUGGER"] = str(_DEBUGGER)


def pytest_configure(config):
    config.addinivalue_line("markers", "mutation: the planted-bug run (tests/mutation/run.py); on demand only")
    if STRICT and ONLY_EXECUTIONS:
        raise pytest.UsageError("PLOC_EXECUTIONS narrows the executions tested; strict mode tests them all")


def pytest_collection_modifyitems(config, items):
    """The planted-bug run takes minutes: it runs only when asked for (`-m mutation`)."""
    if "mutation" in (config.option.markexpr or ""):
        return
    kept = [item for item in items if item.get_closest_marker("mutation") is None]
    if len(kept) < len(items):
        config.hook.pytest_deselected(items=[item for item in items if item.get_closest_marker("mutation")])
        items[:] = kept


def _skip_allowed(item, reason: str) -> bool:
    return item.get_closest_marker("gpu") is not None and any(r in reason for r in NO_GPU_REASONS)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if STRICT and report.skipped:
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        if _skip_allowed(item, reason):
            return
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
        if ONLY_EXECUTIONS and name not in ONLY_EXECUTIONS:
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


def runnable_executions() -> list[str]:
    """Every registered PLOC execution that can run here. One that cannot is dropped only when it
    needs a GPU and none is present; anything else (an unbuilt module, a missing driver library)
    fails in strict mode and is reported as a skip otherwise, never dropped in silence."""
    from ploc.reference.tools import executions

    names, missing = [], []
    for name in executions.names():
        if ONLY_EXECUTIONS and name not in ONLY_EXECUTIONS:
            continue
        reason = executions.get(name).unavailable()
        if reason is None:
            names.append(name)
        elif not (executions.get(name).needs_gpu and any(r in reason for r in NO_GPU_REASONS)):
            missing.append(f"{name}: {reason}")
    if missing:
        message = "executions that cannot run here: " + "; ".join(missing)
        pytest.fail(message) if STRICT else pytest.skip(message)
    return names


@pytest.fixture
def rng():
    return np.random.default_rng(20181)
