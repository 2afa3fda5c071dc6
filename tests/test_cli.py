"""The command line: reports, files, exit codes (0 ok, 1 a negative answer, 2 bad input)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ploc.reference.cli.main import main

REQUIRED = {"impl", "primitives", "radius", "ties", "leaves", "morton_bits", "iterations", "nodes", "leaf_count",
            "sah_cost", "digest", "valid", "build_seconds", "plan"}


def run_json(capsys, *argv) -> tuple[int, dict]:
    code = main([*argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_build_json(capsys, tmp_path):
    code, report = run_json(capsys, "build", "builtin:city", "--impl", "vectorized", "--leaves", "adaptive",
                            "--out", str(tmp_path / "city.bvh"), "--trace", str(tmp_path / "city.trace"))
    assert code == 0
    assert REQUIRED <= set(report)
    assert report["valid"] and report["impl"] == "vectorized" and report["leaves"] == "adaptive"
    assert report["leaf_count"] < report["primitives"] and report["sah_cost"] > 0
    assert (tmp_path / "city.bvh").exists() and (tmp_path / "city.trace").exists()
    code, checked = run_json(capsys, "check", str(tmp_path / "city.bvh"), "builtin:city")
    assert code == 0 and checked["valid"] and checked["digest"] == report["digest"]


def test_check_rejects_a_bvh_of_another_scene(capsys, tmp_path):
    main(["build", "builtin:teaching", "--out", str(tmp_path / "t.bvh"), "--json"])
    capsys.readouterr()
    code, checked = run_json(capsys, "check", str(tmp_path / "t.bvh"), "builtin:city")
    assert code == 1 and not checked["valid"]


def test_trace_and_compare(capsys, tmp_path):
    for impl in ("sequential", "vectorized"):
        assert main(["trace", "builtin:teaching", "--impl", impl, "-o", str(tmp_path / f"{impl}.trace"), "--json"]) == 0
    main(["trace", "builtin:teaching", "--ties", "paper", "-o", str(tmp_path / "paper.trace"), "--json"])
    capsys.readouterr()
    code, same = run_json(capsys, "compare", str(tmp_path / "sequential.trace"), str(tmp_path / "vectorized.trace"))
    assert code == 0 and same["identical"]
    code, differ = run_json(capsys, "compare", str(tmp_path / "sequential.trace"), str(tmp_path / "paper.trace"))
    assert code == 1 and not differ["identical"] and differ["divergence"]["step"] == "input"


def test_explain_prints_the_plan(capsys):
    assert main(["build", "builtin:copies:n=2", "--radius", "14", "--explain"]) == 0
    out = capsys.readouterr().out
    assert "trivial path" in out and "radius clamped to 1" in out and "collapse skipped" in out


def test_scenes_lists_builtins(capsys):
    code = main(["scenes", "--json"])
    names = {row["scene"] for row in json.loads(capsys.readouterr().out)}
    assert code == 0
    assert {"builtin:teaching", "builtin:city", "builtin:random", "builtin:room", "builtin:copies",
            "builtin:airplane", "builtin:ant", "builtin:nut"} <= names


def _write_bad_inputs(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    cases = {}
    nan = np.zeros((4, 3, 3), np.float32)
    nan[2, 1, 0] = np.nan
    np.save(tmp_path / "nan.npy", nan)
    cases["nan"] = (tmp_path / "nan.npy", "primitive 2")
    inf = np.zeros((4, 2, 3), np.float32)
    inf[3, 0, 2] = np.inf
    np.save(tmp_path / "inf.npy", inf)
    cases["inf"] = (tmp_path / "inf.npy", "primitive 3")
    np.save(tmp_path / "shape.npy", np.zeros((4, 4, 3), np.float32))
    cases["shape"] = (tmp_path / "shape.npy", "shape")
    np.save(tmp_path / "dtype.npy", np.zeros((4, 3, 3), np.float64))
    cases["dtype"] = (tmp_path / "dtype.npy", "float64")
    np.save(tmp_path / "empty.npy", np.zeros((0, 3, 3), np.float32))
    cases["empty"] = (tmp_path / "empty.npy", "no primitives")
    (tmp_path / "broken.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n")
    cases["parse"] = (tmp_path / "broken.obj", "line 3")
    cases["missing"] = (tmp_path / "missing.ply", "not found")
    return cases


@pytest.mark.parametrize("case", ["nan", "inf", "shape", "dtype", "empty", "parse", "missing"])
def test_bad_input_exits_2_with_a_clear_message(capsys, tmp_path, case):
    path, needle = _write_bad_inputs(tmp_path)[case]
    assert main(["build", str(path)]) == 2
    err = capsys.readouterr().err
    assert path.name in err and needle in err, err
    assert err.count("\n") == 1, "one line, no traceback"


def test_bad_option_exits_2(capsys):
    assert main(["build", "builtin:teaching", "--leaves", "zero"]) == 2
    assert "leaves" in capsys.readouterr().err


def test_installed_entry_point(tmp_path):
    """The console script works as a user runs it (exit codes included)."""
    ploc = Path(sys.executable).with_name("ploc")
    env = dict(os.environ, COLUMNS="120")
    ok = subprocess.run([str(ploc), "build", "builtin:teaching", "--json"], capture_output=True, text=True, env=env)
    assert ok.returncode == 0 and json.loads(ok.stdout)["valid"]
    bad = subprocess.run([str(ploc), "build", str(tmp_path / "nope.obj")], capture_output=True, text=True, env=env)
    assert bad.returncode == 2 and "not found" in bad.stderr


def test_demo_writes_its_files(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for name in ("city-1.bvh", "city-adaptive.bvh", "city.trace", "city-clusters.png"):
        assert (tmp_path / name).stat().st_size > 0, name
        assert name in out
    from tests.oracles.pictures import distinct_colours, ink, load_rgb

    # Content, not a header: the clusters are drawn in Morton-order colours over a white page.
    picture = load_rgb(tmp_path / "city-clusters.png")
    assert ink(picture) > 0.05, "the cluster picture is nearly blank"
    assert distinct_colours(picture) > 100, "the clusters are not drawn in their Morton-order colours"
