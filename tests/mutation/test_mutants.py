"""The planted-bug run's own tests: the mutants still match the source, planting works, and (on
demand, `-m mutation`) the whole run, which must leave no survivor.

The full run takes minutes, so the default suite only plants one bug and runs one test.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.mutation.mutants import MUTANTS

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("mutant", MUTANTS, ids=lambda m: m.name)
def test_the_mutant_still_matches_the_source(mutant):
    for module, old, _ in mutant.edits:
        source = Path(importlib.util.find_spec(module).origin).read_text()
        assert old in source, f"{mutant.name}: {module} no longer contains {old!r}; update tests/mutation/mutants.py"


def test_a_planted_bug_is_seen_by_the_test_that_should_kill_it(tmp_path):
    report = tmp_path / "report.json"
    test = "tests/test_golden.py::test_four_cubes_on_a_line[vectorized]"
    env = dict(os.environ, PLOC_MUTANT="sa-no-dz-dx", PLOC_MUTANT_REPORT=str(report))
    proc = subprocess.run([sys.executable, "-m", "pytest", "-p", "tests.mutation.plant", "-q", "-n", "0",
                           "-p", "no:cacheprovider", "-o", "addopts=", test], cwd=ROOT, env=env,
                          capture_output=True, text=True)
    result = json.loads(report.read_text())
    assert proc.returncode == 1 and result["failed"] == [test], proc.stdout[-2000:]
    assert result["planted"] == ["ploc.reference.spec.geometry"] and not result["stale"]


@pytest.mark.mutation
def test_every_planted_bug_is_killed():
    from tests.mutation.run import main

    assert main([]) == 0
