"""Strict mode (PLOC_STRICT=1) itself: which skips it turns into failures.

A small test file is run in a fresh pytest with tests/conftest.py as a plugin, once strict and
once not. Only a GPU-marked test whose reason is that no CUDA device is present may skip; a
plain skip, a GPU-marked skip for another reason (an unbuilt module, a missing scene) and a
comparison that would silently drop an execution fail.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = '''
import pytest

pytestmark = pytest.mark.filterwarnings("ignore::pytest.PytestUnknownMarkWarning")
from ploc.reference.tools import executions
from tests.conftest import runnable_executions

@pytest.mark.gpu
def test_gpu_absent():
    pytest.skip("cuda unavailable: no CUDA device: CUDA driver version is insufficient")

@pytest.mark.gpu
def test_gpu_marked_but_module_missing():
    pytest.skip("cuda unavailable: CUDA module not built: run make test")

def test_plain_skip():
    pytest.skip("shared scene teapot.npy not found")

def test_dropped_execution(monkeypatch):
    monkeypatch.setattr(executions.REGISTRY["gl"].__class__, "unavailable",
                        lambda self: "no EGL" if self.name == "gl" else None)
    runnable_executions()
'''


def outcomes(tmp_path: Path, strict: bool) -> dict[str, str]:
    (tmp_path / "test_cases.py").write_text(CASES)
    env = dict(os.environ, PLOC_STRICT="1" if strict else "0")
    env.pop("PLOC_EXECUTIONS", None)
    proc = subprocess.run([sys.executable, "-m", "pytest", "-p", "tests.conftest", "-q", "-rA", "-n", "0",
                           "-p", "no:cacheprovider", "-o", "addopts=", "--rootdir", str(tmp_path),
                           str(tmp_path / "test_cases.py")], cwd=ROOT, env=env, capture_output=True, text=True)
    result = {}
    for line in proc.stdout.splitlines():  # -rA: "FAILED path::name - reason"; skips: "SKIPPED [1] path:line: ..."
        for word in ("PASSED", "FAILED"):
            if line.startswith(word) and "::" in line:
                result[line.split("::")[1].split(" ")[0]] = word
    result["skipped"] = sum(int(line.split("[")[1].split("]")[0]) for line in proc.stdout.splitlines()
                            if line.startswith("SKIPPED ["))
    result["stdout"] = proc.stdout
    return result


def test_strict_mode_lets_only_an_absent_gpu_skip(tmp_path):
    strict = outcomes(tmp_path, strict=True)
    assert strict.get("test_gpu_marked_but_module_missing") == "FAILED", strict["stdout"]
    assert strict.get("test_plain_skip") == "FAILED", strict["stdout"]
    assert strict.get("test_dropped_execution") == "FAILED", strict["stdout"]
    assert "test_gpu_absent" not in strict and strict["skipped"] == 1, strict["stdout"]
    relaxed = outcomes(tmp_path, strict=False)
    assert relaxed["skipped"] == 4, relaxed["stdout"]
