"""`ploc stress`: the report (table and JSON), its exit code, and that the suite catches what it
claims to catch: a deliberately broken execution fails it, a refusing one is reported apart."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from ploc.reference.tools import executions
from ploc.reference.cli.main import main
from ploc.reference.spec.errors import ConfigError
from ploc.reference.tools.stress.cases import get_case
from ploc.reference.tools.stress.runner import check_case


def run_json(capsys, *argv) -> tuple[int, dict]:
    code = main(["stress", *argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_json_report_and_file(capsys, tmp_path):
    out = tmp_path / "report.json"
    code, report = run_json(capsys, "--impl", "vectorized", "--case", "n=3", "--case", "needles", "--no-files",
                            "-o", str(out))
    assert code == 0 and report["ok"] and report["executions"] == ["vectorized"]
    assert [c["name"] for c in report["cases"]] == ["needles", "n=3"]
    assert all(c["results"]["vectorized"]["status"] == "pass" for c in report["cases"])
    assert json.loads(out.read_text()) == report


def test_table_and_fuzz(capsys):
    assert main(["stress", "--impl", "vectorized", "--impl", "sequential", "--group", "radius", "--no-files",
                 "--fuzz", "1"]) == 0
    out = capsys.readouterr().out
    assert "radius_above_n" in out and "pass 3/3" in out and "fuzz:" in out and "all passed" in out


class FakeExecution(executions.Execution):
    def load(self):
        return FAKES[self.name]


def _invalid(boxes, config, record, progress):
    output = executions.get("vectorized").load()(boxes, config, record, progress)
    output.bvh.lo[0] += np.float32(1.0)  # the root no longer is the exact union of its children
    return output


def _other_ties(boxes, config, record, progress):
    flipped = config.replace(ties="paper" if config.ties == "robust" else "robust")
    output = executions.get("vectorized").load()(boxes, flipped, record, progress)
    return output


def _refuses(boxes, config, record, progress):
    if config.morton_bits != 30:
        raise ConfigError("fake does not implement morton_bits=63")
    return executions.get("vectorized").load()(boxes, config, record, progress)


FAKES = {"fake-invalid": _invalid, "fake-ties": _other_ties, "fake-refuses": _refuses}


@pytest.fixture
def fakes(monkeypatch):
    registry = dict(executions.REGISTRY)
    for name in FAKES:
        registry[name] = FakeExecution(name, "a deliberately wrong execution", "unused")
    monkeypatch.setattr(executions, "REGISTRY", registry)


def test_the_suite_fails_a_broken_execution(fakes):
    case = get_case("perfect_grid")
    invalid = check_case(case, "fake-invalid")
    assert invalid.status == "fail" and "does not contain" in invalid.failures[0]
    ties = check_case(case, "fake-ties")
    assert ties.status == "fail" and "first divergence" in ties.failures[0]
    refused = check_case(case, "fake-refuses")
    assert refused.status == "refused" and refused.passed == len(case.configs) - 1


def test_exit_code_reports_failures_and_refusals(fakes, capsys):
    code, report = run_json(capsys, "--impl", "fake-invalid", "--case", "n=33", "--no-files")
    assert code == 1 and not report["ok"]
    code, _ = run_json(capsys, "--impl", "fake-refuses", "--case", "n=33", "--no-files")
    assert code == 1
    code, _ = run_json(capsys, "--impl", "fake-refuses", "--case", "n=33", "--no-files", "--allow-refused")
    assert code == 0


def test_cases_are_deterministic():
    for name in ("span_float32_max", "mixed_building_screws", "n=257"):
        a, b = get_case(name).primitives(), get_case(name).primitives()
        assert a.dtype == np.float32 and np.array_equal(a, b)
    assert dataclasses.is_dataclass(get_case("n=1"))
