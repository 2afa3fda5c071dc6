"""Assertions shared by the test files."""

from __future__ import annotations

from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec.validate import validate


def assert_same_run(expected, actual, label: str = "") -> None:
    """Same digest and the same trace; on mismatch, name the first step and cluster that diverge."""
    if expected.trace is not None and actual.trace is not None:
        divergence = compare_traces(expected.trace, actual.trace)
        assert divergence is None, f"{label}: {expected.plan.impl} vs {actual.plan.impl}: {divergence}"
    assert expected.digest == actual.digest, f"{label}: digests differ but traces agree (trace writer bug?)"


def assert_valid(result, scene, label: str = "") -> None:
    verdict = validate(result.bvh, scene.boxes)
    assert verdict.valid, f"{label}: {verdict}"
